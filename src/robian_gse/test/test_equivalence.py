"""Equivalence core: the MuJoCo RPPP driven along joint laws against a reference wrench."""

from __future__ import annotations

import numpy as np
import pytest

from robian_gse.equivalence import (
    COMPONENTS,
    GSE_INPUT_COMPONENTS,
    equivalence_report,
    periodicity,
    rppp_wrench_mujoco,
)
from robian_gse.gse import GseConfig, integrate_stream
from robian_gse.rppp import wrench
from robian_gse.synthetic import smooth_motion
from robian_sim.params import rppp_params

pytestmark = pytest.mark.filterwarnings("ignore:Attaching a spec with an empty prefix")

RATE = 250.0


@pytest.fixture(scope="module")
def case():
    params = rppp_params()
    t = np.arange(0.0, 4.8, 1 / RATE)
    q, qd, qdd = smooth_motion(t)
    return params, t, q, qd, qdd, wrench(q, qd, qdd, params)


def test_gse_laws_reproduce_reference_in_mujoco(case):
    params, t, _, _, _, w = case
    stamps = np.round(t * 1e9).astype(np.int64)
    Q, QD, QDD, _ = integrate_stream(stamps, w, params, GseConfig(dt=1 / RATE, centring_omega=0.0))
    rep = equivalence_report(t, w, Q, QD, QDD, params)
    assert rep["n"] == len(t) and rep["skipped"] == 0
    for c in COMPONENTS:
        assert rep["whole"][c]["nrms"] < 1e-4, (c, rep["whole"][c])
        assert rep["whole"][c]["corr"] > 1 - 1e-8
    for c in GSE_INPUT_COMPONENTS:  # exact at the samples (q'' = g(X_k, U_k))
        i = COMPONENTS.index(c)
        np.testing.assert_allclose(rep["wrench_rppp"][:, i], w[:, i], atol=1e-8)
    assert set(rep["stages"]) == {"positioning", "launching", "walking"}


def test_known_error_is_measured(case):
    """Reference = exact wrench + a known disturbance on Fx: nrms(Fx) is its RMS / std."""
    params, t, q, qd, qdd, w = case
    ref = w.copy()
    delta = 0.3 * np.sin(2 * np.pi * 3 / 1.2 * t)
    ref[:, 0] += delta
    rep = equivalence_report(t, ref, q, qd, qdd, params)
    expect = np.sqrt(np.mean(delta**2)) / np.std(ref[:, 0])
    assert rep["whole"]["Fx"]["nrms"] == pytest.approx(expect, rel=1e-9)
    assert rep["whole"]["Fx"]["corr"] < 1.0
    for c in ("Fy", "Fz", "Mx", "My", "Mz"):
        assert rep["whole"][c]["nrms"] < 1e-9


def test_mujoco_wrench_is_measured_not_recomputed(case):
    """Laws inconsistent with the reference (a stiffer vertical motion) show up as error."""
    params, t, q, qd, qdd, w = case
    w_mj = rppp_wrench_mujoco(q, qd, 2.0 * qdd, params)
    np.testing.assert_allclose(w_mj, wrench(q, qd, 2.0 * qdd, params), atol=1e-8, rtol=1e-9)
    rep = equivalence_report(t, w, q, qd, 2.0 * qdd, params)
    assert rep["whole"]["Fz"]["nrms"] > 0.5


def test_non_finite_rows_skipped(case):
    params, t, q, qd, qdd, w = case
    q2 = q.copy()
    q2[5] = np.nan
    rep = equivalence_report(t, w, q2, qd, qdd, params)
    assert rep["skipped"] == 1 and rep["n"] == len(t) - 1
    assert np.all(np.isnan(rep["wrench_rppp"][5]))
    with pytest.raises(ValueError, match="shapes"):
        equivalence_report(t, w[:-1], q, qd, qdd, params)


def test_periodicity(case):
    _, t, q, _, _, _ = case
    assert np.all(periodicity(t, q, t_from=2.4) < 1e-9)
    drifting = q + 0.01 * t[:, None]
    np.testing.assert_allclose(periodicity(t, drifting, t_from=2.4), 0.012, rtol=1e-6)


def test_servoed_rppp_needs_acceleration_feedforward(case):
    """Through its servos the RPPP tracks the laws; q'' feed-forward cuts the wrench error."""
    from robian_gse.equivalence import rppp_wrench_servoed, wrench_metrics

    params = case[0]
    t = np.arange(0.0, 2.4, 1 / 500.0)  # the walk's control rate, 2 physics steps a tick
    q, qd, qdd = smooth_motion(t)
    w = wrench(q, qd, qdd, params)
    sel = slice(None)
    res = {}
    for mode in ("none", "inverse"):
        ws, reached = rppp_wrench_servoed(t[sel], q[sel], qd[sel], qdd[sel], params, mode)
        res[mode] = wrench_metrics(ws, w[sel])
        # The servos follow the law: within millimetres (a real forward simulation).
        assert np.abs(reached - q[sel]).max() < 0.01
        assert np.abs(reached - q[sel]).max() > 0.0
    for c in ("Fx", "Fy", "Fz", "Mz"):
        assert res["inverse"][c]["nrms"] < 0.5 * res["none"][c]["nrms"], (c, res)
    with pytest.raises(ValueError, match="feedforward"):
        rppp_wrench_servoed(t[:5], q[:5], qd[:5], qdd[:5], params, "magic")
    with pytest.raises(ValueError, match="multiple of physics_dt"):
        rppp_wrench_servoed(t[:5], q[:5], qd[:5], qdd[:5], params, physics_dt=0.003)
