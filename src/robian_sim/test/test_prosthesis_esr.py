"""The energy-storing-and-returning (ESR) foot of the parameter file: its section, the built
keel and sprung forefoot, and the joint springs' divergence bound."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from robian_sim.models.builder import CONTACT_ROWS, build_model, spring_bound
from robian_sim.models.posture import standing_state
from robian_sim.params import ParameterError, load_params, validate
from robian_sim.prosthesis import (
    ESR_FOREFOOT_MASS,
    ESR_HINGE,
    ESR_TOE_REST,
    PROSTHETIC_FOOT_MASS_FRAC,
    esr_foot,
    esr_toe_stiffness,
    parse_choice,
    section_of_choice,
)


def _esr(side: str = "left", **over) -> dict:
    data = copy.deepcopy(load_params())
    data["prosthesis"] = {**esr_foot(side, data, -0.0878), **over}
    return data


def _foot_mass(model: mujoco.MjModel, side: str) -> float:
    return sum(model.body_mass[model.body(f"{side}_{b}").id] for b in ("foot", "toes"))


def _sole(model: mujoco.MjModel, side: str) -> dict[str, str]:
    """Contact sphere name -> the body that carries it."""
    return {
        model.geom(g).name: model.body(int(model.geom_bodyid[g])).name
        for g in range(model.ngeom)
        if model.geom(g).name.startswith(f"{side}_contact_")
    }


def test_esr_choice_gives_the_literature_section_scaled_to_the_body():
    assert parse_choice("right:esr") == ("right", "esr")
    data = load_params()
    sec = section_of_choice("right", "esr", data, -0.05)
    assert (sec["side"], sec["kind"], sec["neutral"]) == ("right", "esr", -0.05)
    assert sec["mass"] == pytest.approx(PROSTHETIC_FOOT_MASS_FRAC * 25.0)
    assert (sec["hinge"], sec["forefoot_mass"], sec["toe_rest"]) == (ESR_HINGE, 0.3, ESR_TOE_REST)
    # the forefoot hinge's stiffness scales with mass x height (the keel's linear stiffness
    # with mass / foot length, times the squared lever): the adult's is 75 x 1.78 / (25 x 1.1)
    adult = esr_toe_stiffness(75.0, 1.78)
    assert adult / sec["toe_stiffness"] == pytest.approx(75.0 * 1.78 / (25.0 * 1.10))
    assert 20.0 < sec["toe_stiffness"] < 200.0  # N m/rad at 25 kg: tens, as estimated
    # the ankle: near-rigid, 4 x the intact servo's kp, the servo's damping
    assert (sec["stiffness"], sec["damping"]) == pytest.approx((4000.0, 20.0))


@pytest.mark.parametrize(
    "over,match",
    [
        ({"hinge": 0.3}, r"prosthesis\.hinge = 0\.3 is outside .*\[0\.4, 0\.9\]"),
        ({"toe_stiffness": -1.0}, r"prosthesis\.toe_stiffness = -1\.0 is outside"),
        ({"forefoot_mass": 0.95}, r"prosthesis\.forefoot_mass = 0\.95 is outside"),
        ({"toe_rest": 1.0}, r"prosthesis\.toe_rest = 1\.0 is outside .*\[-1\.22, 0\.78\]"),
        ({"law": "track"}, r"unknown key\(s\) \['law'\] in 'prosthesis' \(esr\)"),
    ],
)
def test_bad_esr_refused_with_the_allowed_values(over, match):
    with pytest.raises(ParameterError, match=match):
        validate(_esr(**over))
    bad = _esr()
    del bad["prosthesis"]["toe_damping"]
    with pytest.raises(ParameterError, match=r"prosthesis\.toe_damping is missing"):
        validate(bad)


@pytest.mark.parametrize("kind", ["human25", "robian16"])
def test_esr_foot_is_a_keel_with_a_sprung_forefoot(kind):
    data = _esr("left", toe_stiffness=70.0, toe_damping=0.4, toe_rest=-0.05, mass=0.36)
    sec = data["prosthesis"]
    m, m0 = build_model(kind, params=data), build_model(kind)
    # the near-rigid ankle: its spring about the alignment, the servo kept but disabled
    aj = m.joint("left_ankle_pitch")
    assert aj.stiffness[0] == pytest.approx(sec["stiffness"])
    assert m.qpos_spring[m.jnt_qposadr[aj.id]] == pytest.approx(-0.0878)
    # the forefoot hinge (the contract's toe joint) with the section's spring
    tj = m.joint("left_toe_pitch")
    dof = m.jnt_dofadr[tj.id]
    assert (tj.stiffness[0], m.dof_damping[dof]) == (70.0, 0.4)
    assert m.qpos_spring[m.jnt_qposadr[tj.id]] == -0.05
    # the parts' masses are the prosthetic foot's, split as the section says
    assert _foot_mass(m, "left") == pytest.approx(0.36)
    assert m.body_mass[m.body("left_toes").id] == pytest.approx(ESR_FOREFOOT_MASS * 0.36)
    # the same 4 x 3 grid and contact law, split: heel and midfoot rows on the keel,
    # forefoot rows on the forefoot (hinge 0.5 between the rows 0.38 and 0.66)
    sole = _sole(m, "left")
    assert len(sole) == len(CONTACT_ROWS) * 3
    assert {n for n, b in sole.items() if b == "left_foot"} == {
        f"left_contact_{i}{k}" for i in (0, 1) for k in range(3)
    }
    assert {n for n, b in sole.items() if b == "left_toes"} == {
        f"left_contact_{i}{k}" for i in (2, 3) for k in range(3)
    }
    # the spheres are where the intact foot's are (the hinge moved, not the sole)
    d, d0 = mujoco.MjData(m), mujoco.MjData(m0)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_kinematics(m0, d0)
    for n in sole:
        np.testing.assert_allclose(d.geom_xpos[m.geom(n).id], d0.geom_xpos[m0.geom(n).id])
    # so is the toe landmark (its site follows the moved forefoot body)
    np.testing.assert_allclose(
        d.site_xpos[m.site("lm_left_toe").id], d0.site_xpos[m0.site("lm_left_toe").id]
    )
    # the sound side is the intact foot
    assert _foot_mass(m, "right") == pytest.approx(_foot_mass(m0, "right"))
    assert _sole(m, "right") == _sole(m0, "right")
    assert m.joint("right_toe_pitch").stiffness[0] == m0.joint("right_toe_pitch").stiffness[0]
    assert m.nu == m0.nu
    d.ctrl[m.actuator("left_ankle_pitch").id] = 0.5
    mujoco.mj_forward(m, d)
    assert d.actuator_force[m.actuator("left_ankle_pitch").id] == 0.0


def test_esr_foot_stands_still():
    """The standing state's Newton search frees the sprung ankle and forefoot: they hold."""
    m = build_model("robian16", params=_esr("left"))
    q, ctrl = standing_state(m)
    d = mujoco.MjData(m)
    d.qpos[:], d.ctrl[:] = q, ctrl
    for _ in range(500):  # 0.5 s
        mujoco.mj_step(m, d)
    assert np.max(np.abs(d.qpos[7:] - q[7:])) < 1e-3
    assert np.max(np.abs(d.qvel)) < 1e-3


@pytest.mark.parametrize("kind", ["human25", "robian16"])
def test_loaded_forefoot_does_not_chatter(kind):
    """100 N pressed on the standing ESR forefoot: its hinge settles (robian16's sole-plate
    contact damping on the light forefoot kept it vibrating at 2.2 rad/s RMS)."""
    m = build_model(kind, params=_esr("left"))
    q, ctrl = standing_state(m)
    d = mujoco.MjData(m)
    d.qpos[:], d.ctrl[:] = q, ctrl
    toes = m.body("left_toes").id
    dof = m.jnt_dofadr[m.joint("left_toe_pitch").id]
    v = []
    for i in range(1500):  # 1.5 s: the load ramped over 0.2 s, the last 0.5 s measured
        d.xfrc_applied[toes, 2] = -100.0 * min(1.0, i / 200)
        mujoco.mj_step(m, d)
        if i >= 1000:
            v.append(d.qvel[dof])
    assert np.sqrt(np.mean(np.square(v))) < 0.1  # [rad/s]


@pytest.mark.parametrize(
    "over,key",
    [
        ({"toe_stiffness": 5000.0}, "toe_stiffness"),  # within the schema, not the bound
        ({"stiffness": 9e4, "damping": 1.0}, "stiffness"),
    ],
)
def test_diverging_esr_spring_refused_with_its_bound(over, key):
    with pytest.raises(ParameterError, match=rf"allowed: {key} <= [0-9.]+ N m/rad"):
        build_model("human25", params=_esr(**over))


def test_diverging_passive_ankle_refused():
    """The passive ankle's 1e4 N m/rad diverged on the light foot (docs/prosthesis.md)."""
    data = copy.deepcopy(load_params())
    data["prosthesis"] = {"side": "left", "kind": "passive", "stiffness": 1e4}
    data["prosthesis"].update(damping=0.5, neutral=-0.0878, mass=0.333)
    with pytest.raises(ParameterError, match=r"prosthesis\.stiffness = 10000 N m/rad would"):
        build_model("robian16", params=data)


@pytest.mark.parametrize("joint", ["left_toe_pitch", "left_ankle_pitch"])
def test_spring_bound_separates_stable_from_diverging(joint):
    """In the air (the swinging foot, the lightest case), a spring at 0.9 of spring_bound
    decays and one at 1.5 of it diverges: the bound is MuJoCo's, not a margin."""
    base = build_model("robian16", params=_esr("left"))
    q, ctrl = standing_state(base)

    def kicked(factor: float) -> tuple[float, int]:
        m = build_model("robian16", params=_esr("left"))
        jid = m.joint(joint).id
        dof = m.jnt_dofadr[jid]
        inertia = 1.0 / m.dof_invweight0[dof]
        m.jnt_stiffness[jid] = factor * spring_bound(inertia, m.dof_damping[dof], m.opt.timestep)
        d = mujoco.MjData(m)
        d.qpos[:], d.ctrl[:] = q, ctrl
        d.qpos[2] += 0.5  # the feet 0.5 m above the floor: 0.3 s of fall stays in the air
        d.qvel[dof] = 1.0  # [rad/s]
        vmax = 0.0
        for _ in range(300):
            mujoco.mj_step(m, d)
            vmax = max(vmax, abs(float(d.qvel[dof])))
        return vmax, d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number

    vmax, bad = kicked(0.9)
    assert bad == 0 and vmax <= 1.0 + 1e-9  # never faster than the kick
    vmax, bad = kicked(1.5)
    assert bad > 0 or vmax > 1e3
