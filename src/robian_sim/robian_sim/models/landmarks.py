"""Anatomical landmark and joint-centre sites for inverse kinematics.

Every site is placed from the segment dimensions (robian_sim.models.geometry)
in the frame of the body it moves with, by the table LANDMARKS below. Frames:
pelvis origin at the down-torso CoM (hip centres hip_offset_z below); each limb
body's origin at its proximal joint centre, segment along -z (legs, arms) or +z
(trunk, head); foot origin at the ankle, sole at z = -ankle_height, heel at
x = -ankle_x. ``sgn`` is +1 on the left, -1 on the right (REP-103, y left), so
"lateral" is sgn * y. Names: ``lm_<landmark>`` (with ``left_``/``right_`` where
bilateral) and ``jc_<joint group>`` for joint centres.

Sources and assumptions: ASIS from the hip centres by Bell et al. (1990) inverted
(hip centre 22 % posterior, 30 % distal and 14 % medial of the ASIS, in units of
the inter-ASIS distance W); PSIS and sacrum on the back surface of the trunk box,
0.35 W above the hip centres and 0.18 W lateral (assumption); knee, ankle, elbow
and wrist markers at the joint level, half the epicondyle/malleolus/styloid widths
of geometry.py to each side; thigh and shank markers at mid-segment on the lateral
surface of the visual capsule; foot markers at the metatarsal heads (MT1 medial,
MT5 lateral 8 % of the foot length behind, MT2 dorsal) and the posterior heel;
trunk markers on the front/back surfaces of the trunk boxes at the levels of their
de Leva endpoints (C7 = cervicale, T10 = xiphion level, jugular notch =
suprasternale, sternum = xiphion); head markers on its ellipsoid.
"""

from __future__ import annotations

from collections.abc import Callable

from robian_sim.models.geometry import (
    ANKLE_WIDTH,
    BELL_DISTAL,
    BELL_POSTERIOR,
    ELBOW_WIDTH,
    KNEE_WIDTH,
    SUPRASTERNALE_FRAC,
    WRIST_WIDTH,
    BodyDims,
)

#: Height of the head ellipsoid (vertex to chin, Winter 2009 Fig. 4.1: 0.130 H) and of
#: the toe joint above the sole (fraction of the ankle height, assumption).
HEAD_HEIGHT_FRAC = 0.130
TOE_JOINT_HEIGHT = 0.3

Pos = Callable[[BodyDims, float], tuple[float, float, float]]


def _hz(d: BodyDims) -> float:
    return -d.lpt_com_above_hips


def _asis(d: BodyDims, sgn: float) -> tuple[float, float, float]:
    w = d.asis_width
    # Hip centre = ASIS - 0.22 W x - 0.30 W z, 0.36 W lateral of the midline.
    return (BELL_POSTERIOR * w, sgn * w / 2, _hz(d) + BELL_DISTAL * w)


def head_centre_z(d: BodyDims) -> float:
    """Height of the head ellipsoid's centre above the neck joint [m]."""
    return d.head - HEAD_HEIGHT_FRAC * d.height / 2


def toe_joint_z(d: BodyDims) -> float:
    """Toe joint height in the foot frame [m] (negative: below the ankle)."""
    return -d.ankle_height * (1.0 - TOE_JOINT_HEIGHT)


#: (name, body, bilateral, lower_body, position in the body frame). Body names with
#: "{side}" are expanded for both sides; lower_body sites exist in robian16 too.
LANDMARKS: tuple[tuple[str, str, bool, bool, Pos], ...] = (
    # pelvis
    ("lm_{side}_asis", "pelvis", True, True, _asis),
    (
        "lm_{side}_psis",
        "pelvis",
        True,
        True,
        lambda d, s: (-d.trunk_depth / 2, s * 0.18 * d.asis_width, _hz(d) + 0.35 * d.asis_width),
    ),
    (
        "lm_sacrum",
        "pelvis",
        False,
        True,
        lambda d, s: (-d.trunk_depth / 2, 0.0, _hz(d) + 0.35 * d.asis_width),
    ),
    ("jc_{side}_hip", "pelvis", True, True, lambda d, s: (0.0, s * d.hip_spacing / 2, _hz(d))),
    # thigh
    (
        "lm_{side}_thigh",
        "{side}_thigh",
        True,
        True,
        lambda d, s: (0.0, s * d.r_thigh, -d.thigh / 2),
    ),
    (
        "lm_{side}_knee_lat",
        "{side}_thigh",
        True,
        True,
        lambda d, s: (0.0, s * KNEE_WIDTH / 2 * d.height, -d.thigh),
    ),
    (
        "lm_{side}_knee_med",
        "{side}_thigh",
        True,
        True,
        lambda d, s: (0.0, -s * KNEE_WIDTH / 2 * d.height, -d.thigh),
    ),
    # shank
    ("jc_{side}_knee", "{side}_shank", True, True, lambda d, s: (0.0, 0.0, 0.0)),
    (
        "lm_{side}_shank",
        "{side}_shank",
        True,
        True,
        lambda d, s: (0.0, s * d.r_shank, -d.shank / 2),
    ),
    (
        "lm_{side}_ankle_lat",
        "{side}_shank",
        True,
        True,
        lambda d, s: (0.0, s * ANKLE_WIDTH / 2 * d.height, -d.shank),
    ),
    (
        "lm_{side}_ankle_med",
        "{side}_shank",
        True,
        True,
        lambda d, s: (0.0, -s * ANKLE_WIDTH / 2 * d.height, -d.shank),
    ),
    # foot (origin at the ankle)
    ("jc_{side}_ankle", "{side}_foot", True, True, lambda d, s: (0.0, 0.0, 0.0)),
    (
        "lm_{side}_heel",
        "{side}_foot",
        True,
        True,
        lambda d, s: (-d.ankle_x, 0.0, -0.6 * d.ankle_height),
    ),
    (
        "lm_{side}_mt1",
        "{side}_foot",
        True,
        True,
        lambda d, s: (d.mtp_x, -s * d.foot_width / 2, -0.7 * d.ankle_height),
    ),
    (
        "lm_{side}_mt2",
        "{side}_foot",
        True,
        True,
        lambda d, s: (
            d.mtp_x - 0.03 * d.foot_length,
            -s * 0.15 * d.foot_width,
            -0.45 * d.ankle_height,
        ),
    ),
    (
        "lm_{side}_mt5",
        "{side}_foot",
        True,
        True,
        lambda d, s: (d.mtp_x - 0.08 * d.foot_length, s * d.foot_width / 2, -0.7 * d.ankle_height),
    ),
    # toes (origin at the toe joint)
    ("jc_{side}_toe", "{side}_toes", True, True, lambda d, s: (0.0, 0.0, 0.0)),
    (
        "lm_{side}_toe",
        "{side}_toes",
        True,
        True,
        lambda d, s: (0.9 * (d.foot_length - d.ankle_x - d.mtp_x), -s * 0.1 * d.foot_width, 0.0),
    ),
    # trunk
    ("jc_lumbar", "middle_trunk", False, False, lambda d, s: (0.0, 0.0, 0.0)),
    (
        "lm_t10",
        "middle_trunk",
        False,
        False,
        lambda d, s: (-d.trunk_depth / 2, 0.0, d.middle_trunk),
    ),
    ("jc_thorax", "upper_trunk", False, False, lambda d, s: (0.0, 0.0, 0.0)),
    ("lm_sternum", "upper_trunk", False, False, lambda d, s: (d.trunk_depth / 2, 0.0, 0.0)),
    (
        "lm_clavicle",
        "upper_trunk",
        False,
        False,
        lambda d, s: (0.4 * d.trunk_depth, 0.0, shoulder_z(d)),
    ),
    ("lm_c7", "upper_trunk", False, False, lambda d, s: (-d.trunk_depth / 2, 0.0, d.upper_trunk)),
    (
        "lm_{side}_acromion",
        "upper_trunk",
        True,
        False,
        lambda d, s: (0.0, s * d.shoulder_width / 2, shoulder_z(d) + d.r_upper_arm),
    ),
    # arms
    ("jc_{side}_shoulder", "{side}_upper_arm", True, False, lambda d, s: (0.0, 0.0, 0.0)),
    (
        "lm_{side}_elbow_lat",
        "{side}_upper_arm",
        True,
        False,
        lambda d, s: (0.0, s * ELBOW_WIDTH / 2 * d.height, -d.upper_arm),
    ),
    (
        "lm_{side}_elbow_med",
        "{side}_upper_arm",
        True,
        False,
        lambda d, s: (0.0, -s * ELBOW_WIDTH / 2 * d.height, -d.upper_arm),
    ),
    ("jc_{side}_elbow", "{side}_forearm", True, False, lambda d, s: (0.0, 0.0, 0.0)),
    # Arms hang with the palms facing the thighs: the radius is anterior.
    (
        "lm_{side}_wrist_rad",
        "{side}_forearm",
        True,
        False,
        lambda d, s: (WRIST_WIDTH / 2 * d.height, 0.0, -d.forearm),
    ),
    (
        "lm_{side}_wrist_uln",
        "{side}_forearm",
        True,
        False,
        lambda d, s: (-WRIST_WIDTH / 2 * d.height, 0.0, -d.forearm),
    ),
    ("jc_{side}_wrist", "{side}_hand", True, False, lambda d, s: (0.0, 0.0, 0.0)),
    # head (origin at the neck joint, cervicale level)
    ("jc_neck", "head", False, False, lambda d, s: (0.0, 0.0, 0.0)),
    ("lm_head_top", "head", False, False, lambda d, s: (0.0, 0.0, d.head)),
    (
        "lm_head_front",
        "head",
        False,
        False,
        lambda d, s: (
            d.head_depth / 2 * 0.95,
            0.0,
            head_centre_z(d) + 0.3 * HEAD_HEIGHT_FRAC * d.height / 2,
        ),
    ),
    (
        "lm_head_back",
        "head",
        False,
        False,
        lambda d, s: (
            -d.head_depth / 2 * 0.95,
            0.0,
            head_centre_z(d) + 0.3 * HEAD_HEIGHT_FRAC * d.height / 2,
        ),
    ),
)


def shoulder_z(d: BodyDims) -> float:
    """Shoulder joint centres above the thorax joint (xiphion) [m]: suprasternale level."""
    return d.upper_trunk * (1.0 - SUPRASTERNALE_FRAC)


def landmark_sites(
    d: BodyDims, lower_only: bool
) -> list[tuple[str, str, tuple[float, float, float]]]:
    """(site name, body name, position [m] in the body frame) of every landmark site.

    d: the model's dimensions; lower_only: only pelvis and leg sites (robian16).
    """
    out = []
    for name, body, bilateral, lower, pos in LANDMARKS:
        if lower_only and not lower:
            continue
        sides = (("left", 1.0), ("right", -1.0)) if bilateral else (("", 1.0),)
        for side, sgn in sides:
            out.append((name.format(side=side), body.format(side=side), pos(d, sgn)))
    return out
