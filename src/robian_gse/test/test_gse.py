"""The online GSE: reproduction of a known motion, integrator order, drift, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from robian_gse.gse import Gse, GseConfig, integrate_stream
from robian_gse.rppp import GRAVITY, wrench
from robian_gse.synthetic import smooth_motion
from robian_sim.params import rppp_params

RATE = 500.0
T_END = 4.8  # the paper's schedule [s]


@pytest.fixture(scope="module")
def params():
    return rppp_params()


def _stream(params, rate=RATE, t_end=T_END):
    t = np.arange(0.0, t_end + 1e-9, 1.0 / rate)
    stamps = np.round(t * 1e9).astype(np.int64)
    q, qd, qdd = smooth_motion(t)
    return t, stamps, q, qd, qdd, wrench(q, qd, qdd, params)


def _nrms(a, ref):
    return np.sqrt(np.mean((a - ref) ** 2, axis=0)) / np.std(ref, axis=0)


def test_reproduces_known_motion(params):
    """From the wrench of a known motion, the GSE (no centring) gives that motion back."""
    _, stamps, q, qd, qdd, w = _stream(params)
    cfg = GseConfig(dt=1 / RATE, centring_omega=0.0)
    Q, QD, QDD, gse = integrate_stream(stamps, w, params, cfg)
    err = np.abs(Q - q).max(axis=0)
    print("max |q - q_exact| [rad, m, m, m] at 500 Hz:", err)
    assert np.all(err < 2e-6)
    assert np.abs(QD - qd).max() < 2e-5
    assert np.abs(QDD - qdd).max() < 1e-3
    assert gse.counters.clamps == 0 and gse.counters.rejected_nonfinite == 0
    # The four input components are reproduced exactly at the samples (q'' = g(X_k, U_k)),
    # the two coupled ones to the integration error.
    wr = wrench(Q, QD, QDD, params)
    np.testing.assert_allclose(wr[:, [0, 1, 2, 5]], w[:, [0, 1, 2, 5]], atol=1e-9)
    assert np.max(_nrms(wr, w)) < 1e-4


def test_integrator_third_order(params):
    """Error ratio between 100 Hz and 200 Hz ticks is about 2^3 or better (quadratic input)."""
    errs = []
    for rate in (100.0, 200.0):
        _, stamps, q, _, _, w = _stream(params, rate)
        Q, _, _, _ = integrate_stream(
            stamps, w, params, GseConfig(dt=1 / rate, centring_omega=0.0)
        )
        errs.append(np.abs(Q - q).max())
    print("max |q - q_exact| at 100 / 200 Hz:", errs)
    assert errs[1] < errs[0] / 6.0


def test_quadratic_input_beats_holds(params):
    _, stamps, q, _, _, w = _stream(params)
    out = {}
    for mode in ("quadratic", "linear", "hold"):
        cfg = GseConfig(dt=1 / RATE, centring_omega=0.0, interpolation=mode)
        out[mode] = np.abs(integrate_stream(stamps, w, params, cfg)[0] - q).max()
    print("max |q - q_exact| by input reconstruction:", out)
    assert out["quadratic"] < out["linear"] / 100 and out["linear"] < out["hold"]


def test_weak_centring_cost(params):
    """The documented cost of a weak centring term (0.03 rad/s): under 1 % per component."""
    _, stamps, q, _, _, w = _stream(params)
    cfg = GseConfig(dt=1 / RATE, centring_omega=0.03)
    Q, QD, QDD, _ = integrate_stream(stamps, w, params, cfg)
    cost = _nrms(wrench(Q, QD, QDD, params), w)
    print("normalised RMS wrench error with default centring [%]:", 100 * cost)
    assert np.all(cost < 0.01)
    assert np.all(cost > 0.0)  # the term does act


def test_centring_bounds_a_velocity_offset(params):
    """An input whose body speeds up to 5 mm/s forward between 1 and 2 s and keeps moving.

    Without centring the GSE reproduces that motion, so its forward mass leaves the
    stroke (clamped, counted); with centring (0.3 rad/s) it stays inside.
    """
    t = np.arange(0.0, 40.0, 1 / 100.0)
    stamps = np.round(t * 1e9).astype(np.int64)
    q, qd, qdd = smooth_motion(t)
    v0 = 0.005
    x = np.clip(t - 1.0, 0.0, 1.0)
    q[:, 1] += v0 * (x**3 - x**4 / 2) + v0 * np.clip(t - 2.0, 0.0, None)
    qd[:, 1] += v0 * (3 * x**2 - 2 * x**3)
    qdd[:, 1] += v0 * (6 * x - 6 * x**2)
    w = wrench(q, qd, qdd, params)
    Q0, _, _, g0 = integrate_stream(stamps, w, params, GseConfig(dt=0.01, centring_omega=0.0))
    Qc, _, _, gc = integrate_stream(stamps, w, params, GseConfig(dt=0.01, centring_omega=0.3))
    print(
        "max |q2| without / with centring:",
        np.abs(Q0[:, 1]).max(),
        np.abs(Qc[:, 1]).max(),
    )
    first_out = int(np.argmax(q[:, 1] >= params.stroke_x))
    assert first_out > 0
    assert np.abs(Q0[:first_out, 1] - q[:first_out, 1]).max() < 1e-4
    assert g0.counters.clamps_by_joint[1] > 0
    assert gc.counters.clamps == 0
    assert np.abs(Qc[:, 1]).max() < 0.8 * params.stroke_x


def test_fast_derivative_matches_rppp(params):
    """The float-only f of the online loop equals rppp.accelerations (plus centring)."""
    from robian_gse.gse import _derivative_fast, state_derivative

    rng = np.random.default_rng(5)
    ref = np.array([0.01, -0.02, 0.0, 0.03])
    for _ in range(200):
        x = rng.uniform(-0.1, 0.1, 8)
        u = rng.uniform(-20, 20, 4) + np.array([0, 0, 120, 0])
        a = _derivative_fast(x, u, params, 118.0, 0.3, 0.7, ref, np.array([1, 1, 1, 0.0]))
        b = state_derivative(x, u, params, 118.0, (0.3, 0.7), ref, np.array([1, 1, 1, 0.0]))
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_tare_removes_mass_mismatch_drift(params):
    """A realistic upper part 0.5 kg heavier than the RPPP: no vertical drift with the tare."""
    _, stamps, q, qd, qdd, w = _stream(params)
    w = w.copy()
    w[:, 2] += 0.5 * GRAVITY
    Qt, _, _, gt = integrate_stream(stamps, w, params, GseConfig(dt=1 / RATE))
    assert gt.weight_mismatch_N == pytest.approx(0.5 * GRAVITY, rel=1e-9)
    assert np.abs(Qt[:, 2] - q[:, 2]).max() < 2e-3
    Qn, _, _, gn = integrate_stream(stamps, w, params, GseConfig(dt=1 / RATE, tare_weight=False))
    # 0.5 g / m4 = 2.7 m/s^2: the vertical slider hits its 5 cm stop within 0.2 s.
    assert gn.counters.clamps_by_joint[2] > 0
    assert np.all(np.abs(Qn[:, 2]) <= params.stroke_z)


def test_clamping_counted_and_strokes_kept(params):
    """A forward force bias drives q2 into its stop: clamped, counted, never beyond."""
    _, stamps, _, _, _, w = _stream(params)
    w = w.copy()
    w[:, 0] += 2.0  # N
    w[0, 0] -= 2.0  # the start is at rest, the bias appears afterwards
    Q, QD, QDD, g = integrate_stream(stamps, w, params, GseConfig(dt=1 / RATE))
    assert g.counters.clamps > 0 and g.counters.clamps_by_joint[1] > 0
    assert np.all(np.abs(Q[:, 1]) <= params.stroke_x + 1e-15)
    at_stop = np.abs(Q[:, 1]) >= params.stroke_x
    assert np.all(QD[at_stop, 1] * np.sign(Q[at_stop, 1]) <= 0)
    assert np.all(QDD[at_stop, 1] * np.sign(Q[at_stop, 1]) <= 0)
    assert np.all(np.isfinite(Q))


@pytest.mark.parametrize(
    "bad, counter",
    [
        (np.array([np.nan, 0, 0, 0, 0, 0]), "rejected_nonfinite"),
        (np.array([0, 0, np.inf, 0, 0, 0]), "rejected_nonfinite"),
        (np.array([5e3, 0, 120, 0, 0, 0]), "rejected_bound"),
        (np.array([0, 0, 120, 0, 0, 900.0]), "rejected_bound"),
    ],
)
def test_bad_sample_rejected_and_last_input_held(params, bad, counter):
    _, stamps, _, _, _, w = _stream(params, t_end=0.5)
    k = 100
    good = w.copy()
    good[k] = good[k - 1]  # what holding the last valid input means
    corrupt = w.copy()
    corrupt[k] = bad
    Qh, QDh, QDDh, _ = integrate_stream(stamps, good, params)
    Qc, QDc, QDDc, g = integrate_stream(stamps, corrupt, params)
    assert getattr(g.counters, counter) == 1
    assert np.all(np.isfinite(Qc)) and np.all(np.isfinite(QDDc))
    np.testing.assert_array_equal(Qc, Qh)
    np.testing.assert_array_equal(QDDc, QDDh)


def test_stamps_backwards_rejected(params):
    _, stamps, _, _, _, w = _stream(params, t_end=0.1)
    gse = Gse(params)
    outs = [gse.step(int(s), wk) for s, wk in zip(stamps[:10], w[:10], strict=True)]
    assert all(o is not None for o in outs)
    assert gse.step(int(stamps[5]), w[5]) is None
    assert gse.step(int(stamps[9]), w[9]) is None  # equal stamp: not increasing either
    assert gse.counters.rejected_stamp == 2
    o = gse.step(int(stamps[10]), w[10])
    assert o is not None and o.stamp_ns == stamps[10]


def test_missing_messages_bridged(params):
    """Dropping every 7th message: the gaps are counted and the motion still reproduced."""
    _, stamps, q, _, _, w = _stream(params, t_end=2.4)
    keep = np.arange(len(stamps)) % 7 != 3
    Q, _, _, g = integrate_stream(
        stamps[keep], w[keep], params, GseConfig(dt=1 / RATE, centring_omega=0.0)
    )
    last = np.flatnonzero(keep)[-1]
    assert g.counters.missing_ticks == int(np.sum(~keep[:last]))
    assert np.abs(Q - q[keep]).max() < 1e-5


def test_static_positions_invert_the_static_wrench(params):
    from robian_gse.gse import static_positions

    rng = np.random.default_rng(2)
    for _ in range(50):
        q = np.array([rng.uniform(-1, 1), rng.uniform(-0.1, 0.1), 0.0, rng.uniform(-0.1, 0.1)])
        w0 = wrench(q, np.zeros(4), np.zeros(4), params)
        np.testing.assert_allclose(static_positions(w0, params, q[0]), q, atol=1e-12)


def test_start_leaning_is_matched(params):
    """An upper body at rest but off-centre at the start: the GSE starts where it is."""
    t, stamps, q, qd, qdd, _ = _stream(params, t_end=2.4)
    q = q + np.array([0.0, 0.03, 0.0, -0.02])
    w = wrench(q, qd, qdd, params)
    Q, _, _, g = integrate_stream(stamps, w, params, GseConfig(dt=1 / RATE))
    np.testing.assert_allclose(Q[0], q[0], atol=1e-12)
    assert np.abs(Q - q).max() < 2e-6
    # Forcing a centred start instead leaves the static moments wrong from the first tick.
    Qc, QDc, QDDc, _ = integrate_stream(stamps, w, params, GseConfig(dt=1 / RATE), np.zeros(4))
    assert np.abs(wrench(Qc, QDc, QDDc, params)[:, 4] - w[:, 4]).min() > 0.5


def test_initial_state_q0(params):
    q0 = np.array([0.05, 0.01, -0.01, 0.02])
    _, stamps, q, _, _, w = _stream(params, t_end=1.2)
    gse = Gse(params, GseConfig(centring_omega=0.0), q0=q0)
    o = gse.step(int(stamps[0]), w[0])
    np.testing.assert_array_equal(o.q, q0)
    np.testing.assert_array_equal(o.qd, np.zeros(4))
    with pytest.raises(ValueError, match="outside the strokes"):
        Gse(params, q0=np.array([0.0, 0.5, 0.0, 0.0]))
    with pytest.raises(ValueError, match="interpolation"):
        GseConfig(interpolation="cubic")
