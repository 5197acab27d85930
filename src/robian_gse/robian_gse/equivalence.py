"""Dynamic equivalence (paper III.C, figures 6-8): the RPPP's wrench measured in MuJoCo.

The embedded RPPP (robian_sim.rppp_model.rppp_embedded_spec) is driven along given joint
laws (q, q', q'') and the wrench at the embedding site is read from MuJoCo's
force/torque sensors after inverse dynamics; it is *not* recomputed from the GSE's own
equations (that would be circular: rppp.wrench is what the GSE inverts). The comparison
with the realistic upper body's wrench is per component (all six): the RMS error
normalised by the reference's standard deviation, and the correlation.

Components are REP-103 [Fx Fy Fz Mx My Mz]; PAPER_NAMES says what each is in the paper's
axes (robian_msgs_py.axes). The GSE's four inputs U = [My, Fx, Fy, Fz] (paper) are the
ROS components GSE_INPUT_COMPONENTS; the other two (paper Mx, Mz) are the coupled ones.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from robian_msgs_py.contract import GAIT_PERIOD_S
from robian_sim.params import RpppParams
from robian_sim.rppp_model import SENSOR_FORCE, SENSOR_TORQUE, rppp_embedded_spec

COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
#: Each ROS component in the paper's axes (x forward, y up, z right).
PAPER_NAMES = {"Fx": "Fx", "Fy": "-Fz", "Fz": "Fy", "Mx": "Mx", "My": "-Mz", "Mz": "My"}
#: ROS components carrying the GSE's inputs My, Fx, Fy, Fz (paper): Mz, Fx, Fz, Fy.
GSE_INPUT_COMPONENTS = ("Fx", "Fy", "Fz", "Mz")
#: ROS components of the paper's coupled Mx (= k1 Fz) and Mz (= k2 Fx): Mx and My.
COUPLED_COMPONENTS = ("Mx", "My")
#: The paper's schedule (section II): positioning, launching, two walking cycles [s].
PAPER_STAGES = {
    "positioning": (0.0, 1.2),
    "launching": (1.2, 2.4),
    "walking": (2.4, 4.8),
}


def rppp_wrench_mujoco(
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    params: RpppParams,
    model: mujoco.MjModel | None = None,
) -> np.ndarray:
    """Wrench (N, 6) [N, N m] at the embedding site of the MuJoCo RPPP driven along (q, q', q'').

    q, qd, qdd: (N, 4) joint laws in RPPP_JOINTS order [rad, m, ...]; model: the embedded
    RPPP (default rppp_embedded_spec(params) compiled). Each sample: qpos, qvel, qacc
    set, mj_inverse, then the embedding force/torque sensors (the lower limbs' wrench
    on the RPPP, the /torso/wrench convention).
    """
    m = rppp_embedded_spec(params).compile() if model is None else model
    d = mujoco.MjData(m)
    fa = m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, SENSOR_FORCE)]
    ta = m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, SENSOR_TORQUE)]
    q, qd, qdd = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, qdd))
    if not (q.shape == qd.shape == qdd.shape) or q.shape[1] != m.nq:
        raise ValueError(
            f"q, qd, qdd must all be (N, {m.nq}); got {q.shape}, {qd.shape}, {qdd.shape}"
        )
    out = np.empty((len(q), 6))
    for k in range(len(q)):
        d.qpos[:], d.qvel[:], d.qacc[:] = q[k], qd[k], qdd[k]
        mujoco.mj_inverse(m, d)
        out[k, :3] = d.sensordata[fa : fa + 3]
        out[k, 3:] = d.sensordata[ta : ta + 3]
    return out


def _metrics(w: np.ndarray, ref: np.ndarray) -> dict[str, dict[str, float]]:
    res: dict[str, dict[str, float]] = {}
    for i, name in enumerate(COMPONENTS):
        e = w[:, i] - ref[:, i]
        sd = float(np.std(ref[:, i]))
        rms = float(np.sqrt(np.mean(e**2)))
        sw = float(np.std(w[:, i]))
        corr = (
            float(np.corrcoef(w[:, i], ref[:, i])[0, 1]) if sd > 0.0 and sw > 0.0 else float("nan")
        )
        res[name] = {
            "rms_error": rms,
            "ref_std": sd,
            "nrms": rms / sd if sd > 0.0 else float("nan"),
            "corr": corr,
            "paper": PAPER_NAMES[name],
        }
    return res


def equivalence_report(
    t: np.ndarray,
    wrench_ref: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    params: RpppParams,
    stages: dict[str, tuple[float, float]] | None = None,
    model: mujoco.MjModel | None = None,
) -> dict[str, Any]:
    """Compare the MuJoCo RPPP's wrench along (q, q', q'') with a reference wrench.

    t: (N,) times [s]; wrench_ref: (N, 6) realistic wrench, REP-103 [N, N m] (the
    /torso/wrench samples); q, qd, qdd: (N, 4) joint laws (the /gse/joint_command
    samples of the same stamps); stages: name -> (t0, t1) [s] windows (default
    PAPER_STAGES, skipped where they hold fewer than 3 samples).

    Returns {"n", "whole": {component: {rms_error, ref_std, nrms, corr, paper}},
    "stages": {name: same}, "wrench_rppp": (N, 6) array, "gse_inputs", "coupled"}.
    Rows with a non-finite value (ticks without a command) are left out and counted in
    "skipped".
    """
    t = np.asarray(t, dtype=float)
    ref = np.asarray(wrench_ref, dtype=float)
    q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
    n = len(t)
    if ref.shape != (n, 6) or q.shape != (n, 4) or qd.shape != (n, 4) or qdd.shape != (n, 4):
        raise ValueError(
            f"shapes: t {t.shape}, wrench_ref {ref.shape} (need (N, 6)), q {q.shape}, "
            f"qd {qd.shape}, qdd {qdd.shape} (need (N, 4)) with N = {n}"
        )
    ok = np.all(np.isfinite(ref), 1) & np.all(np.isfinite(np.hstack([q, qd, qdd])), 1)
    if ok.sum() < 3:
        raise ValueError(f"only {int(ok.sum())} complete samples of {n}; need at least 3")
    w = np.full((n, 6), np.nan)
    w[ok] = rppp_wrench_mujoco(q[ok], qd[ok], qdd[ok], params, model)
    report: dict[str, Any] = {
        "n": int(ok.sum()),
        "skipped": int(n - ok.sum()),
        "whole": _metrics(w[ok], ref[ok]),
        "stages": {},
        "wrench_rppp": w,
        "gse_inputs": list(GSE_INPUT_COMPONENTS),
        "coupled": list(COUPLED_COMPONENTS),
    }
    for name, (t0, t1) in (PAPER_STAGES if stages is None else stages).items():
        sel = ok & (t >= t0) & (t < t1)
        if sel.sum() >= 3:
            report["stages"][name] = _metrics(w[sel], ref[sel])
    return report


def periodicity(
    t: np.ndarray, q: np.ndarray, t_from: float, period: float = GAIT_PERIOD_S
) -> np.ndarray:
    """max over t >= t_from of |q(t + period) - q(t)| per joint (4,) [rad, m].

    t: (N,) uniformly sampled times [s]; q: (N, 4). The issue's criterion is this under
    2 % of the stroke in the established cycles.
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    dt = float(np.median(np.diff(t)))
    lag = int(round(period / dt))
    sel = np.flatnonzero(t >= t_from)
    sel = sel[sel + lag < len(t)]
    if len(sel) == 0:
        raise ValueError(
            f"no sample pair one period ({period} s) apart after t = {t_from} s "
            f"in [{t[0]}, {t[-1]}] s"
        )
    return np.abs(q[sel + lag] - q[sel]).max(axis=0)
