"""Conformance test of a robot node against the contract.

See docs/architecture.md, 'Hardware in the loop'.

Anything that publishes /joint_states, /imu and /foot_contact/* and consumes the
joint commands and /robian/estop at the contract's types, rates and QoS can
replace the simulator. `check_robot` starts such a node (a command line), watches
it with a checker node that plays the controllers' part, and returns a
`ConformanceReport`: one `CheckResult` per check, each failure a precise line.

The checker acts as the controllers: for every /joint_states it receives it
publishes the commands of that tick (stamped with the tick, holding the posture
of the first tick), so a robot in lockstep advances. Whether the robot is in
lockstep is observed, not assumed: before answering tick 0 the checker waits
`probe_s` of wall time; a lockstep robot waits for the commands of its tick, a
real-time one keeps publishing. Rates are checked in robot time (the header
stamps' spacing) and, for a real-time robot, also in wall time.

Sequence (robot time, from the header stamps of /joint_states):
observe (at rest, holding) -> command a step on one joint (obeys) -> emergency
stop and a command back (ignored, velocities decay) -> release (obeys again).
`passive=True` (a bag replayed as the robot) only observes.

The process is stopped at the end with SIGINT to its process group, then
SIGKILL after a grace period.
"""

from __future__ import annotations

import os
import shlex
import signal
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py.cli import graph
from robian_msgs_py.launch import LaunchError, NodeProcess
from robian_msgs_py.physics import GRAVITY_MPS2

#: Gravity [m/s^2] a robot's IMU reads at rest: the models' (robian_msgs_py.physics).
GRAVITY = GRAVITY_MPS2

#: Topics every robot must publish (docs/architecture.md, 'Hardware in the loop').
REQUIRED_OUTPUTS: tuple[contract.Topic, ...] = (
    contract.JOINT_STATES,
    contract.IMU,
    contract.FOOT_CONTACT_LEFT,
    contract.FOOT_CONTACT_RIGHT,
)
#: Topics a robot may publish (the simulator does): checked when present.
OPTIONAL_OUTPUTS: tuple[contract.Topic, ...] = (
    contract.CLOCK,
    contract.ODOM,
    contract.ROBOT_DESCRIPTION,
    contract.TORSO_WRENCH,
    contract.TORSO_WRENCH_IN_WALK,
    contract.RUN_STATE,
    contract.DIAGNOSTICS,
)
#: Stamped streams whose stamps must be monotonic and evenly spaced at the control rate.
STAMPED_STREAMS: tuple[contract.Topic, ...] = (
    contract.JOINT_STATES,
    contract.IMU,
    contract.FOOT_CONTACT_LEFT,
    contract.FOOT_CONTACT_RIGHT,
    contract.ODOM,
    contract.TORSO_WRENCH,
    contract.TORSO_WRENCH_IN_WALK,
)
#: header.frame_id each stamped topic must carry.
FRAMES: dict[str, str] = {
    contract.IMU.name: contract.FRAME_IMU,
    contract.FOOT_CONTACT_LEFT.name: contract.FRAME_LEFT_FOOT,
    contract.FOOT_CONTACT_RIGHT.name: contract.FRAME_RIGHT_FOOT,
    contract.ODOM.name: contract.FRAME_ODOM,
    contract.TORSO_WRENCH.name: contract.FRAME_EMBEDDING,
    contract.TORSO_WRENCH_IN_WALK.name: contract.FRAME_EMBEDDING,
}


def command_groups(model: str) -> tuple[tuple[contract.Topic, tuple[str, ...]], ...]:
    """(command topic, its joints) of the groups a robot of `model` consumes."""
    if model == "robian16":
        return (
            (contract.LEG_COMMAND, contract.LEG_JOINTS),
            (contract.RPPP_COMMAND, contract.RPPP_JOINTS),
        )
    if model == "human25":
        return (
            (contract.LEG_COMMAND, contract.LEG_JOINTS),
            (contract.UPPER_COMMAND, contract.UPPER_JOINTS),
        )
    raise ValueError(f"model must be one of {contract.MODELS}, got {model!r}")


def probe_joint(model: str) -> tuple[str, float]:
    """The joint commanded by the obey and estop checks, and its step [rad|m].

    A joint of a free part, so that the step neither fights the ground nor
    upsets the balance: the RPPP forward slider (robian16, 2 cm of a +/-10 cm
    stroke) or a shoulder pitch (human25, 0.1 rad).
    """
    if model == "robian16":
        return contract.RPPP_JOINTS[1], 0.02
    if model == "human25":
        return next(j for j in contract.UPPER_JOINTS if j.endswith("shoulder_pitch")), 0.1
    raise ValueError(f"model must be one of {contract.MODELS}, got {model!r}")


# --------------------------------------------------------------------------
# Effort limits from the parameter file
# --------------------------------------------------------------------------
def effort_limits(model: str, params: Mapping, mass: float | None = None) -> dict[str, float]:
    """Actuator limit of every actuated joint of `model` [N m | N].

    params: a parameter file's mapping (config/robian_ii.yaml of robian_sim):
    rotary joints `actuators.<joint without side>` [N m/kg] times the body mass,
    the RPPP `rppp_actuators.force_yaw` [N m] and `force_slide` [N], as
    robian_sim.models builds the servos' force ranges. mass [kg]: the robot's
    mass if not the file's body.mass.
    """
    actuated = contract.ROBIAN16_ACTUATED if model == "robian16" else contract.HUMAN25_ACTUATED
    if model not in contract.MODELS:
        raise ValueError(f"model must be one of {contract.MODELS}, got {model!r}")
    try:
        per_kg = params["actuators"]
        body_mass = float(params["body"]["mass"] if mass is None else mass)
        rppp = params["rppp_actuators"]
    except (KeyError, TypeError) as exc:
        raise ValueError(
            f"parameter file lacks {exc}: need body, actuators, rppp_actuators"
        ) from None
    out: dict[str, float] = {}
    for j in actuated:
        if j in contract.RPPP_JOINTS:
            out[j] = float(rppp["force_yaw" if j == contract.RPPP_JOINTS[0] else "force_slide"])
            continue
        side, _, rest = j.partition("_")
        key = rest if side in contract.SIDES else j
        if key not in per_kg:
            raise ValueError(f"parameter file has no actuators.{key} (for joint {j!r})")
        out[j] = float(per_kg[key]) * body_mass
    return out


def default_parameter_file() -> Path | None:
    """The parameter file registered by an installed package; None if there is none.

    robian_sim registers its config/robian_ii.yaml as the `robian_ii` entry
    point of the `robian.parameter_files` group (robian_msgs_py.cli.plugins):
    the contract layer names no file or module of the packages above it.
    """
    from robian_msgs_py.cli import plugins  # lazy: only the effort check needs a file

    registered = plugins.entry_points(plugins.PARAMETER_FILES_GROUP)
    if not registered:
        return None
    if len(registered) > 1:
        raise ValueError(
            f"{plugins.PARAMETER_FILES_GROUP}: several parameter files registered "
            f"({', '.join(registered)}): give one with --params"
        )
    p = Path(next(iter(registered.values())).load()())
    return p if p.is_file() else None


def load_effort_limits(
    model: str, path: str | Path | None = None, mass: float | None = None
) -> dict[str, float] | None:
    """effort_limits from a parameter file; None if path is None and none is registered.

    path: YAML file; None for default_parameter_file() (robian_sim's, when
    installed).
    """
    import yaml

    if path is None:
        p = default_parameter_file()
        if p is None:
            return None
    else:
        p = Path(path)
        if not p.is_file():
            raise FileNotFoundError(f"parameter file {str(p)!r} does not exist")
    with open(p) as f:
        return effort_limits(model, yaml.safe_load(f), mass)


# --------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------
PASS, FAIL, SKIP = "pass", "fail", "skip"


@dataclass
class CheckResult:
    """One check: name (e.g. "type /joint_states"), status pass|fail|skip, one-line message."""

    name: str
    status: str
    message: str

    @property
    def ok(self) -> bool:
        """True unless the check failed (a skipped check is not a failure)."""
        return self.status != FAIL

    def line(self) -> str:
        """`FAIL name: message` as printed by `robian contract check`."""
        return f"{self.status.upper()} {self.name}: {self.message}"


@dataclass
class ConformanceReport:
    """The result of one conformance run; `passed` when no check failed."""

    command: str
    model: str
    passive: bool
    clock_mode: str = "unknown"  # lockstep | realtime, as observed
    checks: list[CheckResult] = field(default_factory=list)
    robot_exit: int | None = None
    robot_log: str = ""
    #: wall_s [s], checker_cpu_s [s] (this process), joint_states (messages received)
    stats: dict[str, float] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """True when every check passed or was skipped."""
        return all(c.ok for c in self.checks) and bool(self.checks)

    @property
    def failures(self) -> list[CheckResult]:
        """The failed checks."""
        return [c for c in self.checks if c.status == FAIL]

    def check(self, name: str) -> CheckResult:
        """The result of the check called `name` (KeyError naming the known ones)."""
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(f"no check {name!r}; known: {', '.join(c.name for c in self.checks)}")

    def to_dict(self) -> dict:
        """JSON-ready dict (`robian contract check --json`)."""
        d = asdict(self)
        d["passed"] = self.passed
        return d

    def text(self) -> str:
        """One line per check and a summary line."""
        lines = [c.line() for c in self.checks]
        n_fail = len(self.failures)
        lines.append(
            f"{'PASSED' if self.passed else 'FAILED'}: {len(self.checks) - n_fail} of "
            f"{len(self.checks)} checks ok ({n_fail} failed), {self.model}, "
            f"{'passive' if self.passive else 'active'}, clock {self.clock_mode}"
            + (
                f"; {self.stats['joint_states']} joint states in {self.stats['wall_s']:.1f} s"
                if self.stats
                else ""
            )
        )
        return "\n".join(lines)


@dataclass(frozen=True)
class Tolerances:
    """How far a robot may deviate and still conform.

    rate: relative rate error [-]; spacing: largest stamp spacing deviation from
    the median, relative [-]; quat: | |q| - 1 | [-]; accel: relative error of
    |mean accelerometer| against g [-]; effort: relative excess over the
    actuator limit [-] (the reported effort includes passive joint forces);
    obey_fraction: part of a step the joint must cover within obey_s [s];
    estop_fraction: part of a step the joint may move under the estop within
    estop_s [s]; decay_floor: joint speed counted as at rest [rad/s | m/s].
    """

    rate: float = 0.10
    spacing: float = 0.25
    quat: float = 1e-3
    accel: float = 0.10
    effort: float = 0.05
    obey_fraction: float = 0.5
    obey_s: float = 0.3
    estop_fraction: float = 0.2
    estop_s: float = 0.25
    estop_settle_s: float = 0.02
    decay_floor: float = 0.05


class _Stream:
    """What was received on one topic: stamps, wall receipt times, first faults."""

    def __init__(self) -> None:
        self.stamps: list[int] = []
        self.wall: list[float] = []
        self.frames: set[str] = set()
        self.count = 0
        self.faults: dict[str, str] = {}  # kind -> first description

    def fault(self, kind: str, text: str) -> None:
        self.faults.setdefault(kind, text)


# --------------------------------------------------------------------------
# The robot process
# --------------------------------------------------------------------------
class RobotProcess(NodeProcess):
    """The robot command in its own process group, output in a temporary log file.

    command: a shell-like command line (split with shlex) or an argv list.
    """

    def __init__(self, command: str | Sequence[str], env: Mapping[str, str] | None = None):
        argv = shlex.split(command) if isinstance(command, str) else list(command)
        if not argv:
            raise ValueError("the robot command is empty")
        fd, log = tempfile.mkstemp(prefix="robian-robot-", suffix=".log")
        os.close(fd)
        try:
            super().__init__(f"the robot command {argv[0]!r}", argv, Path(log), env)
        except LaunchError as exc:
            raise ValueError(str(exc)) from None

    def poll(self) -> int | None:
        """Exit status, or None while running."""
        return self.returncode

    def stop(self, grace_s: float = 5.0, signals=(signal.SIGINT, signal.SIGKILL)) -> int:
        """SIGINT to the process group, SIGKILL after grace_s [s]; the exit status."""
        return super().stop(grace_s, signals)

    def tail(self, lines: int = 5) -> str:
        """The last lines of the robot's output."""
        return super().tail(lines)


class RobotExited(RuntimeError):
    """The robot process ended before the checks did."""


class RobotSilent(RuntimeError):
    """The robot stopped publishing /joint_states."""


# --------------------------------------------------------------------------
# The checker
# --------------------------------------------------------------------------
def _qos_text(qos) -> str:
    r = getattr(qos.reliability, "name", str(qos.reliability)).lower()
    d = getattr(qos.durability, "name", str(qos.durability)).lower()
    return f"{r}/{d}"


def _by(endpoint) -> str:
    """ " by <node>" when discovery knows the node (not for unmatched endpoints)."""
    name = endpoint.node_name
    return "" if not name or name.startswith("_NODE_") else f" by {name}"


def qos_incompatibility(publisher, subscription) -> str | None:
    """Why a publisher's QoS cannot serve a subscription's, or None if it can.

    The two policies the contract sets (reliability, durability) by the DDS
    request-offered rules: a reliable reader needs a reliable writer, a
    transient-local reader a transient-local writer. (rclpy's
    qos_check_compatible also judges deadline and liveliness, which endpoint
    discovery reports as unset, so it rejects every remote reader.)
    """
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    if (
        subscription.reliability == ReliabilityPolicy.RELIABLE
        and publisher.reliability == ReliabilityPolicy.BEST_EFFORT
    ):
        return "a reliable reader needs a reliable writer"
    if (
        subscription.durability == DurabilityPolicy.TRANSIENT_LOCAL
        and publisher.durability == DurabilityPolicy.VOLATILE
    ):
        return "a transient_local reader needs a transient_local writer"
    return None


class _Checker:
    """The checker node, its subscriptions and publishers, and the checks' data."""

    def __init__(self, model: str, passive: bool, rate_hz: float, node_name: str):
        import rclpy
        from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
        from rclpy.executors import SingleThreadedExecutor

        self.model = model
        self.passive = passive
        self.rate_hz = rate_hz
        self.names = contract.joint_state_names(model)
        graph.mark_dds_used()
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(node_name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.streams: dict[str, _Stream] = {}
        self.incompatible: dict[str, str] = {}  # topic -> event description
        self.subs = {}
        for t in REQUIRED_OUTPUTS + OPTIONAL_OUTPUTS:
            self.streams[t.name] = _Stream()
            cb = SubscriptionEventCallbacks(
                incompatible_qos=lambda ev, n=t.name: self._on_incompatible(n, ev)
            )
            self.subs[t.name] = self.node.create_subscription(
                t.msg_class,
                t.name,
                lambda msg, n=t.name: self._on_msg(n, msg),
                t.qos.to_rclpy(),
                event_callbacks=cb,
            )
        # joint_states series for the behavioural checks: (stamp_ns, q, qd) of the probe
        self.js_t: list[int] = []
        self.js_q: list[np.ndarray] = []
        self.js_qd: list[np.ndarray] = []
        self.js_effort_max: np.ndarray | None = None
        self.t_max = -1
        self.accel_sum = np.zeros(3)
        self.accel_n = 0
        self.accel_rest: tuple[np.ndarray, int] | None = None
        self.description = ""
        self.odom_children: set[str] = set()
        self.run_states: list[str] = []
        self.pubs = {}
        self.groups = () if passive else command_groups(model)
        self.hold: dict[str, np.ndarray] = {}
        self.targets: dict[str, float] = {}
        self.answer = False  # publish the commands of each tick
        self.answer_every_ns = 0  # realtime: at most one command per this [ns]
        self.last_answer_ns = -1
        if not passive:
            for t, _ in self.groups:
                cb = PublisherEventCallbacks(
                    incompatible_qos=lambda ev, n=t.name: self._on_incompatible(n, ev)
                )
                self.pubs[t.name] = self.node.create_publisher(
                    t.msg_class, t.name, t.qos.to_rclpy(), event_callbacks=cb
                )
            cb = PublisherEventCallbacks(
                incompatible_qos=lambda ev: self._on_incompatible(contract.ESTOP.name, ev)
            )
            self.pubs[contract.ESTOP.name] = self.node.create_publisher(
                contract.ESTOP.msg_class,
                contract.ESTOP.name,
                contract.ESTOP.qos.to_rclpy(),
                event_callbacks=cb,
            )

    # ---------------------------------------------------------- callbacks
    def _on_incompatible(self, topic: str, event) -> None:
        policy = getattr(event, "last_policy_kind", "")
        self.incompatible.setdefault(
            topic, f"incompatible QoS event ({getattr(policy, 'name', policy)})"
        )

    def _on_msg(self, topic: str, msg) -> None:
        s = self.streams[topic]
        s.count += 1
        now = time.monotonic()
        header = getattr(msg, "header", None)
        if header is not None:
            s.stamps.append(cv.time_to_ns(header.stamp))
            s.wall.append(now)
            s.frames.add(header.frame_id)
        elif topic == contract.CLOCK.name:
            s.stamps.append(cv.time_to_ns(msg.clock))
            s.wall.append(now)
        if topic == contract.JOINT_STATES.name:
            self._on_joint_state(s, msg)
        elif topic == contract.IMU.name:
            self._on_imu(s, msg)
        elif topic in (contract.FOOT_CONTACT_LEFT.name, contract.FOOT_CONTACT_RIGHT.name):
            w = cv.wrench_array(msg)
            if not np.all(np.isfinite(w)):
                s.fault("finite", f"non-finite wrench {w.tolist()} at stamp {s.stamps[-1]} ns")
        elif topic == contract.ODOM.name:
            self.odom_children.add(msg.child_frame_id)
        elif topic == contract.ROBOT_DESCRIPTION.name:
            self.description = msg.data
        elif topic == contract.RUN_STATE.name:
            self.run_states.append(msg.data)

    def _on_joint_state(self, s: _Stream, msg) -> None:
        stamp, names, q, qd, eff = cv.joint_state_arrays(msg)
        if tuple(names) != self.names:
            s.fault("names", self._names_fault(names))
        n = len(names)
        for label, arr in (("position", q), ("velocity", qd), ("effort", eff)):
            if len(arr) != n:
                s.fault("sizes", f"{len(arr)} {label} values for {n} names")
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                j = names[bad[0]] if bad[0] < n else f"#{bad[0]}"
                s.fault(
                    "finite",
                    f"{label} of {j} is {arr[bad[0]]} at stamp {stamp} ns "
                    f"({bad.size} non-finite values)",
                )
        index = {nm: i for i, nm in enumerate(names)}
        order = [index.get(nm, -1) for nm in self.names]

        def pick(arr: np.ndarray) -> np.ndarray:
            out = np.full(len(self.names), np.nan)
            for k, i in enumerate(order):
                if 0 <= i < len(arr):
                    out[k] = arr[i]
            return out

        qn, qdn, en = pick(q), pick(qd), pick(eff)
        self.t_max = max(self.t_max, stamp)
        self.js_t.append(stamp)
        self.js_q.append(qn)
        self.js_qd.append(qdn)
        a = np.abs(np.where(np.isfinite(en), en, 0.0))
        self.js_effort_max = a if self.js_effort_max is None else np.maximum(self.js_effort_max, a)
        if not self.hold:
            # the posture of the first tick (a missing or NaN joint held at 0: the
            # name and finiteness checks report it)
            pos = dict(zip(self.names, np.nan_to_num(qn, nan=0.0), strict=True))
            self.hold = {t.name: np.array([pos[j] for j in js]) for t, js in self.groups}
        if self.answer:
            self._answer(stamp)

    def _names_fault(self, names: list[str]) -> str:
        want = list(self.names)
        if sorted(names) == sorted(want):
            i = next(k for k, (a, b) in enumerate(zip(names, want, strict=True)) if a != b)
            return (
                f"joint order differs from contract.joint_state_names({self.model!r}): "
                f"index {i} is {names[i]!r}, contract {want[i]!r}"
            )
        missing = [j for j in want if j not in names]
        extra = [j for j in names if j not in want]
        return (
            f"joint names differ from contract.joint_state_names({self.model!r}): "
            f"missing {missing or '-'}, unexpected {extra or '-'}"
        )

    def _on_imu(self, s: _Stream, msg) -> None:
        quat, gyro, acc = cv.imu_arrays(msg)
        stamp = s.stamps[-1]
        v = np.concatenate([quat, gyro, acc])
        if not np.all(np.isfinite(v)):
            s.fault("finite", f"non-finite value in {v.tolist()} at stamp {stamp} ns")
            return
        norm = float(np.linalg.norm(quat))
        if abs(norm - 1.0) > self.quat_tol:
            s.fault("quat", f"orientation quaternion norm {norm:.6f} at stamp {stamp} ns")
        self.accel_sum += acc
        self.accel_n += 1

    quat_tol = Tolerances.quat

    def _answer(self, stamp: int) -> None:
        """Publish the commands of tick `stamp`: the hold posture plus the targets."""
        if not self.hold:
            return
        if self.answer_every_ns and stamp - self.last_answer_ns < self.answer_every_ns:
            return
        self.last_answer_ns = stamp
        for t, joints in self.groups:
            q = self.hold[t.name].copy()
            for k, j in enumerate(joints):
                if j in self.targets:
                    q[k] = self.targets[j]
            self.pubs[t.name].publish(cv.joint_trajectory_msg(stamp, joints, q, np.zeros(len(q))))

    # ------------------------------------------------------------- graph
    def endpoints(self, topic: str, publishers: bool) -> list:
        """Endpoints of other nodes on a topic (the checker's own are left out)."""
        get = (
            self.node.get_publishers_info_by_topic
            if publishers
            else self.node.get_subscriptions_info_by_topic
        )
        me = self.node.get_name()
        return [e for e in get(topic) if e.node_name != me]

    def spin_until(
        self, done: Callable[[], bool], timeout_s: float, robot: RobotProcess, what: str
    ) -> bool:
        """Spin until done() or timeout_s [s] of wall time; RobotExited if the robot ended."""
        deadline = time.monotonic() + timeout_s
        while True:
            self.drain()
            if done():
                return True
            if robot.poll() is not None:
                raise RobotExited(f"the robot process exited with status {robot.poll()} {what}")
            if time.monotonic() > deadline:
                return False
            # wakes on the next message (one callback) and serves the QoS events
            self.executor.spin_once(timeout_sec=0.005)

    def drain(self) -> int:
        """Take every message waiting on the subscriptions; the number taken.

        The executor runs one callback per wait (a wait set built in Python each
        time): too slow for the ~4500 messages/s of a robot at 500 Hz, which it
        would throttle through the reliable KEEP_ALL history. Taking in a loop
        keeps up.
        """
        n = 0
        for name, sub in self.subs.items():
            while True:
                with sub.handle:
                    info = sub.handle.take_message(sub.msg_type, sub.raw)
                if info is None:
                    break
                self._on_msg(name, info[0])
                n += 1
        return n

    def close(self) -> None:
        """Destroy the node and shut the checker's context down."""
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.context.try_shutdown()


# --------------------------------------------------------------------------
# The checks
# --------------------------------------------------------------------------
def check_robot(
    command: str | Sequence[str],
    model: str = "robian16",
    passive: bool = False,
    duration_s: float = 1.0,
    rate_hz: float = contract.CONTROL_RATE_HZ,
    effort_limits: Mapping[str, float] | None = None,
    tolerances: Tolerances = Tolerances(),
    startup_timeout_s: float = 30.0,
    probe_s: float = 0.3,
    env: Mapping[str, str] | None = None,
) -> ConformanceReport:
    """Start the robot command, check it against the contract, stop it; the report.

    command: the command line of the robot node (or an argv list); model:
    "robian16" | "human25" (the joint names and command groups); passive: only
    observe (no commands, no estop), for a bag replayed as the robot;
    duration_s: observation window at rest [s of robot time]; rate_hz: the
    control rate the streams must have [Hz]; effort_limits: joint -> limit
    [N m | N] (None: the robian_sim parameter file's, if installed);
    startup_timeout_s: wall time for the robot's topics to appear [s];
    probe_s: wall time the checker withholds tick 0's commands to see whether
    the robot waits for them (lockstep) [s]; env: the robot's environment.
    """
    if model not in contract.MODELS:
        raise ValueError(f"model must be one of {contract.MODELS}, got {model!r}")
    if not duration_s > 0:
        raise ValueError(f"duration must be > 0 s, got {duration_s}")
    if not rate_hz > 0:
        raise ValueError(f"rate must be > 0 Hz, got {rate_hz}")
    if effort_limits is None:
        effort_limits = load_effort_limits(model)
    text = command if isinstance(command, str) else shlex.join(command)
    report = ConformanceReport(command=text, model=model, passive=passive)
    checker = _Checker(model, passive, rate_hz, f"robian_conformance_{os.getpid()}")
    checker.quat_tol = tolerances.quat
    robot = RobotProcess(command, env)
    t0, cpu0 = time.monotonic(), time.process_time()
    try:
        _run_checks(
            report,
            checker,
            robot,
            duration_s,
            effort_limits,
            tolerances,
            startup_timeout_s,
            probe_s,
        )  # noqa: E501
    finally:
        if not passive and contract.ESTOP.name in checker.pubs and robot.poll() is None:
            # never leave a latched "engaged" behind for the next user of the graph
            checker.pubs[contract.ESTOP.name].publish(contract.ESTOP.msg_class(data=False))
        report.robot_exit = robot.stop()
        report.robot_log = robot.tail(20)
        report.stats = {
            "wall_s": round(time.monotonic() - t0, 3),
            "checker_cpu_s": round(time.process_time() - cpu0, 3),
            "joint_states": checker.streams[contract.JOINT_STATES.name].count,
        }
        checker.close()
    return report


def _run_checks(
    report: ConformanceReport,
    ck: _Checker,
    robot: RobotProcess,
    duration_s: float,
    limits: Mapping[str, float] | None,
    tol: Tolerances,
    startup_timeout_s: float,
    probe_s: float,
) -> None:
    add = report.checks.append

    def exited(exc: RobotExited) -> None:
        tail = robot.tail(1)
        text = f"{exc}" + (f"; last output: {tail}" if tail else "")
        add(CheckResult("robot process", FAIL, text))

    try:
        topics_ok = _check_graph(report, ck, robot, startup_timeout_s)
    except RobotExited as exc:
        exited(exc)
        return
    if not topics_ok:
        return
    behaviour: list[CheckResult] = []
    try:
        if not ck.passive:
            # a released stop first: the robot learns the latched state, and the
            # writer's first acknowledgement (slow with some DDS) is paid here
            _publish_estop(ck, robot, False)
        _run_phases(report, ck, robot, duration_s, tol, probe_s, behaviour)
    except RobotSilent as exc:
        add(CheckResult("robot time", FAIL, str(exc)))
    except RobotExited as exc:
        exited(exc)
    # what was received is checked whatever stopped the sequence
    _check_streams(report, ck, tol)
    _check_odom_child(report, ck)
    _check_plausibility(report, ck, limits, tol)
    report.checks.extend(behaviour)


def _check_graph(
    report: ConformanceReport, ck: _Checker, robot: RobotProcess, timeout_s: float
) -> bool:
    """Topics present with the contract types and compatible QoS; False stops the run."""
    add = report.checks.append
    inputs = [t for t, _ in ck.groups] + ([] if ck.passive else [contract.ESTOP])

    def present() -> bool:
        outs = all(ck.endpoints(t.name, True) for t in REQUIRED_OUTPUTS)
        ins = all(ck.endpoints(t.name, False) for t in inputs)
        return outs and ins

    ok = ck.spin_until(present, timeout_s, robot, "before its topics appeared")
    if ok:
        # Matched (not only seen on the graph): the endpoints of the contract type
        # with compatible QoS, or a QoS event saying why they cannot match.
        def matched() -> bool:
            subs = [
                ck.subs[t.name].get_publisher_count() > 0
                for t in REQUIRED_OUTPUTS
                if {e.topic_type for e in ck.endpoints(t.name, True)} == {t.type}
            ]
            pubs = [
                ck.pubs[t.name].get_subscription_count() > 0
                for t in inputs
                if {e.topic_type for e in ck.endpoints(t.name, False)} == {t.type}
            ]
            return all(subs + pubs) or bool(ck.incompatible)

        ck.spin_until(matched, 5.0, robot, "during discovery")
    fatal = False
    for t in REQUIRED_OUTPUTS + OPTIONAL_OUTPUTS:
        eps = ck.endpoints(t.name, True)
        required = t in REQUIRED_OUTPUTS
        if not eps:
            if required:
                add(
                    CheckResult(
                        f"topic {t.name}", FAIL, f"no publisher on {t.name} after {timeout_s:g} s"
                    )
                )
                fatal |= t.name == contract.JOINT_STATES.name
            continue
        types = sorted({e.topic_type for e in eps})
        if types != [t.type]:
            add(
                CheckResult(
                    f"type {t.name}",
                    FAIL,
                    f"{t.name} is published as {', '.join(types)}; contract type {t.type}",
                )
            )
            fatal |= t.name == contract.JOINT_STATES.name
            continue
        add(CheckResult(f"type {t.name}", PASS, t.type))
        want = t.qos.to_rclpy()
        bad = [(e, r) for e in eps for r in [qos_incompatibility(e.qos_profile, want)] if r]
        if bad:
            e, reason = bad[0]
            add(
                CheckResult(
                    f"qos {t.name}",
                    FAIL,
                    f"{t.name} published {_qos_text(e.qos_profile)}{_by(e)}, "
                    f"incompatible with the contract's {_qos_text(want)} subscription: {reason}",
                )
            )
            fatal |= t.name == contract.JOINT_STATES.name
        elif t.name in ck.incompatible:
            add(CheckResult(f"qos {t.name}", FAIL, f"{t.name}: {ck.incompatible[t.name]}"))
        else:
            add(CheckResult(f"qos {t.name}", PASS, _qos_text(eps[0].qos_profile)))
    for t in inputs:
        eps = ck.endpoints(t.name, False)
        if not eps:
            add(
                CheckResult(
                    f"subscribes {t.name}",
                    FAIL,
                    f"the robot does not subscribe to {t.name} after {timeout_s:g} s",
                )
            )
            continue
        types = sorted({e.topic_type for e in eps})
        if types != [t.type]:
            add(
                CheckResult(
                    f"subscribes {t.name}",
                    FAIL,
                    f"{t.name} is subscribed as {', '.join(types)}; contract type {t.type}",
                )
            )
            continue
        want = t.qos.to_rclpy()
        bad = [(e, r) for e in eps for r in [qos_incompatibility(want, e.qos_profile)] if r]
        if bad:
            e, reason = bad[0]
            add(
                CheckResult(
                    f"subscribes {t.name}",
                    FAIL,
                    f"{t.name} subscribed {_qos_text(e.qos_profile)}, incompatible with the "
                    f"contract's {_qos_text(want)} publisher: {reason}",
                )
            )
        elif t.name in ck.incompatible:
            add(CheckResult(f"subscribes {t.name}", FAIL, f"{t.name}: {ck.incompatible[t.name]}"))
        else:
            add(
                CheckResult(
                    f"subscribes {t.name}", PASS, f"{t.type}, {_qos_text(eps[0].qos_profile)}"
                )
            )
    return not fatal


def _latest(ck: _Checker) -> int:
    """Robot time [ns]: the largest /joint_states stamp seen."""
    return ck.t_max


def _wait_robot(
    ck: _Checker,
    robot: RobotProcess,
    dt_s: float,
    what: str,
    until: Callable[[], bool] | None = None,
) -> None:
    """Spin for dt_s [s] of robot time (or until until()); RobotSilent if time stops."""
    t_end = _latest(ck) + round(dt_s * 1e9)
    # wall guard only: a lockstep robot runs as fast as the checker answers
    wall = 10.0 + 50.0 * dt_s
    ok = ck.spin_until(
        lambda: _latest(ck) >= t_end or (until is not None and until()),
        wall,
        robot,
        f"during {what}",
    )
    if not ok:
        raise RobotSilent(
            f"{contract.JOINT_STATES.name} stopped advancing at stamp {_latest(ck)} ns "
            f"during {what} ({ck.streams[contract.JOINT_STATES.name].count} messages so far)"
        )


def _publish_estop(ck: _Checker, robot: RobotProcess, engaged: bool) -> float:
    """Publish the estop and spin until the robot's reader acknowledged it; the wait [s].

    A lockstep robot is held at its tick meanwhile (its commands are withheld), so
    the stop takes effect at a known tick whatever the acknowledgement costs.
    """
    from rclpy.duration import Duration

    pub = ck.pubs[contract.ESTOP.name]
    answering = ck.answer
    ck.answer = ck.answer and ck.answer_every_ns > 0  # realtime: keep commanding
    msg = contract.ESTOP.msg_class(data=engaged)
    pub.publish(msg)
    t0 = last = time.monotonic()

    def acked() -> bool:
        # The state is repeated every 20 ms until acknowledged: the same latched
        # value, harmless to repeat, and it makes writers that acknowledge on a
        # periodic heartbeat (Fast DDS: 3 s) piggyback one on the data instead.
        nonlocal last
        if pub.wait_for_all_acked(Duration(nanoseconds=0)):
            return True
        if time.monotonic() - last > 0.02:
            pub.publish(msg)
            last = time.monotonic()
        return False

    acked = ck.spin_until(acked, 5.0, robot, "at the emergency stop")
    if not acked:
        raise RobotSilent(f"the robot did not acknowledge {contract.ESTOP.name} within 5 s")
    ck.answer = answering
    if answering:
        ck._answer(ck.t_max)
    return time.monotonic() - t0


def _run_phases(
    report: ConformanceReport,
    ck: _Checker,
    robot: RobotProcess,
    duration_s: float,
    tol: Tolerances,
    probe_s: float,
    out: list[CheckResult],
) -> None:
    """Observe at rest, then (active) the obey, estop and release sequence."""
    js = ck.streams[contract.JOINT_STATES.name]
    if not ck.spin_until(lambda: js.count > 0, 10.0, robot, "before its first joint state"):
        raise RobotSilent(f"no message on {contract.JOINT_STATES.name} within 10 s")
    if ck.passive:
        report.clock_mode = "realtime"
    else:
        # Lockstep or real time? Withhold tick 0's commands: a lockstep robot waits.
        first = js.stamps[0]
        ck.spin_until(lambda: any(s != first for s in js.stamps), probe_s, robot, "while probed")
        realtime = any(s != first for s in js.stamps)
        report.clock_mode = "realtime" if realtime else "lockstep"
        if realtime:
            # a real-time robot holds the last command: 100 Hz of commands suffice
            # and leave the CPU to the robot
            ck.answer_every_ns = 10_000_000
        ck.answer = True
        ck._answer(ck.t_max)
    _wait_robot(ck, robot, duration_s, "the observation at rest")
    ck.accel_rest = (ck.accel_sum.copy(), ck.accel_n)
    if ck.passive:
        return

    joint, step = probe_joint(ck.model)
    k = ck.names.index(joint)
    topic, joints = next((t, js_) for t, js_ in ck.groups if joint in js_)
    q_hold = float(ck.hold[topic.name][joints.index(joint)])

    def q_now() -> float:
        return float(ck.js_q[-1][k])

    def settled(target: float) -> Callable[[], bool]:
        return lambda: (
            abs(q_now() - target) < 0.05 * abs(step)
            and abs(float(ck.js_qd[-1][k])) < tol.decay_floor
        )

    def moved_toward(i0: int, start: float, target: float) -> float:
        """Largest fraction of (target - start) covered since sample i0."""
        span = target - start
        q = np.array([ck.js_q[i][k] for i in range(i0, len(ck.js_q))])
        q = q[np.isfinite(q)]
        return float(np.max((q - start) / span)) if q.size and span else 0.0

    # 1. obeys: a step on the probe joint
    i0, start, target = len(ck.js_q), q_now(), q_hold + step
    ck.targets[joint] = target
    _wait_robot(ck, robot, tol.obey_s, "the obey check", settled(target))
    frac = moved_toward(i0, start, target)
    obeyed = frac >= tol.obey_fraction
    out.append(
        CheckResult(
            "obeys commands",
            PASS if obeyed else FAIL,
            f"{joint} covered {100 * frac:.0f} % of a {step:g} step to {target:.4f} within "
            f"{tol.obey_s:g} s (at least {100 * tol.obey_fraction:.0f} % required)",
        )
    )
    if not obeyed:
        msg = "not checked: the robot does not obey commands"
        out += [CheckResult(n, SKIP, msg) for n in ("estop ignores commands", "estop damping",
                                                    "obeys after estop release")]  # fmt: skip
        return

    # 2. emergency stop: a command back to the hold posture must be ignored
    _publish_estop(ck, robot, True)
    _wait_robot(ck, robot, tol.estop_settle_s, "the estop settling")
    i1, q_e = len(ck.js_q), q_now()
    ck.targets[joint] = q_hold
    t_e = _latest(ck)
    _wait_robot(ck, robot, tol.estop_s, "the estop check")
    # toward the command only: a damped robot may sag or even fall under the stop (a
    # loaded machine held one stop long enough for the robot to fall, and the probed
    # slider moved 5.8 mm with it), which is no command obeyed
    span = q_hold - q_e
    q = np.array([ck.js_q[i][k] for i in range(i1, len(ck.js_q))])
    q = q[np.isfinite(q)]
    toward = float(np.max((q - q_e) * np.sign(span))) if q.size and span else 0.0
    dist = max(0.0, toward)
    allowed = tol.estop_fraction * abs(step)
    out.append(
        CheckResult(
            "estop ignores commands",
            PASS if dist <= allowed else FAIL,
            f"under {contract.ESTOP.name} true, {joint} moved {dist:.4f} toward a command of "
            f"{span:+.4f} (at most {allowed:.4f} allowed)",
        )
    )
    # damping: the probe joint's speed under the stop must die out, not grow
    t = np.array(ck.js_t[i1:], dtype=float)
    v = np.abs(np.array([qd[k] for qd in ck.js_qd[i1:]]))
    if v.size >= 4:
        v_end = float(np.nanmax(v[t >= t_e + 0.75 * (t[-1] - t_e)]))
        v_start = float(np.nanmax(v[: max(1, v.size // 4)]))
        ok = v_end <= max(tol.decay_floor, v_start)
        out.append(
            CheckResult(
                "estop damping",
                PASS if ok else FAIL,
                f"{joint} speed {v_start:.4f} in the first quarter of the stop, {v_end:.4f} "
                f"in the last (must not grow beyond {tol.decay_floor:g})",
            )
        )
    else:
        out.append(CheckResult("estop damping", FAIL, "fewer than 4 joint states under estop"))

    # 3. release: the robot obeys again
    # hold the posture the robot has now: under damping it may have sagged, and
    # the posture of tick 0 would jerk it back
    now = dict(zip(ck.names, np.nan_to_num(ck.js_q[-1], nan=0.0), strict=True))
    ck.hold = {t.name: np.array([now[j] for j in js_]) for t, js_ in ck.groups}
    _publish_estop(ck, robot, False)
    i2, start = len(ck.js_q), q_now()
    target = q_hold if abs(start - q_hold) > 0.5 * abs(step) else q_hold + step
    ck.targets[joint] = target
    _wait_robot(ck, robot, tol.obey_s, "the release check", settled(target))
    frac = moved_toward(i2, start, target)
    out.append(
        CheckResult(
            "obeys after estop release",
            PASS if frac >= tol.obey_fraction else FAIL,
            f"after {contract.ESTOP.name} false, {joint} covered {100 * frac:.0f} % of a "
            f"{target - start:+.4f} command within {tol.obey_s:g} s",
        )
    )
    ck.targets.pop(joint, None)


def _check_streams(report: ConformanceReport, ck: _Checker, tol: Tolerances) -> None:
    """Stamps monotonic and evenly spaced, rates, frame ids."""
    add = report.checks.append
    rate = ck.rate_hz
    for t in (contract.CLOCK,) + STAMPED_STREAMS:
        s = ck.streams[t.name]
        if s.count == 0:
            if t in REQUIRED_OUTPUTS:
                add(CheckResult(f"rate {t.name}", FAIL, f"no message received on {t.name}"))
            continue
        st = np.array(s.stamps, dtype=np.int64)
        d = np.diff(st)
        bad = np.flatnonzero(d <= 0)
        if bad.size:
            i = int(bad[0]) + 1
            add(
                CheckResult(
                    f"stamps {t.name}",
                    FAIL,
                    f"{t.name} stamps not increasing: {st[i]} ns after {st[i - 1]} ns "
                    f"(message {i}; {bad.size} of {d.size} steps)",
                )
            )
        elif d.size >= 2:
            med = float(np.median(d))
            dev = float(np.max(np.abs(d - med))) / med
            add(
                CheckResult(
                    f"stamps {t.name}",
                    PASS if dev <= tol.spacing else FAIL,
                    f"{t.name} stamp spacing {d.min() * 1e-6:.3f}..{d.max() * 1e-6:.3f} ms "
                    f"around {med * 1e-6:.3f} ms (within +/-{100 * tol.spacing:.0f} % required)",
                )
            )
        if d.size < 2:
            add(CheckResult(f"rate {t.name}", FAIL, f"only {s.count} messages on {t.name}"))
            continue
        pos = d[d > 0]
        med = float(np.median(pos)) if pos.size else float("nan")
        stamp_rate = 1e9 / med if pos.size else 0.0
        lo, hi = rate * (1 - tol.rate), rate * (1 + tol.rate)
        ok = lo <= stamp_rate <= hi
        add(
            CheckResult(
                f"rate {t.name}",
                PASS if ok else FAIL,
                f"{t.name} stamp rate {stamp_rate:.1f} Hz (median spacing {med * 1e-6:.3f} ms); "
                f"contract {rate:g} Hz +/- {100 * tol.rate:.0f} %",
            )
        )
        if report.clock_mode == "realtime":
            # a real-time robot must also deliver that rate in wall time
            span = s.wall[-1] - s.wall[0]
            wall_rate = (len(s.wall) - 1) / span if span > 0 else float("inf")
            ok = lo <= wall_rate <= hi
            add(
                CheckResult(
                    f"wall rate {t.name}",
                    PASS if ok else FAIL,
                    f"{t.name} received at {wall_rate:.1f} Hz of wall time over {span:.2f} s; "
                    f"contract {rate:g} Hz +/- {100 * tol.rate:.0f} %",
                )
            )
    for name, frame in FRAMES.items():
        s = ck.streams[name]
        if s.count == 0:
            continue
        wrong = sorted(s.frames - {frame})
        add(
            CheckResult(
                f"frame {name}",
                FAIL if wrong else PASS,
                f"{name} header.frame_id {', '.join(map(repr, wrong))}; contract {frame!r}"
                if wrong
                else f"{frame!r}",
            )
        )


def _check_odom_child(report: ConformanceReport, ck: _Checker) -> None:
    """/odom's twist frame (child_frame_id) is the floating base (REP-105)."""
    if ck.streams[contract.ODOM.name].count == 0:
        return
    wrong = sorted(ck.odom_children - {contract.FRAME_BASE})
    report.checks.append(
        CheckResult(
            f"child frame {contract.ODOM.name}",
            FAIL if wrong else PASS,
            f"{contract.ODOM.name} child_frame_id {', '.join(map(repr, wrong))}; contract "
            f"{contract.FRAME_BASE!r}"
            if wrong
            else repr(contract.FRAME_BASE),
        )
    )


def _check_plausibility(
    report: ConformanceReport, ck: _Checker, limits: Mapping[str, float] | None, tol: Tolerances
) -> None:
    """Joint names and order, finite values, unit quaternions, gravity, effort bounds."""
    add = report.checks.append
    js = ck.streams[contract.JOINT_STATES.name]
    if js.count == 0:
        return
    f = js.faults
    if "names" in f or "sizes" in f:
        add(CheckResult("joint names", FAIL, f.get("names") or f["sizes"]))
    else:
        add(CheckResult("joint names", PASS, f"{len(ck.names)} joints in contract order"))
    for t in REQUIRED_OUTPUTS:
        s = ck.streams[t.name]
        if s.count == 0:
            continue
        bad = s.faults.get("finite")
        add(CheckResult(f"finite {t.name}", FAIL if bad else PASS, bad or f"{s.count} messages"))
    imu = ck.streams[contract.IMU.name]
    if imu.count:
        bad = imu.faults.get("quat")
        add(
            CheckResult(
                "imu quaternion",
                FAIL if bad else PASS,
                bad or f"unit within {tol.quat:g} in {imu.count} messages",
            )
        )
        acc_sum, n = ck.accel_rest or (ck.accel_sum, ck.accel_n)
        if n:
            g = float(np.linalg.norm(acc_sum / n))
            ok = abs(g - GRAVITY) <= tol.accel * GRAVITY
            add(
                CheckResult(
                    "imu gravity",
                    PASS if ok else FAIL,
                    f"|mean linear_acceleration| {g:.3f} m/s^2 over {n} messages, "
                    f"g = {GRAVITY} m/s^2 +/- {100 * tol.accel:.0f} % expected",
                )
            )
    if limits is None:
        add(CheckResult("efforts", SKIP, "no parameter file with actuator limits"))
    elif ck.js_effort_max is not None:
        worst, text = 0.0, ""
        for j, lim in limits.items():
            if j not in ck.names:
                continue
            e = float(ck.js_effort_max[ck.names.index(j)])
            if e / lim > worst:
                worst, text = e / lim, f"{j} {e:.2f} of {lim:.2f}"
        ok = worst <= 1.0 + tol.effort
        add(
            CheckResult(
                "efforts",
                PASS if ok else FAIL,
                f"largest |effort| against its actuator limit: {text} ({100 * worst:.0f} %)",
            )
        )
    if ck.endpoints(contract.ROBOT_DESCRIPTION.name, True):
        n = len(ck.description)
        add(
            CheckResult(
                f"latched {contract.ROBOT_DESCRIPTION.name}",
                PASS if n else FAIL,
                f"{n} characters" if n else "nothing received from the latched topic",
            )
        )
    unknown = sorted(set(ck.run_states) - set(contract.RUN_STATES))
    if unknown:
        add(
            CheckResult(
                f"values {contract.RUN_STATE.name}",
                FAIL,
                f"{contract.RUN_STATE.name} carried {unknown}; contract {contract.RUN_STATES}",
            )
        )
