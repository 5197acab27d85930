"""GSE: one `Gse.step` and one `equivalence_report` on a synthesised 4.8 s stream.

The stream is what the tests use (robian_gse/test/test_realistic_equivalence.py): the
embedded upper body of robian_sim animated with the normative gait's upper-body laws,
its wrench from MuJoCo's inverse dynamics at 500 Hz, over the paper's 4.8 s schedule
(positioning, launching, two cycles). The RPPP is the parameter file's with
stroke_x = 0.12 m as in that test (the 0.10 m stroke clamps on this gait).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from robian_msgs_py import contract

RATE = 500.0
STROKE_X = 0.12  # [m] as robian_gse/test/test_realistic_equivalence.py


def stream(seconds: float = 4.8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t [s], stamps [ns], wrench (N, 6) REP-103 [N, N m]) of the embedded upper body."""
    from robian_sim.gait import load_gait
    from robian_sim.sim_core import EmbeddedUpperBody

    upper = load_gait("normative").subset(contract.UPPER_JOINTS)
    body = EmbeddedUpperBody.build()
    t = np.arange(0.0, seconds, 1.0 / RATE)
    q, qd, qdd = (np.asarray(a, dtype=float) for a in upper.evaluate(t))
    if q.shape[0] != len(t):
        q, qd, qdd = q.T, qd.T, qdd.T
    w = np.array([body.wrench(q[k], qd[k], qdd[k]) for k in range(len(t))])
    return t, np.round(t * 1e9).astype(np.int64), w


def params():
    """The RPPP of the parameter file, stroke_x widened as in the equivalence test."""
    from robian_sim.params import rppp_params

    return dataclasses.replace(rppp_params(), stroke_x=STROKE_X)


def step_cost(stamps: np.ndarray, w: np.ndarray, p) -> dict:
    """Mean wall and CPU cost of one Gse.step over the whole stream [us]."""
    from robian_gse.gse import Gse, GseConfig

    gse = Gse(p, GseConfig(dt=1.0 / RATE))
    rows = [w[k] for k in range(len(w))]
    c0 = time.process_time()
    t0 = time.perf_counter()
    for k in range(len(stamps)):
        gse.step(int(stamps[k]), rows[k])
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    return {"step_us": 1e6 * wall / len(stamps), "cpu_step_us": 1e6 * cpu / len(stamps)}


def equivalence_cost(t: np.ndarray, stamps: np.ndarray, w: np.ndarray, p) -> dict:
    """Wall and CPU time of equivalence_report on the stream and the GSE's output [s]."""
    from robian_gse.equivalence import equivalence_report
    from robian_gse.gse import GseConfig, integrate_stream

    q, qd, qdd, _ = integrate_stream(stamps, w, p, GseConfig(dt=1.0 / RATE))
    c0 = time.process_time()
    t0 = time.perf_counter()
    rep = equivalence_report(t, w, q, qd, qdd, p)
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "cpu_s": time.process_time() - c0, "n": rep["n"]}
