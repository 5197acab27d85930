"""The parametric models: masses, sizes, DOFs, RPPP, landmarks, ranges, PD, contact, wrench."""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np
import pytest

from robian_msgs_py import contract
from robian_sim import models
from robian_sim.anthropometry import BILATERAL, DE_LEVA_MALE, upper_part_mass
from robian_sim.params import TABLE_I_M12, ParameterError, load_params, rppp_params

G = 9.81
#: (mass [kg], height [m]): the defaults, the paper's adult, and two others.
BODIES = [(None, None), (75.0, 1.78), (40.0, 1.45), (60.0, 1.65)]

#: de Leva segment -> bodies that carry it in human25 (one side for bilateral ones).
SEGMENT_BODIES = {
    "head": ("head",),
    "upper_trunk": ("upper_trunk",),
    "middle_trunk": ("middle_trunk",),
    "lower_trunk": ("pelvis",),
    "upper_arm": ("left_upper_arm",),
    "forearm": ("left_forearm",),
    "hand": ("left_hand",),
    "thigh": ("left_thigh",),
    "shank": ("left_shank",),
    "foot": ("left_foot", "left_toes"),
}


def _mass(model, bodies):
    return sum(model.body_mass[model.body(b).id] for b in bodies)


@pytest.mark.parametrize("mass,height", BODIES)
def test_mass_height_and_fractions(mass, height):
    model = models.build_model("human25", mass=mass, height=height)
    m = 25.0 if mass is None else mass
    h = 1.10 if height is None else height
    info = models.model_info(model)
    assert abs(info.total_mass - m) / m < 1e-3
    assert abs(info.standing_height - h) / h < 0.01
    for seg, bodies in SEGMENT_BODIES.items():
        frac = 100.0 * _mass(model, bodies) / info.total_mass
        ref = DE_LEVA_MALE[seg].mass_pct
        assert abs(frac - ref) / ref < 0.01, (seg, frac, ref)
    # right side carries the same as the left
    for seg in BILATERAL:
        left = _mass(model, SEGMENT_BODIES[seg])
        right = _mass(model, [b.replace("left", "right") for b in SEGMENT_BODIES[seg]])
        assert left == pytest.approx(right, rel=1e-12)
    # plausible whole-body CoM: 0.55-0.57 of stature for adult males (Winter 2009)
    assert 0.54 < info.com_height / h < 0.58


def test_segment_inertia_and_com_follow_de_leva():
    model = models.build_model("human25", mass=75.0, height=1.78)
    thigh = model.body("left_thigh").id
    knee_len = -model.body_pos[model.body("left_shank").id][2]  # hip to knee [m]
    row = DE_LEVA_MALE["thigh"]
    m = model.body_mass[thigh]
    assert model.body_ipos[thigh][2] == pytest.approx(-row.com_pct / 100 * knee_len)
    expect = (
        m
        * (
            np.array([row.r_sagittal_pct, row.r_transverse_pct, row.r_longitudinal_pct])
            / 100
            * knee_len
        )
        ** 2
    )
    np.testing.assert_allclose(model.body_inertia[thigh], expect, rtol=1e-9)


def test_dof_counts_and_joint_names():
    h = models.build_model("human25")
    r = models.build_model("robian16")
    for model, actuated, states in (
        (h, contract.HUMAN25_ACTUATED, contract.HUMAN25_JOINT_STATES),
        (r, contract.ROBIAN16_ACTUATED, contract.ROBIAN16_JOINT_STATES),
    ):
        assert [model.actuator(i).name for i in range(model.nu)] == list(actuated)
        names = [model.joint(i).name for i in range(model.njnt)]
        assert names[0] == models.FREE_JOINT
        assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
        assert model.body(model.jnt_bodyid[0]).name == "pelvis"
        assert sorted(names[1:]) == sorted(states)
        assert model.nv == 6 + len(states)
    assert len(contract.HUMAN25_ACTUATED) == 25 and len(contract.ROBIAN16_ACTUATED) == 16
    up = models.build_model("upper_body")
    assert up.nv == 13 and [up.actuator(i).name for i in range(up.nu)] == list(
        contract.UPPER_JOINTS
    )
    assert models.build_model("rppp").nv == 4
    for model in (h, r, up):
        assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        assert model.opt.timestep == contract.PHYSICS_DT


def test_robian16_rppp_masses_match_table_i_and_upper_part():
    r = models.build_model("robian16")
    h = models.build_model("human25")
    p = load_params()["rppp"]
    assert r.body_mass[r.body("rppp_mass_x").id] == p["m3"] == 3.1
    assert r.body_mass[r.body("rppp_mass_z").id] == p["m4"] == 1.82
    assert r.body_mass[r.body("rppp_mass_y").id] == p["m5"] == 2.76
    rppp_total = r.body_subtreemass[r.body("rppp_base").id]
    human_upper = h.body_subtreemass[h.body("upper_base").id]
    assert rppp_total == pytest.approx(human_upper, rel=1e-12)
    assert rppp_total == pytest.approx(upper_part_mass(25.0), rel=1e-12)
    assert r.body_mass.sum() == pytest.approx(25.0, rel=1e-12)
    # horizontal masses at height a above the embedding point, which is the pelvis CoM
    d = mujoco.MjData(r)
    mujoco.mj_forward(r, d)
    emb = d.site_xpos[r.site(contract.FRAME_EMBEDDING).id]
    np.testing.assert_allclose(emb, d.xipos[r.body("pelvis").id], atol=1e-12)
    for b in ("rppp_mass_x", "rppp_mass_y"):
        assert d.xipos[r.body(b).id][2] - emb[2] == pytest.approx(p["a"], abs=1e-12)
    # Iy: inertia about the vertical axis of the links turning with q1 (all on the axis)
    turning = ("rppp_platform", "rppp_mass_x", "rppp_mass_z", "rppp_mass_y")
    iy = sum(r.body_inertia[r.body(b).id][2] for b in turning)
    assert iy == pytest.approx(p["Iy"], rel=1e-12)
    dev = rppp_params().m12_deviation_from_table_i
    assert rppp_params().m12 == pytest.approx(TABLE_I_M12 + dev)
    # the scaled upper part is lighter than Table I's sum (docs/architecture.md, 'RPPP and GSE')
    assert dev < 0


LANDMARKS = (
    "lm_left_asis lm_right_asis lm_left_psis lm_right_psis lm_sacrum lm_left_thigh "
    "lm_left_knee_lat lm_left_knee_med lm_left_shank lm_left_ankle_lat lm_left_ankle_med "
    "lm_left_heel lm_left_toe lm_left_mt1 lm_left_mt2 lm_left_mt5 lm_c7 lm_t10 lm_clavicle "
    "lm_sternum lm_left_acromion lm_left_elbow_lat lm_left_elbow_med lm_left_wrist_rad "
    "lm_left_wrist_uln lm_head_front lm_head_back lm_head_top jc_left_hip jc_left_knee "
    "jc_left_ankle"
).split()


def _site(model, data, name):
    return data.site_xpos[model.site(name).id]


def test_landmarks_present_and_placed():
    h = models.build_model("human25")
    names = models.landmark_names(h)
    assert set(LANDMARKS) <= set(names)
    assert {n.replace("left", "right") for n in LANDMARKS} <= set(names)
    r = models.build_model("robian16")
    rn = set(models.landmark_names(r))
    lower = {
        n
        for n in names
        if not any(
            k in n
            for k in (
                "c7",
                "t10",
                "clav",
                "stern",
                "acrom",
                "elbow",
                "wrist",
                "head",
                "lumbar",
                "thorax",
                "neck",
                "shoulder",
            )
        )
    }
    assert lower <= rn and not any("head" in n or "c7" in n for n in rn)
    d = mujoco.MjData(h)
    d.qpos[:] = models.standing_qpos(h)
    mujoco.mj_forward(h, d)
    s = lambda n: _site(h, d, n)  # noqa: E731
    assert s("lm_left_asis")[1] > s("lm_right_asis")[1]
    assert s("lm_left_asis")[0] > s("lm_left_psis")[0] > s("jc_left_hip")[0] - 1.0
    np.testing.assert_allclose(
        (s("lm_left_knee_lat") + s("lm_left_knee_med")) / 2, s("jc_left_knee"), atol=1e-12
    )
    assert s("lm_left_knee_lat")[1] > s("lm_left_knee_med")[1]  # lateral is left on the left
    assert s("lm_right_knee_lat")[1] < s("lm_right_knee_med")[1]
    np.testing.assert_allclose(s("jc_left_hip"), d.xpos[h.body("left_thigh").id], atol=1e-12)
    assert s("lm_left_heel")[0] < s("jc_left_ankle")[0] < s("lm_left_mt2")[0] < s("lm_left_toe")[0]
    assert s("lm_head_top")[2] == pytest.approx(1.10, rel=1e-9)
    assert s("lm_c7")[2] > s("lm_t10")[2] and s("lm_clavicle")[0] > s("lm_c7")[0]


def test_human25_ankles_take_kapandjis_ranges_and_robian16_keeps_its_own():
    h, r = models.build_model("human25"), models.build_model("robian16")

    def rng(m, n):
        return np.degrees(m.jnt_range[m.joint(n).id])

    np.testing.assert_allclose(rng(h, "left_ankle_pitch"), [-30, 50])  # 30 deg dorsiflexion
    np.testing.assert_allclose(rng(h, "left_ankle_roll"), [-52, 30])  # inversion 52
    np.testing.assert_allclose(rng(h, "right_ankle_roll"), [-30, 52])  # mirrored
    np.testing.assert_allclose(rng(r, "left_ankle_pitch"), [-20, 50])  # the robot's, AAOS
    np.testing.assert_allclose(rng(r, "left_ankle_roll"), [-35, 15])


def test_joint_ranges_follow_rep103_signs():
    h = models.build_model("human25")

    def rng(n):
        return np.degrees(h.jnt_range[h.joint(n).id])

    assert rng("left_hip_pitch")[0] == pytest.approx(-120)  # flexion negative
    assert rng("left_knee_pitch")[1] == pytest.approx(135)  # flexion positive
    assert rng("left_ankle_pitch")[1] == pytest.approx(50)  # plantarflexion positive
    assert rng("left_hip_roll")[1] == pytest.approx(45) == -rng("right_hip_roll")[0]
    # positive roll of the left hip moves the left foot outwards (+y): abduction
    d = mujoco.MjData(h)
    mujoco.mj_forward(h, d)
    y0 = d.xpos[h.body("left_foot").id][1]
    d.qpos[h.jnt_qposadr[h.joint("left_hip_roll").id]] = 0.2
    mujoco.mj_forward(h, d)
    assert d.xpos[h.body("left_foot").id][1] > y0
    # negative hip pitch moves the knee forward (+x): flexion
    d.qpos[:] = h.qpos0
    d.qpos[h.jnt_qposadr[h.joint("left_hip_pitch").id]] = -0.3
    mujoco.mj_forward(h, d)
    assert d.xpos[h.body("left_shank").id][0] > 0.05


def test_position_actuators_apply_the_pd_law():
    h = models.build_model("human25")
    d = mujoco.MjData(h)
    rng = np.random.default_rng(4)
    names = list(contract.HUMAN25_ACTUATED)
    qadr = [h.jnt_qposadr[h.joint(n).id] for n in names]
    dadr = [h.jnt_dofadr[h.joint(n).id] for n in names]
    d.qpos[qadr] = rng.uniform(-0.1, 0.1, len(names))
    d.qvel[dadr] = rng.uniform(-0.5, 0.5, len(names))
    q_d = d.qpos[qadr] + rng.uniform(-0.005, 0.005, len(names))
    qd_d = rng.uniform(-0.5, 0.5, len(names))
    models.set_pd_targets(h, d, names, q_d, qd_d)
    mujoco.mj_forward(h, d)
    kp, kv = models.actuator_gains(h, names)
    tau = kp * (q_d - d.qpos[qadr]) + kv * (qd_d - d.qvel[dadr])
    np.testing.assert_allclose(d.actuator_force, tau, rtol=1e-9, atol=1e-9)
    assert np.all(np.abs(tau) < h.actuator_forcerange[:, 1])  # the law, not the clamp
    assert kp[0] == pytest.approx(1000.0) and kv[0] == pytest.approx(20.0)  # the prototype's
    # torque limits at most 2 N m per kg of body mass, and the clamp applies them
    assert np.max(h.actuator_forcerange[:, 1]) <= 2.0 * 25.0 + 1e-12
    d.ctrl[:] = d.qpos[qadr] + 1.0
    mujoco.mj_forward(h, d)
    np.testing.assert_allclose(d.actuator_force, h.actuator_forcerange[:, 1])
    with pytest.raises(ValueError, match="kp"):
        models.pd_ctrl([0.0], [0.0], [0.0], [1.0])


def test_contact_mapping_uses_mujocos_regulariser():
    """R of each contact's normal row is (1-d)/d * invweight: the mapping's premise."""
    r = models.build_model("robian16")
    d = mujoco.MjData(r)
    d.qpos[:], d.ctrl[:] = models.standing_state(r)
    mujoco.mj_forward(r, d)
    c = load_params()["contact"]
    assert d.ncon == 24
    for i in range(d.ncon):
        con = d.contact[i]
        g = con.geom2 if r.geom(con.geom1).name == "floor" else con.geom1
        w = r.body_invweight0[r.geom_bodyid[g], 0]
        row = con.efc_address
        imp = c["impedance"]
        assert d.efc_R[row] == pytest.approx((1 - imp) / imp * w, rel=1e-9)
        k = models.physical_stiffness(r.geom_solref[g], r.geom_solimp[g], w)
        assert k == pytest.approx(c["stiffness"], rel=1e-12)
        assert con.friction[0] == c["friction"] <= 1.0
        assert 1.0 / math.sqrt(-r.geom_solref[g][0]) >= 2 * r.opt.timestep
    with pytest.raises(ParameterError, match="time constant"):
        models.contact_solref(1e9, 100.0, 1.0, 0.5, 0.001)
    with pytest.raises(ParameterError, match="stiffness"):
        models.contact_solref(-1.0, 100.0, 1.0, 0.5, 0.001)


#: Bodies (mass [kg], height [m]) of the 40-sample sweep's corners: the lightest (refused
#: before the contact followed the body), the shipped, the paper's adult, the heaviest.
CONTACT_BODIES = [(20.0, 1.0), (22.37, 1.169), (25.0, 1.1), (75.0, 1.78), (110.0, 1.92)]


@pytest.mark.parametrize("kind", ["human25", "robian16"])
def test_contact_stiffness_and_damping_follow_the_body_mass(kind):
    """Each foot point's K and B are the file's x M / 25 kg: the shipped body's exactly,
    and at every body the same contact time constant (>= 2 steps), sinkage and damping
    ratio as the shipped body's (robian_sim.models.contact, module docstring)."""
    c = load_params()["contact"]
    # robian16's rigid sole plate: every point takes robot_foot.contact_damping
    damping = load_params()["robot_foot"]["contact_damping"] if kind == "robian16" else None
    taus, sinkage, zeta = [], [], []
    for mass, height in CONTACT_BODIES:
        m = models.build_model(kind, mass=mass, height=height)
        scale = mass / 25.0
        points = [g for g in range(m.ngeom) if "_contact_" in m.geom(g).name]
        for g in points:
            w = m.body_invweight0[m.geom_bodyid[g], 0]
            k = models.physical_stiffness(m.geom_solref[g], m.geom_solimp[g], w)
            assert k == pytest.approx(c["stiffness"] * scale, rel=1e-12), (mass, height)
            b = -m.geom_solref[g][1] / (w * (1.0 - m.geom_solimp[g][1]))
            assert b == pytest.approx((damping or c["damping"]) * scale, rel=1e-12), (mass, height)
            taus.append(1.0 / math.sqrt(-m.geom_solref[g][0]))
            # damping ratio of the point on its own effective mass 1 / w
            zeta.append(b / (2.0 * math.sqrt(k / w)))
        weight = float(m.body_mass.sum()) * G
        sinkage.append(weight / (len(points) * c["stiffness"] * scale))
        if (mass, height) == (25.0, 1.1):  # the shipped body: the same solref as without mass
            shipped = models.build_model(kind)
            np.testing.assert_array_equal(m.geom_solref, shipped.geom_solref)
    assert min(taus) >= 2 * contract.PHYSICS_DT
    # human25's feet are de Leva fractions of the mass (w M the same); robian16's RPPP is not
    # quite (its inverse weights differ by 0.2 % between 20 and 110 kg)
    tol = 1e-9 if kind == "human25" else 3e-3
    n = len(points)
    for i in range(1, len(CONTACT_BODIES)):
        np.testing.assert_allclose(taus[i * n : (i + 1) * n], taus[:n], rtol=tol)
        np.testing.assert_allclose(zeta[i * n : (i + 1) * n], zeta[:n], rtol=tol)
    np.testing.assert_allclose(sinkage, sinkage[2], rtol=tol)


def test_a_contact_too_stiff_for_mujoco_is_refused_with_the_allowed_value():
    """The bound scales with the body: the file's stiffness the message allows builds at
    that body (its time constant 2 steps), a stiffness 1 % above it is refused, naming the
    value, the body's factor and the allowed range; at 25 kg the message has no factor."""
    data = load_params()
    data["contact"]["stiffness"] = 1e6
    with pytest.raises(ParameterError, match=r"contact.stiffness = 1e\+06 N/m \(x0.8 for") as e:
        models.build_model("human25", mass=20.0, height=1.0, params=data)
    msg = str(e.value)
    assert "ms < 2 timesteps (2.000 ms)" in msg
    allowed = float(msg.rsplit("stiffness <= ", 1)[1].split()[0])
    # the same bound at every body: the contact's time constant does not depend on it
    with pytest.raises(ParameterError, match=re.escape(f"stiffness <= {allowed:.4g} N/m")) as e25:
        models.build_model("human25", mass=25.0, height=1.1, params=data)
    assert "for this body" not in str(e25.value)
    data["contact"]["stiffness"] = allowed * 0.999  # the message's 4 digits, rounded
    m = models.build_model("human25", mass=20.0, height=1.0, params=data)
    tau = min(
        1 / math.sqrt(-m.geom_solref[g][0]) for g in range(m.ngeom) if m.geom_solref[g][0] < 0
    )
    assert 2 * contract.PHYSICS_DT <= tau < 2.01 * contract.PHYSICS_DT
    data["contact"]["stiffness"] = allowed * 1.01
    with pytest.raises(ParameterError, match="time constant"):
        models.build_model("human25", mass=110.0, height=1.92, params=data)
    with pytest.raises(ParameterError, match=r"body mass -1 kg must be a positive"):
        models.body_scale(-1.0)


@pytest.mark.parametrize("kind", ["human25", "robian16"])
def test_servo_gains_scale_from_the_reference_body_whatever_the_file_says(kind):
    """joint_control holds for 25 kg / 1.10 m: a body written into the file's body section
    (robian walk --mass/--height) gets the servos that mass= / height= give it, m h / 27.5
    kg m times the file's (it got the file's own, 1000 N m/rad at every body)."""
    kp = load_params()["joint_control"]["leg_kp"]
    for mass, height in ((20.0, 1.0), (75.0, 1.78)):
        data = load_params()
        data["body"] = {"mass": mass, "height": height}
        by_file = models.build_model(kind, params=data)
        by_args = models.build_model(kind, mass=mass, height=height)
        np.testing.assert_array_equal(by_file.actuator_gainprm, by_args.actuator_gainprm)
        np.testing.assert_array_equal(by_file.actuator_biasprm, by_args.actuator_biasprm)
        a = by_file.actuator("left_knee_pitch").id
        assert by_file.actuator_gainprm[a, 0] == pytest.approx(kp * mass * height / 27.5)
    assert models.build_model(kind).actuator_gainprm[a, 0] == kp  # the shipped body's


def test_embedding_wrench_sign_at_rest():
    m_up = upper_part_mass(25.0)
    for kind in ("upper_body", "rppp"):
        model = models.build_model(kind)
        d = mujoco.MjData(model)
        d.qpos[:], d.ctrl[:] = models.static_equilibrium(model, model.qpos0.copy(), 0)
        mujoco.mj_forward(model, d)
        w = models.embedding_wrench(model, d)
        np.testing.assert_allclose(w, [0, 0, m_up * G, 0, 0, 0], atol=1e-9)
    for kind in ("human25", "robian16"):
        model = models.build_model(kind)
        d = mujoco.MjData(model)
        d.qpos[:], d.ctrl[:] = models.standing_state(model)
        mujoco.mj_forward(model, d)
        w = models.embedding_wrench(model, d)
        assert w[2] == pytest.approx(m_up * G, rel=1e-9)
    # leaning the welded trunk forward: the pelvis holds it with My = -m g x_com
    up = models.build_model("upper_body")
    d = mujoco.MjData(up)
    q = up.qpos0.copy()
    q[up.jnt_qposadr[up.joint("lumbar_pitch").id]] = 0.3
    d.qpos[:], d.ctrl[:] = models.static_equilibrium(up, q, 0)
    mujoco.mj_forward(up, d)
    emb = d.site_xpos[up.site(contract.FRAME_EMBEDDING).id]
    x = d.subtree_com[up.body("upper_base").id] - emb
    assert x[0] > 0.02  # the upper part's CoM moved forward
    w = models.embedding_wrench(up, d)
    np.testing.assert_allclose(w, [0, 0, m_up * G, 0, -m_up * G * x[0], 0], atol=1e-9)


def test_leg_geometry_matches_the_model():
    g = models.leg_geometry()
    r = models.build_model("robian16")
    d = mujoco.MjData(r)
    d.qpos[:] = models.standing_qpos(r)
    mujoco.mj_forward(r, d)
    pos = {b: d.xpos[r.body(b).id] for b in ("pelvis", "left_thigh", "left_shank", "left_foot")}
    assert pos["left_thigh"][2] - pos["left_shank"][2] == pytest.approx(g["thigh"])
    assert pos["left_shank"][2] - pos["left_foot"][2] == pytest.approx(g["shank"])
    assert pos["left_foot"][2] == pytest.approx(g["ankle_height"])
    assert pos["pelvis"][2] == pytest.approx(g["standing_pelvis_height"])
    assert pos["pelvis"][2] - pos["left_thigh"][2] == pytest.approx(g["hip_offset_z"])
    right = d.xpos[r.body("right_thigh").id]
    assert pos["left_thigh"][1] - right[1] == pytest.approx(g["hip_spacing"])
    assert g["com_height"] == pytest.approx(float(d.subtree_com[0][2]))
    sole = d.site_xpos[r.site("left_foot_sole").id]
    assert sole[0] - pos["left_foot"][0] == pytest.approx(g["foot_center_x"])
    # the feasibility prototype had 0.2695/0.2706 m legs: ours are within 3 %
    assert g["thigh"] == pytest.approx(0.2695, rel=0.03)
    assert g["shank"] == pytest.approx(0.2706, rel=0.03)
    with pytest.raises(TypeError):
        models.leg_geometry("robian16")


def test_embedding_wrench_in_motion_is_newton_euler_of_the_upper_part():
    """F = sum m_i (a_i - g), M = sum (c_i - p) x m_i (a_i - g) + I_i alpha_i + w_i x I_i w_i."""
    up = models.build_model("upper_body")
    d = mujoco.MjData(up)
    rng = np.random.default_rng(7)
    names = list(contract.UPPER_JOINTS)
    models.set_pd_targets(up, d, names, rng.uniform(-0.4, 0.4, 13), rng.uniform(-2, 2, 13))
    mujoco.mj_step(up, d, nstep=50)  # moving, accelerating
    mujoco.mj_forward(up, d)
    mujoco.mj_rnePostConstraint(up, d)
    w = models.embedding_wrench(up, d)
    p = d.site_xpos[up.site(contract.FRAME_EMBEDDING).id]
    g = up.opt.gravity
    base = up.body("upper_base").id
    f = np.zeros(3)
    mom = np.zeros(3)
    acc = np.zeros(6)
    vel = np.zeros(6)
    for b in range(up.nbody):
        if up.body_rootid[b] != up.body_rootid[base] or b == 0:
            continue
        anc = b
        while anc not in (0, base):
            anc = up.body_parentid[anc]
        if anc != base or up.body_mass[b] == 0:
            continue
        mujoco.mj_objectAcceleration(up, d, mujoco.mjtObj.mjOBJ_BODY, b, acc, 0)
        mujoco.mj_objectVelocity(up, d, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
        m = up.body_mass[b]
        # MuJoCo's accelerations carry the gravity offset (the world accelerates at -g),
        # so acc[3:] is already a_i - g.
        fi = m * acc[3:]
        r = d.ximat[b].reshape(3, 3)
        inertia = r @ np.diag(up.body_inertia[b]) @ r.T
        f += fi
        mom += (
            np.cross(d.xipos[b] - p, fi) + inertia @ acc[:3] + np.cross(vel[:3], inertia @ vel[:3])
        )
    assert np.linalg.norm(f - up.body_subtreemass[base] * -g) > 1.0  # really dynamic
    np.testing.assert_allclose(w[:3], f, atol=1e-7)
    np.testing.assert_allclose(w[3:], mom, atol=1e-7)


def test_robian16_has_the_robot_foot_and_human25_the_anthropometric_one():
    """robot_foot (parameter file): robian16's sole is 0.5 x its length wide and rigid."""
    h, r = models.build_model("human25"), models.build_model("robian16")
    rf = load_params()["robot_foot"]

    def sole(model):
        ys = [
            model.geom_pos[g][1]
            for g in range(model.ngeom)
            if "left_contact" in model.geom(g).name
        ]
        bodies = {
            model.body(model.geom_bodyid[g]).name
            for g in range(model.ngeom)
            if "left_contact" in model.geom(g).name
        }
        return max(ys) - min(ys) + 2 * model.geom_size[model.geom("left_contact_00").id][0], bodies

    w_h, b_h = sole(h)
    w_r, b_r = sole(r)
    g = models.leg_geometry()
    assert w_r == pytest.approx(rf["width_ratio"] * g["foot_length"], rel=1e-9)
    assert g["foot_width"] == pytest.approx(w_r, rel=1e-9)
    assert w_h == pytest.approx(models.body_dims(1.10).foot_width, rel=1e-9)
    assert w_h < w_r
    assert b_h == {"left_foot", "left_toes"} and b_r == {"left_foot"}  # rigid: no loaded toe
    assert "toe_joint_x" not in g
    # an older parameter file without the section keeps the anthropometric foot
    old = {k: v for k, v in load_params().items() if k != "robot_foot"}
    assert sole(models.build_model("robian16", params=old))[0] == pytest.approx(w_h)


def test_robot_sole_damping_is_robian16s_alone():
    """robot_foot.contact_damping damps robian16's sole points; human25 keeps contact.damping
    (its light sprung toe chatters step by step at the sole's damping)."""
    p = load_params()
    h, r = models.build_model("human25"), models.build_model("robian16")

    def damping(model):
        # solref = (-k', -b') with b' = B invweight (1 - d): B back from the mapping
        g = model.geom("left_contact_00").id
        w = model.body_invweight0[model.geom_bodyid[g], 0]
        return -model.geom_solref[g][1] / (w * (1.0 - model.geom_solimp[g][1]))

    assert damping(r) == pytest.approx(p["robot_foot"]["contact_damping"], rel=1e-9)
    assert damping(h) == pytest.approx(p["contact"]["damping"], rel=1e-9)
    assert p["robot_foot"]["contact_damping"] != p["contact"]["damping"]
