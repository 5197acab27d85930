"""The Robian topic contract: names, types, QoS, frames, joints and rates.

Every node, tool and test imports topic names from here; no topic string is
written anywhere else in the code base (docs/architecture.md, 'Topic contract'). Only standard
ROS 2 interfaces are used, so no message package has to be compiled.

Axes and units follow REP-103 (x forward, y left, z up; SI units). Joint sign
conventions follow from the joint axes: a positive rotation about +y (pitch)
moves a hanging leg backwards, so hip *flexion* is a negative hip pitch,
knee *flexion* is a positive knee pitch and ankle *plantarflexion* is a positive
ankle pitch.
"""

from __future__ import annotations

from dataclasses import dataclass

# --------------------------------------------------------------------------
# Rates and timing
# --------------------------------------------------------------------------
#: Default control rate [Hz]: one tick of the lockstep loop.
CONTROL_RATE_HZ: float = 500.0
#: Default physics timestep [s]; sub-steps per tick = 1 / (rate * dt).
PHYSICS_DT: float = 0.001
#: Default lockstep timeout for the commands of one tick [s].
LOCKSTEP_TIMEOUT_S: float = 5.0
#: Gait period of the paper's schedule [s] (section II).
GAIT_PERIOD_S: float = 1.2

# --------------------------------------------------------------------------
# Frames
# --------------------------------------------------------------------------
FRAME_WORLD = "world"
FRAME_ODOM = "odom"
FRAME_BASE = "base_link"  # the pelvis (down-torso), the floating base
FRAME_IMU = "imu_link"
FRAME_LEFT_FOOT = "left_foot"
FRAME_RIGHT_FOOT = "right_foot"
#: The down-torso embedding point: the down-torso's centre of mass (paper III.A).
FRAME_EMBEDDING = "torso_embedding"

# --------------------------------------------------------------------------
# Joints
# --------------------------------------------------------------------------
SIDES = ("left", "right")

#: One leg, in serial order from the pelvis: hip yaw-roll-pitch, knee, ankle
#: pitch-roll (paper Fig. 1: hip 3, knee 1, ankle 2).
LEG_JOINT_SUFFIXES = (
    "hip_yaw",
    "hip_roll",
    "hip_pitch",
    "knee_pitch",
    "ankle_pitch",
    "ankle_roll",
)


def leg_joints(side: str) -> tuple[str, ...]:
    """Joint names of one leg, pelvis to foot; side: "left" or "right"."""
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, got {side!r}")
    return tuple(f"{side}_{s}" for s in LEG_JOINT_SUFFIXES)


#: The 12 leg joints shared by human25 and robian16 (left leg, then right leg).
LEG_JOINTS: tuple[str, ...] = leg_joints("left") + leg_joints("right")

#: The 13 joints of the human upper part (paper III: trunk 4, neck 3, arms 2 x 3).
#: The trunk's 4 DOFs: lumbar pitch/roll/yaw between the lower and middle trunk,
#: and a thoracic pitch between the middle and upper trunk (de Leva's segments).
UPPER_JOINTS: tuple[str, ...] = (
    "lumbar_pitch",
    "lumbar_roll",
    "lumbar_yaw",
    "thorax_pitch",
    "neck_pitch",
    "neck_roll",
    "neck_yaw",
    "left_shoulder_pitch",
    "left_shoulder_roll",
    "left_elbow_pitch",
    "right_shoulder_pitch",
    "right_shoulder_roll",
    "right_elbow_pitch",
)

#: The RPPP torso of Robian II in the paper's order q1..q4 (paper III.C, Fig. 4):
#: q1 rotation about the vertical, q2 the forward slider (mass m3), q3 the
#: vertical slider (m4), q4 the lateral slider (m5). The lateral slider's axis
#: is +y (left) here; the paper's z points right, so q4_paper = -q4 (see axes.py).
RPPP_JOINTS: tuple[str, ...] = ("rppp_yaw", "rppp_slide_x", "rppp_slide_z", "rppp_slide_y")

#: Passive joints of the flexible feet (sprung forefoot), unactuated.
TOE_JOINTS: tuple[str, ...] = ("left_toe_pitch", "right_toe_pitch")

#: Actuated joints of each model, in /joint_states order (passive joints follow).
HUMAN25_ACTUATED: tuple[str, ...] = LEG_JOINTS + UPPER_JOINTS
ROBIAN16_ACTUATED: tuple[str, ...] = LEG_JOINTS + RPPP_JOINTS

#: The full /joint_states name list of each model.
HUMAN25_JOINT_STATES: tuple[str, ...] = HUMAN25_ACTUATED + TOE_JOINTS
ROBIAN16_JOINT_STATES: tuple[str, ...] = ROBIAN16_ACTUATED + TOE_JOINTS

MODELS = ("human25", "robian16")


def joint_state_names(model: str) -> tuple[str, ...]:
    """The /joint_states name list of a model ("human25" or "robian16")."""
    if model == "human25":
        return HUMAN25_JOINT_STATES
    if model == "robian16":
        return ROBIAN16_JOINT_STATES
    raise ValueError(f"model must be one of {MODELS}, got {model!r}")


# --------------------------------------------------------------------------
# QoS
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class QosSpec:
    """A QoS profile described without importing rclpy (cores stay ROS-free).

    reliability: "reliable" | "best_effort"; durability: "volatile" |
    "transient_local"; history: "keep_all" | "keep_last" (with depth).
    """

    reliability: str = "reliable"
    durability: str = "volatile"
    history: str = "keep_all"
    depth: int = 1000

    def to_rclpy(self):  # -> rclpy.qos.QoSProfile
        """The rclpy QoSProfile for this spec (imports rclpy lazily)."""
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        return QoSProfile(
            reliability=ReliabilityPolicy.RELIABLE
            if self.reliability == "reliable"
            else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL
            if self.durability == "transient_local"
            else DurabilityPolicy.VOLATILE,
            history=HistoryPolicy.KEEP_ALL
            if self.history == "keep_all"
            else HistoryPolicy.KEEP_LAST,
            depth=self.depth,
        )


#: Streams (state, commands, wrenches): reliable and KEEP_ALL, because reliable
#: KEEP_LAST drops messages silently under load (docs/architecture.md, 'Measured figures') and a
#: lockstep run must lose nothing.
QOS_STREAM = QosSpec()
#: Latched data (the model description): late joiners get the last value.
QOS_LATCHED = QosSpec(durability="transient_local", history="keep_last", depth=1)
#: Events (run state, emergency stop): reliable, latched so a late recorder or
#: driver still learns the current state.
QOS_EVENT = QosSpec(durability="transient_local", history="keep_last", depth=10)


# --------------------------------------------------------------------------
# Topics
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Topic:
    """One contract topic: name, ROS type ("pkg/msg/Type"), QoS and meaning."""

    name: str
    type: str
    qos: QosSpec
    doc: str

    @property
    def msg_class(self):
        """The Python message class (imports the message package lazily)."""
        import importlib

        pkg, _, cls = self.type.split("/")
        return getattr(importlib.import_module(f"{pkg}.msg"), cls)


CLOCK = Topic("/clock", "rosgraph_msgs/msg/Clock", QOS_STREAM, "simulated time")
JOINT_STATES = Topic(
    "/joint_states",
    "sensor_msgs/msg/JointState",
    QOS_STREAM,
    "all joints: q [rad|m], qd, effort [N m|N] (the tick's mean)",
)
IMU = Topic("/imu", "sensor_msgs/msg/Imu", QOS_STREAM, "pelvis IMU (imu_link)")
FOOT_CONTACT_LEFT = Topic(
    "/foot_contact/left",
    "geometry_msgs/msg/WrenchStamped",
    QOS_STREAM,
    "ground-on-foot wrench, left foot, in the frame given by frame_id",
)
FOOT_CONTACT_RIGHT = Topic(
    "/foot_contact/right",
    "geometry_msgs/msg/WrenchStamped",
    QOS_STREAM,
    "ground-on-foot wrench, right foot, in the frame given by frame_id",
)
ODOM = Topic(
    "/odom",
    "nav_msgs/msg/Odometry",
    QOS_STREAM,
    "ground-truth floating base, simulator only, for evaluation: no controller may use it",
)
ROBOT_DESCRIPTION = Topic(
    "/robot_description", "std_msgs/msg/String", QOS_LATCHED, "the running model (MJCF)"
)
TORSO_WRENCH = Topic(
    "/torso/wrench",
    "geometry_msgs/msg/WrenchStamped",
    QOS_STREAM,
    "embedded realistic upper body: wrench of the lower limbs on the upper part at the "
    "embedding point (+m_upper g vertical at rest); the GSE's input",
)
TORSO_WRENCH_IN_WALK = Topic(
    "/torso/wrench/in_walk",
    "geometry_msgs/msg/WrenchStamped",
    QOS_STREAM,
    "the same interaction measured in the walking manikin (human25)",
)
LEG_COMMAND = Topic(
    "/leg/joint_command",
    "trajectory_msgs/msg/JointTrajectory",
    QOS_STREAM,
    "leg joint targets (q, qd, qdd) of the gait laws",
)
UPPER_COMMAND = Topic(
    "/upper/joint_command",
    "trajectory_msgs/msg/JointTrajectory",
    QOS_STREAM,
    "upper-body joint targets (q, qd, qdd) of the gait laws (human25)",
)
GSE_COMMAND = Topic(
    "/gse/joint_command",
    "trajectory_msgs/msg/JointTrajectory",
    QOS_STREAM,
    "RPPP joint laws integrated by the GSE",
)
RPPP_COMMAND = Topic(
    "/rppp/joint_command",
    "trajectory_msgs/msg/JointTrajectory",
    QOS_STREAM,
    "what the robot executes on its RPPP: GSE laws plus ZMP corrections",
)
ZMP = Topic("/zmp", "geometry_msgs/msg/PointStamped", QOS_STREAM, "raw ZMP from foot contacts")
ZMP_FILTERED = Topic(
    "/zmp/filtered", "geometry_msgs/msg/PointStamped", QOS_STREAM, "first-order low-pass ZMP"
)
ZMP_MASS_ACCEL = Topic(
    "/zmp_controller/mass_accel",
    "geometry_msgs/msg/Vector3Stamped",
    QOS_STREAM,
    "commanded correction accelerations of the moving masses [m/s^2]",
)
LEG_CORRECTION = Topic(
    "/zmp_controller/leg_correction",
    "trajectory_msgs/msg/JointTrajectory",
    QOS_STREAM,
    "leg target offsets of the DCM ankle strategy [rad], added to /leg by gait_player",
)
PROSTHESIS_COMMAND = Topic(
    "/prosthesis/command",
    "sensor_msgs/msg/JointState",
    QOS_STREAM,
    "a powered prosthesis's motor torque: name [SIDE_ankle_pitch], effort [N m] (REP-103, + "
    "plantarflexion), stamped with the tick; only on a walk with a powered prosthesis",
)
RUN_STATE = Topic(
    "/robian/run_state", "std_msgs/msg/String", QOS_EVENT, "running | done | aborted"
)
ESTOP = Topic(
    "/robian/estop",
    "std_msgs/msg/Bool",
    QOS_EVENT,
    "true: joint damping, commands ignored until released",
)
DIAGNOSTICS = Topic(
    "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", QOS_STREAM, "health of every node"
)

TOPICS: tuple[Topic, ...] = (
    CLOCK,
    JOINT_STATES,
    IMU,
    FOOT_CONTACT_LEFT,
    FOOT_CONTACT_RIGHT,
    ODOM,
    ROBOT_DESCRIPTION,
    TORSO_WRENCH,
    TORSO_WRENCH_IN_WALK,
    LEG_COMMAND,
    UPPER_COMMAND,
    GSE_COMMAND,
    RPPP_COMMAND,
    ZMP,
    ZMP_FILTERED,
    ZMP_MASS_ACCEL,
    LEG_CORRECTION,
    PROSTHESIS_COMMAND,
    RUN_STATE,
    ESTOP,
    DIAGNOSTICS,
)
TOPICS_BY_NAME: dict[str, Topic] = {t.name: t for t in TOPICS}

#: Values of /robian/run_state.
RUN_STATES = ("starting", "running", "done", "aborted")
RUN_STATE_FINAL = ("done", "aborted")
#: The file in a bag directory where `robian walk` writes how the run ended (after the
#: recorder has gone, so not a message): the walk summary and `robian render` read it.
RUN_STATE_FILE = "run_state.yaml"
#: The file in a bag directory holding the parameter file the run's nodes loaded, written
#: by `robian walk` when that is not the shipped one (--mass, --height, --params): the body
#: that walked, for the summary's and the report's figures of that body (its sole outline).
RUN_PARAMS_FILE = "params.yaml"


def topic(name: str) -> Topic:
    """Look up a contract topic by name; a clear error for unknown names."""
    try:
        return TOPICS_BY_NAME[name]
    except KeyError:
        raise KeyError(
            f"{name!r} is not a contract topic; known: {', '.join(TOPICS_BY_NAME)}"
        ) from None


def whole_substeps(dt: float, control_rate: float) -> int | None:
    """Physics steps per control tick when the step divides the control period, else None.

    dt: physics timestep [s] (> 0); control_rate: control ticks per second [Hz] (> 0).
    1 / (control_rate * dt) must be a whole number >= 1 to a relative 1e-9: the one test
    that sim_core (which refuses a model) and the CLI (which refuses an argument) share.
    """
    n = 1.0 / (control_rate * dt)
    k = round(n)
    return None if k < 1 or abs(n - k) > 1e-9 * max(1.0, n) else int(k)
