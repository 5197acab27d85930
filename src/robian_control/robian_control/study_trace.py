"""The ZMP margin and foot slip of a composed walk without a bag (robian study's figures).

A study runs its walks without recording (robian_control.study). SoleTrace, handed to the
composed runner as (part of) its on_tick, places the soles at every tick as the bag
evaluation does (robian_sim.sole_kinematics.sole_poses: forward kinematics of the pelvis
pose and joint positions that /odom and /joint_states carry, the foot wrenches that
/foot_contact/* carry), so walk_figures gives the walk summary's definitions
(robian_control.evaluation: the ZMP margin share, the slip per stance) for a run that
wrote nothing. The margin is scored against the sole outline of the body that ran
(support.sole_outline with the run's parameter file).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robian_control.evaluation import (
    STANCE_LOAD_FRACTION,
    body_weight,
    prosthesis_of_arrays,
    stance_slips_mm,
)
from robian_control.prosthesis_gait import fall_direction
from robian_control.support import margin_series, margin_share, sole_outline
from robian_control.zmp import ZMP_CUTOFF_HZ
from robian_msgs_py import contract
from robian_sim.gait.schedule import Stage, stage_span
from robian_sim.sole_kinematics import SolePoses, model_kind


class SoleTrace:
    """on_tick(sim, obs) of a composed run: the sole sites [m] and foot wrenches [N, N m] of
    every tick, for poses(). Never ends the run (returns False)."""

    def __init__(self) -> None:
        self._model = None
        self._data = None
        self.stamps: list[int] = []
        self.pos: dict[str, list[np.ndarray]] = {s: [] for s in contract.SIDES}
        self.rot: dict[str, list[np.ndarray]] = {s: [] for s in contract.SIDES}
        self.wrench: dict[str, list[np.ndarray]] = {s: [] for s in contract.SIDES}
        self.kind = ""
        # the joints' states and the pelvis orientation, for a prosthesis's figures
        # (prosthesis_figures: evaluation.prosthesis_of_arrays, as the bag's summary)
        self.joint_names: list[str] = []
        self.q: list[np.ndarray] = []
        self.qd: list[np.ndarray] = []
        self.effort: list[np.ndarray] = []
        self.quat: list[np.ndarray] = []

    def _setup(self, model, joint_names) -> None:
        import mujoco

        self._model = model
        self._data = mujoco.MjData(model)  # its own data: the simulation's is left alone
        qadr, cols = [], []
        for c, name in enumerate(joint_names):
            try:
                qadr.append(model.jnt_qposadr[model.joint(name).id])
                cols.append(c)
            except KeyError:
                continue  # as sole_kinematics: joints the model lacks are ignored
        self._qadr, self._cols = np.array(qadr), np.array(cols)
        self._free = model.jnt_qposadr[model.body_jntadr[model.body("pelvis").id]]
        self._sites = {s: model.site(f"{s}_foot_sole").id for s in contract.SIDES}
        self.kind = model_kind(joint_names)
        self.joint_names = list(joint_names)

    def __call__(self, sim, obs) -> bool:
        """Record the tick's observation obs of sim (robian_sim.sim_core)."""
        import mujoco

        if self._model is None:
            self._setup(sim.model, list(obs.joint_names))
        d, f = self._data, self._free
        d.qpos[f : f + 3] = obs.base_pos
        d.qpos[f + 3 : f + 7] = obs.base_quat_wxyz
        q = np.asarray(obs.q, dtype=float)[self._cols]
        d.qpos[self._qadr] = np.where(np.isfinite(q), q, 0.0)
        mujoco.mj_kinematics(self._model, d)
        self.stamps.append(int(obs.time_ns))
        for s, sid in self._sites.items():
            self.pos[s].append(d.site_xpos[sid].copy())
            self.rot[s].append(d.site_xmat[sid].reshape(3, 3).copy())
            self.wrench[s].append(np.asarray(obs.foot_wrench[s], dtype=float).copy())
        self.q.append(np.array(obs.q, dtype=float))
        self.qd.append(np.array(obs.qd, dtype=float))
        self.effort.append(np.array(obs.effort, dtype=float))
        self.quat.append(np.array(obs.base_quat_wxyz, dtype=float))
        return False

    def poses(self) -> SolePoses:
        """The recorded ticks as robian_sim.sole_kinematics.SolePoses (what sole_poses gives
        for the bag of the same run)."""
        st = np.array(self.stamps, dtype=np.int64)
        n = len(st)
        return SolePoses(
            stamps=st,
            t=st * 1e-9,
            pos={s: np.array(v).reshape(n, 3) for s, v in self.pos.items()},
            rot={s: np.array(v).reshape(n, 3, 3) for s, v in self.rot.items()},
            wrench={s: np.array(v).reshape(n, 6) for s, v in self.wrench.items()},
            mass=float(np.sum(self._model.body_mass)) if self._model is not None else 0.0,
            kind=self.kind,
        )


@dataclass(frozen=True)
class WalkFigures:
    """The walk summary's balance figures of one run: zmp_cycles / zmp_walk, the share [-]
    of the established cycles' / the walk's ticks with the ZMP >= support.ZMP_MARGIN_M
    inside the loaded soles (None: no tick in the window); max_slip_mm [mm], the largest
    horizontal travel of a loaded sole over one stance; stances, how many."""

    zmp_cycles: float | None
    zmp_walk: float | None
    max_slip_mm: float
    stances: int


def walk_figures(
    poses: SolePoses,
    stages: tuple[Stage, ...],
    params: dict | None = None,
    until_s: float | None = None,
) -> WalkFigures:
    """The figures of poses (SoleTrace.poses or a bag's sole_poses) over the windows of the
    schedule stages (GaitLaws.stages), the margin against the sole outline of params' body
    (a loaded parameter file; None: the shipped one). until_s [s]: when the run was to end;
    the ticks between its last one (a study's run stops at the fall) and until_s count as
    outside the sole, so that a walk that fell early does not score the few ticks it had
    (None: only the recorded ticks count, as in the walk summary)."""
    if poses.n < 2:
        return WalkFigures(None, None, 0.0, 0)
    outline = sole_outline(poses.kind, params)
    threshold = STANCE_LOAD_FRACTION * body_weight(poses)
    margin = margin_series(
        poses.t, poses.pos, poses.rot, poses.wrench, threshold, outline, ZMP_CUTOFF_HZ
    )
    t = poses.t
    if until_s is not None:
        dt = float(np.median(np.diff(t)))
        extra = t[-1] + dt * np.arange(1, int(round((until_s - t[-1]) / dt)) + 1)
        t = np.concatenate([t, extra])
        margin = np.concatenate([margin, np.full(len(extra), np.nan)])  # NaN: outside
    slips = stance_slips_mm(poses)
    walk = stage_span("launching", "stopping", stages=stages)
    return WalkFigures(
        zmp_cycles=margin_share(t, margin, stage_span("cycles", stages=stages)),
        zmp_walk=margin_share(t, margin, walk),
        max_slip_mm=max(slips) if slips else 0.0,
        stances=len(slips),
    )


#: The prosthesis figures of a study's row (StudyRow's fields of the same names; None: the
#: run has no prosthesis, or the side had no complete stance, or the walk did not fall):
#: stances_p / _s, the complete stances of the prosthetic / sound side; si_*_pct, Robinson's
#: symmetry index [%] of the stance time, the GRF peak, the step length and the ankle range;
#: grf_peak_p_bw / _s_bw [body weights], push_off_p_j / _s_j [J per stance], peak_power_p_w
#: / _s_w [W]; fell_towards, which way the pelvis went (e.g. "forward and to the sound side
#: (right)"). The walk summary's figures (robian_control.prosthesis_gait).
PROSTHESIS_FIELDS = (
    "stances_p",
    "stances_s",
    "si_stance_time_pct",
    "si_grf_peak_pct",
    "si_step_length_pct",
    "si_ankle_range_pct",
    "grf_peak_p_bw",
    "grf_peak_s_bw",
    "push_off_p_j",
    "push_off_s_j",
    "peak_power_p_w",
    "peak_power_s_w",
    "fell_towards",
)


def prosthesis_figures(trace: SoleTrace, side: str, fell_at_s: float | None) -> dict:
    """The walk summary's prosthesis figures (evaluation.prosthesis_of_arrays, the same
    stances and definitions as for the run's bag) of a traced composed run with a prosthesis
    on side ("left" | "right"), read until fell_at_s [s] (None: it stood), flattened into
    PROSTHESIS_FIELDS (a figure the walk did not give, e.g. no complete prosthetic stance
    before the fall, is None: missing, never a number made up)."""
    poses = trace.poses()
    fig = prosthesis_of_arrays(
        poses,
        trace.joint_names,
        np.array(trace.q),
        np.array(trace.qd),
        np.array(trace.effort),
        side,
        fell_at_s,
    )
    p, s, si = fig["prosthetic"], fig["sound"], fig["symmetry_pct"]

    def num(v) -> float | None:
        return None if v is None or not np.isfinite(v) else float(v)

    return {
        "stances_p": p["stances"],
        "stances_s": s["stances"],
        "si_stance_time_pct": num(si["stance_time_s"]),
        "si_grf_peak_pct": num(si["grf_peak_bw"]),
        "si_step_length_pct": num(si["step_length_m"]),
        "si_ankle_range_pct": num(si["ankle_range_deg"]),
        "grf_peak_p_bw": num(p["grf_peak_bw"]),
        "grf_peak_s_bw": num(s["grf_peak_bw"]),
        "push_off_p_j": num(p["push_off_work_j"]),
        "push_off_s_j": num(s["push_off_work_j"]),
        "peak_power_p_w": num(p["peak_ankle_power_w"]),
        "peak_power_s_w": num(s["peak_ankle_power_w"]),
        "fell_towards": fell_towards(trace, fell_at_s, side),
    }


def fell_towards(trace: SoleTrace, fell_at_s: float | None, side: str | None = None) -> str | None:
    """Which way the pelvis of a traced run was tilted at its first fallen tick, fell_at_s
    [s] (prosthesis_gait.fall_direction's "towards", e.g. "to the left and forward"; side:
    the prosthetic side the lateral is named against, None for an intact body). None when
    the run stood or has no tick."""
    if fell_at_s is None or not trace.stamps:
        return None
    t = np.asarray(trace.stamps, dtype=np.int64) * 1e-9
    # the first tick at or after the fall (the run's last one if the fall closed it)
    k = int(np.argmax(t >= fell_at_s)) if t[-1] >= fell_at_s else len(t) - 1
    return fall_direction(trace.quat[k], side)["towards"]
