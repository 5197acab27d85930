"""The ZMP controller's core: from what hardware has to the RPPP command (no ROS).

Inputs are only what a robot reports (joint positions, the pelvis IMU's
orientation, the two foot wrenches) plus the robot's kinematic model and the
walking pattern; never the simulator's ground truth. The floating base is
anchored by leg odometry on the *planned* footholds: the loaded feet are taken
to be where the pattern put them, which is what makes the measured ZMP
comparable with the pattern's reference ZMP.

Per tick: ZMP from the contact wrenches (robian_control.zmp.zmp_from_feet),
first-order low-pass, the moving-mass law of the feasibility prototype on the error to the
reference ZMP, its acceleration bounded per horizontal slider so that the GSE law plus the
correction can always stop inside the stroke (robian_control.zmp.stroke_bounded_accel: a
braking distance; a law that saturates at the strokes winds up and its commands sat at the
stroke on 62 % of the ticks), and the RPPP command = the GSE laws plus the correction,
rotated by q1 into the slider axes and limited by the strokes (a safety net only).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from robian_control.pattern.ik import leg_ik, rot_y
from robian_control.pattern.retarget import RetargetedPattern
from robian_control.zmp import (
    ZMP_CUTOFF_HZ,
    FootWrench,
    LowPass,
    MassLawGains,
    MovingMassCorrection,
    slider_offsets,
    stroke_bounded_accel,
    zmp_from_feet,
)
from robian_msgs_py import contract
from robian_msgs_py.physics import GRAVITY_MPS2
from robian_sim import models
from robian_sim.params import rppp_params

#: A foot carrying more than this normal force [N] is a support for the controllers: the
#: odometry anchors it, the leg strategies act through it (a control tuning in newtons,
#: robian_sim.loads explains the other load thresholds).
LOAD_THRESHOLD_N = 30.0

#: Fixed-point rounds of BalanceController.toe_clearance (the raised leg's shank tilt).
CLEARANCE_ROUNDS = 3

#: Leg joint suffixes, pelvis to foot (contract.LEG_JOINTS order within a side).
LEG_SUFFIXES = tuple(n[len("left_") :] for n in contract.LEG_JOINTS[:6])


def leg_servo_kp(model: mujoco.MjModel) -> float:
    """The leg position servos' stiffness [N m/rad] of a built model (its left ankle pitch
    actuator's gain: joint_control.leg_kp scaled to the model's body by the builder). The
    ankle strategy turns a torque into a target offset with it, so it must be the servo the
    body has, not the file's value for the 25 kg reference body."""
    return float(model.actuator_gainprm[model.actuator("left_ankle_pitch").id, 0])


def _clip(x: float, lo: float, hi: float) -> float:
    """float(np.clip(x, lo, hi)) for a scalar, without numpy's per-call cost (the same
    selection: min(max(x, lo), hi), NaN passes)."""
    return min(max(x, lo), hi)


class _GridInterp:
    """np.interp(t, grid, column) of many columns on one grid at once (numpy's formula).

    t grid (N,) increasing [s], columns (N, K). `at(t)` gives the K values numpy's
    interp gives column by column (numpy/_core/src/multiarray/compiled_base.c: the end
    values outside the grid and at its last point, the grid value at a grid point, else
    slope * (t - t_j) + y_j with slope = (y_j+1 - y_j) / (t_j+1 - t_j)), in one pass of
    array operations instead of K calls of about 1.5 us each.
    """

    def __init__(self, grid: np.ndarray, columns: np.ndarray):
        self.grid = np.asarray(grid, dtype=float)
        self._xs = self.grid.tolist()
        self.y = np.ascontiguousarray(columns, dtype=float)
        self._last: tuple[float, np.ndarray] | None = None

    def at(self, t: float) -> np.ndarray:
        """The K interpolated values at t [s] (a fresh array)."""
        last = self._last
        if last is not None and last[0] == t:
            return last[1].copy()
        if t != t:  # NaN in, NaN out (as numpy)
            return np.full(self.y.shape[1], np.nan)
        xs, y = self._xs, self.y
        j = bisect.bisect_right(xs, t) - 1
        if j < 0:
            row = y[0].copy()
        elif j >= len(xs) - 1 or xs[j] == t:
            row = y[min(j, len(xs) - 1)].copy()
        else:
            x0, x1 = xs[j], xs[j + 1]
            row = (y[j + 1] - y[j]) / (x1 - x0) * (t - x0) + y[j]
            if np.isnan(row).any():  # numpy's retry from the other end: per column
                row = np.array([np.interp(t, self.grid, y[:, k]) for k in range(y.shape[1])])
        self._last = (t, row)
        return row.copy()


@dataclass
class LegStrategyGains:
    """Balance measures that correct the leg targets (each off at 0 / False).

    ankle_dcm: ZMP shift per DCM error [-] realised by the loaded ankles' servos (a DCM law,
    never the ZMP error: positive feedback); servo_kp: the leg servo stiffness [N m/rad]
    (joint_control.leg_kp); mass: robot mass [kg]; ankle_max: offset bound [rad];
    dcm_clip: DCM error bound [m]; swing_world: hold the swing foot at its planned
    world pose against the measured pelvis tilt (IMU); step_dcm: landing shift per DCM
    error [-] (capture-point stepping), step_max [m], min_width: least lateral ankle
    distance [m]; swing_ramp: fade-in after lift-off [s]; decay: fade-out after
    touch-down [s]; com_cutoff_hz: CoM velocity low-pass [Hz]; pelvis_attitude: share of
    the measured pelvis roll/pitch (IMU; the pattern keeps it upright) fed back to the loaded
    legs' hip roll/pitch targets (the stance-hip torso control of SIMBICON, Yin et al. 2007),
    bounded by attitude_max [rad]. prosthesis_side: the side whose ankle pitch is a
    prosthesis's that does not obey its servo (prosthesis_balance: the balance the user asked
    for with prosthesis.balance = 1; None: both ankles obey, the intact controller): the
    ankle strategy's sagittal share of that foot goes to the sound ankle, and its swing
    foot's toe is lifted by the hip and knee by what the ankle's missing dorsiflexion drops
    it (toe_clearance).
    """

    ankle_dcm: float = 0.0
    servo_kp: float = 1000.0
    mass: float = 25.0
    ankle_max: float = 0.1
    dcm_clip: float = 0.05
    swing_world: bool = False
    step_dcm: float = 0.0
    step_max: float = 0.04
    min_width: float = 0.07
    swing_ramp: float = 0.05
    decay: float = 0.15
    com_cutoff_hz: float = 15.0
    pelvis_attitude: float = 0.0
    attitude_max: float = 0.15
    prosthesis_side: str | None = None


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
    #: Leg target corrections {leg joint: offset [rad]} to add to the pattern's leg
    #: command (empty unless a LegStrategy is configured).
    leg_offsets: dict[str, float] = field(default_factory=dict)
    #: Estimated whole-body CoM [m] and DCM [m] in the plan frame (None before the first tick).
    com: np.ndarray | None = None
    dcm_error: np.ndarray | None = None


def soft_stroke(
    q: float, qd: float, qdd: float, stroke: float, knee: float
) -> tuple[float, float, float]:
    """A slider command limited smoothly to +/- stroke [m], unchanged within +/- knee [m].

    Beyond the knee q -> knee + b tanh((q - knee) / b) with b = stroke - knee (C1 at the
    knee), and qd [m/s], qdd [m/s^2] through the chain rule, so a mass that a hard clip
    would stop at the stroke end within one tick (a force spike on the robot) decelerates
    on the way there instead.
    """
    sign = 1.0 if q >= 0 else -1.0
    b = stroke - knee
    u = (abs(q) - knee) / b
    th = float(np.tanh(u))
    d1 = 1.0 - th * th
    d2 = -2.0 * d1 * th / b
    return sign * (knee + b * th), d1 * qd, d1 * qdd + sign * d2 * qd * qd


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
        self._pelvis = pelvis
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
        #: {side: ((forward, up), ...) [m]} of the foot's frontmost and hindmost contact
        #: points from the ankle pitch axis, foot flat at the zero pose (toe_clearance's
        #: levers: the toe and the heel)
        self.toe_from_ankle = {}
        for s in contract.SIDES:
            anchor = self.data.xanchor[model.joint(f"{s}_ankle_pitch").id]
            pts = [
                self.data.geom_xpos[g] - anchor
                for g in range(model.ngeom)
                if (model.geom(g).name or "").startswith(f"{s}_contact_")
            ]
            if pts:
                ends = (max(pts, key=lambda p: float(p[0])), min(pts, key=lambda p: float(p[0])))
                self.toe_from_ankle[s] = tuple((float(p[0]), float(p[2])) for p in ends)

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

    def com_offset(self) -> np.ndarray:
        """Whole-body CoM relative to the pelvis [m], world axes, of the last sole_poses call."""
        mujoco.mj_comPos(self.model, self.data)
        return self.data.subtree_com[self._pelvis].copy()


class BalanceController:
    """The moving-mass ZMP controller of Robian II (paper section IV).

    kinematics: FootKinematics of the robot; pattern: an object with
    zmp_ref(t) -> [x, y] and foot_positions(t) -> {side: [x, y, z]} (the planned
    soles); strokes: {slider joint: +/- stroke [m]}; dt: control period [s];
    cutoff_hz: the ZMP low-pass cut-off [Hz]; enabled: False passes the GSE laws
    through unchanged (the ZMP is still estimated, for the record); odometry: "planned"
    or "anchored" (see _anchored_pelvis); legs: the leg balance measures (None: off);
    soft_limit: share of each stroke beyond which the slider commands are limited smoothly
    (soft_stroke; 0: a hard clip at the stroke); ref_follows_feet: with "anchored"
    odometry, shift the ZMP and DCM references by the feet's landing offsets (_feet_shift);
    brake: the stroke-aware law's braking acceleration [m/s^2] (0: off, the law's state may
    wind up beyond the strokes and its commands are clamped), stroke_guard: how far [m]
    inside the limited strokes the bounded law keeps the sliders.
    """

    def __init__(
        self,
        kinematics: FootKinematics,
        pattern,
        strokes: dict[str, float],
        dt: float,
        cutoff_hz: float = ZMP_CUTOFF_HZ,
        gains: MassLawGains | None = None,
        enabled: bool = True,
        odometry: str = "planned",
        legs: LegStrategyGains | None = None,
        soft_limit: float = 0.0,
        ref_follows_feet: bool = False,
        brake: float = 0.0,
        stroke_guard: float = 0.002,
    ):
        if brake < 0 or not 0.0 <= stroke_guard < min(strokes.values(), default=1.0):
            raise ValueError(
                f"brake must be >= 0 m/s^2 (got {brake}) and stroke_guard in [0, the "
                f"smallest stroke {min(strokes.values(), default=1.0)}) m (got {stroke_guard})"
            )
        #: stroke-aware law (> 0): the correction's acceleration is bounded so the horizontal
        #: sliders can stop stroke_guard [m] inside their limits braking at this [m/s^2]
        self.brake = float(brake)
        self.stroke_guard = float(stroke_guard)
        #: world (x, y) acceleration [m/s^2] the law asked for and the strokes did not allow
        self.remainder = np.zeros(2)
        self.ref_follows_feet = ref_follows_feet
        self._shift = np.zeros(2)
        if not 0.0 <= soft_limit < 1.0:
            raise ValueError(f"soft_limit must be in [0, 1), got {soft_limit}")
        self.soft_limit = soft_limit
        if odometry not in ("planned", "anchored"):
            raise ValueError(f"odometry must be 'planned' or 'anchored', got {odometry!r}")
        self.odometry = odometry
        self.legs = legs
        self._anchor: dict[str, np.ndarray] = {}
        self._loaded: dict[str, bool] = {}
        self._pelvis_prev = np.zeros(3)
        self._com_prev: np.ndarray | None = None
        #: The plan-frame position (x, y, 0) [m] of the pelvis at the first tick: REP-105's
        #: odom frame starts at the robot's initial base pose (as the simulator's /odom), the
        #: plan frame at the planned ankles, so published points subtract it (odom_point).
        self.odom_origin: np.ndarray | None = None
        self._com_vel = LowPass(legs.com_cutoff_hz if legs else 15.0, dt)
        self._swing_hold: dict[str, tuple[float, np.ndarray]] = {}
        self._prosthetic_ankle: float | None = None  # its measured pitch [rad], this tick
        if legs is not None and legs.prosthesis_side not in (None, *contract.SIDES):
            raise ValueError(
                f"prosthesis_side must be None or one of {contract.SIDES}, "
                f"got {legs.prosthesis_side!r}"
            )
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
        com_rel = self.kin.com_offset()
        if self.legs is not None and self.legs.prosthesis_side is not None:
            j = f"{self.legs.prosthesis_side}_ankle_pitch"
            self._prosthetic_ankle = float(q[list(joint_names).index(j)])
        planned = self.pattern.foot_positions(t)
        # Leg odometry: the pelvis is where the loaded feet say it is.
        weights = {s: max(0.0, float(foot_wrenches[s][2])) for s in poses}
        total = sum(weights.values())
        if self.odometry == "anchored":
            pelvis = self._anchored_pelvis(t, poses, planned, weights)
            if self.ref_follows_feet:
                self._shift = self._feet_shift(planned, weights)
        elif total > 1e-6:
            pelvis = (
                sum(
                    weights[s] * (np.asarray(planned[s], dtype=float) - poses[s][0]) for s in poses
                )
                / total
            )
        else:
            pelvis = np.zeros(3)
        if self.odom_origin is None:
            self.odom_origin = np.array([pelvis[0], pelvis[1], 0.0])
        com = pelvis + com_rel
        if self._com_prev is None:
            self._com_prev = com.copy()
        com_vel = self._com_vel((com - self._com_prev) / self.dt)
        self._com_prev = com.copy()
        dcm_err = self._dcm_error(t, com, com_vel)
        leg_offsets = (
            self._leg_offsets(t, pelvis, imu_quat_wxyz, weights, dcm_err)
            if self.legs is not None
            else {}
        )
        feet = {s: FootWrench(pelvis + poses[s][0], poses[s][1], foot_wrenches[s]) for s in poses}
        heights = [float(f.position[2]) for f in feet.values()]
        # np.mean of two values is (a + b) / 2 (numpy's add.reduce, then the division)
        z = (heights[0] + heights[1]) / 2 if len(heights) == 2 else float(np.mean(heights))
        zmp, _ = zmp_from_feet(feet, z=z)
        zmp_f = self.lowpass(zmp) if zmp is not None else self.lowpass.y
        ref = np.asarray(self.pattern.zmp_ref(t), dtype=float)[:2] + self._shift
        names = tuple(gse_names)
        rq = np.array(gse_q, dtype=float)
        rqd = np.array(gse_qd, dtype=float)
        rqdd = np.array(gse_qdd, dtype=float)
        accel = np.zeros(3)
        if self.enabled:
            err = None if zmp_f is None else zmp_f[:2] - ref
            yaw = self._base_yaw(imu_quat_wxyz)
            q1 = rq[names.index("rppp_yaw")]
            ix, iy = names.index("rppp_slide_x"), names.index("rppp_slide_y")
            wanted = self.correction.law(err)
            a = wanted
            if self.brake > 0:
                a = self._stroke_bounded(wanted, rq, rqd, rqdd, (ix, iy), q1, yaw)
            self.remainder = wanted - a
            a = self.correction.advance(a)
            accel[:2] = a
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
            if self.enabled and self.soft_limit > 0 and abs(rq[i]) > self.soft_limit * stroke:
                rq[i], rqd[i], rqdd[i] = soft_stroke(
                    rq[i], rqd[i], rqdd[i], stroke, self.soft_limit * stroke
                )
                clamped = True
            elif abs(rq[i]) > stroke:
                rq[i] = _clip(float(rq[i]), -stroke, stroke)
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
            leg_offsets=leg_offsets,
            com=com,
            dcm_error=dcm_err,
        )

    def _stroke_bounded(self, a_world, rq, rqd, rqdd, idx, q1: float, yaw: float) -> np.ndarray:
        """The law's world (x, y) acceleration [m/s^2] bounded per horizontal slider so that
        the GSE law plus the correction can stop stroke_guard inside the limit (zmp's
        stroke_bounded_accel; the sliders' axes turn by q1 + yaw [rad])."""
        c, s = math.cos(q1 + yaw), math.sin(q1 + yaw)
        a_s = slider_offsets(a_world, q1, yaw)
        p_s = slider_offsets(self.correction.p, q1, yaw)
        v_s = slider_offsets(self.correction.v, q1, yaw)
        for k, (i, j) in enumerate(zip(idx, ("rppp_slide_x", "rppp_slide_y"), strict=True)):
            a_s[k] = stroke_bounded_accel(
                float(a_s[k]),
                float(rq[i] + p_s[k]),
                float(rqd[i] + v_s[k]),
                float(rqdd[i]),
                self.strokes[j] - self.stroke_guard,
                self.dt,
                self.brake,
            )
        return np.array([c * a_s[0] - s * a_s[1], s * a_s[0] + c * a_s[1]])

    # -- leg odometry anchored on the feet's own touch-down positions ---------------------------
    def odom_point(self, p: np.ndarray) -> np.ndarray:
        """A plan-frame point p (3,) [m] in the odom frame (origin: the base at the start)."""
        return np.asarray(p, dtype=float) - self.odom_origin

    def _anchored_pelvis(self, t, poses, planned, weights) -> np.ndarray:
        """Pelvis position [m] in the plan frame from feet anchored where they touched down.

        A foot's sole is anchored (fixed in the world) while it carries more than
        LOAD_THRESHOLD_N; it is anchored at its estimated position when it becomes
        loaded (height: the planned one, the floor is flat), so a foot that lands off
        its planned spot does not make the estimate jump as the planned-sole anchoring
        does. At the first tick both feet are anchored at their planned positions.
        """
        if not self._anchor:
            for s in poses:
                self._anchor[s] = np.asarray(planned[s], dtype=float).copy()
                self._loaded[s] = True
        est = {}
        for s in poses:
            loaded = weights[s] > LOAD_THRESHOLD_N
            if loaded and not self._loaded[s]:
                a = self._pelvis_prev + poses[s][0]
                a[2] = float(planned[s][2])
                self._anchor[s] = a
            self._loaded[s] = loaded
            est[s] = self._anchor[s] - poses[s][0]
        w = {s: weights[s] for s in poses if self._loaded[s]}
        tot = sum(w.values())
        if tot > 1e-6:
            pelvis = sum(w[s] * est[s] for s in w) / tot
        else:
            pelvis = self._pelvis_prev.copy()
        self._pelvis_prev = pelvis
        return pelvis

    def _dcm_error(self, t: float, com: np.ndarray, com_vel: np.ndarray) -> np.ndarray:
        """DCM error xi - xi_ref (x, y) [m]; xi = c + c' / omega (Englsberger et al. 2015)."""
        ref = self.pattern.com(t)
        h = 1e-3
        ref_v = (self.pattern.com(t + h) - self.pattern.com(t - h)) / (2 * h)
        omega = math.sqrt(GRAVITY_MPS2 / max(float(ref[2]), 0.1))  # correctly rounded in both
        xi = com[:2] + com_vel[:2] / omega
        xi_ref = ref[:2] + ref_v[:2] / omega
        return xi - xi_ref - self._shift

    def _feet_shift(self, planned, weights) -> np.ndarray:
        """Load-weighted offset (x, y) [m] of the anchored feet from their planned spots.

        Feet land off their planned spots (a few cm after a few steps); with the
        references shifted by it, the ZMP and DCM are tracked relative to the feet the
        robot stands on, not to where the plan wanted them (footstep adaptation).
        """
        w = {s: weights[s] for s in weights if self._loaded.get(s)}
        tot = sum(w.values())
        if tot <= 1e-6:
            return self._shift
        return (
            sum(w[s] * (self._anchor[s][:2] - np.asarray(planned[s], dtype=float)[:2]) for s in w)
            / tot
        )

    def _leg_offsets(self, t, pelvis, quat, weights, dcm_err) -> dict[str, float]:
        """Leg joint offsets [rad]: stance-ankle strategy, world-frame swing foot, step shift."""
        g = self.legs
        out: dict[str, float] = {}
        total = sum(weights.values())
        swing = self.pattern.swing(t)
        # Ankle strategy: a torque M g k e at the loaded ankles shifts the ZMP by k e
        # towards the DCM error (the DCM law p = xi + k (xi - xi_ref) in its ankle form);
        # the position servo gives the torque as kp * offset. Never from the ZMP error.
        if g.ankle_dcm > 0 and total > LOAD_THRESHOLD_N:
            ex = _clip(float(dcm_err[0]), -g.dcm_clip, g.dcm_clip)
            ey = _clip(float(dcm_err[1]), -g.dcm_clip, g.dcm_clip)
            k = g.ankle_dcm * g.mass * GRAVITY_MPS2
            pitch_share = self._pitch_shares(weights, total, swing)
            for s in contract.SIDES:
                share = weights[s] / total
                if share <= 0 or (swing is not None and swing[0] == s):
                    continue
                tau_x, tau_y = k * ex * pitch_share[s], k * ey * share  # the vector law's order
                out[f"{s}_ankle_pitch"] = _clip(tau_x / g.servo_kp, -g.ankle_max, g.ankle_max)
                out[f"{s}_ankle_roll"] = _clip(-tau_y / g.servo_kp, -g.ankle_max, g.ankle_max)
        # Pelvis attitude through the stance hips: pelvis pitch = thigh pitch - hip pitch in the
        # sagittal plane (roll likewise), so an offset k * tilt on the loaded hips turns it back.
        if g.pelvis_attitude > 0 and total > LOAD_THRESHOLD_N:
            w_, x_, y_, z_ = (float(v) for v in quat)
            roll = float(np.arctan2(2 * (w_ * x_ + y_ * z_), 1 - 2 * (x_ * x_ + y_ * y_)))
            pitch = float(np.arcsin(_clip(2 * (w_ * y_ - z_ * x_), -1.0, 1.0)))
            for s in contract.SIDES:
                share = weights[s] / total
                if share <= 0 or (swing is not None and swing[0] == s):
                    continue
                lim = g.attitude_max
                out[f"{s}_hip_pitch"] = _clip(g.pelvis_attitude * pitch * share, -lim, lim)
                out[f"{s}_hip_roll"] = _clip(g.pelvis_attitude * roll * share, -lim, lim)
        if g.prosthesis_side is not None and swing is not None and swing[0] == g.prosthesis_side:
            for name, off in self.toe_clearance(t, swing[0]).items():
                out[name] = out.get(name, 0.0) + off
        # Swing foot in the world: IK from the estimated pelvis pose (IMU orientation) to the
        # planned ankle, plus a DCM step shift; held and faded out after touch-down.
        if g.swing_world or g.step_dcm > 0:
            w_, x_, y_, z_ = (float(v) for v in quat)
            rot = np.array(
                [
                    [
                        1 - 2 * (y_ * y_ + z_ * z_),
                        2 * (x_ * y_ - z_ * w_),
                        2 * (x_ * z_ + y_ * w_),
                    ],
                    [
                        2 * (x_ * y_ + z_ * w_),
                        1 - 2 * (x_ * x_ + z_ * z_),
                        2 * (y_ * z_ - x_ * w_),
                    ],
                    [
                        2 * (x_ * z_ - y_ * w_),
                        2 * (y_ * z_ + x_ * w_),
                        1 - 2 * (x_ * x_ + y_ * y_),
                    ],
                ]
            )
            # Without swing_world the step shift is taken relative to the planned pelvis, so the
            # foot goes where the plan puts it relative to the body, plus the shift.
            base = pelvis
            if not g.swing_world:
                rot = np.eye(3)
                base = self.pattern.pelvis(t)
            if swing is not None:
                side, t_lift, t_land = swing
                ankle = self.pattern.ankle(t, side)
                pitch = self.pattern.pitch(t, side)
                if g.step_dcm > 0:
                    shift = np.clip(g.step_dcm * dcm_err, -g.step_max, g.step_max)
                    s_ = min(1.0, (t - t_lift) / max(1e-3, 0.5 * (t_land - t_lift)))
                    ankle = ankle.copy()
                    ankle[:2] += s_ * shift
                    other_y = self.pattern.ankle(t, "left" if side == "right" else "right")[1]
                    sign = 1.0 if ankle[1] > other_y else -1.0
                    if sign * (ankle[1] - other_y) < g.min_width:
                        ankle[1] = other_y + sign * g.min_width
                qs = leg_ik(
                    self.pattern.geometry,
                    side,
                    base[None],
                    rot[None],
                    ankle[None],
                    rot_y(np.array([pitch])),
                )[0]
                i0 = 0 if side == "left" else 6
                ramp = min(1.0, (t - t_lift) / g.swing_ramp)
                plan_q = self.pattern.legs(t)  # only here: a spline evaluation
                off = ramp * (qs - plan_q[i0 : i0 + 6])
                self._swing_hold[side] = (t_land, off)
                for k, suf in enumerate(LEG_SUFFIXES):
                    out[f"{side}_{suf}"] = out.get(f"{side}_{suf}", 0.0) + float(off[k])
            for side, (t_land, off) in list(self._swing_hold.items()):
                if swing is not None and swing[0] == side:
                    continue
                fade = float(np.exp(-(t - t_land) / g.decay))
                if fade < 1e-3:
                    del self._swing_hold[side]
                    continue
                for k, suf in enumerate(LEG_SUFFIXES):
                    out[f"{side}_{suf}"] = out.get(f"{side}_{suf}", 0.0) + fade * float(off[k])
        return out

    def _pitch_shares(self, weights, total: float, swing) -> dict[str, float]:
        """{side: its share [-] of the ankle strategy's sagittal torque}: the load's (the
        intact controller), or with legs.prosthesis_side all of it on the sound ankle while
        that ankle is loaded and in stance (a passive ankle ignores its servo: its share
        would be lost), none on the prosthetic one."""
        shares = {s: weights[s] / total for s in contract.SIDES}
        pside = self.legs.prosthesis_side
        if pside is None:
            return shares
        sound = "right" if pside == "left" else "left"
        if shares[sound] > 0 and not (swing is not None and swing[0] == sound):
            return {pside: 0.0, sound: 1.0}
        return shares

    def toe_clearance(self, t: float, side: str) -> dict[str, float]:
        """Leg joint offsets [rad] of side's swing leg that raise its ankle by what the
        ankle's not following the plan drops the sole [m]: the measured ankle pitch q against
        the plan's q* (REP-103, + plantarflexion), Delta = q - q*, drops a sole point (x, z)
        from the ankle axis by x sin Delta + z (1 - cos Delta): the toe when the ankle lacks
        the plan's dorsiflexion (Delta > 0, mid-swing), the heel when it lacks its
        plantarflexion (Delta < 0); the larger drop of the two is made up. IK of the planned
        pelvis to the raised planned ankle gives the hip and knee that lift it (the hip
        hiking / knee flexion a transtibial amputee's swing uses for clearance). Empty when
        neither end is lower than planned."""
        if self._prosthetic_ankle is None or side not in self.kin.toe_from_ankle:
            return {}
        i0 = 0 if side == "left" else 6
        ia = i0 + LEG_SUFFIXES.index("ankle_pitch")
        plan_q = self.pattern.legs(t)
        delta = self._prosthetic_ankle - float(plan_q[ia])
        base, rot = self.pattern.pelvis(t)[None], np.eye(3)[None]
        foot = rot_y(np.array([self.pattern.pitch(t, side)]))
        planned = np.asarray(self.pattern.ankle(t, side), dtype=float)
        qs, tilt = None, 0.0
        # the raised leg's shank tilts (its knee bends more) and the passive ankle does not
        # take that up: the foot turns with the shank by minus the IK's ankle change, which
        # drops the sole again; a few fixed-point rounds take it in (3: within 1 mm of the
        # fixed point for 20 deg, test_prosthesis_balance)
        for _ in range(CLEARANCE_ROUNDS):
            d = delta + tilt
            drop = max(
                x * math.sin(d) + z * (1.0 - math.cos(d)) for x, z in self.kin.toe_from_ankle[side]
            )
            if not drop > 0:
                break
            ankle = planned.copy()
            ankle[2] += drop
            qs = leg_ik(self.pattern.geometry, side, base, rot, ankle[None], foot)[0]
            tilt = -(float(qs[LEG_SUFFIXES.index("ankle_pitch")]) - float(plan_q[ia]))
        if qs is None:
            return {}
        return {
            f"{side}_{suf}": float(qs[k] - plan_q[i0 + k])
            for k, suf in enumerate(LEG_SUFFIXES)
            if suf != "ankle_pitch"  # the passive ankle takes no command
        }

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
        self._table: _GridInterp | None = None
        self._cols: dict[str, slice] = {}

    def _row(self, t: float) -> np.ndarray | None:
        """Every interpolated series of a RetargetedPattern at t in one pass (_GridInterp:
        the values np.interp gives one by one), or None for another kind of pattern."""
        if self._table is None:
            p = self.pattern
            cls = type(p)
            if not (
                isinstance(p, RetargetedPattern)
                and all(
                    getattr(cls, m) is getattr(RetargetedPattern, m)
                    for m in ("com", "zmp_ref", "_interp")
                )
            ):
                self._table = False  # type: ignore[assignment]
                return None
            series = {"com": p.com_plan, "zmp_ref": p.zmp_ref_grid}
            for side, ft in p.feet.items():
                series[f"{side}_pos"] = ft.pos
                series[f"{side}_pitch"] = np.asarray(ft.pitch)[:, None]
            cols, k = {}, 0
            for name, arr in series.items():
                cols[name] = slice(k, k + arr.shape[1])
                k += arr.shape[1]
            self._cols = cols
            self._table = _GridInterp(p.t, np.hstack([series[n] for n in cols]))
        if self._table is False:
            return None
        return self._table.at(t)

    def zmp_ref(self, t: float) -> np.ndarray:
        """Reference ZMP (x, y) [m] at t [s]."""
        row = self._row(t)
        if row is not None:
            return row[self._cols["zmp_ref"]]
        return np.asarray(self.pattern.zmp_ref(t), dtype=float)

    @property
    def geometry(self):
        """The pattern's leg geometry (robian_control.pattern.geometry.LegGeometry)."""
        return self.pattern.geometry

    def com(self, t: float) -> np.ndarray:
        """Planned whole-body CoM [m] at t [s]."""
        row = self._row(t)
        if row is not None:
            return row[self._cols["com"]]
        return np.asarray(self.pattern.com(t), dtype=float)

    def pelvis(self, t: float) -> np.ndarray:
        """Planned pelvis position [m] at t [s]."""
        return np.asarray(self.pattern.pelvis_position(t), dtype=float)

    def legs(self, t: float) -> np.ndarray:
        """Planned leg joint angles (12,) [rad] at t [s], contract.LEG_JOINTS order."""
        return self.pattern.evaluate(t)[0]

    def swing(self, t: float) -> tuple[str, float, float] | None:
        """(side, lift-off time [s], touch-down time [s]) of the step in the air at t, or None."""
        for f in self.pattern.footsteps:
            if f.t_lift <= t < f.t_land:
                return f.side, f.t_lift, f.t_land
        return None

    def ankle(self, t: float, side: str) -> np.ndarray:
        """Planned ankle position [m] of a side at t [s]."""
        row = self._row(t)
        if row is not None:
            return row[self._cols[f"{side}_pos"]]
        ft = self.pattern.feet[side]
        return np.array([np.interp(t, self.pattern.t, ft.pos[:, k]) for k in range(3)])

    def pitch(self, t: float, side: str) -> float:
        """Planned foot pitch [rad] of a side at t [s]."""
        row = self._row(t)
        if row is not None:
            return float(row[self._cols[f"{side}_pitch"]][0])
        return float(np.interp(t, self.pattern.t, self.pattern.feet[side].pitch))

    def foot_positions(self, t: float) -> dict[str, np.ndarray]:
        """Planned sole-site positions [m] per side at t [s]."""
        grid = self.pattern.t
        row = self._row(t)
        out = {}
        for side, off in self.sole_from_ankle.items():
            if row is not None:
                ankle = row[self._cols[f"{side}_pos"]]
                pitch = float(row[self._cols[f"{side}_pitch"]][0])
            else:
                ft = self.pattern.feet[side]
                ankle = np.array([np.interp(t, grid, ft.pos[:, k]) for k in range(3)])
                pitch = float(np.interp(t, grid, ft.pitch))
            c, s = np.cos(pitch), np.sin(pitch)
            rot_y = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
            out[side] = ankle + rot_y @ off
        return out


def prosthesis_balance(params: dict | None) -> dict:
    """The LegStrategyGains fields of the prosthesis-aware balance a loaded parameter file
    asks for: {"prosthesis_side": side} when its prosthesis section has balance = 1, else {}
    (no prosthesis, or balance 0 / absent: the intact controller, unchanged)."""
    pros = (params or {}).get("prosthesis") or {}
    if int(pros.get("balance", 0)) != 1:
        return {}
    return {"prosthesis_side": str(pros["side"])}


#: zmp_controller's defaults for the walk (measured: robian16 stands the whole schedule).
DEFAULT_ODOMETRY = "anchored"
DEFAULT_ANKLE_DCM = 1.0
DEFAULT_PELVIS_ATTITUDE = 0.8
#: [m] inside the strokes (measured: 10 mm keeps the executed masses within +/-0.10 m)
DEFAULT_STROKE_MARGIN = 0.01
#: [m/s^2] the stroke-aware law's braking acceleration (0: the law saturates at the strokes).
#: Measured on the default walk (walk_offline), clamped ticks / ZMP share of the cycles / the
#: masses alone (--no-ankle): saturating law 2160 of 3500 / 93.2 % / falls at 5.31 s;
#: 1: 0 / 94.4 % / stands (0.016 m/s at the end); 2: 0 / 94.3 % / stands (0.016 m/s);
#: 3: 0 / 94.1 % / stands (0.039 m/s); 5: 0 / 94.3 % / 0.083 m/s, not standing still.
DEFAULT_BRAKE = 2.0


def controller_for(
    params: dict,
    pattern,
    dt: float,
    enabled: bool = True,
    cutoff_hz: float = ZMP_CUTOFF_HZ,
    gains: MassLawGains | None = None,
    odometry: str = DEFAULT_ODOMETRY,
    ankle_dcm: float = DEFAULT_ANKLE_DCM,
    pelvis_attitude: float = DEFAULT_PELVIS_ATTITUDE,
    ref_follows_feet: bool = True,
    legs_extra: dict | None = None,
    stroke_margin: float = DEFAULT_STROKE_MARGIN,
    brake: float = DEFAULT_BRAKE,
) -> BalanceController:
    """The BalanceController of robian16 as zmp_controller runs it (one place for both the
    node and robian_control.walk_offline).

    params: loaded parameter file (robian_sim.params.load_params); pattern: a
    RetargetedPattern; dt: control period [s]; enabled: ZMP control on; ankle_dcm: DCM
    ankle strategy gain [-] (0, or ZMP control off: no leg strategy at all, the moving
    masses alone); pelvis_attitude: stance-hip pelvis attitude share [-]; legs_extra: other
    LegStrategyGains fields; stroke_margin: the slider commands are limited this far [m]
    inside the strokes (the joint ranges are the strokes; MuJoCo's soft limit lets a mass
    that hits the end at speed overshoot by a few mm; ZMP control off: none); brake: the
    stroke-aware law's braking acceleration [m/s^2] (0: the law saturates at the strokes);
    the others as BalanceController.
    """
    rp = rppp_params(params)
    margin = stroke_margin if enabled else 0.0  # ZMP control off: the GSE laws unchanged
    kinematics = FootKinematics(models.build_model("robian16", params=params))
    legs = None
    if enabled and ankle_dcm > 0:
        legs = LegStrategyGains(
            ankle_dcm=ankle_dcm,
            pelvis_attitude=pelvis_attitude,
            servo_kp=leg_servo_kp(kinematics.model),
            mass=float(params["body"]["mass"]),
            **prosthesis_balance(params),
            **(legs_extra or {}),
        )
    return BalanceController(
        kinematics,
        PatternReference(pattern, kinematics.sole_from_ankle),
        strokes={
            "rppp_slide_x": rp.stroke_x - margin,
            "rppp_slide_y": rp.stroke_y - margin,
            "rppp_slide_z": rp.stroke_z - margin,
        },
        dt=dt,
        cutoff_hz=cutoff_hz,
        gains=gains,
        enabled=enabled,
        odometry=odometry,
        legs=legs,
        ref_follows_feet=ref_follows_feet,
        brake=brake if enabled else 0.0,
    )
