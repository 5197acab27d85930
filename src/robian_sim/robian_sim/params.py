"""Loading and validating the Robian parameter file (config/robian_ii.yaml).

One loader for every package: the models (robian_sim) and the GSE
(robian_gse) read the same file, so the mechanism that is simulated and the
one whose equations are integrated can never disagree.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from robian_sim.anthropometry import upper_part_mass

#: Table I of the paper: m1 + m2 as printed [kg], for the deviation report.
TABLE_I_M12 = 9.77


class ParameterError(ValueError):
    """A parameter file with a missing, unknown or non-physical value."""


def default_params_path() -> Path:
    """Path of the parameter file shipped with robian_sim."""
    return Path(str(resources.files("robian_sim") / "config" / "robian_ii.yaml"))


def load_params(path: str | Path | None = None) -> dict[str, Any]:
    """Read a parameter file (default: the shipped one) and validate it.

    path: YAML file; None for the default. Raises ParameterError naming the key.
    """
    p = Path(path) if path is not None else default_params_path()
    if not p.is_file():
        raise ParameterError(f"parameter file {str(p)!r} does not exist")
    with open(p) as f:
        data = yaml.safe_load(f)
    if not isinstance(data, dict):
        raise ParameterError(f"parameter file {str(p)!r} is not a YAML mapping")
    validate(data, source=str(p))
    return data


def _require(section: dict, key: str, where: str, lo: float, hi: float) -> float:
    if key not in section:
        raise ParameterError(f"{where}.{key} is missing")
    v = section[key]
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        raise ParameterError(f"{where}.{key} must be a number, got {v!r}")
    if not lo <= float(v) <= hi:
        raise ParameterError(f"{where}.{key} = {v} is outside the allowed range [{lo}, {hi}]")
    return float(v)


#: Rotary joints of the actuator table (both sides share a limit).
ACTUATOR_KEYS = (
    "hip_yaw",
    "hip_roll",
    "hip_pitch",
    "knee_pitch",
    "ankle_pitch",
    "ankle_roll",
    "lumbar_pitch",
    "lumbar_roll",
    "lumbar_yaw",
    "thorax_pitch",
    "neck_pitch",
    "neck_roll",
    "neck_yaw",
    "shoulder_pitch",
    "shoulder_roll",
    "elbow_pitch",
)
#: The project's torque cap [N m per kg of body mass] for rotary joints.
MAX_TORQUE_PER_KG = 2.0
#: The body [kg], [m] whose values the parameter file's per-body sections hold for: the
#: joint_control gains and the contact's stiffness and damping (the shipped body, Robian II's
#: 25 kg / 1.10 m). A model of another body scales them from this one (models.builder,
#: models.contact), whatever the file's body section says: robian walk --mass / --height
#: write the walked body into that section.
REFERENCE_MASS_KG = 25.0
REFERENCE_HEIGHT_M = 1.1


def servo_scale(mass: float, height: float) -> float:
    """The factor [-] from the file's joint_control gains (the reference body's) to those of
    a body of mass [kg] and height [m]: (m h) / (m0 h0), as gravity torques scale. 1 for
    the reference body. The leg servos (models.builder) and a powered prosthesis that
    tracks with the intact servo's gains (robian_sim.prosthesis) both use it."""
    return (mass * height) / (REFERENCE_MASS_KG * REFERENCE_HEIGHT_M)


#: section -> key -> allowed range. Ranges say what is physical (no negative
#: stiffness, friction at most 1, torque at most MAX_TORQUE_PER_KG).
SCHEMA: dict[str, dict[str, tuple[float, float]]] = {
    # Human-plausible body: from a small child to a heavy adult (the BMI is checked
    # separately by robian_sim.models).
    "body": {"mass": (5.0, 200.0), "height": (0.5, 2.5)},
    "rppp": {
        "a": (0.0, 1.0),
        "m3": (1e-3, 50.0),
        "m4": (1e-3, 50.0),
        "m5": (1e-3, 50.0),
        "Iy": (1e-6, 10.0),
        "stroke_x": (1e-3, 0.5),
        "stroke_z": (1e-3, 0.5),
        "stroke_y": (1e-3, 0.5),
    },
    # Ranges as robian_sim.rppp_model._ACT_RANGES (which reads this section).
    "rppp_actuators": {
        "kp_yaw": (0.0, 1e5),
        "kv_yaw": (0.0, 1e4),
        "force_yaw": (1e-3, 1e4),
        "kp_slide": (0.0, 1e6),
        "kv_slide": (0.0, 1e5),
        "force_slide": (1e-3, 1e5),
    },
    "contact": {
        # [N/m], [N s/m] per point of a 25 kg body, x mass / 25 kg (models.contact.body_scale)
        "stiffness": (1.0, 1e8),
        "damping": (0.0, 1e6),
        "friction": (0.05, 1.0),
        "impedance": (0.01, 0.99),
        "impratio": (1.0, 1000.0),
        "sphere_radius": (1e-3, 0.05),  # [m]
    },
    "feet": {
        "toe_stiffness": (0.0, 1e4),  # [N m/rad]
        "toe_damping": (0.0, 1e3),  # [N m s/rad]
    },
    "joint_control": {
        f"{group}_{gain}": (0.0, 1e5)
        for group in ("leg", "trunk", "neck", "arm")
        for gain in ("kp", "kv")
    },
    "actuators": {k: (1e-3, MAX_TORQUE_PER_KG) for k in ACTUATOR_KEYS},
}


#: Sections that may be absent (older parameter files): robot_foot, robian16's robot sole
#: (width_ratio: sole width / foot length [-]; rigid: 1 all contact points on the foot
#: plate, 0 a sprung toe as human25's; contact_damping: its contact points' damping [N s/m],
#: instead of contact.damping). Absent: robian16 keeps the anthropometric foot.
OPTIONAL_SCHEMA: dict[str, dict[str, tuple[float, float]]] = {
    "robot_foot": {"width_ratio": (0.2, 1.0), "rigid": (0.0, 1.0), "contact_damping": (0.0, 1e6)},
}

#: The optional prosthesis section (absent: both legs intact): a transtibial prosthesis that
#: replaces the foot and ankle of one side (robian_sim.prosthesis has the literature values
#: and the builder's use). side: left | right; kind: passive (a spring-damper ankle, no
#: actuator), powered (a torque-limited motor commanded over /prosthesis/command by the
#: prosthesis_controller node) or esr (a keel on a near-rigid ankle spring with a sprung
#: forefoot, ESR_SCHEMA). Numbers: stiffness [N m/rad] and damping [N m s/rad] of the
#: ankle pitch spring (powered: of the law's stance impedance; its damping is the drive's),
#: neutral: its unloaded ankle pitch [rad] (REP-103, + plantarflexion; inside the narrowest
#: ankle range of the models, AAOS -20..50 deg), mass: the prosthetic foot's [kg] (the foot
#: and toe bodies together, as the anatomical foot they replace). Ranges: physical, from a
#: free joint (0) to one stiffer than any servo of the file (1e5 N m/rad).
PROSTHESIS_SIDES = ("left", "right")
PROSTHESIS_KINDS = ("passive", "powered", "esr")
PROSTHESIS_SCHEMA: dict[str, tuple[float, float]] = {
    "stiffness": (0.0, 1e5),
    "damping": (0.0, 1e3),
    "neutral": (-0.34, 0.87),
    "mass": (0.01, 10.0),
}
#: The powered ankle's keys besides PROSTHESIS_SCHEMA's: torque_limit [N m], the motor's
#: output, the command less its drive's damping (MuJoCo forcerange; up to 4x the project's
#: 2 N m/kg servo cap at 100 kg);
#: push_off_torque [N m, + plantarflexion] added in late stance, push_off_angle [rad] of
#: dorsiflexion past neutral that starts it, load_threshold [-] the foot's vertical load, as
#: a fraction of body weight, above which the foot is in stance; track_kp [N m/rad] and
#: track_kv [N m s/rad], the intact servo's gains the track law follows the leg command with.
#: keel: 1, every sole contact point on a keel as the passive foot's; 0, the anatomical
#: foot's sole, its toe joint sprung as the intact foot's (the "ideal" prosthesis).
#: law: impedance (stance impedance and push-off) | track (the "ideal" prosthesis).
POWERED_SCHEMA: dict[str, tuple[float, float]] = {
    "keel": (0.0, 1.0),
    "torque_limit": (0.0, 800.0),
    "push_off_torque": (0.0, 800.0),
    "push_off_angle": (0.0, 0.87),
    "load_threshold": (0.0, 1.0),
    "track_kp": (0.0, 1e5),
    "track_kv": (0.0, 1e3),
}
POWERED_LAWS = ("impedance", "track")
#: An optional key of every kind: balance, 0 (absent: the controllers unchanged) or 1 (the
#: prosthesis-aware balance the user asks for, robian_control.balance.prosthesis_balance: the
#: sound ankle takes the ankle strategy's sagittal share, the hip and knee lift the
#: prosthetic foot's toe in swing).
PROSTHESIS_OPTIONAL = ("balance",)
#: The energy-storing-and-returning (ESR) foot's keys besides PROSTHESIS_SCHEMA's (whose
#: stiffness, damping and neutral are then the near-rigid pylon-foot attachment's ankle pitch
#: spring, mass the whole foot's): toe_stiffness [N m/rad], toe_damping [N m s/rad] and
#: toe_rest [rad, REP-103: - toes up, the toe_pitch joint's range] of the forefoot keel's
#: hinge (the contract's SIDE_toe_pitch joint); hinge [-], its place as a fraction of the
#: foot's length from the heel, between the contact grid's second and last rows (0.38,
#: 0.92: both the heel keel and the forefoot keep contact points); forefoot_mass [-], the
#: forefoot body's share of mass. Explicit joint springs (MuJoCo integrates only damping
#: implicitly) also need k dt^2 / I below 4 + 2 c dt / I on the built foot (builder:
#: check_prosthesis_springs refuses a stiffer one, the bound in its message).
ESR_SCHEMA: dict[str, tuple[float, float]] = {
    "toe_stiffness": (0.0, 1e4),
    "toe_damping": (0.0, 1e3),
    "toe_rest": (-1.22, 0.78),
    "hinge": (0.40, 0.90),
    "forefoot_mass": (0.05, 0.90),
}


def validate_prosthesis(sec: Any, source: str = "parameters") -> None:
    """ParameterError unless sec is a valid prosthesis section (PROSTHESIS_SCHEMA, a side
    among PROSTHESIS_SIDES, a kind among PROSTHESIS_KINDS; a powered one also POWERED_SCHEMA
    and a law among POWERED_LAWS, an esr one ESR_SCHEMA); the message names the bad value
    and what is allowed."""
    if not isinstance(sec, dict):
        raise ParameterError(f"{source}: section 'prosthesis' must be a mapping, got {sec!r}")
    for key, choices in (("side", PROSTHESIS_SIDES), ("kind", PROSTHESIS_KINDS)):
        if sec.get(key) not in choices:
            raise ParameterError(
                f"{source}: prosthesis.{key} = {sec.get(key)!r}; allowed: {list(choices)}"
            )
    powered = sec["kind"] == "powered"
    extra = {"powered": POWERED_SCHEMA, "esr": ESR_SCHEMA}.get(sec["kind"], {})
    schema = {**PROSTHESIS_SCHEMA, **extra}
    allowed = {"side", "kind", *schema, *PROSTHESIS_OPTIONAL, *(("law",) if powered else ())}
    unknown = set(sec) - allowed
    if unknown:
        raise ParameterError(
            f"{source}: unknown key(s) {sorted(unknown)} in 'prosthesis' ({sec['kind']}); "
            f"allowed: {sorted(allowed)}"
        )
    if powered and sec.get("law") not in POWERED_LAWS:
        raise ParameterError(
            f"{source}: prosthesis.law = {sec.get('law')!r}; allowed: {list(POWERED_LAWS)}"
        )
    for key, (lo, hi) in schema.items():
        _require(sec, key, "prosthesis", lo, hi)
    if powered and sec["keel"] not in (0, 1):
        raise ParameterError(f"{source}: prosthesis.keel = {sec['keel']} must be 0 or 1")
    if sec.get("balance", 0) not in (0, 1) or isinstance(sec.get("balance"), bool):
        raise ParameterError(
            f"{source}: prosthesis.balance = {sec.get('balance')!r} must be 0 (the controllers "
            "unchanged) or 1 (prosthesis-aware balance)"
        )


def validate(data: dict[str, Any], source: str = "parameters") -> None:
    """Check every section of SCHEMA (and OPTIONAL_SCHEMA's and the prosthesis section if
    present): keys present, none unknown, values in range."""
    optional = {k: v for k, v in OPTIONAL_SCHEMA.items() if k in data}
    for section, keys in {**SCHEMA, **optional}.items():
        if section not in data:
            raise ParameterError(f"{source}: section {section!r} is missing")
        sec = data[section]
        if not isinstance(sec, dict):
            raise ParameterError(f"{source}: section {section!r} must be a mapping")
        unknown = set(sec) - set(keys)
        if unknown:
            raise ParameterError(
                f"{source}: unknown key(s) {sorted(unknown)} in {section!r}; "
                f"allowed: {sorted(keys)}"
            )
        for key, (lo, hi) in keys.items():
            _require(sec, key, section, lo, hi)
    if data.get("prosthesis") is not None:  # absent or null: no prosthesis
        validate_prosthesis(data["prosthesis"], source)
    if "robot_foot" in data and data["robot_foot"]["rigid"] not in (0, 1):
        raise ParameterError(
            f"{source}: robot_foot.rigid = {data['robot_foot']['rigid']} must be 0 or 1"
        )


@dataclass(frozen=True)
class RpppParams:
    """The RPPP mechanism (paper III.C, Table I), SI units.

    m12 is m1 + m2 (the rotating platform and its base), taken so that
    m12 + m3 + m4 + m5 equals the realistic upper part's mass.
    """

    a: float
    m12: float
    m3: float
    m4: float
    m5: float
    Iy: float
    stroke_x: float
    stroke_z: float
    stroke_y: float

    @property
    def total_mass(self) -> float:
        """m1 + m2 + m3 + m4 + m5 [kg]."""
        return self.m12 + self.m3 + self.m4 + self.m5

    @property
    def m12_deviation_from_table_i(self) -> float:
        """m1 + m2 here minus Table I's 9.77 kg [kg]."""
        return self.m12 - TABLE_I_M12


def rppp_params(data: dict[str, Any] | None = None, body_mass: float | None = None) -> RpppParams:
    """RpppParams from a loaded parameter file, m1 + m2 as the upper-part remainder.

    data: from load_params (default file if None); body_mass [kg] overrides body.mass.
    """
    data = load_params() if data is None else data
    r = data["rppp"]
    mass = float(data["body"]["mass"] if body_mass is None else body_mass)
    upper = upper_part_mass(mass)
    m12 = upper - (r["m3"] + r["m4"] + r["m5"])
    if m12 <= 0:
        raise ParameterError(
            f"the moving masses m3+m4+m5 = {r['m3'] + r['m4'] + r['m5']:.3f} kg exceed the "
            f"upper part's mass {upper:.3f} kg for a {mass} kg body; m1+m2 must be > 0"
        )
    return RpppParams(
        a=float(r["a"]),
        m12=m12,
        m3=float(r["m3"]),
        m4=float(r["m4"]),
        m5=float(r["m5"]),
        Iy=float(r["Iy"]),
        stroke_x=float(r["stroke_x"]),
        stroke_z=float(r["stroke_z"]),
        stroke_y=float(r["stroke_y"]),
    )


def with_overrides(data: dict[str, Any], **sections: dict[str, Any]) -> dict[str, Any]:
    """A validated deep copy of data with some keys replaced, e.g. body={"mass": 30}."""
    out = copy.deepcopy(data)
    for name, values in sections.items():
        out.setdefault(name, {}).update(values)
    validate(out)
    return out
