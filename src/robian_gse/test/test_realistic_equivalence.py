"""The paper's equivalence claim, measured on the realistic wrench of the built-in gait.

The embedded upper body of robian_sim (de Leva manikin at 25 kg, welded at the
embedding point) is animated with the built-in normative gait's upper-body laws over
the whole schedule; MuJoCo's inverse dynamics gives its wrench (robian_sim.sim_core).
The GSE integrates it and the MuJoCo RPPP is driven along the result. What the issue
asks: the four GSE inputs within 2 % normalised RMS error, the two coupled components
within sqrt(1 - R^2) + 0.05 of the same run's coupling fit, the strokes kept, and the
motions periodic in the established cycles (under 2 % of the stroke per period).

Stroke: the normative gait leans the trunk forward 0.115 rad during positioning, which
moves the upper part's centre of mass 23 mm forward; the forward mass (m3 = 3.1 kg of
12.3 kg) follows it to q2 = 0.091 m (Fx equation) and the gait adds its swing on top:
q2 spans 0 to 0.109 m, inside the parameter file's stroke_x = 0.12 m (robian_gse.gse,
Drift). The file's strokes are used as they are.
"""

from __future__ import annotations

import numpy as np
import pytest

from robian_gse.coupling import coupling
from robian_gse.equivalence import (
    COMPONENTS,
    COUPLED_COMPONENTS,
    GSE_INPUT_COMPONENTS,
    equivalence_report,
    periodicity,
)
from robian_gse.gse import GseConfig, integrate_stream
from robian_msgs_py import contract
from robian_sim.params import rppp_params

pytestmark = pytest.mark.filterwarnings("ignore:Attaching a spec with an empty prefix")

RATE = 500.0


@pytest.fixture(scope="module")
def run():
    from robian_sim.gait import load_gait
    from robian_sim.sim_core import EmbeddedUpperBody

    laws = load_gait("normative")
    upper = laws.subset(contract.UPPER_JOINTS)
    body = EmbeddedUpperBody.build()
    t = np.arange(0.0, laws.duration, 1.0 / RATE)
    q, qd, qdd = (np.asarray(a, dtype=float) for a in upper.evaluate(t))
    if q.shape[0] != len(t):
        q, qd, qdd = q.T, qd.T, qdd.T
    w = np.array([body.wrench(q[k], qd[k], qdd[k]) for k in range(len(t))])
    params = rppp_params()
    stamps = np.round(t * 1e9).astype(np.int64)
    Q, QD, QDD, gse = integrate_stream(stamps, w, params, GseConfig(dt=1.0 / RATE))
    stages = {s.name: (s.t0, s.t1) for s in laws.stages}
    rep = equivalence_report(t, w, Q, QD, QDD, params, stages=stages)
    return t, w, Q, params, gse, rep, laws


def test_mass_consistent(run):
    _, w, _, params, gse, _, _ = run
    # The RPPP weighs what the realistic upper part weighs: no vertical drift to tare.
    assert abs(gse.weight_mismatch_N) < 1e-9 * params.total_mass * 9.81
    assert w[0, 2] == pytest.approx(params.total_mass * 9.81, rel=1e-12)


def test_four_inputs_reproduced(run):
    _, _, _, _, _, rep, _ = run
    for c in GSE_INPUT_COMPONENTS:
        assert rep["whole"][c]["nrms"] < 0.02, (c, rep["whole"][c])
        for stage, m in rep["stages"].items():
            if m[c]["ref_std"] > 1e-6:
                assert m[c]["nrms"] < 0.02, (stage, c, m[c])


def test_coupled_components_within_coupling_fit(run):
    _, w, _, _, _, rep, _ = run
    fits = coupling(w)
    # ROS Mx = paper Mx (k1 fit), ROS My = -paper Mz (k2 fit).
    r2 = {"Mx": fits.k1_fit.r2, "My": fits.k2_fit.r2}
    for c in COUPLED_COMPONENTS:
        bound = np.sqrt(1.0 - r2[c]) + 0.05
        print(f"{c}: nrms {rep['whole'][c]['nrms']:.3f} <= {bound:.3f} (R^2 {r2[c]:.3f})")
        assert rep["whole"][c]["nrms"] <= bound
    assert set(COMPONENTS) == set(GSE_INPUT_COMPONENTS) | set(COUPLED_COMPONENTS)


def test_strokes_kept_and_periodic(run):
    t, _, Q, params, gse, _, laws = run
    assert gse.counters.clamps == 0
    strokes = np.array([1.5, params.stroke_x, params.stroke_z, params.stroke_y])
    assert np.all(np.abs(Q) < strokes)
    cyc = next(s for s in laws.stages if s.name == "cycles")
    sel = t < cyc.t1
    per = periodicity(t[sel], Q[sel], t_from=cyc.t0, period=laws.period)
    print("max |q(t + T) - q(t)| / stroke in the cycles:", per / strokes)
    assert np.all(per[1:] < 0.02 * strokes[1:])
