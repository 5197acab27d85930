"""Tabulating a retargeted pattern (for `robian gait export --pattern retargeted`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from robian_control.pattern.retarget import RetargetedPattern


def pattern_table(pattern: RetargetedPattern, rate: float = 500.0) -> tuple[list[str], np.ndarray]:
    """Header and rows of the pattern sampled at rate [Hz].

    Columns: t [s]; q_<joint> [rad], qd_<joint> [rad/s], qdd_<joint> [rad/s^2] for the 12
    leg joints (contract.LEG_JOINTS order); zmp_ref_x, zmp_ref_y, com_x, com_y, com_z,
    pelvis_x, pelvis_y, pelvis_z [m]; stage index (0 positioning .. 4 standing).
    """
    if not 1.0 <= rate <= 10000.0:
        raise ValueError(f"rate = {rate} Hz is outside [1, 10000] Hz")
    t = np.arange(0.0, pattern.t_end + 0.5 / rate, 1.0 / rate)
    q, qd, qdd = pattern.evaluate_many(t)
    grid = pattern.t

    def interp(a: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(t, grid, a[:, k]) for k in range(a.shape[1])])

    bounds = np.array([a for _, a, _ in pattern.stages[1:]])
    stage = np.searchsorted(bounds, t, side="right").astype(float)
    names = pattern.joint_names
    header = (
        ["t"]
        + [f"q_{n}" for n in names]
        + [f"qd_{n}" for n in names]
        + [f"qdd_{n}" for n in names]
        + ["zmp_ref_x", "zmp_ref_y", "com_x", "com_y", "com_z"]
        + ["pelvis_x", "pelvis_y", "pelvis_z", "stage"]
    )
    rows = np.column_stack(
        [
            t,
            q,
            qd,
            qdd,
            interp(pattern.zmp_ref_grid),
            interp(pattern.com_plan),
            interp(pattern.pelvis),
            stage,
        ]
    )
    return header, rows


def write_csv(pattern: RetargetedPattern, path: str | Path, rate: float = 500.0) -> Path:
    """Write pattern_table(pattern, rate) as CSV with a header line; returns the path."""
    header, rows = pattern_table(pattern, rate)
    out = Path(path)
    np.savetxt(out, rows, delimiter=",", header=",".join(header), comments="", fmt="%.9g")
    return out
