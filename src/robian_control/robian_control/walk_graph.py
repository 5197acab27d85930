"""The walk's node graph, declared once: nodes, their parameters, topics and readers.

`declare_walk` turns a walk's options (scenario, pattern, human setup, ZMP and ankle
strategy on/off, clock, robot, rates, ...) into a WalkGraph: the nodes of the run in
start order (name, package, ROS parameters), and per node the per-tick topics it
publishes and subscribes, as robian_msgs_py.contract Topics. Three consumers read it:

- the DDS launcher (robian_control.cli_walk.build_graph): one process per node, its
  parameters on the command line;
- the hosted-controllers mode (cli_walk.host_controllers): the controller nodes in one
  process, their parameters in one params file;
- the composed runner (robian_control.composed.run_composed): each node's tick core
  built from the same parameters and wired to the same topics, in one process.

The reader counts every publisher waits for at its first message (`expected_readers`,
so that tick 0 is in the bag however slow discovery is) and the subscribers sim_node
waits for on /joint_states before tick 0 (`expected_subscribers`) are derived here from
the declared subscriptions (WalkGraph.readers), never typed by hand: the recorder reads
every topic, robian walk's own listener (cli_walk.Progress) reads /joint_states.

Only the per-tick streams are declared. /diagnostics and /robian/run_state go from every
node to the recorder and the others without a reader count (the run state is latched),
and the /clock subscription that use_sim_time gives each node is rclpy's: no node waits
for it, so /clock counts the recorder only.

No rclpy, no model: a plain module, cheap to import (tests/test_walk_declaration.py).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from robian_control.zmp_tick import HUMAN_INPUTS, INPUTS
from robian_msgs_py import contract, realtime
from robian_msgs_py.contract import Topic
from robian_sim.gait.schedule import CYCLES, check_cycles
from robian_sim.prosthesis import powered_side

c = contract

#: The scenarios and the model each one walks.
SCENARIO_MODELS = {"robian": "robian16", "human": "human25"}
#: The robot kinds of `robian walk --robot` (cli_walk.parse_robot).
ROBOTS = ("sim", "replay", "external")
#: What sim_node publishes each tick, in the order its expected readers are listed.
SIM_STATE = (
    c.JOINT_STATES,
    c.TORSO_WRENCH,
    c.IMU,
    c.FOOT_CONTACT_LEFT,
    c.FOOT_CONTACT_RIGHT,
    c.CLOCK,
    c.ODOM,
    c.ROBOT_DESCRIPTION,
)
#: What a replayed bag plays as the robot: what hardware publishes (no /odom, no
#: commands, no run_state: the controllers answer and robian walk ends the run).
REPLAY_TOPICS = (
    c.CLOCK,
    c.JOINT_STATES,
    c.IMU,
    c.FOOT_CONTACT_LEFT,
    c.FOOT_CONTACT_RIGHT,
    c.TORSO_WRENCH,
    c.TORSO_WRENCH_IN_WALK,
    c.ROBOT_DESCRIPTION,
)
#: Topics the recorder reads: all of them (docs/architecture.md, 'Recording': the bag is the run).
RECORDER = "recorder"
#: robian walk's own listener (cli_walk.Progress) on /joint_states: counted so that it
#: never stands in for the recorder when sim_node counts its subscribers.
LISTENER_TOPICS = (c.JOINT_STATES,)
#: sim_node's wait for the graph before tick 0 [s] (its start_timeout default), and what
#: each established cycle past the paper's two adds to it: gait_player and zmp_controller
#: plan the whole walk's pattern before their first command, about 0.6 s per cycle in one
#: process (100 cycles: 62 s), both at once on a loaded 2-core machine.
START_TIMEOUT_S = 30.0
PLAN_S_PER_CYCLE = 3.0


def start_timeout_s(cycles: int = CYCLES) -> float:
    """sim_node's start_timeout [s] for a walk of `cycles` established cycles: the default
    START_TIMEOUT_S, with PLAN_S_PER_CYCLE for each cycle past the paper's CYCLES (the
    controllers' planning grows with the walk; a 100-cycle walk outgrew the default)."""
    return START_TIMEOUT_S + PLAN_S_PER_CYCLE * max(0, check_cycles(cycles) - CYCLES)


def lockstep_commands(model: str) -> tuple[Topic, ...]:
    """The command topics a robot of `model` waits for each tick (sim_node's default)."""
    if model not in c.MODELS:
        raise ValueError(f"model {model!r}: allowed {', '.join(c.MODELS)}")
    return (c.LEG_COMMAND, c.RPPP_COMMAND if model == "robian16" else c.UPPER_COMMAND)


@dataclass(frozen=True)
class WalkNode:
    """One node of the walk graph.

    name: the ROS node name (and its executable's); package: its ROS package, None for
    a robot robian walk does not start from an executable (a replayed bag, a driver);
    params: its ROS parameters without the derived ones (WalkGraph.parameters adds
    them); publishes, subscribes: the per-tick contract topics it writes and reads.
    """

    name: str
    package: str | None
    params: Mapping[str, object]
    publishes: tuple[Topic, ...] = ()
    subscribes: tuple[Topic, ...] = ()
    started: bool = True  # False: the robot is already on the graph (--robot external)


@dataclass(frozen=True)
class WalkGraph:
    """The declared walk graph: the model, the robot kind and the nodes in start order
    (the recorder, which reads every topic, is implicit: it is always there)."""

    model: str
    robot: str
    nodes: tuple[WalkNode, ...]
    listener: bool = True  # robian walk's Progress listens to /joint_states
    _by_name: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        names = [n.name for n in self.nodes]
        if len(set(names)) != len(names) or RECORDER in names:
            raise ValueError(f"walk graph node names must be unique, not {RECORDER!r}: {names}")
        self._by_name.update({n.name: n for n in self.nodes})

    def node(self, name: str) -> WalkNode:
        """The node called name; KeyError naming the declared ones."""
        try:
            return self._by_name[name]
        except KeyError:
            declared = list(self._by_name)
            raise KeyError(f"no node {name!r} in the walk graph; declared: {declared}") from None

    def names(self) -> list[str]:
        """The declared node names, in start order."""
        return [n.name for n in self.nodes]

    def readers(self, topic: Topic) -> int:
        """Readers of topic on the graph: the recorder, the declared subscribers and, on
        /joint_states, robian walk's listener."""
        listener = self.listener and topic in LISTENER_TOPICS
        return 1 + sum(topic in n.subscribes for n in self.nodes) + int(listener)

    def subscribers(self, topic: Topic) -> list[WalkNode]:
        """The declared nodes that read topic, in start order."""
        return [n for n in self.nodes if topic in n.subscribes]

    def parameters(self, name: str) -> dict[str, object]:
        """Node name's ROS parameters, the derived reader counts included.

        expected_readers: every topic it publishes, with its readers; /joint_states is
        waited for before tick 0 instead (sim_node's expected_subscribers: a stronger
        wait, and the one that counts robian walk's listener).
        """
        node = self.node(name)
        params = dict(node.params)
        streams = [t for t in node.publishes if t != c.JOINT_STATES]
        if streams and node.package is not None:
            params["expected_readers"] = [f"{t.name}:{self.readers(t)}" for t in streams]
        if c.JOINT_STATES in node.publishes and node.package is not None:
            params["expected_subscribers"] = self.readers(c.JOINT_STATES)
        return params


def declare_walk(
    scenario: str = "robian",
    pattern: str = "retargeted",
    setup: str | None = None,
    zmp: bool = True,
    ankle: bool = True,
    clock: str = "lockstep",
    robot: str = "sim",
    torso_wrench: bool = False,
    gait: str = "normative",
    rate: float = c.CONTROL_RATE_HZ,
    dt: float = c.PHYSICS_DT,
    duration: float = 0.0,
    lockstep_timeout: float | None = None,
    stop_after_fall: float | None = None,
    silence_timeout: float | None = None,
    params_file: str = "",
    cycles: int = CYCLES,
    prosthesis: str | None = None,
) -> WalkGraph:
    """The walk graph of `robian walk`'s options (the names are its options').

    scenario: "robian" | "human"; pattern: gait_player's pattern; setup: human25's
    balance setup name (robian_control.human_balance.SETUPS; None: the plain graph);
    zmp: ZMP control on (robian16); ankle: the DCM ankle strategy (robian16, ZMP on);
    clock: "lockstep" | "realtime"; robot: "sim" | "replay" | "external"; torso_wrench:
    the torso_wrench node for a robot without its own /torso/wrench; gait: "normative" or
    a marker file; rate: control rate [Hz]; dt: physics step [s]; duration [s] (0: the
    whole schedule); lockstep_timeout [s] (None: sim_node's default); stop_after_fall
    [s sim] (None: sim_node's default); silence_timeout [s] a node waits before it calls
    its input silent (None: 2.5 control periods, at least realtime.SILENCE_TIMEOUT_S);
    params_file: the parameter file (the body, robian_control.walk_params) of every node
    that builds a model or the RPPP from it ("": the shipped one, the parameter left out);
    cycles: established cycles of the gait's schedule for every node that loads the gait
    (robian_sim.gait.schedule; the paper's 2, then the parameter is left out); prosthesis:
    the side of a powered prosthesis in params_file (robian_sim.prosthesis.powered_side;
    None: none), whose prosthesis_controller node commands its motor on /prosthesis/command,
    which sim_node then waits for too (the default graph is unchanged without one).
    """
    if scenario not in SCENARIO_MODELS:
        raise ValueError(f"scenario {scenario!r}: allowed {', '.join(SCENARIO_MODELS)}")
    if robot not in ROBOTS:
        raise ValueError(f"robot {robot!r}: allowed {', '.join(ROBOTS)}")
    model = SCENARIO_MODELS[scenario]
    rate = float(rate)
    if silence_timeout is None:
        # a robot silent for 2.5 periods is stopped (at least the 10 ms of realtime.py)
        silence_timeout = max(realtime.SILENCE_TIMEOUT_S, 2.5 / rate)
    common = {"use_sim_time": True, "clock_mode": clock, "silence_timeout": silence_timeout}
    # the body: each node that builds the model (or the RPPP) reads the same file
    body = {"params_file": str(params_file)} if params_file else {}
    # the schedule: each node that loads the gait laws plays the same number of cycles
    schedule = {"cycles": check_cycles(cycles)} if cycles != CYCLES else {}
    robian = model == "robian16"
    # DCM ankle strategy (zmp_controller -> /zmp_controller/leg_correction -> gait_player)
    ankle = robian and zmp and ankle
    # human25 with a balance setup: zmp_controller runs its leg strategies (no masses)
    human = model == "human25" and setup is not None
    correction = (c.LEG_CORRECTION,) if ankle or human else ()
    commands = lockstep_commands(model)
    nodes: list[WalkNode] = []

    player = {
        "model": model,
        "pattern": pattern,
        "gait_source": gait,
        "leg_correction": bool(correction),
        "control_rate": rate,
        **schedule,
        **common,
    }
    if human:
        player["human_setup"] = setup
    nodes.append(
        WalkNode(
            "gait_player",
            "robian_control",
            player,
            publishes=(c.LEG_COMMAND,) + (() if robian else (c.UPPER_COMMAND,)),
            subscribes=(c.JOINT_STATES, *correction),
        )
    )
    if robian:
        gse = {"control_rate": rate, **body, **common}
        nodes.append(
            WalkNode(
                "gse_node",
                "robian_gse",
                gse,
                publishes=(c.GSE_COMMAND,),
                subscribes=(c.TORSO_WRENCH,),
            )
        )
        zmp_params = {
            "zmp_enabled": bool(zmp),
            "ankle_dcm": 1.0 if ankle else 0.0,
            "pattern": pattern,
            "gait_source": gait,
            "control_rate": rate,
            **body,
            **schedule,
            **common,
        }
        outputs = (c.RPPP_COMMAND, c.ZMP, c.ZMP_FILTERED, c.ZMP_MASS_ACCEL, *correction)
        nodes.append(
            WalkNode("zmp_controller", "robian_control", zmp_params, outputs, tuple(INPUTS))
        )
    if human:
        zmp_params = {
            "model": model,
            "human_setup": setup,
            "gait_source": gait,
            "control_rate": rate,
            **body,
            **schedule,
            **common,
        }
        outputs = (c.ZMP, c.ZMP_FILTERED, *correction)  # no moving masses, no RPPP
        nodes.append(
            WalkNode("zmp_controller", "robian_control", zmp_params, outputs, tuple(HUMAN_INPUTS))
        )
    if prosthesis is not None:
        if prosthesis not in c.SIDES or robot != "sim":
            raise ValueError(
                f"a powered prosthesis on side {prosthesis!r} of robot {robot!r}: allowed "
                f"sides {', '.join(c.SIDES)} of the simulated robot (sim)"
            )
        contact = c.FOOT_CONTACT_LEFT if prosthesis == "left" else c.FOOT_CONTACT_RIGHT
        pros_params = {"side": prosthesis, "control_rate": rate, **body, **common}
        nodes.append(
            WalkNode(
                "prosthesis_controller",
                "robian_control",
                pros_params,
                publishes=(c.PROSTHESIS_COMMAND,),
                subscribes=(c.JOINT_STATES, contact, c.LEG_COMMAND),
            )
        )
        commands = commands + (c.PROSTHESIS_COMMAND,)
    if robot == "sim":
        sim_params: dict[str, object] = {
            "model": model,
            "clock_mode": clock,
            "control_rate": rate,
            "physics_dt": float(dt),
            "gait_source": gait,
            "silence_timeout": silence_timeout,
            **body,
            **schedule,
        }
        if schedule:  # another length of walk: its controllers' planning before tick 0
            sim_params["start_timeout"] = start_timeout_s(cycles)
        if duration:
            sim_params["duration"] = float(duration)
        if lockstep_timeout:
            sim_params["lockstep_timeout"] = float(lockstep_timeout)
        if stop_after_fall is not None:
            sim_params["stop_after_fall"] = float(stop_after_fall)
        if prosthesis is not None:  # the model's default commands and the motor's
            sim_params["lockstep_commands"] = [t.name for t in commands]
        state = SIM_STATE + (() if robian else (c.TORSO_WRENCH_IN_WALK,))
        nodes.append(WalkNode("sim_node", "robian_sim", sim_params, state, commands))
    else:
        # a replayed bag (started by robian walk, `robian bag play`) or a driver already
        # on the graph: it reads the same commands as sim_node
        nodes.append(
            WalkNode("robot", None, {}, REPLAY_TOPICS, commands, started=robot == "replay")
        )
        if torso_wrench:
            # a robot without the realistic upper body: the GSE's input, stamped with its ticks
            tw = {"gait_source": gait, "use_sim_time": True, "clock_mode": clock}
            tw.update(body, **schedule)
            nodes.append(
                WalkNode(
                    "torso_wrench",
                    "robian_sim",
                    tw,
                    publishes=(c.TORSO_WRENCH,),
                    subscribes=(c.JOINT_STATES,),
                )
            )
    return WalkGraph(model, robot, tuple(nodes))


def declare_from_args(args, robot: str) -> WalkGraph:
    """The walk graph of `robian walk`'s parsed arguments (cli_walk.parse_args); robot:
    the kind of args.robot (cli_walk.parse_robot)."""
    return declare_walk(
        scenario=args.scenario,
        pattern=args.pattern,
        setup=getattr(args, "setup", None),
        zmp=not args.no_zmp,
        ankle=not args.no_ankle,
        clock=args.clock,
        robot=robot,
        torso_wrench=bool(args.torso_wrench),
        gait=args.gait,
        rate=float(args.rate),
        dt=float(args.dt),
        duration=float(args.duration or 0.0),
        lockstep_timeout=args.lockstep_timeout,
        stop_after_fall=args.stop_after_fall,
        params_file=getattr(args, "params_file", "") or "",
        cycles=int(getattr(args, "cycles", CYCLES)),
        prosthesis=powered_side(getattr(args, "body", None)),
    )
