"""The parameter file and bad input: clear errors naming the key and the range."""

from __future__ import annotations

import math

import pytest
import yaml

from robian_sim import models
from robian_sim.anthropometry import DE_LEVA_MALE, total_mass_pct, upper_part_mass
from robian_sim.params import (
    SCHEMA,
    ParameterError,
    default_params_path,
    load_params,
    rppp_params,
    with_overrides,
)


def _write(tmp_path, data):
    p = tmp_path / "p.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_default_file_valid_and_rppp_api_kept():
    data = load_params()
    assert set(SCHEMA) <= set(data)
    assert data["body"] == {"mass": 25.0, "height": 1.10}
    r = rppp_params(data)
    assert r.total_mass == pytest.approx(upper_part_mass(25.0), rel=1e-12)
    assert r.m12 == pytest.approx(upper_part_mass(25.0) - 3.1 - 1.82 - 2.76)
    assert default_params_path().name == "robian_ii.yaml"
    # every rotary torque limit obeys the 2 N m/kg cap; friction at most 1
    assert max(data["actuators"].values()) <= 2.0
    assert data["contact"]["friction"] <= 1.0


def test_de_leva_table_sums_to_100_percent():
    assert total_mass_pct() == pytest.approx(100.0, abs=1e-9)
    assert DE_LEVA_MALE["head"].endpoints == "VERT-CERV"
    # upper part = trunk above the omphalion, head and both arms: 49.11 %
    assert upper_part_mass(100.0) == pytest.approx(49.11, abs=1e-9)


@pytest.mark.parametrize(
    "section,key,value,match",
    [
        ("contact", "stiffness", -5.0, r"contact\.stiffness = -5\.0.*\[1\.0, 100000000\.0\]"),
        ("contact", "friction", 1.5, r"contact\.friction = 1\.5.*\[0\.05, 1\.0\]"),
        ("feet", "toe_damping", -1.0, r"feet\.toe_damping"),
        ("actuators", "hip_pitch", 2.5, r"actuators\.hip_pitch = 2\.5.*2\.0\]"),
        ("joint_control", "leg_kp", "stiff", r"joint_control\.leg_kp must be a number"),
        ("body", "mass", 400.0, r"body\.mass = 400\.0.*\[5\.0, 200\.0\]"),
        ("robot_foot", "rigid", 0.5, r"robot_foot\.rigid = 0\.5 must be 0 or 1"),
        ("robot_foot", "width_ratio", 2.0, r"robot_foot\.width_ratio = 2\.0"),
    ],
)
def test_non_physical_values_are_rejected(tmp_path, section, key, value, match):
    data = load_params()
    data[section][key] = value
    with pytest.raises(ParameterError, match=match):
        load_params(_write(tmp_path, data))


def test_missing_and_unknown_keys(tmp_path):
    data = load_params()
    del data["contact"]["damping"]
    with pytest.raises(ParameterError, match=r"contact\.damping is missing"):
        load_params(_write(tmp_path, data))
    data = load_params()
    data["feet"]["toe_stifness"] = 3.0
    with pytest.raises(ParameterError, match=r"unknown key.*toe_stifness.*'feet'"):
        load_params(_write(tmp_path, data))
    data = load_params()
    del data["joint_control"]
    with pytest.raises(ParameterError, match="section 'joint_control' is missing"):
        load_params(_write(tmp_path, data))
    with pytest.raises(ParameterError, match="does not exist"):
        load_params(tmp_path / "nope.yaml")


@pytest.mark.parametrize(
    "mass,height,match",
    [
        (0.0, 1.1, r"body\.mass = 0\.0 kg is outside the allowed range \[5\.0, 200\.0\]"),
        (-25.0, 1.1, r"body\.mass"),
        (25.0, 0.2, r"body\.height = 0\.2 m is outside the allowed range \[0\.5, 2\.5\]"),
        (25.0, math.nan, r"body\.height"),
        (150.0, 1.10, r"body-mass index of 124\.0.*\[10\.0, 60\.0\]"),
        (8.0, 1.80, r"body-mass index of 2\.5"),
    ],
)
def test_implausible_bodies_are_rejected_before_building(mass, height, match):
    for kind in models.KINDS:
        with pytest.raises(ParameterError, match=match):
            models.build_spec(kind, mass=mass, height=height)


def test_inertia_must_be_physical():
    with pytest.raises(ParameterError, match="not positive definite"):
        models.check_inertia("thigh", 1.0, [0.1, -0.1, 0.1])
    with pytest.raises(ParameterError, match="triangle inequality"):
        models.check_inertia("thigh", 1.0, [0.1, 0.1, 0.3])
    with pytest.raises(ParameterError, match="mass = 0"):
        models.check_inertia("thigh", 0, [0.1, 0.1, 0.1])
    models.check_inertia("thigh", 1.0, [0.1, 0.1, 0.2])  # a thin rod is fine


def test_rppp_moving_masses_heavier_than_the_upper_part():
    data = with_overrides(load_params(), rppp={"m3": 20.0})
    with pytest.raises(ParameterError, match="m1\\+m2 must be > 0"):
        models.build_spec("robian16", params=data)


def test_gains_scale_with_body_and_limits_with_mass():
    h = models.build_model("human25", mass=75.0, height=1.78)
    a = h.actuator("left_knee_pitch").id
    assert h.actuator_gainprm[a, 0] == pytest.approx(1000.0 * 75 * 1.78 / (25 * 1.10))
    assert h.actuator_forcerange[a, 1] == pytest.approx(2.0 * 75.0)
