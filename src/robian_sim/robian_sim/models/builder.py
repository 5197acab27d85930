"""The MjSpec builder of the four models, generated from data.

Masses, centres of mass and inertias are de Leva's (1996, Table 4, male; see
robian_sim.anthropometry), set explicitly on every body (``explicitinertial``), so
the segment mass fractions are the table's exactly; geoms carry no mass. Shapes
follow the Hanavan (1964) model (E. P. Hanavan, "A mathematical model of the human
body", AMRL-TR-64-102, Wright-Patterson AFB): an ellipsoid head, boxes for the
elliptical-cylinder trunk pieces, capsules for the frustum limbs, a sphere hand
and box feet. In the two walking models (human25, robian16) every solid but the feet's
boxes also touches the floor, and only the floor (body_floor_contact); the feet touch
it through their contact spheres alone.

Principal axes of every segment are the body axes in the neutral standing pose
(x forward, y left, z up). De Leva's "sagittal" radius of gyration is taken about
the antero-posterior axis (x), "transverse" about the medio-lateral axis (y) and
"longitudinal" about the segment's long axis (z; x for the foot, whose long axis
is horizontal; its sagittal radius is then about y and its transverse about z).
The table does not say it in so many words; the two transverse radii differ by a
few per cent for the limbs, more for the trunk.

Joint ranges are normal adult active ranges of motion of the AAOS (American
Academy of Orthopaedic Surgeons, 1965, "Joint motion: method of measuring and
recording", normal averages, also Greene and Heckman 1994), converted to the
REP-103 joint signs of robian_msgs_py.contract; the thoracolumbar range is split
between the lumbar joints and the thorax joint (an assumption, the table gives
the spine as a whole). human25's ankles take the wider ranges of Kapandji
(HUMAN25_JOINT_RANGES_DEG), so that its marker IK can follow normal gait; robian16's
stay the AAOS ones.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import mujoco
import numpy as np

from robian_msgs_py import contract
from robian_msgs_py.physics import GRAVITY_MPS2
from robian_sim.anthropometry import DE_LEVA_MALE
from robian_sim.models import contact as contact_mod
from robian_sim.models.geometry import (
    MTP_FROM_HEEL,
    TOE_MASS_FRACTION,
    BodyDims,
    _defaults,
    body_dims,
)
from robian_sim.models.landmarks import (
    HEAD_HEIGHT_FRAC,
    head_centre_z,
    landmark_sites,
    shoulder_z,
    toe_joint_z,
)
from robian_sim.params import (
    ParameterError,
    rppp_params,
    servo_scale,
)
from robian_sim.prosthesis import drive_damping, motor_name, prosthesis_of
from robian_sim.rppp_model import add_rppp, rppp_actuators, rppp_embedded_spec

KINDS = ("human25", "robian16", "upper_body", "rppp")
#: Name of the floating base joint (a free joint on the pelvis).
FREE_JOINT = "floating_base"
#: Plausible body-mass index range [kg/m^2] for a human-shaped body (a sanity bound:
#: WHO's severe thinness starts below 16, class III obesity above 40).
BMI_RANGE = (10.0, 60.0)
#: Contact grid of each sole: rows along the foot, as fractions of the foot length
#: from the heel (heel, midfoot, forefoot on the foot body; toes on the toe body),
#: three columns across (medial edge, centre, lateral edge).
CONTACT_ROWS = (0.06, 0.38, 0.66, 0.92)
CONTACT_COLUMNS = (-1.0, 0.0, 1.0)
#: Collision bits. MuJoCo tests a geom pair when (contype_a & conaffinity_b) or
#: (contype_b & conaffinity_a) is non-zero. The floor has affinity for both bits; the foot
#: spheres carry FOOT_CONTACT_BIT and the body solids BODY_CONTACT_BIT, none of them any
#: affinity, so the only pairs are sphere-floor and body-floor: no sphere-sphere, body-body
#: (neighbouring and crossing Hanavan solids overlap in a human model) or body-sphere pair.
FOOT_CONTACT_BIT = 1
BODY_CONTACT_BIT = 2
#: Body-floor contact (a fall ends on the floor): MuJoCo's soft contact, critically damped
#: (damping ratio 1), impedance 0.9-0.95 over 1 mm (MuJoCo's default solimp), with a time
#: constant of 5 ms (5 physics steps; MuJoCo keeps it >= 2 steps for a coarser --dt)
#: instead of MuJoCo's default 20 ms: a critically damped contact struck at v sinks up to
#: about v tc / e, 2 cm for a segment landing at 3 m/s with 20 ms (measured: the pelvis of
#: a robian16 fall 21 mm into the floor), 5 mm with 5 ms. A stiff, bounce-free contact is
#: what a rigid segment striking a floor needs; the feet's spring-damper (contact_solref)
#: models a sole's compliance and is not the law for a head or an elbow. The floor's
#: solmix 0 makes each body-floor contact take these values from the body geom.
BODY_FLOOR_SOLREF = (0.005, 1.0)
BODY_FLOOR_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
#: Actuator group of a prosthesis's passive joint, disabled in the model
#: (option.disableactuator): the actuator stays, named as the joint, so that the contract's
#: leg command still addresses it, but it applies no force (no PD acts on a passive ankle).
PASSIVE_ACTUATOR_GROUP = 5
SENSOR_FORCE = "embedding_force"
SENSOR_TORQUE = "embedding_torque"

_D = math.pi / 180.0
#: Joint ranges [deg] in REP-103 signs for the LEFT side (right: roll and yaw
#: mirrored). AAOS (1965) normal averages: hip flexion 120, extension 30, abduction
#: 45, adduction 30, rotation 45/45; knee flexion 135, hyperextension 10; ankle
#: dorsiflexion 20, plantarflexion 50, inversion 35, eversion 15; first MTP
#: extension 70, flexion 45; thoracolumbar flexion 80, extension 25, lateral bending
#: 35, rotation 45 (lumbar 60/20, thorax 20/5); cervical flexion 45, extension 45,
#: lateral bending 45, rotation 60; shoulder flexion 180, extension 60, abduction
#: 180, adduction 30 (across the body); elbow flexion 150 (5 hyperextension).
JOINT_RANGES_DEG: dict[str, tuple[float, float]] = {
    "hip_yaw": (-45.0, 45.0),  # + = external rotation (left)
    "hip_roll": (-30.0, 45.0),  # + = abduction (left)
    "hip_pitch": (-120.0, 30.0),  # - = flexion
    "knee_pitch": (-10.0, 135.0),  # + = flexion
    "ankle_pitch": (-20.0, 50.0),  # + = plantarflexion
    "ankle_roll": (-35.0, 15.0),  # + = eversion (left), - = inversion
    "toe_pitch": (-70.0, 45.0),  # - = extension (toes up)
    "lumbar_pitch": (-20.0, 60.0),  # + = flexion (trunk forward)
    "lumbar_roll": (-35.0, 35.0),
    "lumbar_yaw": (-45.0, 45.0),
    "thorax_pitch": (-5.0, 20.0),
    "neck_pitch": (-45.0, 45.0),  # + = flexion
    "neck_roll": (-45.0, 45.0),
    "neck_yaw": (-60.0, 60.0),
    "shoulder_pitch": (-180.0, 60.0),  # - = flexion (arm forward)
    "shoulder_roll": (-30.0, 180.0),  # + = abduction (left)
    "elbow_pitch": (-150.0, 5.0),  # - = flexion
}
_MIRRORED = ("roll", "yaw")
#: human25's ankle ranges [deg] (REP-103, LEFT side as above), wider than the AAOS
#: active averages because the marker IK must follow normal gait: with the AAOS ends the
#: Rajagopal trial sat on the 20 deg dorsiflexion limit in 20 % of its frames (OpenSim's
#: own IK of it reaches 16-19 deg, ours 2-5 deg more from the foot frame's zero) and on
#: the 35 deg inversion limit at push-off, and the BMClab trial on the 15 deg eversion
#: limit. Kapandji, The Physiology of the Joints, vol. 2 (lower limb): ankle flexion
#: (dorsiflexion) 20-30 deg, extension (plantarflexion) 30-50 deg; foot supination
#: (inversion) 52 deg, pronation (eversion) 25-30 deg; the upper ends are taken. Only
#: human25: robian16 (a robot's leg servos) keeps JOINT_RANGES_DEG.
HUMAN25_JOINT_RANGES_DEG: dict[str, tuple[float, float]] = {
    "ankle_pitch": (-30.0, 50.0),  # + = plantarflexion
    "ankle_roll": (-52.0, 30.0),  # + = eversion (left), - = inversion
}

#: Joint groups of the PD gains (parameter file section joint_control).
GAIN_GROUP = {
    **{j: "leg" for j in contract.LEG_JOINTS},
    **{j: "trunk" for j in ("lumbar_pitch", "lumbar_roll", "lumbar_yaw", "thorax_pitch")},
    **{j: "neck" for j in ("neck_pitch", "neck_roll", "neck_yaw")},
    **{
        f"{s}_{j}": "arm"
        for s in contract.SIDES
        for j in ("shoulder_pitch", "shoulder_roll", "elbow_pitch")
    },
}

_VIS_RGBA = {
    "skin": [0.85, 0.7, 0.6, 1.0],
    "trunk": [0.3, 0.45, 0.7, 1.0],
    "leg": [0.35, 0.35, 0.4, 1.0],
    "foot": [0.2, 0.2, 0.2, 1.0],
}


# ----------------------------------------------------------------- inertia
def check_inertia(name: str, mass: float, inertia: np.ndarray) -> None:
    """Raise ParameterError unless mass > 0 and the principal inertia is physical.

    inertia: principal moments [kg m^2]; each must be > 0 and obey the triangle
    inequality (I1 + I2 >= I3), i.e. the tensor is positive definite and realisable.
    """
    i = np.asarray(inertia, dtype=float)
    if not (np.isfinite(mass) and mass > 0):
        raise ParameterError(f"{name}: mass = {mass} kg must be > 0")
    if i.shape != (3,) or not np.all(np.isfinite(i)) or np.any(i <= 0):
        raise ParameterError(f"{name}: inertia {i.tolist()} kg m^2 is not positive definite")
    s = i.sum()
    if np.any(2.0 * i > s * (1.0 + 1e-9)):
        raise ParameterError(
            f"{name}: inertia {i.tolist()} kg m^2 violates the triangle inequality "
            "(each principal moment must be <= the sum of the other two)"
        )


def segment_inertia(name: str, mass: float, length: float, long_axis: str = "z") -> np.ndarray:
    """Principal moments [kg m^2] (about x, y, z) of a de Leva segment of mass [kg].

    length: segment length [m]; long_axis: "z" (limbs, trunk, head) or "x" (foot).
    """
    s = DE_LEVA_MALE[name]
    r_sag, r_tr, r_long = (
        (p / 100.0 * length) ** 2 * mass
        for p in (s.r_sagittal_pct, s.r_transverse_pct, s.r_longitudinal_pct)
    )
    return np.array([r_long, r_sag, r_tr] if long_axis == "x" else [r_sag, r_tr, r_long])


def _inertial(body: mujoco.MjsBody, name: str, mass: float, ipos, inertia) -> None:
    check_inertia(name, mass, inertia)
    body.mass = float(mass)
    body.ipos = [float(v) for v in ipos]
    body.inertia = [float(v) for v in inertia]
    body.explicitinertial = True


def _visual(body, gtype, size, pos=(0, 0, 0), rgba="skin", fromto=None) -> None:
    g = body.add_geom()
    g.type = gtype
    g.size = list(size) + [0.0] * (3 - len(size))
    if fromto is not None:
        g.fromto = list(fromto)
    else:
        g.pos = list(pos)
    g.contype = 0
    g.conaffinity = 0
    g.mass = 0.0
    g.group = 1
    g.rgba = _VIS_RGBA[rgba]


def _joint(body, name: str, axis, kind=mujoco.mjtJoint.mjJNT_HINGE) -> mujoco.MjsJoint:
    j = body.add_joint()
    j.name = name
    j.type = kind
    j.axis = list(axis)
    key = name.split("_", 1)[1] if name.split("_", 1)[0] in contract.SIDES else name
    lo, hi = JOINT_RANGES_DEG[key]
    if name.startswith("right_") and key.endswith(_MIRRORED):
        lo, hi = -hi, -lo
    j.range = [lo * _D, hi * _D]
    j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    return j


_AXES = {"pitch": (0, 1, 0), "roll": (1, 0, 0), "yaw": (0, 0, 1)}


def _axis(joint: str) -> tuple[int, int, int]:
    return _AXES[joint.rsplit("_", 1)[1]]


# ------------------------------------------------------------------ bodies
def _add_pelvis(parent, d: BodyDims, mass: float, z0: float, floating: bool):
    pelvis = parent.add_body()
    pelvis.name = "pelvis"
    pelvis.pos = [0.0, 0.0, z0]
    if floating:
        j = pelvis.add_joint()
        j.name = FREE_JOINT
        j.type = mujoco.mjtJoint.mjJNT_FREE
    m = DE_LEVA_MALE["lower_trunk"].mass_pct / 100.0 * mass
    _inertial(pelvis, "pelvis", m, (0, 0, 0), segment_inertia("lower_trunk", m, d.lower_trunk))
    # The body origin is the down-torso CoM (the embedding point): omphalion above it
    # at 61.15 % of the LPT length, mid-hip below at 38.85 %.
    top = d.lower_trunk - d.lpt_com_above_hips
    bottom = -d.lpt_com_above_hips
    _visual(
        pelvis,
        mujoco.mjtGeom.mjGEOM_BOX,
        (d.trunk_depth / 2, d.hip_width / 2, (top - bottom) / 2),
        pos=(0, 0, (top + bottom) / 2),
        rgba="trunk",
    )
    imu = pelvis.add_site()
    imu.name = "imu"
    imu.pos = [0.0, 0.0, 0.0]
    return pelvis


def _add_leg(
    pelvis, side: str, d: BodyDims, mass: float, data: dict[str, Any], robot_foot: bool = False
) -> None:
    """One leg; robot_foot: robian16's robot sole (the parameter file's robot_foot section).

    With the parameter file's prosthesis section on this side, the foot is the prosthesis's
    (robian_sim.prosthesis): its mass replaces the anatomical foot's (split between the foot
    and toe bodies and placed as the anatomical foot's, with the same radii of gyration: a
    keel of the foot's shape), the ankle pitch joint is a spring-damper about its neutral
    angle (no servo: _add_actuators disables it), the sole's contact points the same grid
    and law, all on the foot body (a rigid keel, no loaded toe). An ESR foot (kind esr) is
    a keel cut at prosthesis.hinge: the foot body (the heel and midfoot rows) on a near-rigid
    ankle spring, the toe body (its forefoot_mass share, the forefoot rows) on the toe pitch
    hinge with the section's toe_stiffness, toe_damping and toe_rest.
    """
    pros = prosthesis_of(data)
    pros = pros if pros is not None and pros["side"] == side else None
    sgn = 1.0 if side == "left" else -1.0
    hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll = contract.leg_joints(side)
    thigh = pelvis.add_body()
    thigh.name = f"{side}_thigh"
    thigh.pos = [0.0, sgn * d.hip_spacing / 2, -d.lpt_com_above_hips]
    for jn in (hip_yaw, hip_roll, hip_pitch):
        _joint(thigh, jn, _axis(jn))
    m = DE_LEVA_MALE["thigh"].mass_pct / 100.0 * mass
    c = DE_LEVA_MALE["thigh"].com_pct / 100.0 * d.thigh
    _inertial(thigh, thigh.name, m, (0, 0, -c), segment_inertia("thigh", m, d.thigh))
    _visual(
        thigh,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        (d.r_thigh * 0.8,),
        fromto=(0, 0, -d.r_thigh * 0.5, 0, 0, -d.thigh + d.r_shank),
        rgba="leg",
    )

    shank = thigh.add_body()
    shank.name = f"{side}_shank"
    shank.pos = [0.0, 0.0, -d.thigh]
    _joint(shank, knee, _axis(knee))
    m = DE_LEVA_MALE["shank"].mass_pct / 100.0 * mass
    c = DE_LEVA_MALE["shank"].com_pct / 100.0 * d.shank
    _inertial(shank, shank.name, m, (0, 0, -c), segment_inertia("shank", m, d.shank))
    _visual(
        shank,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        (d.r_shank * 0.8,),
        fromto=(0, 0, 0, 0, 0, -d.shank + d.r_shank * 0.5),
        rgba="leg",
    )

    # Foot: origin at the ankle axes; the toe body (10 % of the foot's mass, an
    # assumption) hinges at the metatarsal heads; the rear part's CoM is placed so
    # that the whole foot's CoM is de Leva's (44.15 % of heel-toe from the heel).
    foot = shank.add_body()
    foot.name = f"{side}_foot"
    foot.pos = [0.0, 0.0, -d.shank]
    aj = _joint(foot, ankle_pitch, _axis(ankle_pitch))
    _joint(foot, ankle_roll, _axis(ankle_roll))
    esr = pros is not None and pros["kind"] == "esr"
    if pros is not None and pros["kind"] in ("passive", "esr"):
        # the passive ankle: MuJoCo's joint spring, -k (q - q0) - c q' (a powered ankle's
        # joint is free: its motor, _add_actuators, applies the law); the ESR foot's is its
        # near-rigid pylon attachment, the foot's compliance being its keel's
        aj.stiffness = [float(pros["stiffness"]), 0.0, 0.0]
        aj.damping = [float(pros["damping"]), 0.0, 0.0]
        aj.springref = float(pros["neutral"])
    lf, ha, w = d.foot_length, d.ankle_height, d.foot_width
    rf = data.get("robot_foot") if robot_foot else None
    rigid = False
    if rf is not None:
        # Robian II is a robot: its sole is a plate as wide as the feasibility prototype's foot
        # (0.16 x 0.08 m), not the anthropometric 0.055 H; rigid: every contact point on
        # the foot body, the passive toe joint (kept for the joint-state contract) unloaded.
        w = float(rf["width_ratio"]) * lf
        rigid = bool(rf["rigid"])
    mf = DE_LEVA_MALE["foot"].mass_pct / 100.0 * mass
    if pros is not None:
        mf = float(pros["mass"])
        # A passive prosthetic foot has a keel, no toe joint: every contact point on the foot
        # body (as robian16's rigid sole), the toe joint kept for the joint-state contract.
        # A sprung toe of a light prosthetic foot (25 g at 25 kg) would also be too light for
        # contact.stiffness (contact.contact_solref's 2-timestep bound). A powered section's
        # keel = 0 keeps the anatomical foot's toe (the "ideal" prosthesis: the removed
        # segment as it was, its ankle commanded by the prosthesis's node).
        rigid = rigid if int(pros.get("keel", 1)) == 0 else True
    # the toe body's hinge from the heel [-]: the ESR foot's forefoot keel hinges further
    # back than the metatarsal heads, so that the heel keel and the forefoot each carry
    # contact rows (robian_sim.prosthesis.ESR_HINGE)
    hinge = float(pros["hinge"]) if esr else MTP_FROM_HEEL
    if esr:
        rigid = False  # the forefoot rows on the sprung forefoot
    mt = (float(pros["forefoot_mass"]) if esr else TOE_MASS_FRACTION) * mf
    mr = mf - mt
    toe_len = (1.0 - hinge) * lf
    toe_com_from_heel = hinge * lf + toe_len / 2
    com_from_heel = DE_LEVA_MALE["foot"].com_pct / 100.0 * lf
    rear_com = (com_from_heel * mf - toe_com_from_heel * mt) / mr
    rear_len = hinge * lf
    if esr:  # a keel cut at the hinge: a box's inertia, de Leva's radii are the whole foot's
        ir = mr / 12.0 * np.array([w**2 + ha**2, rear_len**2 + ha**2, rear_len**2 + w**2])
    else:
        ir = segment_inertia("foot", mr, lf, long_axis="x")
    _inertial(foot, foot.name, mr, (rear_com - d.ankle_x, 0.0, -ha / 2), ir)
    _visual(
        foot,
        mujoco.mjtGeom.mjGEOM_BOX,
        (rear_len / 2, w / 2, ha / 2),
        pos=(rear_len / 2 - d.ankle_x, 0, -ha / 2),
        rgba="foot",
    )
    # The dorsum: a fall can lay a foot on its side or its back, where it has no contact
    # sphere (seen: a foot box 14 mm into the floor). A collision-only box (group 3, not
    # drawn) over the upper half of the foot box gives it floor contact; its bottom, ha/2
    # (21 mm) above the sole, stays off the floor for a foot rolled or pitched up to 45 deg
    # on its spheres, so stance and walking never load it (the sole is the spheres' alone).
    top = foot.add_geom()
    top.name = f"{side}_foot_dorsum"
    top.type = mujoco.mjtGeom.mjGEOM_BOX
    top.size = [rear_len / 2, w / 2, ha / 4]
    top.pos = [rear_len / 2 - d.ankle_x, 0.0, -ha / 4]
    top.contype = 0  # body_floor_contact sets the bits
    top.conaffinity = 0
    top.mass = 0.0
    top.group = 3
    sole = foot.add_site()
    sole.name = f"{side}_foot_sole"
    sole.pos = [0.5 * lf - d.ankle_x, 0.0, -ha]

    toes = foot.add_body()
    toes.name = f"{side}_toes"
    tz = toe_joint_z(d)
    toe_x = hinge * lf - d.ankle_x if esr else d.mtp_x  # ahead of the ankle [m]
    toes.pos = [toe_x, 0.0, tz]
    tj = _joint(toes, f"{side}_toe_pitch", (0, 1, 0))
    feet = data["feet"]
    if esr:  # the forefoot keel's spring (robian_sim.prosthesis.esr_foot)
        feet = {"toe_stiffness": pros["toe_stiffness"], "toe_damping": pros["toe_damping"]}
    tj.stiffness = [float(feet["toe_stiffness"]), 0.0, 0.0]
    tj.damping = [float(feet["toe_damping"]), 0.0, 0.0]
    tj.springref = float(pros["toe_rest"]) if esr else 0.0
    toe_h = ha + tz  # toe body height above the sole
    it = mt / 12.0 * np.array([w**2 + toe_h**2, toe_len**2 + toe_h**2, toe_len**2 + w**2])
    _inertial(toes, toes.name, mt, (toe_len / 2, 0.0, -toe_h / 2), it)
    _visual(
        toes,
        mujoco.mjtGeom.mjGEOM_BOX,
        (toe_len / 2, w / 2, toe_h / 2),
        pos=(toe_len / 2, 0, -toe_h / 2),
        rgba="foot",
    )

    # Contact spheres: bottoms on the sole plane.
    r = float(data["contact"]["sphere_radius"])
    for i, fx in enumerate(CONTACT_ROWS):
        x_heel = fx * lf
        on_toes = x_heel > hinge * lf and not rigid
        body = toes if on_toes else foot
        for k, cy in enumerate(CONTACT_COLUMNS):
            g = body.add_geom()
            g.name = f"{side}_contact_{i}{k}"
            g.type = mujoco.mjtGeom.mjGEOM_SPHERE
            g.size = [r, 0.0, 0.0]
            x = x_heel - d.ankle_x - (toe_x if on_toes else 0.0)
            z = -ha + r - (tz if on_toes else 0.0)
            g.pos = [x, cy * (w / 2 - r), z]
            g.contype = FOOT_CONTACT_BIT
            g.conaffinity = 0
            g.condim = 3
            g.mass = 0.0
            g.group = 0
            g.friction = [float(data["contact"]["friction"]), 0.005, 0.0001]
            g.solmix = 1.0
            g.rgba = [0.9, 0.3, 0.1, 1.0]


def _add_upper(pelvis, d: BodyDims, mass: float) -> None:
    """The 13-DOF upper part on a massless, jointless carrier at the embedding point.

    The carrier ``upper_base`` is welded to the pelvis at its origin (the down-torso
    CoM), so a force/torque sensor on it measures the pelvis-upper part interaction
    exactly at the embedding point, whatever the lumbar joints do.
    """
    base = pelvis.add_body()
    base.name = "upper_base"
    base.mass = 0.0
    base.inertia = [0.0, 0.0, 0.0]
    base.explicitinertial = True
    _embedding_sensors_site(base)

    def seg_mass(n: str) -> float:
        return DE_LEVA_MALE[n].mass_pct / 100.0 * mass

    def com_up(n: str, length: float) -> float:
        # trunk pieces and head: CoM % from the cranial endpoint; origin caudal.
        return (1.0 - DE_LEVA_MALE[n].com_pct / 100.0) * length

    mid = base.add_body()
    mid.name = "middle_trunk"
    mid.pos = [0.0, 0.0, d.lower_trunk - d.lpt_com_above_hips]
    for jn in ("lumbar_pitch", "lumbar_roll", "lumbar_yaw"):
        _joint(mid, jn, _axis(jn))
    m = seg_mass("middle_trunk")
    _inertial(
        mid,
        "middle_trunk",
        m,
        (0, 0, com_up("middle_trunk", d.middle_trunk)),
        segment_inertia("middle_trunk", m, d.middle_trunk),
    )
    _visual(
        mid,
        mujoco.mjtGeom.mjGEOM_BOX,
        (d.trunk_depth / 2 * 0.95, d.chest_width * 0.45, d.middle_trunk / 2),
        pos=(0, 0, d.middle_trunk / 2),
        rgba="trunk",
    )

    up = mid.add_body()
    up.name = "upper_trunk"
    up.pos = [0.0, 0.0, d.middle_trunk]
    _joint(up, "thorax_pitch", _axis("thorax_pitch"))
    m = seg_mass("upper_trunk")
    _inertial(
        up,
        "upper_trunk",
        m,
        (0, 0, com_up("upper_trunk", d.upper_trunk)),
        segment_inertia("upper_trunk", m, d.upper_trunk),
    )
    _visual(
        up,
        mujoco.mjtGeom.mjGEOM_BOX,
        (d.trunk_depth / 2, d.chest_width / 2, d.upper_trunk / 2),
        pos=(0, 0, d.upper_trunk / 2),
        rgba="trunk",
    )

    head = up.add_body()
    head.name = "head"
    head.pos = [0.0, 0.0, d.upper_trunk]
    for jn in ("neck_pitch", "neck_roll", "neck_yaw"):
        _joint(head, jn, _axis(jn))
    m = seg_mass("head")
    _inertial(head, "head", m, (0, 0, com_up("head", d.head)), segment_inertia("head", m, d.head))
    hc = HEAD_HEIGHT_FRAC * d.height / 2
    _visual(
        head,
        mujoco.mjtGeom.mjGEOM_ELLIPSOID,
        (d.head_depth / 2, d.head_width / 2, hc),
        pos=(0, 0, head_centre_z(d)),
    )
    neck_top = head_centre_z(d) - 0.5 * hc
    _visual(
        head,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        (d.head_width * 0.3,),
        fromto=(0, 0, 0, 0, 0, neck_top),
    )

    for side in contract.SIDES:
        sgn = 1.0 if side == "left" else -1.0
        ua = up.add_body()
        ua.name = f"{side}_upper_arm"
        ua.pos = [0.0, sgn * d.shoulder_spacing / 2, shoulder_z(d)]
        for jn in (f"{side}_shoulder_pitch", f"{side}_shoulder_roll"):
            _joint(ua, jn, _axis(jn))
        m = seg_mass("upper_arm")
        c = DE_LEVA_MALE["upper_arm"].com_pct / 100.0 * d.upper_arm
        _inertial(ua, ua.name, m, (0, 0, -c), segment_inertia("upper_arm", m, d.upper_arm))
        _visual(
            ua,
            mujoco.mjtGeom.mjGEOM_CAPSULE,
            (d.r_upper_arm * 0.8,),
            fromto=(0, 0, 0, 0, 0, -d.upper_arm),
        )
        fa = ua.add_body()
        fa.name = f"{side}_forearm"
        fa.pos = [0.0, 0.0, -d.upper_arm]
        _joint(fa, f"{side}_elbow_pitch", _axis("elbow_pitch"))
        m = seg_mass("forearm")
        c = DE_LEVA_MALE["forearm"].com_pct / 100.0 * d.forearm
        _inertial(fa, fa.name, m, (0, 0, -c), segment_inertia("forearm", m, d.forearm))
        _visual(
            fa,
            mujoco.mjtGeom.mjGEOM_CAPSULE,
            (d.r_forearm * 0.8,),
            fromto=(0, 0, 0, 0, 0, -d.forearm),
        )
        # The hand is fixed to the forearm (paper Fig. 1: 3 DOFs per arm).
        hand = fa.add_body()
        hand.name = f"{side}_hand"
        hand.pos = [0.0, 0.0, -d.forearm]
        m = seg_mass("hand")
        c = DE_LEVA_MALE["hand"].com_pct / 100.0 * d.hand
        _inertial(hand, hand.name, m, (0, 0, -c), segment_inertia("hand", m, d.hand))
        _visual(hand, mujoco.mjtGeom.mjGEOM_SPHERE, (d.hand * 0.5,), pos=(0, 0, -c))


def _embedding_sensors_site(body) -> None:
    site = body.add_site()
    site.name = contract.FRAME_EMBEDDING
    site.pos = [0.0, 0.0, 0.0]
    site.group = 3


def _add_embedding_sensors(spec: mujoco.MjSpec) -> None:
    for name, stype in (
        (SENSOR_FORCE, mujoco.mjtSensor.mjSENS_FORCE),
        (SENSOR_TORQUE, mujoco.mjtSensor.mjSENS_TORQUE),
    ):
        s = spec.add_sensor()
        s.name = name
        s.type = stype
        s.objtype = mujoco.mjtObj.mjOBJ_SITE
        s.objname = contract.FRAME_EMBEDDING


def _add_landmarks(
    spec: mujoco.MjSpec, d: BodyDims, lower_only: bool, skip_missing: bool = False
) -> None:
    for name, body, pos in landmark_sites(d, lower_only):
        b = spec.body(body)
        if b is None:
            if skip_missing:  # upper_body: no legs
                continue
            raise RuntimeError(f"landmark {name}: no body {body!r} in the model")
        s = b.add_site()
        s.name = name
        s.pos = list(pos)
        s.size = [0.006 * d.height, 0.0, 0.0]
        s.group = 4 if name.startswith("lm_") else 5
        s.rgba = [0.1, 0.8, 0.1, 1.0] if name.startswith("lm_") else [0.9, 0.9, 0.1, 1.0]


def _add_actuators(
    spec: mujoco.MjSpec, joints: tuple[str, ...], mass: float, height: float, data: dict
) -> None:
    """Position servos (PD) on joints of a body of mass [kg] and height [m]; the file's
    joint_control gains hold for the reference body (params.REFERENCE_MASS_KG,
    REFERENCE_HEIGHT_M) and are scaled by (m h) / (m0 h0) from it, as gravity torques scale.
    A prosthesis's passive ankle keeps its actuator, in the disabled PASSIVE_ACTUATOR_GROUP."""
    jc, lim = data["joint_control"], data["actuators"]
    pros = prosthesis_of(data)
    passive = f"{pros['side']}_ankle_pitch" if pros is not None else None
    # From the reference body, not from the file's body section: robian walk --mass/--height
    # write the walked body there, and a scale from it was 1 at every body (a 75 kg, 1.78 m
    # adult stood on the 25 kg body's 1000 N m/rad, below its toppling stiffness m g h of
    # about 700 N m/rad; built with mass= and height= the same body got 4855 N m/rad).
    scale = servo_scale(mass, height)
    for jn in joints:
        group = GAIN_GROUP[jn]
        key = jn.split("_", 1)[1] if jn.split("_", 1)[0] in contract.SIDES else jn
        a = spec.add_actuator()
        a.name = jn
        a.target = jn
        a.trntype = mujoco.mjtTrn.mjTRN_JOINT
        a.set_to_position(kp=jc[f"{group}_kp"] * scale, kv=jc[f"{group}_kv"] * scale)
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        tmax = float(lim[key]) * mass
        a.forcerange = [-tmax, tmax]
        a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        if jn == passive:  # kept (the command addresses it) but disabled: no PD acts
            a.group = PASSIVE_ACTUATOR_GROUP
            spec.option.disableactuator |= 1 << PASSIVE_ACTUATOR_GROUP
    if pros is not None and pros["kind"] == "powered" and passive in joints:  # legs built
        _add_motor(spec, pros)


def _add_motor(spec: mujoco.MjSpec, pros: dict) -> None:
    """The powered ankle's motor: a torque source on the prosthetic ankle pitch joint, ctrl
    the commanded torque [N m], its output within +-torque_limit, with the drive's viscous damping
    -drive_damping q' [N m s/rad] in the actuator's bias: MuJoCo integrates it implicitly at the
    physics step, as a drive's inner damping loop runs at its own rate. The commanded
    torque is held over a control tick: a damping of the intact servo's 20 N m s/rad
    computed at 500 Hz on a 0.3 kg foot (damping x period / inertia about 26, above 2)
    would diverge in swing (robian_control.prosthesis_law)."""
    lim = float(pros["torque_limit"])
    a = spec.add_actuator()
    a.name = motor_name(pros["side"])
    a.target = f"{pros['side']}_ankle_pitch"
    a.trntype = mujoco.mjtTrn.mjTRN_JOINT
    a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    a.gainprm[0] = 1.0
    a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
    a.biasprm[2] = -drive_damping(pros)
    # the limit is the motor's output torque, the command's less the drive's damping, as a
    # servo's forcerange bounds kp (q* - q) + kv (q*' - q'): a command bounded at the limit
    # itself would leave a swinging foot at 2.5 rad/s no torque at all (50 - 20 x 2.5 N m;
    # the first ideal walk measured that, 12 deg behind its target)
    a.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    a.forcerange = [-lim, lim]
    a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE


def spring_bound(inertia: float, damping: float, dt: float) -> float:
    """The stiffest joint spring [N m/rad] that MuJoCo integrates without diverging on a
    joint of effective inertia [kg m^2] with damping [N m s/rad] at the timestep dt [s].

    MuJoCo's joint springs are explicit and their damping implicit (implicitfast): one step
    is v' = (v - dt k q / I) / (1 + dt c / I), q' = q + dt v', whose two eigenvalues stay
    within the unit circle while k dt^2 / I < 4 + 2 c dt / I. Without damping that is
    k < 4 I / dt^2 (a light foot's 1e4 N m/rad passive ankle diverged, docs/prosthesis.md)."""
    return (4.0 * inertia + 2.0 * damping * dt) / dt**2


def check_prosthesis_springs(spec: mujoco.MjSpec, data: dict) -> None:
    """ParameterError when a passive or ESR prosthesis's joint spring (the ankle pitch's;
    an ESR foot's forefoot hinge, SIDE_toe_pitch, too) is stiffer than spring_bound on the
    built model: its effective inertia 1 / dof_invweight0 (the joint's, the rest of the
    body free: the swinging foot, the lightest case) at the spec's timestep. The message
    names the value, the inertia and the allowed range. Compiles the spec once."""
    pros = prosthesis_of(data)
    if pros is None or pros["kind"] not in ("passive", "esr"):
        return
    springs = [("ankle_pitch", "stiffness", "damping")]
    if pros["kind"] == "esr":
        springs.append(("toe_pitch", "toe_stiffness", "toe_damping"))
    m = _compile(spec)
    dt = float(m.opt.timestep)
    for joint, k_key, c_key in springs:
        dof = m.jnt_dofadr[m.joint(f"{pros['side']}_{joint}").id]
        inertia = 1.0 / float(m.dof_invweight0[dof])
        k, c = float(pros[k_key]), float(pros[c_key])
        bound = spring_bound(inertia, c, dt)
        if k > bound:
            raise ParameterError(
                f"prosthesis.{k_key} = {k:g} N m/rad would diverge: MuJoCo's joint spring is "
                f"explicit, k dt^2 / I = {k * dt**2 / inertia:.3g} must stay below "
                f"4 + 2 c dt / I = {4.0 + 2.0 * c * dt / inertia:.3g} (I = {inertia:.3g} kg m^2, "
                f"c = prosthesis.{c_key} = {c:g} N m s/rad, dt = {dt:g} s); allowed: "
                f"{k_key} <= {bound:.4g} N m/rad (or more damping)"
            )


def _shift_esr_landmarks(spec: mujoco.MjSpec, d: BodyDims, data: dict) -> None:
    """An ESR foot's forefoot body hinges behind the metatarsal heads: its landmark sites
    (placed from the toe joint, landmarks.py) moved back where they are on the foot."""
    pros = prosthesis_of(data)
    if pros is None or pros["kind"] != "esr":
        return
    shift = d.mtp_x - (float(pros["hinge"]) * d.foot_length - d.ankle_x)
    for site in spec.sites:
        if site.parent.name == f"{pros['side']}_toes":
            site.pos = [site.pos[0] + shift, site.pos[1], site.pos[2]]


def _options(spec: mujoco.MjSpec, data: dict) -> None:
    spec.compiler.degree = False
    spec.option.timestep = contract.PHYSICS_DT
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = float(data["contact"]["impratio"])
    spec.option.gravity = [0.0, 0.0, -GRAVITY_MPS2]


def _add_floor(spec: mujoco.MjSpec, data: dict) -> None:
    g = spec.worldbody.add_geom()
    g.name = "floor"
    g.type = mujoco.mjtGeom.mjGEOM_PLANE
    g.size = [10.0, 10.0, 0.05]
    g.contype = 0
    g.conaffinity = FOOT_CONTACT_BIT | BODY_CONTACT_BIT
    # solmix 0: the contact takes the foot sphere's solref/solimp (contact_solref).
    g.solmix = 0.0
    g.friction = [float(data["contact"]["friction"]), 0.005, 0.0001]
    g.rgba = [0.8, 0.8, 0.8, 1.0]


def body_floor_contact(spec: mujoco.MjSpec, data: dict) -> list[str]:
    """Give every solid of the model but the feet's boxes contact with the floor only.

    The solids are the visual geoms (Hanavan shapes, the RPPP's plate, column and moving
    masses: in robian16 the masses are the top of the robot and reach the floor first in
    a fall) and each foot's dorsum box; they keep no mass. The foot and toe boxes stay
    contact-free: the soles touch the floor through their contact spheres alone (their
    distributed spring-damper model), the heel box's edges would dip below the spheres'
    plane at every heel strike. Friction: the floor's coefficient (MuJoCo takes the larger
    of the two geoms'). Returns the bodies given floor contact. Called after the RPPP is
    attached.
    """
    feet = {f"{s}_{part}" for s in contract.SIDES for part in ("foot", "toes")}
    friction = [float(data["contact"]["friction"]), 0.005, 0.0001]
    bodies = []
    for g in spec.geoms:
        body = g.parent.name
        dorsum = g.name.endswith("_foot_dorsum")
        if body in ("world", "") or (body in feet and not dorsum) or "_contact_" in g.name:
            continue
        g.contype = BODY_CONTACT_BIT
        g.conaffinity = 0
        g.condim = 3
        g.friction = friction
        g.solref = list(BODY_FLOOR_SOLREF)
        g.solimp = list(BODY_FLOOR_SOLIMP)
        if body not in bodies:
            bodies.append(body)
    return bodies


def _map_contacts(
    spec: mujoco.MjSpec, data: dict, body_mass: float, robot_foot: bool = False
) -> None:
    """Set every foot sphere's solref/solimp from its body's inverse weight (one compile),
    the file's stiffness and damping scaled to the body of body_mass [kg]
    (contact.body_scale: the contact's time constant, sinkage and damping ratio those of the
    shipped body); robot_foot: robian16's sole plate, damped by robot_foot.contact_damping
    if given."""
    names = contact_geom_names(spec)
    if not names:
        return
    m = _compile(spec)
    c = data["contact"]
    scale = contact_mod.body_scale(body_mass)
    damping = float(c["damping"])
    if robot_foot and "robot_foot" in data:
        damping = float(data["robot_foot"]["contact_damping"])
    # an ESR foot's light sprung forefoot keeps the feet's contact.damping on robian16 too:
    # the plate's 1500 N s/m (a mass-normalised damping rate x timestep of 3.3 on its 0.1
    # kg) made the loaded forefoot chatter, 2.2 rad/s RMS at its hinge under 100 N, as
    # robot_foot's comment found for human25's sprung toe
    pros = prosthesis_of(data)
    esr_forefoot = f"{pros['side']}_toes" if pros is not None and pros["kind"] == "esr" else None
    invweight = {n: float(m.body_invweight0[m.geom_bodyid[m.geom(n).id], 0]) for n in names}
    # the lightest body's points first: its contact is the fastest, so a stiffness too high
    # is refused there, with the bound of the whole model in the message (a foot point's,
    # checked first, allowed 7 times the stiffness that human25's toe points can take)
    for n in sorted(names, key=lambda n: -invweight[n]):
        body = int(m.geom_bodyid[m.geom(n).id])
        w = invweight[n]
        b = float(c["damping"]) if m.body(body).name == esr_forefoot else damping
        solref, solimp = contact_mod.contact_solref(
            float(c["stiffness"]), b, w, float(c["impedance"]), m.opt.timestep, scale
        )
        g = spec.geom(n)
        g.solref = solref
        g.solimp = solimp


def contact_geom_names(spec: mujoco.MjSpec) -> list[str]:
    """Names of the foot contact spheres of a spec ("<side>_contact_<row><column>")."""
    return [g.name for g in spec.geoms if "_contact_" in g.name]


def _compile(spec: mujoco.MjSpec) -> mujoco.MjModel:
    with warnings.catch_warnings():
        # add_rppp attaches with an empty prefix; names stay unique (robian_sim.rppp_model).
        warnings.simplefilter("ignore", UserWarning)
        return spec.compile()


def standing_z0(d: BodyDims) -> float:
    """Pelvis origin height [m] with straight legs and the soles on the ground."""
    return d.ankle_height + d.shank + d.thigh + d.lpt_com_above_hips


def check_body(mass: float, height: float) -> None:
    """ParameterError when mass [kg] and height [m] give a body-mass index outside
    BMI_RANGE [kg/m^2] (each value's own range is params.SCHEMA's body section)."""
    bmi = mass / height**2
    if not BMI_RANGE[0] <= bmi <= BMI_RANGE[1]:
        raise ParameterError(
            f"body.mass = {mass} kg and body.height = {height} m give a body-mass index of "
            f"{bmi:.1f} kg/m^2, outside the human-plausible range {list(BMI_RANGE)}"
        )


def _human_ranges(spec: mujoco.MjSpec) -> None:
    """Set human25's HUMAN25_JOINT_RANGES_DEG on both legs (right roll/yaw mirrored)."""
    for side in contract.SIDES:
        for key, (lo, hi) in HUMAN25_JOINT_RANGES_DEG.items():
            if side == "right" and key.endswith(_MIRRORED):
                lo, hi = -hi, -lo
            spec.joint(f"{side}_{key}").range = [lo * _D, hi * _D]


def build_spec(
    kind: str,
    mass: float | None = None,
    height: float | None = None,
    params: dict[str, Any] | None = None,
) -> mujoco.MjSpec:
    """The MjSpec of a model, ready to compile.

    kind: "human25" | "robian16" | "upper_body" | "rppp"; mass [kg], height [m]:
    None for the parameter file's body section (25 kg, 1.10 m), e.g. 75 and 1.78 for
    the paper's adult; params: a loaded parameter file (None: the default one).
    Raises ParameterError for out-of-range values, ValueError for an unknown kind.
    """
    if kind not in KINDS:
        raise ValueError(f"model must be one of {KINDS}, got {kind!r}")
    m, h, data = _defaults(mass, height, params)
    check_body(m, h)
    d = body_dims(h)
    if kind == "rppp":
        spec = rppp_embedded_spec(rppp_params(data, body_mass=m), rppp_actuators(data))
        _options(spec, data)
        spec.modelname = "rppp"
        return spec
    spec = mujoco.MjSpec()
    spec.modelname = kind
    _options(spec, data)
    z0 = standing_z0(d)
    floating = kind != "upper_body"
    pelvis = _add_pelvis(spec.worldbody, d, m, z0, floating)
    if kind in ("human25", "robian16"):
        _add_floor(spec, data)
        for side in contract.SIDES:
            _add_leg(pelvis, side, d, m, data, robot_foot=kind == "robian16")
    if kind in ("human25", "upper_body"):
        _add_upper(pelvis, d, m)
        _add_embedding_sensors(spec)
        joints = contract.UPPER_JOINTS if kind == "upper_body" else contract.HUMAN25_ACTUATED
        _add_actuators(spec, joints, m, h, data)
    else:  # robian16: the RPPP on the pelvis, its origin the embedding point
        # Leg servos first, so that the actuators are in contract.ROBIAN16_ACTUATED order.
        _add_actuators(spec, contract.LEG_JOINTS, m, h, data)
        add_rppp(pelvis, rppp_params(data, body_mass=m), actuators=rppp_actuators(data))
    _add_landmarks(spec, d, lower_only=kind == "robian16", skip_missing=kind == "upper_body")
    if kind in ("human25", "robian16"):
        _shift_esr_landmarks(spec, d, data)
    if kind == "human25":
        _human_ranges(spec)
    if kind in ("human25", "robian16"):
        body_floor_contact(spec, data)
    _map_contacts(spec, data, m, robot_foot=kind == "robian16")
    if kind in ("human25", "robian16"):
        check_prosthesis_springs(spec, data)
    return spec


def build_model(
    kind: str,
    mass: float | None = None,
    height: float | None = None,
    params: dict[str, Any] | None = None,
) -> mujoco.MjModel:
    """build_spec(...) compiled to an MjModel (same arguments)."""
    return _compile(build_spec(kind, mass, height, params))


def export_xml(
    kind: str,
    path: str,
    mass: float | None = None,
    height: float | None = None,
    params: dict[str, Any] | None = None,
) -> str:
    """Write the model's MJCF to path (loadable by mujoco.MjModel.from_xml_path); returns it."""
    spec = build_spec(kind, mass, height, params)
    _compile(spec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # add_rppp's empty attach prefix
        # MuJoCo's writer keeps 6 significant digits (a relative rounding <= 5e-6).
        xml = spec.to_xml()
    with open(path, "w") as f:
        f.write(xml)
    return xml


def standing_com_height(
    kind: str,
    mass: float | None = None,
    height: float | None = None,
    params: dict[str, Any] | None = None,
) -> float:
    """Whole-body CoM height [m] of a model standing straight (all joints 0) on the ground."""
    model = build_model(kind, mass, height, params)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return float(data.subtree_com[0][2])


def leg_geometry(
    mass: float | None = None, height: float | None = None, params: dict[str, Any] | None = None
) -> dict[str, float]:
    """Leg and foot dimensions [m] of robian16 (the same legs as human25), REP-103 axes.

    mass [kg], height [m]: None for the parameter file's body section; params: a
    loaded parameter file (None: the default one). Keys: thigh (hip to knee axis),
    shank (knee to ankle axis), ankle_height (ankle axes above the sole), hip_spacing
    (between hip joint centres), hip_offset_z (hip centres below the pelvis origin,
    positive down), hip_offset_x (0: hips under the pelvis origin), foot_length,
    foot_width (sole rectangle), foot_center_x (sole centre ahead of the ankle axis),
    heel_x (heel behind the ankle, negative), toe_joint_x (toe joint ahead of the
    ankle), standing_pelvis_height (pelvis origin = base_link = down-torso CoM =
    embedding point above the ground, straight legs), hip_height (hip centres above
    the ground), com_height (whole-body CoM of robian16 standing straight; needs a
    model build), mass, height. With the parameter file's robot_foot section the foot
    width is robian16's robot sole's, and a rigid sole has no toe_joint_x.
    """
    m, h, data = _defaults(mass, height, params)
    d = body_dims(h)
    hip_height = d.ankle_height + d.shank + d.thigh
    out = {
        "thigh": d.thigh,
        "shank": d.shank,
        "ankle_height": d.ankle_height,
        "hip_spacing": d.hip_spacing,
        "hip_offset_z": d.lpt_com_above_hips,
        "hip_offset_x": 0.0,
        "foot_length": d.foot_length,
        "foot_width": d.foot_width,
        "foot_center_x": 0.5 * d.foot_length - d.ankle_x,
        "heel_x": -d.ankle_x,
        "toe_joint_x": d.mtp_x,
        "standing_pelvis_height": hip_height + d.lpt_com_above_hips,
        "hip_height": hip_height,
        "mass": m,
        "height": h,
    }
    rf = data.get("robot_foot")
    if rf is not None:  # robian16's robot sole (parameter file robot_foot; builder._add_leg)
        out["foot_width"] = float(rf["width_ratio"]) * d.foot_length
        if rf["rigid"]:
            del out["toe_joint_x"]  # no loaded toe hinge: the heel-off pivot is the toe tip
    out["com_height"] = standing_com_height("robian16", mass=m, height=h, params=data)
    return out
