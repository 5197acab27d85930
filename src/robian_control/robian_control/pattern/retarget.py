"""The retargeted walking pattern: human gait timing -> footsteps -> ZMP reference ->
CoM (full-horizon LQ on the cart-table model) -> pelvis (whole-body CoM correction)
-> analytic leg IK -> 12 leg joint laws.

Why: a feasibility prototype (docs/experiments/feasibility_prototype.md) found that human-like
joint curves tracked by joint PD fall on a 25 kg / 1.10 m biped while a ZMP-consistent pattern
walks; Boutin et al. (IROS 2010) and Nakaoka et al. (IJRR 2007) retarget human motion to humanoids
the same way (timing and footsteps from the human, balance from a ZMP-consistent
waist/CoM). Human-likeness is kept where the ZMP allows it: the CoM height is not a
crouched constant but rises over each stance leg and dips in double support (as the
human CoM does), bounded by a minimum knee flexion so the legs never reach the
straight-knee singularity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy import sparse
from scipy.interpolate import BSpline, CubicSpline, make_lsq_spline
from scipy.optimize import linprog

from robian_control.pattern.com import cart_table_zmp, plan_com
from robian_control.pattern.footsteps import (
    DEFAULT_STAGES,
    Footstep,
    FootTrajectory,
    WalkParams,
    foot_trajectories,
    hull_margin,
    plan_footsteps,
    rect_margin,
    smoothstep,
    zmp_reference,
)
from robian_control.pattern.geometry import LegGeometry, PatternError, robian16_geometry
from robian_control.pattern.ik import leg_fk, leg_ik, rot_y
from robian_control.pattern.multibody import multibody_zmp
from robian_control.pattern.wholebody import LumpedCoM, MujocoCoM
from robian_msgs_py.physics import GRAVITY_MPS2, model_gravity
from robian_sim.models import build_model, standing_state

try:
    from robian_msgs_py.contract import LEG_JOINTS
except ImportError:  # pragma: no cover - the contract is part of this workspace
    LEG_JOINTS = tuple(
        f"{s}_{j}"
        for s in ("left", "right")
        for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee_pitch", "ankle_pitch", "ankle_roll")
    )

#: Joint-name suffixes of one leg, pelvis to foot (contract.LEG_JOINT_SUFFIXES).
_SUFFIXES = tuple(n[len("left_") :] for n in LEG_JOINTS[:6])

#: Index of each leg's sagittal joints in the 12-vector (contract.LEG_JOINTS order).
SAGITTAL = {"hip_pitch": 2, "knee_pitch": 3, "ankle_pitch": 4}


@dataclass(frozen=True)
class PlanOptions:
    """Numerical choices of the planner.

    dt: plan sample time [s] (Kajita ICRA 2003 used 5 ms); knee_min: least knee
    flexion of either leg [rad] (keeps the IK away from the straight-knee
    singularity; human mid-stance knee flexion is about 5-10 deg, Perry & Burnfield
    2010, ch. 9); knee_max: largest stance knee flexion allowed [rad] (35 deg, the human-likeness
    target; the default pattern's 20 deg heel rise keeps it at 33 deg, flat feet needed 48);
    height_knot: knot spacing [s] of the pelvis-height spline; height_acc: bound on
    its vertical acceleration [m/s^2] (limits the coupling into the cart-table ZMP;
    the human CoM's vertical acceleration stays within about +/-0.3 g in walking,
    Winter 2009, ch. 5 -- we take 0.2 g);
    zmp_margin: required ZMP distance inside the sole in single support [m]
    (hrpsys emergency check); com_tol: whole-body CoM tolerance [m];
    iterations: CoM-height / LQ / pelvis-correction rounds; start_blend: duration [s]
    of the positioning blend from the start posture; multibody_passes: second-pass
    corrections of the CoM for the multibody ZMP (MuJoCo model only; 0: cart-table only,
    the default: with a pass the *cart-table* ZMP of the planned CoM leaves the soles by
    design, which the issue's criterion forbids, so the check below then applies to
    the multibody ZMP instead); human_blend: weights (hip, knee, ankle pitch) in [0, 1]
    that move each leg's sagittal joints from the retargeted laws toward the human ones
    over the established cycles (blend_human; 0: the ZMP-consistent plan as it is),
    ramped in and out over human_blend_ramp [s] around the cycles; human_blend_swing_only:
    blend only while the foot swings, ramped over human_blend_swing_ramp [s] after the
    lift-off and before the touchdown (a pair: (after the lift-off, before the
    touchdown)) (a stance leg bent away from the IK moves the body
    off the plan: every blend of the stance legs measured fell, docs/architecture.md,
    "Legs closer to the human laws"); swing_ankle_clearance: each swinging ankle moved
    toward the human ankle law as far as the sole stays this high [m] above the ground
    (clear_swing_ankle; None: the IK's ankle), over the first swing_ankle_until share of
    each swing (the toe-off plantarflexion is what the ankle's r is made of).
    """

    dt: float = 0.005
    knee_min: float = math.radians(10.0)
    knee_max: float = math.radians(35.0)
    height_knot: float = 0.05
    height_acc: float = 2.0
    zmp_margin: float = 0.020
    com_tol: float = 0.005
    iterations: int = 4
    start_blend: float = 1.0
    multibody_passes: int = 0
    human_blend: tuple[float, float, float] = (0.0, 0.0, 0.0)
    human_blend_ramp: float = 0.3
    human_blend_swing_only: bool = False
    human_blend_swing_ramp: float | tuple[float, float] = 0.1
    swing_ankle_clearance: float | None = None
    swing_ankle_until: float = 0.5

    def __post_init__(self) -> None:
        if len(self.human_blend) != 3 or not all(0.0 <= w <= 1.0 for w in self.human_blend):
            raise PatternError(
                f"human_blend needs three weights (hip, knee, ankle pitch) in [0, 1], got "
                f"{self.human_blend!r}"
            )
        if self.human_blend_ramp <= 0.0:
            raise PatternError(f"human_blend_ramp must be > 0 s, got {self.human_blend_ramp!r}")
        if self.swing_ankle_clearance is not None and not 0.0 < self.swing_ankle_clearance <= 0.1:
            raise PatternError(
                "swing_ankle_clearance must be in (0, 0.1] m or None, got "
                f"{self.swing_ankle_clearance!r}"
            )
        if not 0.0 < self.swing_ankle_until <= 1.0:
            raise PatternError(
                f"swing_ankle_until must be in (0, 1] of the swing, got {self.swing_ankle_until!r}"
            )
        ramps = np.atleast_1d(np.asarray(self.human_blend_swing_ramp, dtype=float))
        if ramps.shape not in ((1,), (2,)) or not np.all(ramps > 0.0):
            raise PatternError(
                "human_blend_swing_ramp must be > 0 s, or a pair (after the lift-off, before "
                f"the touchdown) of them, got {self.human_blend_swing_ramp!r}"
            )


@dataclass
class RetargetedPattern:
    """A walking pattern for the 12 leg joints of robian16 (contract.LEG_JOINTS order).

    evaluate(t) gives (q, qd, qdd) [rad, rad/s, rad/s^2] from a C2 cubic spline
    through the IK solutions on the plan grid (clamped: at rest at both ends), so
    velocities are continuous everywhere and qd, qdd are the spline's exact
    derivatives. Before the start and after the end the pattern holds still.
    """

    t: np.ndarray
    q: np.ndarray
    pelvis: np.ndarray
    com_plan: np.ndarray
    com_actual: np.ndarray
    zmp_ref_grid: np.ndarray
    zmp_plan: np.ndarray
    feet: dict[str, FootTrajectory]
    footsteps: list[Footstep]
    stages: tuple[tuple[str, float, float], ...]
    params: WalkParams
    geometry: LegGeometry
    options: PlanOptions
    report: dict[str, Any] = field(default_factory=dict)
    joint_names: tuple[str, ...] = LEG_JOINTS
    #: Multibody ZMP along the plan (N, 2) [m] (MuJoCo inverse dynamics), if computed.
    zmp_multibody: np.ndarray | None = None

    def __post_init__(self) -> None:
        spl = CubicSpline(self.t, self.q, axis=0, bc_type="clamped")
        self._c = np.ascontiguousarray(spl.c)  # (4, N-1, 12), highest power first
        self._dt = float(self.t[1] - self.t[0])
        self._spl = spl

    @property
    def t_end(self) -> float:
        """Last time of the plan [s]."""
        return float(self.t[-1])

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Leg joint laws at time t [s]: q [rad], qd [rad/s], qdd [rad/s^2], each (12,)."""
        t0 = self.t[0]
        if t <= t0 or t >= self.t[-1]:
            z = np.zeros(12)
            return (self.q[0] if t <= t0 else self.q[-1]).copy(), z, z.copy()
        i = min(int((t - t0) / self._dt), len(self.t) - 2)
        tau = t - self.t[i]
        c3, c2, c1, c0 = self._c[:, i]
        q = ((c3 * tau + c2) * tau + c1) * tau + c0
        qd = (3.0 * c3 * tau + 2.0 * c2) * tau + c1
        qdd = 6.0 * c3 * tau + 2.0 * c2
        return q, qd, qdd

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised evaluate for times t (M,) [s]: three (M, 12) arrays."""
        tt = np.clip(t, self.t[0], self.t[-1])
        return self._spl(tt), self._spl(tt, 1), self._spl(tt, 2)

    def _interp(self, arr: np.ndarray, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.t, arr[:, k]) for k in range(arr.shape[1])])

    def zmp_ref(self, t: float) -> np.ndarray:
        """Reference ZMP (x, y) [m] at time t [s]."""
        return self._interp(self.zmp_ref_grid, t)

    def com(self, t: float) -> np.ndarray:
        """Planned whole-body CoM (x, y, z) [m] at time t [s]."""
        return self._interp(self.com_plan, t)

    def pelvis_position(self, t: float) -> np.ndarray:
        """Planned pelvis origin (x, y, z) [m], pelvis upright, at time t [s]."""
        return self._interp(self.pelvis, t)

    def stage_at(self, t: float) -> str:
        """Name of the schedule stage at time t [s]."""
        for name, a, b in self.stages:
            if a <= t < b:
                return name
        return self.stages[-1][0]


# ---------------------------------------------------------------------------
# Parameters from the human laws
# ---------------------------------------------------------------------------
def human_gait_features(gait: Any, geom: LegGeometry) -> dict[str, float]:
    """Step length [m], swing ankle lift [m] and swing foot pitch extremes [rad] of the
    human laws replayed on Robian's legs (joint angles are scale-free, so forward
    kinematics on Robian's thigh and shank scales the lengths), pelvis upright.

    Evaluated over the first established cycle (gait.cycle_start, one gait.period):
    step_length is the largest fore-aft ankle distance, ankle_lift the swing ankle's
    highest point above the stance ankle, toe_off_pitch / heel_strike_pitch the largest
    heel-up / toe-up foot pitch.
    """
    names = list(gait.joint_names)
    t0 = float(getattr(gait, "cycle_start", 2.4))
    period = float(gait.period)
    t = np.linspace(t0, t0 + period, 241)
    qh = np.array([np.asarray(gait.evaluate(float(x))[0]) for x in t])
    n = len(t)
    eye = np.broadcast_to(np.eye(3), (n, 3, 3))
    out = {}
    pos, pitch = {}, {}
    for side in ("left", "right"):
        cols = [names.index(f"{side}_{j}") for j in _SUFFIXES]
        ankle, rf = leg_fk(geom, side, np.zeros((n, 3)), eye, qh[:, cols])
        pos[side], pitch[side] = ankle, np.arctan2(rf[:, 0, 2], rf[:, 0, 0])
    out["step_length"] = float(np.max(np.abs(pos["left"][:, 0] - pos["right"][:, 0])))
    out["ankle_lift"] = float(np.max(np.abs(pos["left"][:, 2] - pos["right"][:, 2])))
    both = np.r_[pitch["left"], pitch["right"]]
    out["toe_off_pitch"] = float(np.max(both))
    out["heel_strike_pitch"] = float(-np.min(both))
    out["period"] = period
    return out


def params_from_gait(gait: Any, geom: LegGeometry, base: WalkParams | None = None) -> WalkParams:
    """WalkParams from the human laws: their timing, their step and foot-pitch profile
    scaled to Robian (human_gait_features), each capped by what the ZMP plan allows.

    step_time = period / 2; n_steps: two per established cycle of gait's schedule (base's
    when the gait has no stage table); step_length = min(human, base.step_length) -- the human step
    on Robian's legs (~0.43 m) is longer than the legs reach with the stance knee at
    most 35 deg (max_step_length, ~0.31 m), so the cap is the prototype's 0.25 m, which
    walked; toe_off_pitch and heel_strike_pitch likewise (the human's ~69 deg heel-up
    and ~20 deg toe-up are capped at base's: 20 and 5 deg by default, as more heel rise
    tipped robian16 at lift-off; footsteps.HUMANLIKE has 45 and 10 deg). The double
    support stays at the prototype's 20 % per step (the laws do not say when a foot is
    loaded), the clearance at base's 5 cm (the human swing ankle rises higher, ~0.12 m
    on Robian's legs, but the sole's clearance is what matters and it is a few cm in humans).
    """
    p = base or WalkParams()
    f = human_gait_features(gait, geom)
    step_time = f["period"] / 2.0
    n_steps = p.n_steps
    stages = {st.name: st for st in getattr(gait, "stages", ())}
    if "cycles" in stages:  # two steps per established cycle: 4 in the paper's schedule
        cyc = stages["cycles"]
        n_steps = int(round((cyc.t1 - cyc.t0) / step_time))
    return replace(
        p,
        step_time=step_time,
        n_steps=n_steps,
        step_length=min(f["step_length"], p.step_length),
        first_step_length=min(f["step_length"], p.step_length) / 2.0,
        toe_off_pitch=min(f["toe_off_pitch"], p.toe_off_pitch),
        heel_strike_pitch=min(f["heel_strike_pitch"], p.heel_strike_pitch),
    )


def max_step_length(geom: LegGeometry, opts: PlanOptions) -> float:
    """Longest foot-to-foot step [m] the legs reach with the stance knee <= knee_max.

    In double support each leg spans half the step with the knee at least knee_min;
    the pelvis then sits at most sqrt(L(knee_min)^2 - (step/2)^2) above the ankles,
    and the stance leg under a pelvis that low bends by knee_for_distance of that.
    """
    reach = geom.hip_to_ankle(opts.knee_min)
    low = geom.hip_to_ankle(opts.knee_max)
    return 2.0 * math.sqrt(max(reach**2 - low**2, 0.0))


def validate_params(params: WalkParams, geom: LegGeometry, opts: PlanOptions) -> None:
    """Raise PatternError naming the limit when no ZMP-consistent plan can follow params."""
    if not 0.5 <= params.swing_forward_share <= 1.0:
        raise PatternError(
            f"swing_forward_share = {params.swing_forward_share} is outside [0.5, 1]: the "
            "foot must travel forward over at least half of its swing"
        )
    lim = max_step_length(geom, opts)
    for name in ("step_length", "first_step_length"):
        v = getattr(params, name)
        if not 0.0 <= v <= lim:
            raise PatternError(
                f"{name} = {v:.3f} m is outside [0, {lim:.3f}] m: a longer step than "
                f"{lim:.3f} m is beyond what the legs (thigh {geom.thigh:.4f} m, shank "
                f"{geom.shank:.4f} m) reach with the stance knee at most "
                f"{math.degrees(opts.knee_max):.0f} deg"
            )
    if not 0.3 <= params.step_time <= 1.5:
        raise PatternError(f"step_time = {params.step_time} s is outside [0.3, 1.5] s")
    if not 0.05 <= params.double_support <= 0.6:
        raise PatternError(
            f"double_support = {params.double_support} is outside [0.05, 0.6] of a step"
        )
    t_ds = params.step_time * params.double_support
    if not 0.0 <= params.pre_swing < t_ds:
        raise PatternError(
            f"pre_swing = {params.pre_swing} s must be in [0, {t_ds:.3f}) s: the heel can "
            f"rise only while the other foot is on the ground (double support "
            f"{params.double_support:.0%} of {params.step_time} s)"
        )
    if not 0.005 <= params.clearance <= 0.15:
        raise PatternError(f"clearance = {params.clearance} m is outside [0.005, 0.15] m")
    if params.step_width is not None and not (geom.foot_width + 0.01 <= params.step_width <= 0.4):
        raise PatternError(
            f"step_width = {params.step_width} m is outside [{geom.foot_width + 0.01:.3f}, "
            f"0.4] m (feet would overlap or the hips could not reach)"
        )
    if not 0 <= params.zmp_roll <= geom.foot_length / 2 - opts.zmp_margin:
        raise PatternError(
            f"zmp_roll = {params.zmp_roll} m is outside [0, "
            f"{geom.foot_length / 2 - opts.zmp_margin:.3f}] m (sole half length minus margin)"
        )


# ---------------------------------------------------------------------------
# Planner
# ---------------------------------------------------------------------------
def _pelvis_height(
    t: np.ndarray,
    pel_xy: np.ndarray,
    feet: dict[str, FootTrajectory],
    geom: LegGeometry,
    opts: PlanOptions,
) -> np.ndarray:
    """Smooth pelvis height [m] as high as the legs allow with knee >= knee_min.

    The upper bound at each sample is the lower of the two legs' reach (from the
    current pelvis xy and the feet); the curve maximises the mean height under it
    with bounded vertical acceleration.
    """
    reach = geom.hip_to_ankle(opts.knee_min)
    bound = np.full(len(t), np.inf)
    for side in ("left", "right"):
        sign = 1.0 if side == "left" else -1.0
        hx = pel_xy[:, 0] + geom.hip_offset_x
        hy = pel_xy[:, 1] + sign * geom.hip_spacing / 2
        a = feet[side].pos
        rho2 = (hx - a[:, 0]) ** 2 + (hy - a[:, 1]) ** 2
        zmax = a[:, 2] + np.sqrt(np.maximum(reach**2 - rho2, 1e-6)) + geom.hip_offset_z
        bound = np.minimum(bound, zmax)
    # The curve: a cubic B-spline (knots every height_knot seconds, so z'' is continuous)
    # as high as possible on average (an LP, scipy HiGHS) under the bound, with
    # |z''| <= height_acc and at rest at both ends.
    n = len(t)
    t_end = float(t[-1])
    nk = max(4, int(round(t_end / opts.height_knot)))
    inner = np.linspace(0.0, t_end, nk + 1)
    knots = np.r_[[0.0] * 3, inner, [t_end] * 3]
    nb = len(knots) - 4
    # Sparse, as HiGHS takes them: dense, the three (n, nb) blocks grow with the square of
    # the walk's length (100 cycles: 24,921 samples x 2,495 basis functions, 1.5 GB for
    # A_ub alone; 300 cycles, 13 GB, got the planner killed). The same non-zeros as the
    # dense matrices had, so HiGHS gets the same problem, bit for bit.
    basis = BSpline.design_matrix(np.clip(t, 0.0, t_end), knots, 3).tocsc()
    basis.eliminate_zeros()
    basis.sort_indices()
    dd = _second_derivative_matrix(t, knots)
    ub = bound - 1e-4
    a_ub = sparse.vstack([basis, dd, -dd], format="csc")
    b_ub = np.r_[ub, np.full(n, opts.height_acc), np.full(n, opts.height_acc)]
    eq = np.zeros((4, nb))
    eq[0, 0], eq[0, 1] = 1, -1
    eq[1, 1], eq[1, 2] = 1, -1
    eq[2, -1], eq[2, -2] = 1, -1
    eq[3, -2], eq[3, -3] = 1, -1
    res = linprog(
        -_column_sums(basis),
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=eq,
        b_eq=np.zeros(4),
        bounds=[(None, None)] * nb,
        method="highs",
    )
    if not res.success:
        raise PatternError(
            f"no pelvis height curve stays under the legs' reach with |z''| <= "
            f"{opts.height_acc} m/s^2: {res.message}"
        )
    return _rows_times(basis.tocsr(), res.x)


def _second_derivative_matrix(t: np.ndarray, knots: np.ndarray, k: int = 3) -> sparse.csc_array:
    """(len(t), nb) sparse matrix of the second derivative [1/s^2] of each B-spline basis
    function of knots (degree k) at the times t [s]: each evaluated on its support only
    (knots[j] .. knots[j + k + 1]), where the dense evaluation had its non-zeros."""
    nb = len(knots) - k - 1
    rows, cols, vals = [], [], []
    for j in range(nb):
        lo, hi = np.searchsorted(t, (knots[j], knots[j + k + 1]), side="left")
        hi = min(len(t), hi + 1)  # the support's closed right end
        coef = np.zeros(nb)
        coef[j] = 1.0
        v = BSpline(knots, coef, k).derivative(2)(t[lo:hi])
        keep = v != 0.0
        rows.append(np.arange(lo, hi)[keep])
        cols.append(np.full(int(keep.sum()), j))
        vals.append(v[keep])
    m = sparse.csc_array(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(len(t), nb),
    )
    m.sort_indices()
    return m


def _column_sums(m: sparse.csc_array) -> np.ndarray:
    """Each column's sum, its entries added in row order from 0 (what numpy's sum over
    axis 0 of the dense matrix does: adding its zeros changes no bit)."""
    out = np.zeros(m.shape[1])
    for j in range(m.shape[1]):
        col = m.data[m.indptr[j] : m.indptr[j + 1]]
        out[j] = np.cumsum(col)[-1] if len(col) else 0.0
    return out


def _rows_times(m: sparse.csr_array, x: np.ndarray, rows: int = 4096) -> np.ndarray:
    """m @ x through dense blocks of rows: the dense product's own arithmetic (BLAS),
    without the whole dense matrix in memory."""
    return np.concatenate([m[i : i + rows].toarray() @ x for i in range(0, m.shape[0], rows)])


def _smooth(t: np.ndarray, y: np.ndarray, knot: float) -> np.ndarray:
    """Least-squares cubic spline of y(t) with knots every `knot` seconds, at rest at the ends."""
    t_end = float(t[-1])
    inner = np.linspace(0.0, t_end, max(4, int(round(t_end / knot))) + 1)
    knots = np.r_[[0.0] * 3, inner, [t_end] * 3]
    return make_lsq_spline(t, y, knots, k=3)(t)


def _ik_all(geom: LegGeometry, pelvis: np.ndarray, feet: dict[str, FootTrajectory]) -> np.ndarray:
    n = len(pelvis)
    eye = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    ql = leg_ik(geom, "left", pelvis, eye, feet["left"].pos, rot_y(feet["left"].pitch))
    qr = leg_ik(geom, "right", pelvis, eye, feet["right"].pos, rot_y(feet["right"].pitch))
    return np.hstack([ql, qr])


def standing_legs() -> np.ndarray:
    """Leg angles [rad] of robian_sim's neutral standing state (the simulator's reset)."""
    m = build_model("robian16")
    qpos, _ = standing_state(m)
    return np.array([qpos[m.jnt_qposadr[m.joint(n).id]] for n in LEG_JOINTS])


def _blend_from(
    q_start: np.ndarray,
    t: np.ndarray,
    q: np.ndarray,
    pelvis: np.ndarray,
    com_plan: np.ndarray,
    feet: dict[str, FootTrajectory],
    geom: LegGeometry,
    model: Any,
    t_blend: float,
):
    """Positioning from q_start: q = q_start + (q_pattern - q_start) s(t / t_blend).

    Like the human laws' positioning (neutral stance -> initial posture), slow and in
    double stance (the pattern itself barely moves then: the LQ's preview starts the
    weight shift a few millimetres early); the pelvis follows from the left leg's
    forward kinematics and the planned CoM is the robot's own over this blend.
    """
    m = t < t_blend
    s = smoothstep(t[m] / t_blend)[:, None]
    q = q.copy()
    q[m] = q_start + (q[m] - q_start) * s
    eye = np.broadcast_to(np.eye(3), (int(m.sum()), 3, 3))
    ankle, _ = leg_fk(geom, "left", np.zeros((int(m.sum()), 3)), eye, q[m, :6])
    pelvis = pelvis.copy()
    pelvis[m] = feet["left"].pos[m] - ankle
    com_act = model.com(pelvis, q)
    com_plan = com_plan.copy()
    com_plan[m] = com_act[m]
    return q, pelvis, com_plan, com_act


#: The walk's options (robian16's gait_player and zmp_controller, `robian gait export`):
#: the swinging legs copy the human hip and knee laws over the established cycles, ramped
#: in over 0.15 s after each lift-off and out over 0.18 s before each touchdown, and the
#: legs straighten to 6.5 deg (knee_min) where the plan lets them, so the pelvis rides higher
#: and the trailing hip extends further. Measured on the default walk (docs/architecture.md,
#: "Legs closer to the human laws"): hip r 0.85 -> 0.95, knee r 0.52 -> 0.90, still standing,
#: ZMP >= 10 mm inside the soles 95 -> 96 % of the cycles. The touchdown ramp sets the hip
#: and the balance: 0.16 s and shorter, a 30 kg body falls; a blend of the stance legs falls.
#: Over the first half of each swing the ankle moves toward the human one as far as the sole
#: stays 20 mm up (clear_swing_ankle): ankle r -0.03 -> 0.27, the rest unchanged; with 30 mm
#: the sole strikes the ground in mid-swing (the walk is chaotic there), 15 mm touches it
#: just after the lift-off.
WALK_OPTIONS = PlanOptions(
    knee_min=math.radians(6.5),
    human_blend=(1.0, 1.0, 0.0),
    human_blend_swing_only=True,
    human_blend_swing_ramp=(0.15, 0.18),
    swing_ankle_clearance=0.020,
    swing_ankle_until=0.5,
)


#: The walk's parameters before the human laws cap them (params_from_gait's base): the heel
#: rises to 30 deg at the toe-off (WalkParams' 20; the human foot's 50-60). With the swing
#: ankle's clearance blend the higher heel leaves the early swing's ankle more room: ankle r
#: 0.27 -> 0.30, stance knee 34.3 -> 33.3 deg, hip r 0.951 -> 0.952, knee r 0.89 -> 0.91;
#: the price: ZMP share 96 -> 94 % of the cycles. 35 deg gets ankle r 0.35 and 33.0 deg,
#: but a 26.9 kg / 1.31 m body falls in its tenth cycle with it (docs/architecture.md,
#: "The stance legs and the swing ankle, as optimisations").
WALK_TOE_OFF_PITCH_DEG = 30.0
#: The walk's WalkParams (the toe-off pitch above; no tie to the fall criterion's 30 deg).
WALK_PARAMS = WalkParams(toe_off_pitch=math.radians(WALK_TOE_OFF_PITCH_DEG))


def walk_pattern(gait: Any) -> RetargetedPattern:
    """The walk's retargeted pattern of the human laws gait (retarget with WALK_OPTIONS,
    its parameters from gait on WALK_PARAMS)."""
    params = (
        WALK_PARAMS if gait is None else params_from_gait(gait, robian16_geometry(), WALK_PARAMS)
    )
    return retarget(gait, params=params, options=WALK_OPTIONS)


def blend_human(
    t: np.ndarray,
    q: np.ndarray,
    gait: Any,
    stages: tuple[tuple[str, float, float], ...],
    weights: tuple[float, float, float],
    ramp_s: float,
    swing: dict[str, np.ndarray] | None = None,
    swing_ramp_s: float | tuple[float, float] = 0.1,
) -> np.ndarray:
    """q (N, 12) [rad] on the plan grid t (N,) [s] with each leg's sagittal joints moved
    toward the human laws: q + w s(t) (q_human - q), w per joint (hip, knee, ankle pitch,
    in [0, 1]), s(t) 1 over the schedule's established cycles and ramped (smoothstep over
    ramp_s [s]) before and after them, 0 elsewhere, so that the launch and the stop stay
    the ZMP-consistent plan. gait: the human laws (evaluate(t) -> (q, qd, qdd),
    joint_names)."""
    if gait is None:
        raise PatternError("human_blend needs the human laws (gait), got None")
    c0, c1 = next((a, b) for name, a, b in stages if name == "cycles")
    s = np.zeros_like(t)
    s[(t >= c0) & (t <= c1)] = 1.0
    up = (t > c0 - ramp_s) & (t < c0)
    s[up] = smoothstep((t[up] - (c0 - ramp_s)) / ramp_s)
    down = (t > c1) & (t < c1 + ramp_s)
    s[down] = smoothstep((c1 + ramp_s - t[down]) / ramp_s)
    names = list(gait.joint_names)
    live = s > 0
    qh = np.array([np.asarray(gait.evaluate(float(x))[0]) for x in t[live]])
    q = q.copy()
    for side_i, side in enumerate(("left", "right")):
        sl = s[live]
        if swing is not None:
            sl = sl * _swing_window(t, swing[side], swing_ramp_s)[live]
        for (jn, j), w in zip(SAGITTAL.items(), weights, strict=True):
            if w == 0.0:
                continue
            col = 6 * side_i + j
            h = qh[:, names.index(f"{side}_{jn}")]
            q[live, col] += w * sl * (h - q[live, col])
    return q


#: Plan samples (5 ms each) either side over which the swing ankle's share is eroded and
#: averaged (clear_swing_ankle): it never exceeds a neighbour's limit, and it has no steps.
_ERODE = 2


def sole_heights(
    geom: LegGeometry, side: str, pelvis: np.ndarray, q_leg: np.ndarray
) -> np.ndarray:
    """(N, 2) heights [m] of the sole's toe and heel edges (its sagittal ends, on the
    centre line) of one leg with angles q_leg (N, 6) [rad] under an upright pelvis (N, 3)."""
    n = len(pelvis)
    eye = np.broadcast_to(np.eye(3), (n, 3, 3))
    ankle, rf = leg_fk(geom, side, pelvis, eye, q_leg)
    out = np.empty((n, 2))
    for k, dx in enumerate((geom.foot_length / 2, -geom.foot_length / 2)):
        corner = np.array([geom.foot_center_x + dx, 0.0, -geom.ankle_height])
        out[:, k] = ankle[:, 2] + rf[:, 2, :] @ corner
    return out


def clear_swing_ankle(
    t: np.ndarray,
    q: np.ndarray,
    gait: Any,
    stages: tuple[tuple[str, float, float], ...],
    pelvis: np.ndarray,
    feet: dict[str, FootTrajectory],
    geom: LegGeometry,
    clearance: float,
    ramp_s: float,
    until: float = 0.5,
) -> np.ndarray:
    """q (N, 12) [rad] with each swinging ankle moved toward the human ankle law as far as
    the sole stays clearance [m] above the ground, per plan sample (a one-variable
    constrained least squares: the share w in [0, 1], on a 0.05 grid, of q_human - q, the
    largest that keeps both sole ends that high, or no lower than the plan's own), eroded
    and averaged over +/- _ERODE samples so that it never exceeds a neighbour's limit;
    over the established cycles (ramped over ramp_s [s]) and the first share until of
    each swing (ramped out over 0.05 s), 0 in stance. The foot leaves and lands where the
    plan puts it: at the lift-off the toe is on the ground, so the share is 0 there.

    Why: the ankle's r is made of the early swing, where the human ankle plantarflexes to
    +12 deg while the IK's keeps -20 (docs/architecture.md,
    "The ankle: what its r is made of"); the swing blend's human hip and knee already lift
    the sole there."""
    if gait is None:
        raise PatternError("swing_ankle_clearance needs the human laws (gait), got None")
    c0, c1 = next((a, b) for name, a, b in stages if name == "cycles")
    cyc = np.clip(np.minimum((t - (c0 - ramp_s)) / ramp_s, (c1 + ramp_s - t) / ramp_s), 0, 1)
    cyc = smoothstep(cyc)
    names = list(gait.joint_names)
    q = q.copy()
    grid = np.linspace(0.0, 1.0, 21)
    for side_i, side in enumerate(("left", "right")):
        live = np.flatnonzero(~feet[side].contact & (cyc > 0))
        if len(live) == 0:
            continue
        col = 6 * side_i + SAGITTAL["ankle_pitch"]
        h = np.array(
            [gait.evaluate(float(x))[0][names.index(f"{side}_ankle_pitch")] for x in t[live]]
        )
        leg = q[live, 6 * side_i : 6 * side_i + 6]
        floor = np.minimum(sole_heights(geom, side, pelvis[live], leg), clearance)
        share = np.zeros(len(live))
        alive = np.ones(len(live), dtype=bool)  # every smaller share kept the sole up
        for w in grid[1:]:
            trial = leg.copy()
            trial[:, 4] += w * (h - trial[:, 4])
            ok = np.all(sole_heights(geom, side, pelvis[live], trial) >= floor - 1e-9, axis=1)
            alive &= ok
            share[alive] = w
        full = np.zeros(len(t))
        full[live] = share
        k = _ERODE
        pad = np.r_[np.zeros(k), full, np.zeros(k)]
        win = np.lib.stride_tricks.sliding_window_view(pad, 2 * k + 1)
        eroded = win.min(axis=1)
        pad = np.r_[np.zeros(k), eroded, np.zeros(k)]
        smooth = np.lib.stride_tricks.sliding_window_view(pad, 2 * k + 1).mean(axis=1)
        wgt = smooth[live] * cyc[live]
        # ramped out (over 0.05 s) by the share `until` of each swing
        d = np.diff(np.concatenate([[0], (~feet[side].contact).astype(int), [0]]))
        early = np.zeros(len(t))
        for a, b in zip(np.where(d == 1)[0], np.where(d == -1)[0], strict=True):
            t_out = t[a] + until * (t[b - 1] - t[a])
            early[a:b] = smoothstep((t_out - t[a:b]) / 0.05 + 1.0)
        wgt = wgt * early[live]
        q[live, col] += wgt * (h - q[live, col])
    return q


def _swing_window(
    t: np.ndarray, swing: np.ndarray, ramp_s: float | tuple[float, float]
) -> np.ndarray:
    """(N,) 1 inside each swing (swing: (N,) bool) at least ramp_s [s] from its lift-off
    and touchdown (a pair: (after the lift-off, before the touchdown) [s]), smoothstep
    ramps from 0 at both ends, 0 in stance: the foot leaves and lands where the plan puts
    it."""
    r_in, r_out = (ramp_s, ramp_s) if np.isscalar(ramp_s) else ramp_s
    out = np.zeros_like(t)
    d = np.diff(np.concatenate([[0], swing.astype(int), [0]]))
    for a, b in zip(np.where(d == 1)[0], np.where(d == -1)[0], strict=True):
        ta, tb = t[a], t[b - 1]
        half = 0.5 * (tb - ta)
        ri, ro = min(r_in, half), min(r_out, half)
        if ri <= 0 or ro <= 0:
            continue
        tt = t[a:b]
        out[a:b] = smoothstep((tt - ta) / ri) * smoothstep((tb - tt) / ro)
    return out


def default_com_model(geom: LegGeometry):
    """MujocoCoM of robian_sim's robian16 if it can be built, else the LumpedCoM draft."""
    try:
        return MujocoCoM(build_model("robian16"), LEG_JOINTS)
    except Exception:  # noqa: BLE001 - any failure to build falls back to the draft model
        return LumpedCoM(geom)


def retarget(
    gait: Any = None,
    geometry: LegGeometry | None = None,
    params: WalkParams | None = None,
    com_model: Any = None,
    options: PlanOptions | None = None,
    stages: tuple[tuple[str, float, float], ...] = DEFAULT_STAGES,
    start_posture: Any = "standing",
) -> RetargetedPattern:
    """Build the retargeted walking pattern.

    gait: human laws (robian_sim.gait.GaitLaws) giving the step timing, or None for
    the normative defaults (1.2 s period, 20 % double support per step, the prototype's);
    geometry: leg lengths (None: robian16's, else the prototype's); params: walk
    parameters overriding the ones taken from gait; com_model: object with
    com(pelvis (N, 3), q (N, 12)) -> (N, 3) (None: MuJoCo robian16, else a lumped
    draft); options: numerical choices. Raises PatternError (naming the limit) if the
    steps or timing cannot be followed by a ZMP-consistent plan.
    """
    geom = geometry or robian16_geometry()
    opts = options or PlanOptions()
    if params is None:
        params = params_from_gait(gait, geom) if gait is not None else WalkParams()
    validate_params(params, geom, opts)
    if gait is not None and hasattr(gait, "stages"):
        stages = tuple((st.name, float(st.t0), float(st.t1)) for st in gait.stages)
    steps, start = plan_footsteps(params, geom, stages)
    dt = opts.dt
    t = np.round(np.arange(0.0, stages[-1][2] + dt / 2, dt), 9)
    feet = foot_trajectories(t, steps, start, params, geom)
    zref = zmp_reference(t, steps, start, params, geom, stages)
    model = com_model if com_model is not None else default_com_model(geom)
    # plan in the g the robot walks in: the CoM model's own where it is a MuJoCo model
    g = model_gravity(model.model) if isinstance(model, MujocoCoM) else GRAVITY_MPS2
    if isinstance(start_posture, str):
        if start_posture != "standing":
            raise PatternError(
                f"start_posture must be 'standing', None or 12 angles, got {start_posture!r}"
            )
        start_posture = standing_legs()
    if start_posture is not None and np.shape(start_posture) != (12,):
        raise PatternError(
            f"start_posture needs 12 leg angles, got shape {np.shape(start_posture)}"
        )

    n = len(t)
    pelvis = np.zeros((n, 3))
    pelvis[:, :2] = zref
    pelvis[:, 2] = geom.hip_to_ankle(opts.knee_min) + geom.ankle_height + geom.hip_offset_z
    c_xy = zref.copy()
    z_plan = None
    for _ in range(opts.iterations):
        pelvis[:, 2] = _pelvis_height(t, pelvis[:, :2], feet, geom, opts)
        q = _ik_all(geom, pelvis, feet)
        com_act = model.com(pelvis, q)
        # The planned CoM height: the robot's, smoothed (least-squares cubic spline,
        # knots every height_knot) so the swinging legs' small jerks stay out of the LQ.
        z_plan = _smooth(t, com_act[:, 2], opts.height_knot)
        try:
            c_xy = plan_com(zref, z_plan, dt, g=g)
        except ValueError as e:
            raise PatternError(f"no cart-table CoM for steps of {params.step_time} s: {e}") from e
        for _ in range(5):  # move the pelvis until the whole-body CoM is on the plan
            pelvis[:, :2] += c_xy - com_act[:, :2]
            q = _ik_all(geom, pelvis, feet)
            com_act = model.com(pelvis, q)
    # Second pass (Kajita et al. ICRA 2003, IV): the multibody ZMP of the robot along the
    # plan differs from the cart-table one (the swinging legs' angular momentum); plan a
    # CoM offset whose cart-table ZMP cancels that difference, and correct the pelvis.
    if isinstance(model, MujocoCoM):
        for _ in range(opts.multibody_passes):
            zmb = multibody_zmp(model.model, LEG_JOINTS, t, pelvis, q)
            mb_err = zmb - zref  # residual of the whole robot against the reference
            c_xy = c_xy + plan_com(-mb_err, z_plan, dt, g=g)
            for _ in range(5):
                pelvis[:, :2] += c_xy - com_act[:, :2]
                q = _ik_all(geom, pelvis, feet)
                com_act = model.com(pelvis, q)
    com_plan = np.column_stack([c_xy, z_plan])
    com_ik_error = float(np.max(np.linalg.norm(com_act - com_plan, axis=1)))
    if any(opts.human_blend):
        swing = None
        if opts.human_blend_swing_only:
            swing = {side: ~feet[side].contact for side in ("left", "right")}
        q = blend_human(
            t,
            q,
            gait,
            stages,
            opts.human_blend,
            opts.human_blend_ramp,
            swing=swing,
            swing_ramp_s=opts.human_blend_swing_ramp,
        )
        com_act = model.com(pelvis, q)
    if opts.swing_ankle_clearance is not None:
        q = clear_swing_ankle(
            t,
            q,
            gait,
            stages,
            pelvis,
            feet,
            geom,
            opts.swing_ankle_clearance,
            opts.human_blend_ramp,
            opts.swing_ankle_until,
        )
        com_act = model.com(pelvis, q)
    if start_posture is not None:
        q, pelvis, com_plan, com_act = _blend_from(
            np.asarray(start_posture, dtype=float),
            t,
            q,
            pelvis,
            com_plan,
            feet,
            geom,
            model,
            min(opts.start_blend, stages[0][2]),
        )
    zmp_plan = cart_table_zmp(com_plan[:, :2], com_plan[:, 2], dt, g=g)
    pat = RetargetedPattern(
        t=t,
        q=q,
        pelvis=pelvis,
        com_plan=com_plan,
        com_actual=com_act,
        zmp_ref_grid=zref,
        zmp_plan=zmp_plan,
        feet=feet,
        footsteps=steps,
        stages=tuple(stages),
        params=params,
        geometry=geom,
        options=opts,
    )
    pat.report = pattern_report(pat)
    # with a human blend the legs leave the ZMP-consistent plan by design (the moving
    # masses carry the difference); the CoM tolerance is the IK's, before the blend
    pat.report["com_error_ik_max_m"] = com_ik_error
    if isinstance(model, MujocoCoM):
        pat.zmp_multibody = multibody_zmp(model.model, LEG_JOINTS, t, pelvis, q)
        mg = zmp_margins(pat, pat.zmp_multibody)
        pat.report["zmp_margin_multibody_single_min_m"] = float(np.nanmin(mg["single"]))
        pat.report["zmp_multibody_vs_cart_table_max_m"] = float(
            np.max(np.linalg.norm(pat.zmp_multibody - pat.zmp_plan, axis=1))
        )
    if gait is not None:
        pat.report["human_features"] = human_gait_features(gait, geom)
    _check(pat)
    return pat


# ---------------------------------------------------------------------------
# Figures of merit
# ---------------------------------------------------------------------------
def support_phases(pat: RetargetedPattern) -> np.ndarray:
    """Per sample: "left" / "right" (single support on that foot), "double", "transfer".

    "double" is double stance in positioning/standing (and the held weight-shift
    start); "transfer" is a double-support transition between steps.
    """
    cl, cr = pat.feet["left"].contact, pat.feet["right"].contact
    al = np.isnan(pat.feet["left"].support[:, 0])  # in the air
    ar = np.isnan(pat.feet["right"].support[:, 0])
    out = np.where(cl & ar, "left", np.where(cr & al, "right", "transfer")).astype(object)
    first_lift = min(f.t_lift for f in pat.footsteps)
    last_land = max(f.t_land for f in pat.footsteps)
    pos_end = pat.stages[0][2]
    stop_end = [b for name, a, b in pat.stages if name == "stopping"][0]
    both = cl & cr
    out[both & ((pat.t <= pos_end) | (pat.t >= stop_end))] = "double"
    # Weight shift and final settling are transitions too (the ZMP travels between feet).
    out[both & (pat.t > pos_end) & (pat.t < first_lift)] = "transfer"
    out[both & (pat.t > last_land) & (pat.t < stop_end)] = "transfer"
    return out


def zmp_margins(pat: RetargetedPattern, zmp: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """ZMP distance inside the support [m] per sample: "single" on the stance sole
    (NaN elsewhere), "hull" inside the convex hull of both soles in contact."""
    zmp = pat.zmp_plan if zmp is None else zmp
    ph = support_phases(pat)
    g = pat.geometry
    single = np.full(len(pat.t), np.nan)
    for side in ("left", "right"):
        m = ph == side
        single[m] = rect_margin(zmp[m], pat.feet[side].pos[m], g)
    hull = np.full(len(pat.t), np.nan)
    m = (ph == "double") | (ph == "transfer")
    hull[m] = hull_margin(zmp[m], pat.feet, np.flatnonzero(m), g)
    return {"single": single, "hull": hull, "phase": ph}


def stance_knee(pat: RetargetedPattern, t0: float | None = None, t1: float | None = None):
    """Largest knee flexion [rad] of a foot in contact between t0 and t1 [s] (the walk)."""
    t0 = pat.stages[1][1] if t0 is None else t0
    t1 = [b for name, a, b in pat.stages if name == "stopping"][0] if t1 is None else t1
    w = (pat.t >= t0) & (pat.t <= t1)
    k = -np.inf
    for side, j in (("left", 3), ("right", 9)):
        m = w & pat.feet[side].contact
        k = max(k, float(np.max(pat.q[m, j])))
    return k


def pattern_report(pat: RetargetedPattern) -> dict[str, Any]:
    """The plan's numbers: step lengths, CoM height range, ZMP margins, knee bend, CoM error."""
    mg = zmp_margins(pat)
    walk = (pat.t >= pat.stages[1][1]) & (pat.t <= pat.stages[3][2])
    err = np.linalg.norm(pat.com_actual - pat.com_plan, axis=1)
    xs = sorted({(f.side, f.x1) for f in pat.footsteps}, key=lambda s: s[1])
    lengths = []
    x_other = {"left": 0.0, "right": 0.0}
    for f in pat.footsteps:
        lengths.append(round(f.x1 - x_other["right" if f.side == "left" else "left"], 4))
        x_other[f.side] = f.x1
    del xs
    return {
        "step_lengths_m": lengths,
        "distance_m": max(f.x1 for f in pat.footsteps),
        "com_height_range_m": (
            float(pat.com_plan[walk, 2].min()),
            float(pat.com_plan[walk, 2].max()),
        ),
        "pelvis_height_range_m": (
            float(pat.pelvis[walk, 2].min()),
            float(pat.pelvis[walk, 2].max()),
        ),
        "zmp_margin_single_min_m": float(np.nanmin(mg["single"])),
        "zmp_margin_hull_min_m": float(np.nanmin(mg["hull"])),
        "zmp_ref_error_max_m": float(np.max(np.abs(pat.zmp_plan - pat.zmp_ref_grid))),
        "stance_knee_max_deg": math.degrees(stance_knee(pat)),
        # over the IK-made part (the start posture may have straight knees)
        "knee_min_deg": math.degrees(
            float(np.min(pat.q[pat.t >= pat.options.start_blend][:, [3, 9]]))
        ),
        "com_error_max_m": float(np.max(err)),
        "com_lateral_sway_m": float(np.ptp(pat.com_plan[walk, 1]) / 2),
    }


def _check(pat: RetargetedPattern) -> None:
    r, o = pat.report, pat.options
    key = "zmp_margin_single_min_m"
    zmp = None
    if o.multibody_passes > 0 and pat.zmp_multibody is not None:
        key, zmp = "zmp_margin_multibody_single_min_m", pat.zmp_multibody
    if r[key] < o.zmp_margin:
        mg = zmp_margins(pat, zmp)["single"]
        k = int(np.nanargmin(mg))
        raise PatternError(
            f"the plan's {'multibody' if zmp is not None else 'cart-table'} ZMP comes within "
            f"{r[key] * 1e3:.1f} mm "
            f"of the stance sole's edge at t = {pat.t[k]:.3f} s (required: "
            f"{o.zmp_margin * 1e3:.0f} mm inside): steps of "
            f"{pat.params.step_time} s with {pat.params.double_support:.0%} double support are "
            f"too fast for a CoM at {r['com_height_range_m'][0]:.3f} m (pendulum time "
            f"constant {math.sqrt(r['com_height_range_m'][0] / GRAVITY_MPS2):.3f} s)"
        )
    if r["stance_knee_max_deg"] > math.degrees(o.knee_max) + 1e-6:
        raise PatternError(
            f"the stance knee bends {r['stance_knee_max_deg']:.1f} deg, more than knee_max = "
            f"{math.degrees(o.knee_max):.1f} deg: the CoM cannot rise fast enough between "
            f"double supports of steps of {pat.params.step_time} s (raise knee_max or "
            f"PlanOptions.height_acc, or lengthen the steps' time)"
        )
    if r.get("com_error_ik_max_m", r["com_error_max_m"]) > o.com_tol:
        raise PatternError(
            f"the whole-body CoM correction left {r['com_error_max_m'] * 1e3:.1f} mm of error "
            f"(tolerance {o.com_tol * 1e3:.1f} mm)"
        )


def human_likeness(pat: RetargetedPattern, gait: Any) -> dict[str, dict[str, float]]:
    """Correlation and RMS difference [deg] of the sagittal hip, knee and ankle laws of
    the pattern against the human laws, per established cycle and leg.

    gait: object with evaluate(t) -> (q, qd, qdd) and joint_names (robian_sim.gait).
    Keys: "cycle1/left_hip_pitch", ...; values {"corr": r, "rms_deg": d}.
    """
    names = list(gait.joint_names)
    cyc0, cyc1 = [(a, b) for name, a, b in pat.stages if name == "cycles"][0]
    period = 2.0 * pat.params.step_time
    out: dict[str, dict[str, float]] = {}
    k = 0
    c = cyc0
    while c + period <= cyc1 + 1e-9:
        k += 1
        tt = np.linspace(c, c + period, 241)
        qr = pat.evaluate_many(tt)[0]
        qh = np.array([np.asarray(gait.evaluate(float(x))[0]) for x in tt])
        for side_i, side in enumerate(("left", "right")):
            for jn, j in SAGITTAL.items():
                name = f"{side}_{jn}"
                a = qr[:, 6 * side_i + j]
                b = qh[:, names.index(name)]
                corr = float(np.corrcoef(a, b)[0, 1]) if np.std(a) > 0 and np.std(b) > 0 else 0.0
                out[f"cycle{k}/{name}"] = {
                    "corr": corr,
                    "rms_deg": math.degrees(float(np.sqrt(np.mean((a - b) ** 2)))),
                }
        c += period
    return out
