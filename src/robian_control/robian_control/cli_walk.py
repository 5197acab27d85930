"""`robian walk`: a walk scenario through the node graph, recorded to a bag.

Starts the graph as separate processes over real DDS (recorder, sim_node,
gait_player and, for Robian, gse_node and zmp_controller), lets the simulator
wait for discovery, shows progress, and prints the run's honest summary from
the bag once the recorder has closed it.
"""

from __future__ import annotations

import json
import sys
import threading
import time
from datetime import datetime
from pathlib import Path

from robian_msgs_py import contract
from robian_msgs_py.cli.common import CliError, parser
from robian_msgs_py.launch import LaunchError, NodeProcess, find_executable, ros_args

SCENARIOS = ("robian", "human")


def _default_out(scenario: str) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("bags") / f"{scenario}-{stamp}"


class Progress:
    """Prints the simulator's progress from /diagnostics on one terminal line."""

    def __init__(self, total_s: float):
        self.total_s = total_s
        self.sim_t = 0.0
        self.rtf = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._tty = sys.stderr.isatty()

    def start(self) -> None:
        """Start listening in a background thread."""
        self._thread.start()

    def _spin(self) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from robian_msgs_py import convert as cv

        context = rclpy.Context()
        rclpy.init(context=context)
        node = rclpy.create_node("walk_progress", context=context)

        def on_diag(msg) -> None:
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
        ex = SingleThreadedExecutor(context=context)
        ex.add_node(node)
        last = 0.0
        while not self._stop.is_set():
            ex.spin_once(timeout_sec=0.1)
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

    def stop(self) -> None:
        """Stop listening."""
        self._stop.set()
        self._thread.join(timeout=5.0)


def build_graph(args, out: Path) -> list[tuple[str, list[str]]]:
    """The (name, argv) of every node process of the scenario, recorder first."""
    model = "robian16" if args.scenario == "robian" else "human25"
    rate = float(args.rate)
    common = {"use_sim_time": True}
    sim_params = {
        "model": model,
        "clock_mode": args.clock,
        "control_rate": rate,
        "physics_dt": float(args.dt),
        "gait_source": args.gait,
    }
    if args.duration:
        sim_params["duration"] = float(args.duration)
    subscribers = 2  # the recorder and gait_player listen to /joint_states
    nodes: list[tuple[str, list[str]]] = []
    rec = find_executable("robian_msgs_py", "recorder")
    # sim time from the start: "auto" falls back to wall time when /clock is late (a
    # slow start-up), and a bag's log times must not depend on how fast nodes start
    nodes.append(
        ("recorder", [str(rec), "-o", str(out), "--stop-on-run-state", "--time-source", "sim"])
    )
    # Readers each publisher waits for at its first message (the recorder
    # is one of them), so that tick 0 is in the bag however slow discovery is.
    c = contract
    player = {
        "model": model,
        "pattern": args.pattern,
        "gait_source": args.gait,
        "expected_readers": [f"{c.LEG_COMMAND.name}:2"]
        + ([f"{c.UPPER_COMMAND.name}:2"] if model == "human25" else []),
        **common,
    }
    nodes.append(
        ("gait_player", [str(find_executable("robian_control", "gait_player")), *ros_args(player)])
    )
    if model == "robian16":
        subscribers += 1  # zmp_controller
        gse = {"control_rate": rate, "expected_readers": [f"{c.GSE_COMMAND.name}:2"], **common}
        nodes.append(
            ("gse_node", [str(find_executable("robian_gse", "gse_node")), *ros_args(gse)])
        )
        zmp = {
            "zmp_enabled": not args.no_zmp,
            "pattern": args.pattern,
            "gait_source": args.gait,
            "control_rate": rate,
            "expected_readers": [
                f"{c.RPPP_COMMAND.name}:2",
                f"{c.ZMP.name}:1",
                f"{c.ZMP_FILTERED.name}:1",
                f"{c.ZMP_MASS_ACCEL.name}:1",
            ],
            **common,
        }
        nodes.append(
            (
                "zmp_controller",
                [str(find_executable("robian_control", "zmp_controller")), *ros_args(zmp)],
            )
        )
    sim_params["expected_subscribers"] = subscribers
    two = [c.TORSO_WRENCH, c.IMU, c.FOOT_CONTACT_LEFT, c.FOOT_CONTACT_RIGHT]
    sim_params["expected_readers"] = (
        [f"{t.name}:{2 if model == 'robian16' else 1}" for t in two]
        + [f"{c.CLOCK.name}:1", f"{c.ODOM.name}:1"]
        + ([f"{c.TORSO_WRENCH_IN_WALK.name}:1"] if model == "human25" else [])
    )
    nodes.append(
        ("sim_node", [str(find_executable("robian_sim", "sim_node")), *ros_args(sim_params)])
    )
    return nodes


def main(argv: list[str], prog: str = "robian walk") -> int:
    """Run a walk; exit 0 when the run completed (fallen or not), 1 when it aborted."""
    p = parser(prog, __doc__.splitlines()[0])
    p.add_argument("--scenario", choices=SCENARIOS, default="robian")
    p.add_argument(
        "--pattern",
        choices=("retargeted", "human"),
        default="retargeted",
        help="robian16 legs: the ZMP-consistent pattern or the raw human replay",
    )
    p.add_argument("--no-zmp", action="store_true", help="ZMP control off (GSE laws unchanged)")
    p.add_argument("--clock", choices=("lockstep", "realtime"), default="lockstep")
    p.add_argument("--duration", type=float, default=0.0, help="[s], 0: the whole schedule")
    p.add_argument("--gait", default="normative", help="normative or a marker file")
    p.add_argument("--rate", type=float, default=contract.CONTROL_RATE_HZ, help="control [Hz]")
    p.add_argument("--dt", type=float, default=contract.PHYSICS_DT, help="physics step [s]")
    p.add_argument("--out", type=Path, default=None, help="bag directory")
    p.add_argument("--json", type=Path, default=None, help="write the summary as JSON here")
    p.add_argument(
        "--composed",
        action="store_true",
        help="the node cores in this one process, wired directly without DDS (batch runs)",
    )
    args = p.parse_args(argv)
    out = args.out or _default_out(args.scenario)
    if out.exists():
        raise CliError(f"output directory {str(out)!r} exists already")
    if args.duration < 0:
        raise CliError(f"--duration must be >= 0 s, got {args.duration}")
    try:
        graph = build_graph(args, out)
    except LaunchError as exc:
        raise CliError(str(exc)) from None
    logs = out.parent / f"{out.name}.logs"
    from robian_sim.gait import load_gait

    total = args.duration or float(load_gait(args.gait).duration)
    print(
        f"robian walk: {args.scenario} ({args.pattern}, ZMP {'off' if args.no_zmp else 'on'}, "
        f"{args.clock}), {total:.2f} s -> {out}",
        file=sys.stderr,
    )
    if args.composed:  # the same reactions and bag, no processes (robian_control.composed)
        from robian_control.composed import walk_composed

        return walk_composed(args, out)
    procs: dict[str, NodeProcess] = {}
    progress = Progress(total)
    wall0 = time.perf_counter()
    wall = 0.0
    status = 1
    try:
        for name, cmd in graph:
            procs[name] = NodeProcess(name, cmd, logs / f"{name}.log")
        progress.start()
        sim = procs["sim_node"]
        # A dead controller is sim_node's to notice: in lockstep its command
        # timeout aborts the run with a clear error and run_state "aborted".
        while sim.returncode is None:
            time.sleep(0.1)
        status = sim.returncode
        wall = time.perf_counter() - wall0
        rec = procs["recorder"]
        if rec.wait(30.0) is None:
            print(
                "robian walk: the recorder did not close the bag in 30 s; stopping it",
                file=sys.stderr,
            )
    except KeyboardInterrupt:
        print("\nrobian walk: interrupted; stopping the graph", file=sys.stderr)
        status = 130
    finally:
        progress.stop()
        order = ["sim_node", "gait_player", "gse_node", "zmp_controller", "recorder"]
        for name in order:
            if name in procs:
                procs[name].stop()
    if status not in (0,):
        print(f"robian walk: sim_node exited with status {status}; its log:", file=sys.stderr)
        print(procs["sim_node"].tail() if "sim_node" in procs else "", file=sys.stderr)
    if not (out / "metadata.yaml").exists() and not list(out.glob("*.mcap")):
        print(f"robian walk: no bag was written in {out}", file=sys.stderr)
        return 1
    from robian_control.evaluation import summarize

    summary = summarize(out)
    # The real-time factor is sim_node's own (from its first tick); the wall
    # time here includes starting the processes and discovery.
    summary.wall_time_s = wall if status == 0 else None
    print("\n".join(summary.lines()))
    print(f"bag              {out}")
    if args.json:
        args.json.write_text(json.dumps(summary.to_dict(), indent=2))
    return 0 if status == 0 else 1
