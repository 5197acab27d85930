"""The passive transtibial prosthesis of the parameter file: validation and the built models."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from robian_sim.models.builder import build_model, build_spec
from robian_sim.models.posture import standing_state
from robian_sim.params import ParameterError, load_params, validate
from robian_sim.prosthesis import (
    ideal_ankle,
    motor_name,
    parse_choice,
    passive_ankle,
    powered_ankle,
)


def _with(side: str = "left", **over) -> dict:
    data = copy.deepcopy(load_params())
    data["prosthesis"] = {**passive_ankle(side, 25.0), **over}
    return data


@pytest.mark.parametrize(
    "over,match",
    [
        ({"side": "middle"}, r"prosthesis\.side = 'middle'; allowed: \['left', 'right'\]"),
        (
            {"kind": "carbon"},
            r"prosthesis\.kind = 'carbon'; allowed: \['passive', 'powered', 'esr'\]",
        ),
        (
            {"torque_limit": 40.0},
            r"unknown key\(s\) \['torque_limit'\] in 'prosthesis' \(passive\)",
        ),
        ({"stiffness": -1.0}, r"prosthesis\.stiffness = -1\.0 is outside .*\[0\.0, 100000\.0\]"),
        ({"neutral": 1.2}, r"prosthesis\.neutral = 1\.2 is outside"),
        ({"mass": 0.0}, r"prosthesis\.mass = 0\.0 is outside"),
        ({"spring": 3.0}, r"unknown key\(s\) \['spring'\] in 'prosthesis'"),
    ],
)
def test_bad_prosthesis_refused_with_the_allowed_values(over, match):
    with pytest.raises(ParameterError, match=match):
        validate(_with(**over))


def test_choice_parsed_and_bad_choice_lists_the_allowed():
    assert parse_choice("right:passive") == ("right", "passive")
    assert parse_choice("left:ideal") == ("left", "ideal")
    allowed = "allowed left:passive, left:powered, left:ideal, left:esr"
    with pytest.raises(ParameterError, match=allowed):
        parse_choice("left:carbon")


def test_literature_values_scale_with_body_mass():
    a, b = passive_ankle("left", 25.0), passive_ankle("left", 75.0)
    assert b["stiffness"] == pytest.approx(3 * a["stiffness"])
    assert b["mass"] == pytest.approx(1.0)  # an adult's 0.5-1 kg prosthetic foot
    assert a["neutral"] == 0.0


def test_no_prosthesis_builds_the_same_model():
    data = copy.deepcopy(load_params())
    data["prosthesis"] = None  # null is "none", as an absent section
    validate(data)
    assert build_spec("human25", params=data).to_xml() == build_spec("human25").to_xml()


@pytest.mark.parametrize("kind", ["human25", "robian16"])
def test_passive_ankle_replaces_the_foot_and_its_servo(kind):
    data = _with("right", stiffness=200.0, damping=0.7, neutral=0.05, mass=0.36)
    m, m0 = build_model(kind, params=data), build_model(kind)
    j = m.joint("right_ankle_pitch")
    neutral = m.qpos_spring[m.jnt_qposadr[j.id]]
    assert (j.stiffness[0], m.dof_damping[m.jnt_dofadr[j.id]], neutral) == (200.0, 0.7, 0.05)
    assert m0.joint("right_ankle_pitch").stiffness[0] == 0.0
    assert m.joint("left_ankle_pitch").stiffness[0] == 0.0  # the sound side keeps its ankle

    def foot_mass(model, side):
        return sum(model.body_mass[model.body(f"{side}_{b}").id] for b in ("foot", "toes"))

    assert foot_mass(m, "right") == pytest.approx(0.36)
    assert foot_mass(m, "left") == pytest.approx(foot_mass(m0, "left"))
    # the same 4 x 3 contact grid, all on the keel (the foot body)
    geoms = [g for g in range(m.ngeom) if m.geom(g).name.startswith("right_contact_")]
    assert len(geoms) == 12
    assert {m.body(int(m.geom_bodyid[g])).name for g in geoms} == {"right_foot"}
    # the actuator is still there, named as the joint (the contract's command reaches it),
    # and applies nothing however far its set-point is; the sound ankle's acts
    assert m.nu == m0.nu
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    d.ctrl[m.actuator("right_ankle_pitch").id] = 0.5
    d.ctrl[m.actuator("left_ankle_pitch").id] = 0.5
    mujoco.mj_forward(m, d)
    assert d.actuator_force[m.actuator("right_ankle_pitch").id] == 0.0
    assert d.actuator_force[m.actuator("left_ankle_pitch").id] != 0.0


def test_passive_ankle_stands_still():
    """The standing state's Newton search frees the passive ankle: the spring holds it."""
    m = build_model("robian16", params=_with("left"))
    q, ctrl = standing_state(m)
    d = mujoco.MjData(m)
    d.qpos[:], d.ctrl[:] = q, ctrl
    ja = m.jnt_qposadr[m.joint("left_ankle_pitch").id]
    for _ in range(500):  # 0.5 s
        mujoco.mj_step(m, d)
    assert abs(d.qpos[ja] - q[ja]) < 1e-4
    assert np.max(np.abs(d.qvel)) < 1e-3


def _powered(side: str = "left", **over) -> dict:
    data = copy.deepcopy(load_params())
    data["prosthesis"] = {**powered_ankle(side, data, -0.0878), **over}
    return data


@pytest.mark.parametrize(
    "over,match",
    [
        ({"law": "pid"}, r"prosthesis\.law = 'pid'; allowed: \['impedance', 'track'\]"),
        (
            {"torque_limit": -1.0},
            r"prosthesis\.torque_limit = -1\.0 is outside .*\[0\.0, 800\.0\]",
        ),
        ({"load_threshold": 2.0}, r"prosthesis\.load_threshold = 2\.0 is outside"),
    ],
)
def test_bad_powered_prosthesis_refused_with_the_allowed_values(over, match):
    with pytest.raises(ParameterError, match=match):
        validate(_powered(**over))
    bad = _powered()
    del bad["prosthesis"]["push_off_torque"]
    with pytest.raises(ParameterError, match=r"prosthesis\.push_off_torque is missing"):
        validate(bad)


def test_ideal_ankle_has_the_anatomical_foot_and_the_servo_law():
    data = load_params()
    sec = ideal_ankle("right", data)
    assert sec["law"] == "track" and sec["kind"] == "powered"
    assert (sec["track_kp"], sec["track_kv"]) == (1000.0, 20.0)  # the shipped leg servo's
    assert sec["torque_limit"] == pytest.approx(2.0 * 25.0)  # actuators.ankle_pitch x mass
    m, m0 = build_model("robian16", params={**data, "prosthesis": sec}), build_model("robian16")

    def foot_mass(model, side):
        return sum(model.body_mass[model.body(f"{side}_{b}").id] for b in ("foot", "toes"))

    assert foot_mass(m, "right") == pytest.approx(foot_mass(m0, "right"))
    # keel 0: human25's ideal foot keeps the anatomical sole and sprung toe (a keel made its
    # walk fall at 6.77 s, docs/prosthesis.md), the same bodies and inertias as the intact foot
    h = build_model("human25", params={**data, "prosthesis": sec})
    h0 = build_model("human25")

    def sole(model):
        return sorted(
            model.body(int(model.geom_bodyid[g])).name
            for g in range(model.ngeom)
            if model.geom(g).name.startswith("right_contact_")
        )

    assert sole(h) == sole(h0) and "right_toes" in sole(h)
    for b in ("right_foot", "right_toes"):
        assert h.body_inertia[h.body(b).id] == pytest.approx(h0.body_inertia[h0.body(b).id])
    tj = h.joint("right_toe_pitch")
    assert tj.stiffness[0] == h0.joint("right_toe_pitch").stiffness[0] > 0.0


@pytest.mark.parametrize("kind", ["human25", "robian16"])
def test_powered_ankle_is_a_torque_limited_motor_with_the_drive_damping(kind):
    data = _powered("left", torque_limit=30.0, damping=0.8)
    m, m0 = build_model(kind, params=data), build_model(kind)
    assert m.nu == m0.nu + 1  # the motor, beside the disabled servo
    a = m.actuator(motor_name("left"))
    j = m.joint("left_ankle_pitch")
    assert int(m.actuator_trnid[a.id, 0]) == j.id
    assert list(m.actuator_forcerange[a.id]) == [-30.0, 30.0]  # its output torque
    assert j.stiffness[0] == 0.0  # no joint spring: the law is the motor's
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    d.ctrl[a.id] = 12.0
    d.ctrl[m.actuator("left_ankle_pitch").id] = 0.5  # the servo is disabled
    d.qvel[m.jnt_dofadr[j.id]] = 2.0
    mujoco.mj_forward(m, d)
    assert d.actuator_force[a.id] == pytest.approx(12.0 - 0.8 * 2.0)  # torque - damping q'
    assert d.actuator_force[m.actuator("left_ankle_pitch").id] == 0.0
    d.ctrl[a.id] = 500.0  # the output is clipped to the torque limit, the damping included
    mujoco.mj_forward(m, d)
    assert d.actuator_force[a.id] == pytest.approx(30.0)
    d.ctrl[a.id] = 31.0  # 31 - 0.8 x 2 is within it
    mujoco.mj_forward(m, d)
    assert d.actuator_force[a.id] == pytest.approx(29.4)


def test_powered_ankle_stands_with_its_standing_torque():
    """The standing state holds the powered ankle with its motor: ctrl is the joint's torque."""
    m = build_model("robian16", params=_powered("left"))
    q, ctrl = standing_state(m)
    d = mujoco.MjData(m)
    d.qpos[:], d.ctrl[:] = q, ctrl
    for _ in range(200):  # 0.2 s with the standing torque held
        mujoco.mj_step(m, d)
    assert np.max(np.abs(d.qvel)) < 1e-3


@pytest.mark.parametrize("mass,height", [(25.0, 1.10), (50.0, 1.60), (75.0, 1.78)])
def test_track_gains_are_the_bodys_leg_servo_gains(mass, height):
    """The track law follows the leg command with the intact ankle servo of the same body:
    the builder scales the file's gains (the 25 kg / 1.10 m reference body's) by m h / m0 h0,
    and so must the prosthesis section (unscaled, a 75 kg, 1.78 m adult's ideal ankle had a
    fifth of its sound ankle's stiffness)."""
    data = copy.deepcopy(load_params())
    data["body"].update(mass=mass, height=height)
    intact = build_model("robian16", params=data)
    servo = intact.actuator("left_ankle_pitch").id
    kp, kv = intact.actuator_gainprm[servo, 0], -intact.actuator_biasprm[servo, 2]
    for sec in (powered_ankle("left", data, law="track"), ideal_ankle("left", data)):
        assert sec["track_kp"] == pytest.approx(kp, rel=1e-12)
        assert sec["track_kv"] == pytest.approx(kv, rel=1e-12)
    if (mass, height) == (25.0, 1.10):  # the default body: the file's values, bags unchanged
        assert (sec["track_kp"], sec["track_kv"]) == (1000.0, 20.0)
    else:
        assert sec["track_kp"] > 1000.0 * 1.5
