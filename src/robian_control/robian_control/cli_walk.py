"""`robian walk`: a walk scenario through the node graph, recorded to a bag.

Starts the graph as separate processes over real DDS (recorder, sim_node,
gait_player and, for Robian, gse_node and zmp_controller), lets the simulator
wait for discovery, shows progress, and prints the run's honest summary from
the bag once the recorder has closed it.

The robot (`--robot`, docs/architecture.md, 'Hardware in the loop'):
- `sim` (default): sim_node is started;
- `replay:BAG`: the robot topics of a recorded run (what hardware has: no /odom)
  are played as the robot, passive (in lockstep tick by tick, waiting for the
  controllers' commands of each tick, so the controllers see the recorded inputs);
- `external`: no robot is started; the controllers and the recorder run
  against whatever robot node is on the graph (a driver). The run ends when
  the robot publishes done/aborted on /robian/run_state, after `--duration` s
  of robot time (then "done" is published here), or when the robot has been
  silent for `--robot-timeout` s (then "aborted").
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path

from robian_control.composed import walk_composed
from robian_control.controllers import NODE_NAMES
from robian_control.evaluation import RunState, write_run_state
from robian_control.human_balance import DEFAULT_SETUP as DEFAULT_HUMAN_SETUP
from robian_control.human_balance import SETUPS as HUMAN_SETUPS
from robian_control.walk_graph import (
    REPLAY_TOPICS,
    SCENARIO_MODELS,
    WalkGraph,
    declare_from_args,
    start_timeout_s,
)
from robian_control.walk_params import (
    HEIGHT_RANGE_M,
    MASS_RANGE_KG,
    body_params,
    check_model,
    keep_with_bag,
    write_params,
)
from robian_control.walk_summary import print_summary
from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py.bag.reader import BagError, BagReader
from robian_msgs_py.cli import graph
from robian_msgs_py.cli.common import (
    CliError,
    UsageError,
    at_least,
    check_new_dir,
    check_step_divides,
    creatable_path,
    existing_bag,
    parser,
    positive,
    within,
)
from robian_msgs_py.launch import (
    LaunchError,
    NodeProcess,
    describe_exit,
    find_executable,
    first_exited,
    ros_args,
    stopped_sim_time,
)
from robian_msgs_py.lifecycle import EXECUTOR_ENV
from robian_msgs_py.publishing import create_contract_publisher, publish_reliably
from robian_sim.gait import load_gait
from robian_sim.gait.schedule import CYCLES, CYCLES_RANGE
from robian_sim.params import ParameterError

#: the verb's line in `robian -h` (read from here without importing the module)
DESCRIPTION = "run a walk scenario through the node graph"

SCENARIOS = ("robian", "human")
CONTROLLERS = ("gait_player", "gse_node", "zmp_controller")


def parse_robot(text: str) -> tuple[str, Path | None]:
    """`sim` | `external` | `replay:BAG` -> (kind, bag or None); CliError otherwise."""
    if text in ("sim", "external"):
        return text, None
    if text.startswith("replay:") and text[len("replay:") :]:
        try:
            bag = existing_bag(text[len("replay:") :])
        except argparse.ArgumentTypeError as exc:
            raise UsageError(f"--robot {text}: {exc}") from None
        return "replay", bag
    raise UsageError(f"--robot {text!r}: allowed sim, external, replay:BAG")


def _default_out(scenario: str) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("bags") / f"{scenario}-{stamp}"


class Progress:
    """Prints the simulator's progress from /diagnostics on one terminal line."""

    def __init__(self, total_s: float):
        self.total_s = total_s
        self.sim_t = 0.0
        self.rtf = 0.0
        self.final_state: str | None = None  # run_state done|aborted seen on the graph
        self.final_state_wall: float | None = None  # when it was seen (monotonic [s])
        self.robot_silent: dict[str, bool] = {}  # per controller, its last word
        self.first_stamp: int | None = None  # robot time of the first /joint_states [ns]
        self.last_stamp = 0
        self.last_state_wall: float | None = None
        self._to_publish: list[str] = []
        self._published = threading.Event()
        self._stop = threading.Event()
        self._ready = threading.Event()  # the listener's node and subscriptions exist
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._tty = sys.stderr.isatty()

    def start(self, timeout_s: float = 10.0) -> None:
        """Start listening in a background thread; returns once its subscriptions exist (at
        most timeout_s [s]), so that a graph started next is heard from its first tick."""
        self._thread.start()
        self._ready.wait(timeout_s)

    def _spin(self) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        graph.mark_dds_used()  # `robian walk` then ends by graph.end_process
        context = rclpy.Context()
        rclpy.init(context=context)
        node = rclpy.create_node("walk_progress", context=context)

        def on_diag(msg) -> None:
            for name, v in cv.diagnostic_values(msg).items():
                if "robot_silent" in v:
                    self.robot_silent[name] = v["robot_silent"] == "true"
            vals = cv.diagnostic_values(msg).get("sim_node")
            if vals:
                self.sim_t = float(vals.get("sim_time_s", 0.0))
                self.rtf = float(vals.get("real_time_factor", 0.0))

        node.create_subscription(
            contract.DIAGNOSTICS.msg_class,
            contract.DIAGNOSTICS.name,
            on_diag,
            contract.DIAGNOSTICS.qos.to_rclpy(),
        )

        def on_run_state(msg) -> None:
            if msg.data in contract.RUN_STATE_FINAL:
                if self.final_state is None:
                    self.final_state_wall = time.monotonic()
                self.final_state = msg.data

        def on_state(msg) -> None:
            stamp = cv.time_to_ns(msg.header.stamp)
            if self.first_stamp is None:
                self.first_stamp = stamp
            self.last_stamp = stamp
            self.last_state_wall = time.monotonic()
            if not self.rtf:  # no sim_node diagnostics (external or replayed robot)
                self.sim_t = (stamp - self.first_stamp) * 1e-9

        for t, cb in ((contract.RUN_STATE, on_run_state), (contract.JOINT_STATES, on_state)):
            node.create_subscription(t.msg_class, t.name, cb, t.qos.to_rclpy())

        run_state = create_contract_publisher(node, contract.RUN_STATE)
        ex = SingleThreadedExecutor(context=context)
        ex.add_node(node)
        self._ready.set()
        last = 0.0
        while not self._stop.is_set():
            ex.spin_once(timeout_sec=0.05)
            while self._to_publish:
                publish_reliably(run_state, cv.string_msg(self._to_publish.pop(0)))
                self._published.set()
            now = time.monotonic()
            if now - last >= (0.2 if self._tty else 2.0) and self.sim_t > 0:
                last = now
                pct = 100.0 * self.sim_t / self.total_s if self.total_s else 0.0
                line = (
                    f"  t = {self.sim_t:6.2f} / {self.total_s:.2f} s  ({pct:3.0f} %)  "
                    f"RTF {self.rtf:.2f}"
                )
                print(
                    ("\r" + line) if self._tty else line,
                    end="" if self._tty else "\n",
                    file=sys.stderr,
                    flush=True,
                )
        if self._tty:
            print(file=sys.stderr)
        node.destroy_node()
        ex.shutdown()
        rclpy.shutdown(context=context)

    def robot_time_s(self) -> float:
        """Robot time [s] from the first /joint_states seen to the last."""
        return 0.0 if self.first_stamp is None else (self.last_stamp - self.first_stamp) * 1e-9

    def silent_s(self) -> float:
        """Wall time [s] since the last /joint_states (0 before the first)."""
        return 0.0 if self.last_state_wall is None else time.monotonic() - self.last_state_wall

    def publish_run_state(self, state: str, timeout_s: float = 5.0) -> None:
        """Publish running | done | aborted on /robian/run_state (the orchestrator's word)."""
        self._published.clear()
        self._to_publish.append(state)
        self._published.wait(timeout_s)

    def stop(self) -> None:
        """Stop listening (nothing to stop when a node failed to start before start())."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)


def build_graph(args, out: Path) -> list[tuple[str, list[str]]]:
    """The (name, argv) of every node process of the scenario, recorder first.

    The nodes, their parameters and reader counts are robian_control.walk_graph's
    declaration of args (the one the composed runner reads too).
    """
    robot, bag = parse_robot(args.robot)
    graph = declare_from_args(args, robot)
    rec = find_executable("robian_msgs_py", "recorder")
    # sim time from the start: "auto" falls back to wall time when /clock is late (a
    # slow start-up), and a bag's log times must not depend on how fast nodes start
    # use_sim_time: the recorder stamps its own /diagnostics with its clock, sim time here
    rec_cmd = [str(rec), "-o", str(out), "--stop-on-run-state", "--time-source", "sim"]
    nodes: list[tuple[str, list[str]]] = [
        ("recorder", [*rec_cmd, *ros_args({"use_sim_time": True})])
    ]
    for node in graph.nodes:
        if not node.started:
            continue  # an external robot: already on the graph
        if node.package is None:  # a replayed bag plays the robot
            nodes.append((node.name, replay_command(bag, node.subscribes, args.clock)))
            continue
        exe = find_executable(node.package, node.name)
        nodes.append((node.name, [str(exe), *ros_args(graph.parameters(node.name))]))
    if getattr(args, "controllers_in_one_process", False):
        nodes = host_controllers(nodes, graph, out.parent / f"{out.name}.logs")
    return nodes


def host_controllers(
    nodes: list[tuple[str, list[str]]], graph: WalkGraph, logs: Path
) -> list[tuple[str, list[str]]]:
    """The graph with its controller nodes in one `controllers` process (at the first one's
    place), each node's declared parameters (graph.parameters) in its section of
    logs/controllers.params.yaml."""
    import yaml

    hosted = [name for name, _ in nodes if name in NODE_NAMES]
    if not hosted:
        return nodes
    sections = {name: {"ros__parameters": graph.parameters(name)} for name in hosted}
    logs.mkdir(parents=True, exist_ok=True)
    path = logs / "controllers.params.yaml"
    path.write_text(yaml.safe_dump(sections, sort_keys=False))
    names = ",".join(hosted)
    exe = str(find_executable("robian_control", "controllers"))
    cmd = [exe, "--nodes", names, "--ros-args", "--params-file", str(path)]
    first = next(i for i, (name, _) in enumerate(nodes) if name in NODE_NAMES)
    rest = [(name, c) for name, c in nodes if name not in NODE_NAMES]
    return rest[:first] + [("controllers", cmd)] + rest[first:]


#: The processes `--cpus` can pin ("robot": sim_node or the replayed bag's player).
PINNABLE = ("robot", "sim_node", "torso_wrench", "controllers", *NODE_NAMES, "recorder")


def parse_cpus(text: str) -> dict[str, set[int]]:
    """--cpus "robot:0,controllers:1" -> {process: CPUs}; a CPU list may be "0-1" or "0+2".

    UsageError naming the bad entry, an unknown process (allowed: PINNABLE) or a CPU this
    process may not run on (os.sched_getaffinity).
    """
    usable = os.sched_getaffinity(0)
    out: dict[str, set[int]] = {}
    for entry in (e.strip() for e in text.split(",") if e.strip()):
        name, sep, cpus = entry.partition(":")
        if not sep or name not in PINNABLE:
            raise UsageError(
                f"--cpus {entry!r}: want PROCESS:CPUS, PROCESS one of {', '.join(PINNABLE)}"
            )
        chosen: set[int] = set()
        try:
            for part in cpus.split("+"):
                lo, _, hi = part.partition("-")
                chosen.update(range(int(lo), int(hi or lo) + 1))
        except ValueError:
            raise UsageError(f"--cpus {entry!r}: CPUS is N, N-M or N+M") from None
        if not chosen or not chosen <= usable:
            raise UsageError(
                f"--cpus {entry!r}: CPUs {sorted(chosen)} not all usable; usable: {sorted(usable)}"
            )
        out["sim_node" if name == "robot" else name] = chosen
    return out


def pin_process(name: str, proc: NodeProcess, cpus: dict[str, set[int]]) -> bool:
    """Pin the started process `name` to its CPUs in cpus (parse_cpus; "robot", a replayed
    bag's player, counts as sim_node), right after its start: its threads (DDS, the
    executor) start later and inherit the mask. Whether cpus named it."""
    chosen = cpus.get("sim_node" if name == "robot" else name)
    if chosen is None:
        return False
    try:
        os.sched_setaffinity(proc.proc.pid, chosen)
    except OSError as exc:  # it ended already: robian walk names the dead node
        print(f"robian walk: --cpus: cannot pin {name}: {exc}", file=sys.stderr)
    return True


def replay_command(bag: Path, commands: Sequence[contract.Topic], clock: str) -> list[str]:
    """`robian bag play` of bag's robot topics as the robot (lockstep: tick by tick, waiting
    for the commands the declared robot reads, walk_graph.lockstep_commands)."""
    c = contract

    try:
        reader = BagReader(str(bag)).scan()  # a whole scan: is the bag damaged?
        recorded = set(reader.topics)
    except BagError as exc:
        raise CliError(f"--robot replay:{bag}: {exc}") from None
    note = reader.damage_note()
    if note:  # the robot plays the readable part: say how much of the run that is
        print(f"robian walk: warning: --robot replay: {note}", file=sys.stderr)
    topics = [t.name for t in REPLAY_TOPICS if t.name in recorded]
    if c.JOINT_STATES.name not in topics:
        raise CliError(f"--robot replay:{bag}: the bag has no {c.JOINT_STATES.name}")
    robian = [
        sys.executable,
        "-c",
        "import sys; from robian_msgs_py.cli import main; sys.exit(main())",
    ]
    cmd = [*robian, "bag", "play", str(bag), "--topics", *topics]
    cmd += ["--wait-matched", "1"]
    if clock == "lockstep":
        cmd += ["--lockstep", "--trigger", c.JOINT_STATES.name, "--wait-for"]
        cmd += [t.name for t in commands]
    return cmd


def parse_args(argv: list[str], prog: str = "robian walk") -> argparse.Namespace:
    """The options of `robian walk` (CliError for a bad combination)."""
    p = parser(prog, __doc__.splitlines()[0])
    p.add_argument("--scenario", choices=SCENARIOS, default="robian")
    p.add_argument(
        "--pattern",
        choices=("retargeted", "human"),
        default="retargeted",
        help="robian16 legs: the ZMP-consistent pattern or the raw human replay",
    )
    p.add_argument(
        "--setup",
        choices=sorted(HUMAN_SETUPS),
        default=None,
        help="human25: the retargeted walk with this balance setup (robian_control."
        "human_balance; zmp_controller runs its leg strategies, no moving masses); "
        f"default for --scenario human --pattern retargeted: {DEFAULT_HUMAN_SETUP} "
        "(open: the open-loop baseline)",
    )
    p.add_argument("--no-zmp", action="store_true", help="ZMP control off (GSE laws unchanged)")
    p.add_argument(
        "--no-ankle", action="store_true", help="no DCM ankle strategy: the moving masses alone"
    )
    p.add_argument("--clock", choices=("lockstep", "realtime"), default="lockstep")
    p.add_argument(
        "--duration",
        type=at_least(0.0, "s", float),
        default=0.0,
        help="[s], 0: the whole schedule",
    )
    p.add_argument("--gait", default="normative", help="normative or a marker file")
    add_cycles_argument(p)
    add_body_arguments(p)
    p.add_argument(
        "--rate", type=positive("Hz"), default=contract.CONTROL_RATE_HZ, help="control [Hz]"
    )
    p.add_argument(
        "--dt", type=positive("s"), default=contract.PHYSICS_DT, help="physics step [s]"
    )
    p.add_argument("--out", type=creatable_path, default=None, help="bag directory")
    p.add_argument(
        "--json", type=creatable_path, default=None, help="write the summary as JSON here"
    )
    p.add_argument(
        "--robot",
        default="sim",
        metavar="sim|replay:BAG|external",
        help="the robot: sim_node (default), a bag's robot topics played as the robot, "
        "or none started (a driver already on the graph)",
    )
    p.add_argument(
        "--torso-wrench",
        action="store_true",
        help="with --robot external|replay:BAG: start torso_wrench, the embedded upper "
        "body's wrench for each robot tick (for a robot that publishes no /torso/wrench)",
    )
    p.add_argument(
        "--lockstep-timeout",
        type=positive("s"),
        default=None,
        metavar="S",
        help=f"sim_node's wait for a tick's commands (default {contract.LOCKSTEP_TIMEOUT_S} s)",
    )
    p.add_argument(
        "--stop-after-fall",
        type=float,
        default=None,
        metavar="S",
        help="sim_node: stop this long [s sim] after a fall (default 0.5; < 0: never)",
    )
    p.add_argument(
        "--robot-timeout",
        type=positive("s"),
        default=5.0,
        metavar="S",
        help="external robot: abort after this long [s wall] without /joint_states",
    )
    p.add_argument(
        "--controllers-in-one-process",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="gse_node, zmp_controller and gait_player in one process on one executor "
        "(robian_control.controllers), their messages to each other handed over in-process "
        "(and over DDS to the others): the same bag, fewer process hops (default: on in "
        "real time, where it halved the controllers' latency p50; off in lockstep)",
    )
    p.add_argument(
        "--cpus",
        type=parse_cpus,
        default={},
        metavar="PROC:CPUS,...",
        help="pin node processes to CPUs, e.g. robot:0,controllers:1 (PROC: "
        f"{', '.join(PINNABLE)}; CPUS: N, N-M or N+M)",
    )
    p.add_argument(
        "--composed",
        action="store_true",
        help="the node cores in this one process, wired directly without DDS (batch runs)",
    )
    args = p.parse_args(argv)
    if args.controllers_in_one_process is None:  # bench/README.md, "In-process delivery"
        args.controllers_in_one_process = args.clock == "realtime"
    robot, _ = parse_robot(args.robot)
    if args.torso_wrench and robot == "sim":
        raise UsageError(
            "--torso-wrench is for --robot external|replay:BAG (sim_node has its own)"
        )
    if args.setup is not None and (args.scenario != "human" or args.pattern != "retargeted"):
        raise UsageError(
            f"--setup {args.setup} is for --scenario human --pattern retargeted, got "
            f"--scenario {args.scenario} --pattern {args.pattern}"
        )
    check_step_divides(args.dt, args.rate)
    if args.composed and robot != "sim":
        raise UsageError(f"--composed runs the simulated robot only, not --robot {args.robot}")
    if args.out is not None:
        check_new_dir(args.out, "--out")
    if args.gait not in ("normative", "") and not Path(args.gait).is_file():
        raise UsageError(f"--gait {args.gait!r}: no such marker file (or give normative)")
    if args.setup is None and args.scenario == "human" and args.pattern == "retargeted":
        args.setup = DEFAULT_HUMAN_SETUP  # the manikin's walk that stands
    args.body = parse_body(args)
    args.params_file = ""  # set by main once the body's file is written (walk_params)
    return args


def add_cycles_argument(p: argparse.ArgumentParser) -> None:
    """--cycles N: established walking cycles of the schedule (robian walk, robian study)."""
    lo, hi = CYCLES_RANGE
    p.add_argument(
        "--cycles",
        type=within(lo, hi, kind=int),
        default=CYCLES,
        metavar="N",
        help=f"established walking cycles of the schedule, {lo}-{hi} (default {CYCLES}, "
        "the paper's)",
    )


def add_body_arguments(p: argparse.ArgumentParser) -> None:
    """--params FILE, --mass KG and --height M (robian walk, robian study)."""
    p.add_argument(
        "--params",
        type=Path,
        default=None,
        metavar="FILE",
        help="parameter file, any of its parameters (default: the shipped one)",
    )
    p.add_argument(
        "--mass",
        type=within(*MASS_RANGE_KG, "kg"),
        default=None,
        help=f"body mass [kg], {MASS_RANGE_KG[0]:g}-{MASS_RANGE_KG[1]:g} "
        "(default: the parameter file's, 25)",
    )
    p.add_argument(
        "--height",
        type=within(*HEIGHT_RANGE_M, "m"),
        default=None,
        help=f"body height [m], {HEIGHT_RANGE_M[0]:g}-{HEIGHT_RANGE_M[1]:g} "
        "(default: the parameter file's, 1.10; with --mass a body-mass index of 10-60)",
    )
    p.add_argument(
        "--prosthesis",
        default=None,
        metavar="SIDE:KIND",
        help="a transtibial prosthesis replacing that side's foot and ankle, SIDE left or "
        "right: SIDE:passive (a spring-damper ankle), SIDE:powered (a motor commanded by the "
        "prosthesis_controller node: stance impedance and push-off), SIDE:ideal (powered, "
        "tracking the leg command with the intact servo's gains, the anatomical foot's "
        "mass), SIDE:esr (an energy-storing foot: a keel on a near-rigid ankle and a sprung "
        "forefoot); robian_sim.prosthesis; default: none",
    )
    p.add_argument(
        "--prosthesis-balance",
        action="store_true",
        help="with a prosthesis: the prosthesis-aware balance (prosthesis.balance 1: the "
        "sound ankle takes the ankle strategy's sagittal share, hip and knee lift the "
        "prosthetic sole in swing); default: the intact controllers",
    )


def parse_body(args) -> dict | None:
    """The parameter file of args.params / mass / height (walk_params.body_params), None
    when none is given (the shipped body: the nodes get no params_file); UsageError naming
    the bad value and its allowed range."""
    prosthesis = getattr(args, "prosthesis", None)
    asked = prosthesis is not None or getattr(args, "prosthesis_balance", False)
    if args.params is None and args.mass is None and args.height is None and not asked:
        return None
    if args.params is not None and not args.params.is_file():
        raise UsageError(f"--params {str(args.params)!r}: no such file")
    try:
        data = body_params(args.params, args.mass, args.height, prosthesis)
        if getattr(args, "prosthesis_balance", False):
            if not data.get("prosthesis"):
                raise ParameterError(
                    "--prosthesis-balance: the run has no prosthesis; give --prosthesis "
                    "SIDE:KIND or a --params file with a prosthesis section"
                )
            data["prosthesis"]["balance"] = 1
        check_model(SCENARIO_MODELS[args.scenario], data)  # what only the built model says
    except ParameterError as exc:
        raise UsageError(str(exc)) from None
    return data


def main(argv: list[str], prog: str = "robian walk") -> int:
    """Run a walk; exit 0 when the run completed (fallen or not), 1 when it aborted."""
    args = parse_args(argv, prog)
    robot, _ = parse_robot(args.robot)
    out = args.out or _default_out(args.scenario)
    check_new_dir(out, "output directory")
    env = dict(os.environ)
    if args.clock == "realtime":
        # the EventsExecutor (lockstep's default: faster) gives callbacks no message info,
        # so the controllers' latency would leave out the executor queue's wait: in real
        # time, where the latency is the figure, the node processes take the
        # SingleThreadedExecutor unless $ROBIAN_EXECUTOR says otherwise
        env.setdefault(EXECUTOR_ENV, "single")
    logs = out.parent / f"{out.name}.logs"
    if args.body is not None:  # one file for every node, the composed run's included
        args.params_file = str(write_params(args.body, logs))
    try:
        graph = build_graph(args, out)
    except LaunchError as exc:
        raise CliError(str(exc)) from None

    total = args.duration or float(load_gait(args.gait, cycles=args.cycles).duration)
    print(
        f"robian walk: {args.scenario} ({args.pattern}"
        + (f", setup {args.setup}" if args.setup else "")
        # human25 has no moving masses: no ZMP control to report
        + (f", ZMP {'off' if args.no_zmp else 'on'}" if args.scenario == "robian" else "")
        + (
            f", body {args.body['body']['mass']:g} kg, {args.body['body']['height']:g} m"
            if args.body is not None
            else ""
        )
        + (f", prosthesis {args.prosthesis}" if args.prosthesis else "")
        + (", prosthesis-aware balance" if args.prosthesis_balance else "")
        + (f", {args.cycles} cycles" if args.cycles != CYCLES else "")
        + f", {args.clock}, robot {args.robot}), {total:.2f} s -> {out}",
        file=sys.stderr,
    )
    if args.composed:  # the same reactions and bag, no processes (robian_control.composed)
        if robot != "sim":
            raise CliError(f"--composed runs the simulated robot only, not --robot {args.robot}")

        return walk_composed(args, out)
    procs: dict[str, NodeProcess] = {}
    progress = Progress(total)
    run = RunState("aborted", "robian walk did not start the graph", clock=args.clock)
    wall0 = time.perf_counter()
    wall = 0.0
    status = 1
    try:
        # listening before the graph starts: sim_node then matches this reader before tick 0,
        # and a node killed early is named at its sim time (a listener started after the
        # graph once had no state yet at tick 50 under load: "died at sim time 0.00 s")
        progress.start()
        for name, cmd in graph:
            procs[name] = NodeProcess(name, cmd, logs / f"{name}.log", env=env)
            pin_process(name, procs[name], args.cpus)
        for name in set(args.cpus) - {"sim_node" if n == "robot" else n for n in procs}:
            print(f"robian walk: --cpus: no {name} process in this graph", file=sys.stderr)
        status = wait_for_robot(args, robot, procs, progress, run, out)
        wall = time.perf_counter() - wall0
        rec = procs["recorder"]
        if rec.wait(30.0) is None:
            print(
                "robian walk: the recorder did not close the bag in 30 s; stopping it",
                file=sys.stderr,
            )
    except KeyboardInterrupt:
        print("\nrobian walk: interrupted; stopping the graph", file=sys.stderr)
        t = run_sim_time(robot, progress)
        run = RunState("aborted", "interrupted (Ctrl-C)", None, None, t, args.clock)
        status = 130
    finally:
        progress.stop()
        # the usual order (launch.py): the robot first, the controllers, the recorder last
        order = ["sim_node", "robot", "torso_wrench", "gait_player", "gse_node"]
        order += ["zmp_controller", "controllers", "recorder"]
        for name in order + [n for n in procs if n not in order]:
            if name in procs:
                procs[name].stop()
    robot_proc = procs.get("sim_node") or procs.get("robot")
    if status not in (0,) and robot_proc is not None and run.node == robot_proc.name:
        if robot_proc.returncode is not None and robot_proc.returncode > 0:
            print(
                f"robian walk: {robot_proc.name} exited with status {status}; its log:",
                file=sys.stderr,
            )
            print(robot_proc.tail(), file=sys.stderr)
    if not (out / "metadata.yaml").exists() and not list(out.glob("*.mcap")):
        print(f"robian walk: no bag was written in {out}", file=sys.stderr)
        return 1
    # how the run ended, beside the bag, for print_summary and robian bag report
    write_run_state(out, run)
    keep_with_bag(args.params_file, out)
    rec_status = procs["recorder"].returncode if "recorder" in procs else None
    if rec_status not in (0, None) and not (out / "metadata.yaml").exists():
        if run.node != "recorder":  # abort_for_dead_node said it already
            # a killed recorder leaves its last chunk and no footer
            # (docs/architecture.md, 'Measured figures')
            print(
                f"robian walk: the recorder exited with status {rec_status} before closing "
                f"the bag; `robian bag reindex {out}` recovers what it wrote",
                file=sys.stderr,
            )
        return 1
    # The real-time factor is sim_node's own (from its first tick); the wall
    # time here includes starting the processes and discovery.
    print_summary(args, out, wall if status == 0 else None)
    return 0 if status == 0 and not run.aborted else 1


def wait_controllers_silent(progress: Progress, names: list[str], timeout_s: float = 5.0):
    """Wait until each of names reported the robot silent (its safe command sent)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if all(progress.robot_silent.get(n) for n in names):
            # DDS orders nothing across writers: let the recorder, which lags in real
            # time, take the reports before "aborted" starts its drain
            time.sleep(1.0)
            return
        time.sleep(0.02)
    late = [n for n in names if not progress.robot_silent.get(n)]
    print(f"robian walk: no robot-silent report from {', '.join(late)}", file=sys.stderr)


#: How often [s] robian walk polls its node processes (a dead node is named within 1 s).
WATCH_PERIOD_S = 0.1
#: How long [s] a node that exited with status 0 may precede the run's final state on the
#: graph before it counts as dead (it left on "done", which robian walk hears a bit later).
CLEAN_EXIT_GRACE_S = 1.0


def run_sim_time(robot: str, progress: Progress) -> float:
    """The run's sim time [s] now: the stamp of the last /joint_states heard (sim_node and a
    replayed bag start at 0; an external robot's time counts from its first state)."""
    if progress.first_stamp is None:
        return progress.sim_t
    return progress.robot_time_s() if robot == "external" else progress.last_stamp * 1e-9


#: How long robian walk's listener must have heard no /joint_states before a dead node's
#: sim time is read [s], and the longest it waits for that (DEATH_SETTLE_LIMIT_S).
# 0.2 s named a gait_player killed after tick 50 at 0.01 s in a clean clone run on two
# pytest workers: the listener's thread was starved longer than that (the recorder's
# drain_quiet is 1.0 s for the same reason)
DEATH_SETTLE_S = 1.0
DEATH_SETTLE_LIMIT_S = 2.0


def settled_sim_time(robot: str, progress: Progress) -> float:
    """run_sim_time once the listener has taken the states already on their way (none for
    DEATH_SETTLE_S, at most DEATH_SETTLE_LIMIT_S [s]). A node's death stops the lockstep
    chain, and a listener behind it (its thread starved on a busy 2-core machine) would
    name a sim time before the death: in a clean-clone run, "died at sim time 0.00 s" for
    a controller killed after tick 50."""
    deadline = time.monotonic() + DEATH_SETTLE_LIMIT_S
    while time.monotonic() < deadline and (
        progress.first_stamp is None or progress.silent_s() < DEATH_SETTLE_S
    ):
        time.sleep(0.02)
    return run_sim_time(robot, progress)


#: How long [s] the robot may take to log where it stopped after SIGINT (sim_node says it
#: first thing), and to exit: its flush waits up to 5 + 2 s for acknowledgements that a
#: dead reader never sends, and SIGTERM before that would end the flush with a traceback.
ROBOT_STOP_LINE_S = 10.0
ROBOT_STOP_GRACE_S = 15.0


def log_size(proc: NodeProcess) -> int:
    """The size of proc's log now [bytes] (0 if it has none yet)."""
    try:
        return proc.log_path.stat().st_size
    except OSError:
        return 0


def robot_stopped_time(
    proc: NodeProcess, start: int = 0, timeout_s: float = ROBOT_STOP_LINE_S
) -> float | None:
    """The sim time [s] at which the robot process says it stopped (its STOPPED_AT log
    line past byte start, sent on SIGINT), waiting up to timeout_s [s] or until it exits;
    None if it did not say. In lockstep a dead controller stops the robot's clock at the
    tick it left unanswered, so this is the time of death by the robot's own clock: robian
    walk's listener, starved on a busy 2-core machine, named 0.00 s for a death at 0.10 s
    (CI, twice) even after waiting for a second of silence."""
    deadline = time.monotonic() + timeout_s
    while True:
        exited = proc.returncode is not None
        with open(proc.log_path, "rb") as log:
            log.seek(start)
            t = stopped_sim_time(log.read().decode(errors="replace"))
        if t is not None or exited or time.monotonic() > deadline:
            return t
        time.sleep(0.02)


#: How long [s] the robot process may outlive the run's final state on the graph before
#: robian walk stops it (sim_node's flush waits at most 2 x 5 s for acknowledgements).
ROBOT_EXIT_GRACE_S = 20.0
#: How long [s wall] a simulated or replayed robot that still runs may go without a
#: /joint_states (ROBOT_FIRST_STATE_S: from the start, discovery included) before robian
#: walk calls it hung. sim_node's own start (30 s) and lockstep (5 s) timeouts end a
#: stalled graph well before; these bound a process blocked where no timeout reaches.
ROBOT_STALL_S = 60.0
ROBOT_FIRST_STATE_S = 120.0


def robot_hang(
    progress: Progress,
    started: float,
    now: float | None = None,
    first_state_s: float = ROBOT_FIRST_STATE_S,
) -> str:
    """Why the robot process, still running, counts as hung ("" while it does not).

    started, now: monotonic times [s] of the graph's start and of now (default: now);
    first_state_s: the longest wait for the first /joint_states [s] (a long walk's
    controllers plan longer: first_state_timeout_s).
    """
    now = time.monotonic() if now is None else now
    if progress.final_state_wall is not None:
        if now - progress.final_state_wall > ROBOT_EXIT_GRACE_S:
            return (
                f"has not exited {ROBOT_EXIT_GRACE_S:g} s after run_state {progress.final_state}"
            )
        return ""
    if progress.last_state_wall is None:
        if now - started > first_state_s:
            return f"published no /joint_states in {first_state_s:g} s"
        return ""
    if now - progress.last_state_wall > ROBOT_STALL_S:
        return f"published no /joint_states for {ROBOT_STALL_S:g} s"
    return ""


def first_state_timeout_s(cycles: int = CYCLES) -> float:
    """How long [s wall] robian walk waits for a simulated robot's first /joint_states:
    ROBOT_FIRST_STATE_S, longer by what sim_node's start_timeout grows for a walk of more
    cycles than the paper's (walk_graph.start_timeout_s)."""
    return ROBOT_FIRST_STATE_S + start_timeout_s(cycles) - start_timeout_s(CYCLES)


def _last_error(proc: NodeProcess) -> str:
    """The text of the last ERROR line in proc's log ("" if none)."""
    for line in reversed(proc.tail(40).splitlines()):
        if "[ERROR]" in line:
            return line.split("]: ", 1)[-1].strip()
    return ""


def abort_for_dead_node(
    args,
    robot: str,
    procs: dict[str, NodeProcess],
    progress: Progress,
    name: str,
    status: int,
    out: Path | None = None,
) -> RunState:
    """Name the dead node `name` (its exit status, the sim time), end the run as aborted.

    The robot process is stopped first (SIGINT): sim_node then publishes "aborted" itself,
    so the bag holds one final state and the robot stops stepping without its commands;
    "aborted" is published here when nobody has said it (a replayed or external robot).
    """
    robot_proc = procs.get("sim_node") or procs.get("robot")
    t = None
    if robot_proc is not None:
        start = log_size(robot_proc)  # a log appended to: only what this stop adds
        if robot_proc.send(signal.SIGINT):
            t = robot_stopped_time(robot_proc, start)
    if t is None:  # a replayed robot, or one that did not say: what the listener heard
        t = settled_sim_time(robot, progress)
    how = describe_exit(status)
    line = f"robian walk: {name} died ({how}) at sim time {t:.2f} s: aborting the run"
    if name == "recorder":
        line += f"; the bag is not closed: `robian bag reindex {out}` recovers what it wrote"
    print(line, file=sys.stderr, flush=True)
    if robot_proc is not None and robot_proc.wait(ROBOT_STOP_GRACE_S) is None:
        robot_proc.stop(grace_s=5.0, signals=(signal.SIGTERM, signal.SIGKILL))
    if progress.final_state is None:
        progress.publish_run_state("aborted")
    return RunState("aborted", f"{name} died ({how})", name, how, t, args.clock)


def wait_for_robot(
    args,
    robot: str,
    procs: dict[str, NodeProcess],
    progress: Progress,
    run: RunState | None = None,
    out: Path | None = None,
) -> int:
    """Wait until the run ends; its status (0 done, else the robot's exit status or 1).

    run (filled in): how the run ended, for the summary and run_state.yaml; out: the bag
    (named in the message when the recorder dies). Every node
    process is polled each WATCH_PERIOD_S: one that exits before the run's end (or with a
    non-zero status) is named with its exit status and the sim time, and the run is aborted
    (abort_for_dead_node) rather than left to sim_node's lockstep timeout. A robot process
    that dies without saying so (SIGKILL) or a silent external robot is reported "aborted"
    here, so that the controllers leave and the recorder closes the bag.
    """
    run = run if run is not None else RunState()
    proc = procs.get("sim_node") or procs.get("robot")
    start = time.monotonic()
    clean_exit_seen: dict[str, float] = {}

    def ended(rs: RunState, status: int) -> int:
        run.__dict__.update(rs.__dict__)
        return status

    while True:
        if proc is not None and proc.returncode is not None:
            status = proc.returncode
            t = settled_sim_time(robot, progress) if status < 0 else run_sim_time(robot, progress)
            how = describe_exit(status)
            if robot == "replay" and progress.final_state is None:
                progress.publish_run_state("done" if status == 0 else "aborted")
            elif status < 0 and progress.final_state is None:
                print(
                    f"robian walk: {proc.name} died ({how}) at sim time {t:.2f} s: "
                    "aborting the run",
                    file=sys.stderr,
                    flush=True,
                )
                if args.clock == "realtime":  # the controllers hold the robot first
                    wait_controllers_silent(progress, [n for n in CONTROLLERS if n in procs])
                progress.publish_run_state("aborted")
            if status == 0:
                return ended(RunState("completed", clock=args.clock), 0)
            if status < 0:
                reason = f"{proc.name} died ({how})"
            else:
                err = _last_error(proc)
                reason = f"{proc.name} aborted the run ({how})" + (f": {err}" if err else "")
            return ended(RunState("aborted", reason, proc.name, how, t, args.clock), status)
        first = first_state_timeout_s(getattr(args, "cycles", CYCLES))
        hang = robot_hang(progress, start, first_state_s=first) if proc is not None else ""
        if hang:
            print(f"robian walk: {proc.name} {hang}: stopping it", file=sys.stderr, flush=True)
            how = describe_exit(proc.stop())
            if progress.final_state == "done":  # the bag is whole: the run completed
                return ended(RunState("completed", clock=args.clock), 0)
            t = run_sim_time(robot, progress)
            if progress.final_state is None:
                progress.publish_run_state("aborted")
            reason = f"{proc.name} {hang}"
            return ended(RunState("aborted", reason, proc.name, how, t, args.clock), 1)
        skip = [proc.name] if proc is not None else []
        dead = first_exited(procs, skip)
        if dead is not None:
            name, status = dead
            if status == 0 and progress.final_state is None:
                # a clean exit before the final state reached robian walk: most likely the
                # node left on "done" or "aborted" a moment before this listener heard it
                first = clean_exit_seen.setdefault(name, time.monotonic())
                if time.monotonic() - first < CLEAN_EXIT_GRACE_S:
                    dead = None
            elif status == 0:
                dead = None  # left on the run's final state, as it should
            if dead is not None:
                rs = abort_for_dead_node(args, robot, procs, progress, name, status, out)
                return ended(rs, 1)
        if robot == "external":
            if progress.final_state is not None:
                if progress.final_state == "done":
                    return ended(RunState("completed", clock=args.clock), 0)
                t = run_sim_time(robot, progress)
                rs = RunState("aborted", "the robot published run_state aborted", None, None, t)
                return ended(rs, 1)
            if args.duration and progress.robot_time_s() >= args.duration - 1e-9:
                progress.publish_run_state("done")
                return ended(RunState("completed", clock=args.clock), 0)
            never = progress.first_stamp is None and time.monotonic() - start > 60.0
            if never or progress.silent_s() > args.robot_timeout:
                why = "no /joint_states " + (
                    "from any robot in 60 s" if never else f"for {args.robot_timeout:g} s"
                )
                print(f"robian walk: {why}: run_state aborted", file=sys.stderr)
                progress.publish_run_state("aborted")
                t = run_sim_time(robot, progress)
                return ended(RunState("aborted", why, None, None, t, args.clock), 1)
        time.sleep(WATCH_PERIOD_S)
