"""Known smooth RPPP motions with exact derivatives, for tests and error measurements.

q_i(t) = A_i sin^3(w_i t + 0) starts at rest (q, q', q'' all zero at t = 0), as a run
does, and is periodic with period 2 pi / w_i, like a gait law.
"""

from __future__ import annotations

import numpy as np

from robian_msgs_py.contract import GAIT_PERIOD_S

#: Default amplitudes [rad, m, m, m] (inside the strokes of config/robian_ii.yaml).
DEFAULT_AMPLITUDES = (0.1, 0.05, 0.02, 0.04)
#: Default harmonics of the gait frequency per joint (the vertical one at twice, as the
#: centre of mass of a walker moves vertically twice per gait cycle).
DEFAULT_HARMONICS = (1, 1, 2, 1)


def smooth_motion(
    t: np.ndarray,
    amplitudes: tuple[float, ...] = DEFAULT_AMPLITUDES,
    harmonics: tuple[int, ...] = DEFAULT_HARMONICS,
    period: float = GAIT_PERIOD_S,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, qd, qdd), each (N, 4), of q_i = A_i sin^3(2 pi n_i t / period).

    t: times [s] (N,); amplitudes [rad, m]; harmonics n_i; period [s].
    """
    t = np.asarray(t, dtype=float)[:, None]
    a = np.asarray(amplitudes, dtype=float)[None, :]
    w = 2.0 * np.pi * np.asarray(harmonics, dtype=float)[None, :] / period
    s, c = np.sin(w * t), np.cos(w * t)
    q = a * s**3
    qd = 3.0 * a * w * s**2 * c
    qdd = 3.0 * a * w**2 * s * (2.0 - 3.0 * s**2)
    return q, qd, qdd
