"""The simulation core: ticks, foot contact wrenches, the embedded upper body, faults."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robian_msgs_py import contract
from robian_sim.sim_core import SimulationError, build_simulation, substeps_per_tick

G = 9.81


@pytest.fixture(scope="module")
def robian():
    sim, xml = build_simulation("robian16")
    sim.reset_standing()
    for _ in range(500):  # 1 s: settle on the springs
        sim.step()
    return sim, xml


def _reference_foot_wrenches(sim) -> dict[str, np.ndarray]:
    """The same wrenches the slow way: mj_contactForce per contact."""
    m, d = sim.model, sim.data
    out = {}
    for side, geoms in sim._foot_geoms.items():
        f_tot, m_tot = np.zeros(3), np.zeros(3)
        site = sim._foot_site[side]
        for i in range(d.ncon):
            c = d.contact[i]
            sign = 1.0 if c.geom2 in geoms else -1.0 if c.geom1 in geoms else 0.0
            if not sign:
                continue
            f6 = np.zeros(6)
            mujoco.mj_contactForce(m, d, i, f6)
            fr = c.frame.reshape(3, 3)
            f, t = sign * fr.T @ f6[:3], sign * fr.T @ f6[3:]
            f_tot += f
            m_tot += np.cross(c.pos - d.site_xpos[site], f) + t
        rot = d.site_xmat[site].reshape(3, 3)
        out[side] = np.r_[rot.T @ f_tot, rot.T @ m_tot]
    return out


def test_substeps_must_be_whole():
    assert substeps_per_tick(0.001, 500.0) == 2
    assert substeps_per_tick(0.0005, 250.0) == 8
    with pytest.raises(ValueError, match="not a whole number"):
        substeps_per_tick(0.001, 300.0)
    with pytest.raises(ValueError, match="> 0"):
        substeps_per_tick(0.0, 500.0)


def test_standing_weight_carried_by_both_feet(robian):
    sim, _ = robian
    obs = sim.observe(contact_detail=True)
    weight = float(np.sum(sim.model.body_mass)) * G
    fz = obs.foot_wrench["left"][2] + obs.foot_wrench["right"][2]
    assert fz == pytest.approx(weight, rel=0.01)
    assert min(obs.foot_loaded_points.values()) >= 6
    assert sum(obs.foot_normal_force.values()) == pytest.approx(fz, rel=0.02)
    assert sim.observe().foot_loaded_points is None  # the per-contact pass only on request
    assert obs.time_ns == 500 * 2_000_000
    assert obs.joint_names == contract.ROBIAN16_JOINT_STATES
    assert np.all(np.isfinite(obs.q)) and np.all(np.isfinite(obs.effort))


def test_vectorised_foot_wrench_equals_mj_contact_force(robian):
    sim, _ = robian
    fast = sim.foot_wrench()
    slow = _reference_foot_wrenches(sim)
    for side in ("left", "right"):
        np.testing.assert_allclose(fast[side], slow[side], rtol=1e-9, atol=1e-9)


def test_embedded_upper_body_at_rest_carries_its_weight(robian):
    sim, _ = robian
    from robian_sim.anthropometry import upper_part_mass

    w = sim.embedded.wrench(np.zeros(13), np.zeros(13), np.zeros(13))
    # contract sign: the lower limbs' wrench on the upper part, +m_upper g at rest
    assert w[2] == pytest.approx(upper_part_mass(25.0) * G, rel=1e-9)
    np.testing.assert_allclose(w[[0, 1]], 0.0, atol=1e-9)


def test_commands_go_through_the_pd_and_unknown_joints_fail(robian):
    sim, _ = robian
    with pytest.raises(ValueError, match="not actuated"):
        sim.apply_command(["lumbar_pitch"], np.zeros(1), np.zeros(1))
    sim.apply_command(["rppp_slide_x"], np.array([0.02]), np.array([0.0]))
    for _ in range(250):
        sim.step()
    i = sim.joint_names.index("rppp_slide_x")
    assert sim.observe().q[i] == pytest.approx(0.02, abs=2e-3)


def test_rppp_servos_feed_the_commanded_acceleration_forward():
    """The vertical slider held at 0 sags m4 g / kp under its own weight with a PD alone
    (3.6 mm at 1.82 kg, 5000 N/m); with the command's q'' (here 0) the servo adds the force
    the motion needs (robian_sim.rppp_model.RpppFeedForward), its weight included."""
    names = list(contract.RPPP_JOINTS)
    z = {}
    for ff in (False, True):
        sim, _ = build_simulation("robian16", with_embedded=False, rppp_feedforward=ff)
        sim.reset_standing()
        zero = np.zeros(len(names))
        for _ in range(250):  # 0.5 s: the servo settles (40 rad/s)
            sim.apply_command(names, zero, zero, zero)
            sim.step()
        z[ff] = sim.observe().q[sim.joint_names.index("rppp_slide_z")]
    assert z[False] == pytest.approx(-1.82 * G / 5000.0, rel=0.1)
    assert abs(z[True]) < 0.2e-3, z


def test_estop_damps_and_ignores_commands():
    sim, _ = build_simulation("robian16", with_embedded=False)
    sim.reset_standing()
    sim.set_estop(True)
    sim.apply_command(["rppp_slide_x"], np.array([0.05]), np.array([0.0]))
    for _ in range(100):
        sim.step()
    i = sim.joint_names.index("rppp_slide_x")
    assert abs(sim.observe().q[i]) < 0.01


def test_divergence_is_an_error_not_nan():
    sim, _ = build_simulation("robian16", with_embedded=False)
    sim.reset_standing()
    sim.data.qvel[:] = np.nan
    with pytest.raises(SimulationError, match="diverged"):
        sim.step()


def test_lockstep_ticks_are_bit_reproducible():
    def run() -> np.ndarray:
        sim, _ = build_simulation("human25", with_embedded=False)
        sim.reset_standing()
        for _ in range(200):
            sim.step()
        o = sim.observe()
        return np.r_[o.q, o.qd, o.foot_wrench["left"], o.foot_wrench["right"]]

    a, b = run(), run()
    assert a.tobytes() == b.tobytes()


def _numpy_foot_wrenches(sim) -> dict[str, np.ndarray]:
    """The foot wrench as numpy arrays (the former vectorised pass): r x f as
    r[P1] f[P2] - r[P2] f[P1] per contact-carrying body, summed from 0, rotated by matmul."""
    d = sim.data
    p1, p2 = np.array([1, 2, 0]), np.array([2, 0, 1])
    out = {}
    for side in ("left", "right"):
        site = sim._foot_site[side]
        f_sum = t_sum = 0.0
        for b, root in sim._foot_bodies_roots[side]:
            cf = d.cfrc_ext[b]
            r = d.subtree_com[root] - d.site_xpos[site]
            f = cf[3:]
            t_sum = t_sum + (cf[:3] + r[p1] * f[p2] - r[p2] * f[p1])
            f_sum = f_sum + f
        rot = d.site_xmat[site].reshape(3, 3)
        out[side] = np.concatenate([rot.T @ f_sum, rot.T @ t_sum])
    return out


def test_plain_float_foot_wrench_is_numpys_to_rounding():
    """The plain-float moment arms and sums give numpy's vectorised wrench, tick after tick,
    to rounding: the two are different implementations (numpy's reductions and BLAS kernels
    differ between CPUs, Intel or AMD), so they are compared with a tolerance of a few ulps of
    the wrench's scale, not byte for byte (a byte check failed on an AMD EPYC machine)."""
    sim, _ = build_simulation("robian16", with_embedded=False)
    sim.reset_standing()
    names = contract.LEG_JOINTS
    q0 = np.array([sim.data.ctrl[sim._act[sim._act_of_joint[n]]] for n in names])
    nonzero = 0
    for k in range(300):  # a sway that loads, unloads and slides the contact points
        sim.apply_command(names, q0 + 0.08 * np.sin(0.05 * k), np.zeros(len(names)))
        sim.step()
        fast = sim.foot_wrench()
        slow = _numpy_foot_wrenches(sim)
        for side in ("left", "right"):
            scale = 1.0 + float(np.max(np.abs(slow[side])))  # [N] or [N m]
            err = float(np.max(np.abs(fast[side] - slow[side])))
            assert err <= 1e-12 * scale, (k, side, err, scale)
            nonzero += bool(np.any(fast[side][3:] != 0.0))
    assert nonzero > 300  # the moments were really exercised (600 foot-ticks)


def test_effort_is_the_mean_torque_of_the_ticks_physics_steps():
    """A 500 Hz tick's effort is the mean of what its two 1 ms steps applied: the same state
    and set-points stepped as two 1000 Hz ticks (one physics step each, whose effort is that
    step's torque) give the same motion, and the mean of their efforts. The last step's
    torque alone differs from it wherever a servo's PD moves within the tick."""
    fast, _ = build_simulation("robian16", control_rate=1000.0, with_embedded=False)
    slow, _ = build_simulation("robian16", control_rate=500.0, with_embedded=False)
    for sim in (fast, slow):
        sim.reset_standing()
    # a brisk set-point step on the legs: their servos' torques change within the tick
    q0 = slow.observe().q
    legs = [n for n in contract.ROBIAN16_ACTUATED if "knee" in n or "ankle_pitch" in n]
    target = np.array([q0[slow.joint_names.index(n)] for n in legs]) + 0.05
    for sim in (fast, slow):
        sim.apply_command(legs, target, np.zeros(len(legs)))
    slow.step()
    efforts = []
    for _ in range(2):
        fast.step()
        efforts.append(fast.observe().effort)
    a, b = slow.observe(), fast.observe()
    assert np.array_equal(a.q, b.q) and np.array_equal(a.qd, b.qd)  # the same two steps
    assert a.effort == pytest.approx(0.5 * (efforts[0] + efforts[1]), abs=1e-9)
    k = slow.joint_names.index(legs[0])
    assert abs(efforts[1][k] - efforts[0][k]) > 1.0  # the servo's torque moved in the tick
