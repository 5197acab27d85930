"""The ZMP controller's core: from what hardware has to the RPPP command (no ROS).

Inputs are only what a robot reports (joint positions, the pelvis IMU's
orientation, the two foot wrenches) plus the robot's kinematic model and the
walking pattern; never the simulator's ground truth. The floating base is
anchored by leg odometry on the *planned* footholds: the loaded feet are taken
to be where the pattern put them, which is what makes the measured ZMP
comparable with the pattern's reference ZMP.

Per tick: ZMP from the contact wrenches (robian_control.zmp.zmp_from_feet),
first-order low-pass, the moving-mass law of DESIGN 7.1 on the error to the
reference ZMP, and the RPPP command = the GSE laws plus the correction,
rotated by q1 into the slider axes and limited by the strokes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from robian_control.zmp import (
    FootWrench,
    LowPass,
    MassLawGains,
    MovingMassCorrection,
    slider_offsets,
    zmp_from_feet,
)
from robian_msgs_py import contract


@dataclass
class BalanceOutput:
    """What the controller publishes for one tick."""

    zmp: np.ndarray | None  # raw ZMP estimate in the world [m]
    zmp_filtered: np.ndarray | None
    zmp_ref: np.ndarray  # the pattern's reference [m]
    mass_accel: np.ndarray  # world-frame correction accelerations (x, y, 0) [m/s^2]
    rppp_names: tuple[str, ...]
    rppp_q: np.ndarray
    rppp_qd: np.ndarray
    rppp_qdd: np.ndarray
    clamped: bool


class FootKinematics:
    """Sole poses relative to the pelvis from joint positions and the IMU orientation.

    model: robian16 MjModel (same builder as the robot); the pelvis is placed
    at the origin with the IMU's orientation, so the returned positions are
    world-aligned offsets from the pelvis.
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.data = mujoco.MjData(model)
        pelvis = model.body("pelvis").id
        self._free = model.jnt_qposadr[model.body_jntadr[pelvis]]
        self._sites = {s: model.site(f"{s}_foot_sole").id for s in contract.SIDES}
        self._qadr_cache: dict[tuple[str, ...], np.ndarray] = {}
        # the sole site seen from the ankle joint, in the sole frame (legs straight)
        mujoco.mj_kinematics(model, self.data)
        self.sole_from_ankle = {}
        for s, i in self._sites.items():
            anchor = self.data.xanchor[model.joint(f"{s}_ankle_pitch").id]
            rot = self.data.site_xmat[i].reshape(3, 3)
            self.sole_from_ankle[s] = rot.T @ (self.data.site_xpos[i] - anchor)

    def sole_poses(
        self, names: Sequence[str], q: np.ndarray, quat_wxyz: np.ndarray
    ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """{side: (position relative to the pelvis [m], rotation 3 x 3)} in world axes."""
        key = tuple(names)
        qadr = self._qadr_cache.get(key)
        if qadr is None:
            qadr = np.array([self.model.jnt_qposadr[self.model.joint(n).id] for n in key])
            self._qadr_cache[key] = qadr
        d = self.data
        d.qpos[self._free : self._free + 3] = 0.0
        d.qpos[self._free + 3 : self._free + 7] = quat_wxyz
        d.qpos[qadr] = q
        mujoco.mj_kinematics(self.model, d)
        return {
            s: (d.site_xpos[i].copy(), d.site_xmat[i].reshape(3, 3).copy())
            for s, i in self._sites.items()
        }


class BalanceController:
    """The moving-mass ZMP controller of Robian II (paper section IV, DESIGN 7.1).

    kinematics: FootKinematics of the robot; pattern: an object with
    zmp_ref(t) -> [x, y] and foot_positions(t) -> {side: [x, y, z]} (the planned
    soles); strokes: {slider joint: +/- stroke [m]}; dt: control period [s];
    cutoff_hz: the ZMP low-pass cut-off [Hz]; enabled: False passes the GSE laws
    through unchanged (the ZMP is still estimated, for the record).
    """

    def __init__(
        self,
        kinematics: FootKinematics,
        pattern,
        strokes: dict[str, float],
        dt: float,
        cutoff_hz: float = 10.0,
        gains: MassLawGains | None = None,
        enabled: bool = True,
    ):
        self.kin = kinematics
        self.pattern = pattern
        self.strokes = strokes
        self.dt = dt
        self.lowpass = LowPass(cutoff_hz, dt)
        self.correction = MovingMassCorrection(dt, gains)
        self.enabled = enabled
        self.clamp_count = 0

    def update(
        self,
        t: float,
        joint_names: Sequence[str],
        q: np.ndarray,
        imu_quat_wxyz: np.ndarray,
        foot_wrenches: dict[str, np.ndarray],
        gse_names: Sequence[str],
        gse_q: np.ndarray,
        gse_qd: np.ndarray,
        gse_qdd: np.ndarray,
    ) -> BalanceOutput:
        """One control tick at time t [s]; see the class docstring."""
        poses = self.kin.sole_poses(joint_names, q, imu_quat_wxyz)
        planned = self.pattern.foot_positions(t)
        # Leg odometry: the pelvis is where the loaded feet say it is.
        weights = {s: max(0.0, float(foot_wrenches[s][2])) for s in poses}
        total = sum(weights.values())
        if total > 1e-6:
            pelvis = (
                sum(
                    weights[s] * (np.asarray(planned[s], dtype=float) - poses[s][0]) for s in poses
                )
                / total
            )
        else:
            pelvis = np.zeros(3)
        feet = {s: FootWrench(pelvis + poses[s][0], poses[s][1], foot_wrenches[s]) for s in poses}
        zmp, _ = zmp_from_feet(feet, z=float(np.mean([f.position[2] for f in feet.values()])))
        zmp_f = self.lowpass(zmp) if zmp is not None else self.lowpass.y
        ref = np.asarray(self.pattern.zmp_ref(t), dtype=float)[:2]
        names = tuple(gse_names)
        rq = np.array(gse_q, dtype=float)
        rqd = np.array(gse_qd, dtype=float)
        rqdd = np.array(gse_qdd, dtype=float)
        accel = np.zeros(3)
        if self.enabled:
            err = None if zmp_f is None else zmp_f[:2] - ref
            a = self.correction.update(err)
            accel[:2] = a
            yaw = self._base_yaw(imu_quat_wxyz)
            q1 = rq[names.index("rppp_yaw")]
            ix, iy = names.index("rppp_slide_x"), names.index("rppp_slide_y")
            for vec, arr in (
                (self.correction.p, rq),
                (self.correction.v, rqd),
                (self.correction.a, rqdd),
            ):
                off = slider_offsets(vec, q1, yaw)
                arr[ix] += off[0]
                arr[iy] += off[1]
        clamped = False
        for j, stroke in self.strokes.items():
            i = names.index(j)
            if abs(rq[i]) > stroke:
                rq[i] = float(np.clip(rq[i], -stroke, stroke))
                rqd[i] = 0.0
                rqdd[i] = 0.0
                clamped = True
        if clamped:
            self.clamp_count += 1
        return BalanceOutput(
            zmp=zmp,
            zmp_filtered=None if zmp_f is None else np.asarray(zmp_f),
            zmp_ref=np.array([ref[0], ref[1], 0.0]),
            mass_accel=accel,
            rppp_names=names,
            rppp_q=rq,
            rppp_qd=rqd,
            rppp_qdd=rqdd,
            clamped=clamped,
        )

    @staticmethod
    def _base_yaw(quat_wxyz: np.ndarray) -> float:
        w, x, y, z = (float(v) for v in quat_wxyz)
        return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


class PatternReference:
    """The walking pattern seen by the controller: reference ZMP and planned soles.

    pattern: a robian_control.pattern.RetargetedPattern (ankle trajectories and
    foot pitch per side on its time grid); sole_from_ankle: the sole site's
    offset from the ankle joint in the sole frame (FootKinematics).
    """

    def __init__(self, pattern, sole_from_ankle: dict[str, np.ndarray]):
        self.pattern = pattern
        self.sole_from_ankle = sole_from_ankle

    def zmp_ref(self, t: float) -> np.ndarray:
        """Reference ZMP (x, y) [m] at t [s]."""
        return np.asarray(self.pattern.zmp_ref(t), dtype=float)

    def foot_positions(self, t: float) -> dict[str, np.ndarray]:
        """Planned sole-site positions [m] per side at t [s]."""
        grid = self.pattern.t
        out = {}
        for side, off in self.sole_from_ankle.items():
            ft = self.pattern.feet[side]
            ankle = np.array([np.interp(t, grid, ft.pos[:, k]) for k in range(3)])
            pitch = float(np.interp(t, grid, ft.pitch))
            c, s = np.cos(pitch), np.sin(pitch)
            rot_y = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
            out[side] = ankle + rot_y @ off
        return out
