"""Closed-form inverse kinematics of a 6-DOF leg (hip yaw-roll-pitch, knee pitch,
ankle pitch-roll), after Kajita et al., "Introduction to Humanoid Robotics"
(Springer 2014), section 2.5.2 (analytical IK, the ``IK_leg`` listing), and the
matching forward kinematics.

Axes and signs follow REP-103 and the contract (robian_msgs_py.contract): a
positive pitch is a rotation about +y, so hip flexion is a negative hip pitch,
knee flexion a positive knee pitch and ankle plantarflexion a positive ankle
pitch. All functions are vectorised over a leading sample axis.
"""

from __future__ import annotations

import numpy as np

from robian_control.pattern.geometry import LegGeometry


def rot_x(a: np.ndarray) -> np.ndarray:
    """Rotation matrices about x for angles a [rad], shape a.shape + (3, 3)."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2
    )


def rot_y(a: np.ndarray) -> np.ndarray:
    """Rotation matrices about y for angles a [rad], shape a.shape + (3, 3)."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2
    )


def rot_z(a: np.ndarray) -> np.ndarray:
    """Rotation matrices about z for angles a [rad], shape a.shape + (3, 3)."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2
    )


def hip_offset(geom: LegGeometry, side: str) -> np.ndarray:
    """Hip joint centre in the pelvis frame [m] for side "left" (+y) or "right"."""
    sign = 1.0 if side == "left" else -1.0
    return np.array([geom.hip_offset_x, sign * geom.hip_spacing / 2.0, -geom.hip_offset_z])


def leg_ik(
    geom: LegGeometry,
    side: str,
    pelvis_pos: np.ndarray,
    pelvis_rot: np.ndarray,
    ankle_pos: np.ndarray,
    foot_rot: np.ndarray,
) -> np.ndarray:
    """Joint angles [rad] (hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll).

    pelvis_pos, ankle_pos: (N, 3) world positions [m] of the pelvis origin and of
    the ankle axes' intersection; pelvis_rot, foot_rot: (N, 3, 3) world rotations.
    Returns (N, 6). A target beyond the leg's reach gives a straight knee (the
    caller checks reach; see check_reach).
    """
    a, b = geom.thigh, geom.shank
    hip = pelvis_pos + np.einsum("nij,j->ni", pelvis_rot, hip_offset(geom, side))
    # r: hip centre seen from the ankle, in the foot frame (Kajita's "crotch from ankle").
    r = np.einsum("nji,nj->ni", foot_rot, hip - ankle_pos)
    c = np.linalg.norm(r, axis=1)
    c5 = np.clip((c * c - a * a - b * b) / (2.0 * a * b), -1.0, 1.0)
    q_knee = np.arccos(c5)
    q6a = np.arcsin(np.clip((a / c) * np.sin(np.pi - q_knee), -1.0, 1.0))
    q_aroll = np.arctan2(r[:, 1], r[:, 2])
    q_aroll = np.where(q_aroll > np.pi / 2, q_aroll - np.pi, q_aroll)
    q_aroll = np.where(q_aroll < -np.pi / 2, q_aroll + np.pi, q_aroll)
    q_apitch = -np.arctan2(r[:, 0], np.sign(r[:, 2]) * np.hypot(r[:, 1], r[:, 2])) - q6a
    # Hip rotation Rz(yaw) Rx(roll) Ry(pitch) = Rb^T Rf Rx(-q7) Ry(-q6-q5).
    rh = np.einsum(
        "nji,njk,nkl,nlm->nim",
        pelvis_rot,
        foot_rot,
        rot_x(-q_aroll),
        rot_y(-q_apitch - q_knee),
    )
    q_yaw = np.arctan2(-rh[:, 0, 1], rh[:, 1, 1])
    cz, sz = np.cos(q_yaw), np.sin(q_yaw)
    q_hroll = np.arctan2(rh[:, 2, 1], -rh[:, 0, 1] * sz + rh[:, 1, 1] * cz)
    q_hpitch = np.arctan2(-rh[:, 2, 0], rh[:, 2, 2])
    return np.stack([q_yaw, q_hroll, q_hpitch, q_knee, q_apitch, q_aroll], axis=1)


def leg_fk(
    geom: LegGeometry,
    side: str,
    pelvis_pos: np.ndarray,
    pelvis_rot: np.ndarray,
    q: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Ankle position (N, 3) [m] and foot rotation (N, 3, 3) from joint angles q (N, 6) [rad]."""
    hip = pelvis_pos + np.einsum("nij,j->ni", pelvis_rot, hip_offset(geom, side))
    r1 = pelvis_rot @ rot_z(q[:, 0]) @ rot_x(q[:, 1]) @ rot_y(q[:, 2])
    knee = hip + r1[:, :, 2] * -geom.thigh
    r2 = r1 @ rot_y(q[:, 3])
    ankle = knee + r2[:, :, 2] * -geom.shank
    rf = r2 @ rot_y(q[:, 4]) @ rot_x(q[:, 5])
    return ankle, rf


def rotation_angle(r_a: np.ndarray, r_b: np.ndarray) -> np.ndarray:
    """Angle [rad] of the relative rotation between two (N, 3, 3) rotation stacks."""
    rel = np.einsum("nji,njk->nik", r_a, r_b)
    tr = np.clip((np.trace(rel, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return np.arccos(tr)
