"""Transtibial prostheses: the parameter file's prosthesis section and its literature values.

The first kind is a passive ankle (the parameter file's prosthesis.kind = passive): the foot
and ankle of one side are replaced by a prosthetic foot of its own mass on a rotational
spring-damper about the ankle pitch axis, with no actuator (robian_sim.models.builder). The
joint stays in the contract's /joint_states; the controllers' commands for it reach a
disabled actuator and do nothing.

Values (scaled to body mass where the sources are, so that --mass keeps them human):
- Stiffness: Hansen et al. 2004 ("The human ankle during walking: implications for design
  of biomimetic ankle prostheses", J Biomech 37:1467-1474) find the able-bodied ankle's
  moment-angle curve at self-selected normal speed close to a spring (its hysteresis loop
  nearly vanishes), i.e. a rotational spring-damper can stand in for it. The slope used here,
  PASSIVE_STIFFNESS_PER_KG = 5.7 N m/(rad kg) (0.1 N m/(deg kg), 143 N m/rad at 25 kg, 430
  at 75 kg), is the quasi-stiffness implied by the gait's peak plantarflexion moment of
  about 1.5 N m/kg (Winter 1991, The Biomechanics and Motor Control of Human Gait) over
  the roughly 15 deg of controlled dorsiflexion in stance; it is an estimate of that order,
  not a number read from Hansen et al.'s tables.
- Damping: small (passive feet are nearly elastic at normal speed, Hansen et al. 2004);
  PASSIVE_DAMPING_PER_KG = 0.02 N m s/(rad kg) is an assumption (0.5 N m s/rad at 25 kg: a
  time constant damping / stiffness of 3.5 ms).
- Neutral angle: the standing posture's ankle pitch (robian walk --prosthesis: -0.088 rad,
  -5.0 deg, for the shipped body, robian_sim.models.posture.neutral_posture), i.e. the
  prosthesis statically aligned, as a prosthetist aligns one, with the foot flat under the
  standing leg and its spring unloaded there. Unaligned (neutral 0, foot flat under a
  vertical shank) the spring pushes the standing body back by k x 5 deg (12 N m at 25 kg):
  the robian walk then fell backward in its first step (docs/prosthesis.md).
- Mass: commercial prosthetic feet weigh about 0.5-1 kg for an adult; PROSTHETIC_FOOT_MASS_FRAC
  = 1 kg / 75 kg = 1.33 % of body mass, the range's upper end (a foot shell and shoe on
  the keel; the anatomical foot is de Leva's 1.37 %). The lower end does not build at 25 kg:
  human25's keel must weigh at least about 0.32 kg for the shipped contact.stiffness (the
  contact time constant's 2-timestep bound, robian_sim.models.contact), and the builder
  refuses a lighter one with that bound in its message.

The second kind is a powered ankle (prosthesis.kind = powered): the same keel on an ankle
pitch joint driven by a torque-limited motor (its own MuJoCo actuator, SIDE_ankle_pitch_motor),
commanded over /prosthesis/command by the prosthesis_controller node, whose law is
robian_control.prosthesis_law. Values:
- Torque limit: POWERED_TORQUE_PER_KG = 2.0 N m/kg, the intact ankle servo's (the parameter
  file's actuators.ankle_pitch), above the 1.5-1.6 N m/kg peak plantarflexion moment of
  normal walking (Winter 2009, Biomechanics and Motor Control of Human Movement, 4th ed.),
  which a powered ankle-foot prosthesis is sized to (Au, Weber & Herr 2009, "Powered
  ankle-foot prosthesis improves walking metabolic economy", IEEE T-RO 25:51-66, sized theirs
  to the biological ankle's moment and power).
- Stance impedance: the passive ankle's stiffness and neutral (the quasi-stiffness above,
  Hansen et al. 2004), as the stance phases of Sup, Bohara & Goldfarb's impedance controller
  (2008, IJRR 27:263-273, and Sup et al. 2009, IEEE/ASME T-Mech 14:667-676: tau = k (theta -
  theta0) + b theta_dot per phase, the phase from the foot's load and the joint angles);
  damping POWERED_DAMPING_PER_KG = 0.02 N m s/(rad kg), the passive ankle's (an assumption).
- Push-off: Au, Weber & Herr's powered plantarflexion in late stance adds work the spring
  cannot return; here a constant PUSH_OFF_TORQUE_PER_KG = 0.3 N m/kg (7.5 N m at 25 kg, a
  fifth of Winter's peak moment: an assumption, to be studied), from PUSH_OFF_ANGLE = 0.087
  rad (5 deg) of dorsiflexion past neutral until the foot unloads.
- Stance: the foot's vertical load above LOAD_THRESHOLD = 0.05 body weights (an assumption:
  above the 1-2 % of a contact's noise, below a heel strike's first load).
- The "ideal" powered ankle (ideal_ankle): the law `track`, the leg command's ankle target
  followed with the intact servo's gains (joint_control.leg_kp, leg_kv, scaled to the body
  as the builder scales the leg servos: params.servo_scale), on the anatomical
  foot (de Leva's 1.37 % of body mass, its sole and sprung toe: keel = 0): the intact leg
  with its ankle commanded as a torque from another node, what the "ideal" check of
  docs/prosthesis.md compares with the intact walk.

The third kind is an energy-storing-and-returning (ESR) foot (prosthesis.kind = esr), after
the carbon-fibre feet Hafner et al. review (2002, "Energy storage and return prostheses: does
patient perception correlate with biomechanical analysis?", Clin Biomech 17:325-344: a heel
and a flexible keel spring under a pylon, no ankle joint): the ankle pitch joint a near-rigid
spring at the alignment angle (the pylon-foot attachment), the foot a keel body carrying the
heel and midfoot contact rows, and a forefoot body on a sprung hinge (the contract's
SIDE_toe_pitch joint) carrying the forefoot rows, all on the feet's distributed contact
model. Values:
- Forefoot keel stiffness: Adamczyk, Roland & Hahn (2017, "Sensitivity of biomechanical
  outcomes to independent variations of hindfoot and forefoot stiffness in foot prostheses",
  Hum Mov Sci 54:154-171) varied an experimental foot's forefoot stiffness in steps of 15
  N/mm, a stiffer forefoot lowering the prosthetic push-off. ESR_FOREFOOT_STIFFNESS_ADULT =
  45 N/mm (three such steps) for a 75 kg adult is an estimate of that order, not a value
  read from their tables. It is made a hinge stiffness k = k_lin L^2 with L the lever from
  the hinge to the forefoot rows' centre, and scaled to the body so that body weight bends the
  forefoot by the same fraction of the foot's length: k_lin in proportion to mass / foot
  length, the hinge's k to mass x height (esr_foot). At 25 kg, 1.10 m: about 58 N m/rad.
- Forefoot damping: ESR_TOE_DAMPING_PER_KG = 0.02 N m s/(rad kg), the passive ankle's (an
  assumption: carbon keels are nearly elastic; Hafner et al. 2002 report the feet's energy
  return as a large share of what they store).
- Rest angle ESR_TOE_REST = -0.05 rad (2.9 deg toes up): a toe rise, as a shoe's toe
  spring, that leaves the forefoot rows 1-4 mm off the floor in the standing posture, so the
  forefoot loads when the shank rolls over it (an assumption). At 0 (the keel flat with the
  foot flat) the light forefoot's contacts chattered on and off at rest (0.6 rad/s at the
  hinge after 1 s of standing still, robian16; none at -0.05). The hinge at
  ESR_HINGE = 0.5 of the foot's length from the heel, between the midfoot (0.38) and forefoot
  (0.66) contact rows (a modelling choice: the keel bends ahead of the pylon; the anatomical
  toe hinge, 0.73, would leave the forefoot one row).
- Mass: the passive foot's (PROSTHETIC_FOOT_MASS_FRAC), ESR_FOREFOOT_MASS = 0.3 of it on the
  forefoot (an estimate: the forefoot keel is a thin blade, the heavier pylon adapter and
  heel are behind it).
- Ankle: ESR_ANKLE_STIFFNESS_PER_KG = 160 N m/(rad kg) and ESR_ANKLE_DAMPING_PER_KG = 0.8 N m
  s/(rad kg) about the alignment angle: a pylon attachment 4 times as stiff as the intact
  ankle's servo (kp 1000 N m/rad at 25 kg; 4000 here), which Winter's 1.5 N m/kg peak
  moment bends by 0.5 deg, with the servo's damping (kv 20 N m s/rad at 25 kg). MuJoCo's
  joint springs are explicit and only their damping is implicit: a spring k on a joint of
  effective inertia I diverges once k dt^2 / I exceeds 4 + 2 c dt / I (semi-implicit Euler
  with implicit damping c), which the builder refuses with the bound in its message
  (robian_sim.models.builder.check_prosthesis_springs). The ankle's is about 10 times its
  value; a rigid pylon would need a constraint, not a spring.
"""

from __future__ import annotations

from typing import Any

from robian_sim.anthropometry import DE_LEVA_MALE
from robian_sim.params import PROSTHESIS_SIDES, ParameterError, servo_scale, validate_prosthesis

#: Ankle quasi-stiffness of normal walking [N m/(rad kg)] (module docstring).
PASSIVE_STIFFNESS_PER_KG = 5.7
#: Ankle damping of the passive prosthesis [N m s/(rad kg)] (an assumption).
PASSIVE_DAMPING_PER_KG = 0.02
#: Prosthetic foot mass as a fraction of body mass [-] (1 kg for a 75 kg adult).
PROSTHETIC_FOOT_MASS_FRAC = 1.0 / 75.0
#: The powered ankle's torque limit [N m/kg] (module docstring: the intact servo's).
POWERED_TORQUE_PER_KG = 2.0
#: The powered ankle's stance damping [N m s/(rad kg)] (the passive ankle's, an assumption).
POWERED_DAMPING_PER_KG = PASSIVE_DAMPING_PER_KG
#: The push-off torque [N m/kg] added in late stance (an assumption, module docstring).
PUSH_OFF_TORQUE_PER_KG = 0.3
#: Dorsiflexion past neutral [rad] that starts the push-off (5 deg).
PUSH_OFF_ANGLE = 0.087
#: The foot's vertical load [body weights] above which it is in stance.
LOAD_THRESHOLD = 0.05
#: The ESR forefoot keel's linear stiffness [N/m] of a 75 kg adult (an estimate, above).
ESR_FOREFOOT_STIFFNESS_ADULT = 45e3
#: The adult the forefoot stiffness is of: mass [kg], height [m] (the paper's adult).
ESR_ADULT_MASS, ESR_ADULT_HEIGHT = 75.0, 1.78
#: The forefoot's load point [-, of the foot's length from the heel]: the centre of the
#: contact grid's forefoot rows (robian_sim.models.builder.CONTACT_ROWS 0.66 and 0.92).
ESR_FOREFOOT_LOAD = 0.79
#: The forefoot hinge [-, of the foot's length from the heel].
ESR_HINGE = 0.5
#: The forefoot hinge's rest angle [rad] (REP-103, - toes up: a toe rise, an assumption).
ESR_TOE_REST = -0.05
#: The forefoot body's share of the prosthetic foot's mass [-] (an estimate).
ESR_FOREFOOT_MASS = 0.3
#: The forefoot hinge's damping [N m s/(rad kg)] (the passive ankle's, an assumption).
ESR_TOE_DAMPING_PER_KG = PASSIVE_DAMPING_PER_KG
#: The near-rigid ankle's stiffness [N m/(rad kg)] and damping [N m s/(rad kg)].
ESR_ANKLE_STIFFNESS_PER_KG = 160.0
ESR_ANKLE_DAMPING_PER_KG = 0.8
#: The choices robian walk --prosthesis takes: passive, powered and esr are the section's
#: kinds; ideal is a powered ankle with the law track and the anatomical foot's mass.
KINDS = ("passive", "powered", "ideal", "esr")


def passive_ankle(side: str, body_mass: float, neutral: float = 0.0) -> dict[str, Any]:
    """The parameter file's prosthesis section of a passive ankle on side ("left" |
    "right") of a body of body_mass [kg], from the literature values above; neutral: the
    spring's unloaded ankle pitch [rad] (the alignment; robian walk gives the standing
    posture's)."""
    sec = {
        "side": side,
        "kind": "passive",
        "stiffness": PASSIVE_STIFFNESS_PER_KG * body_mass,
        "damping": PASSIVE_DAMPING_PER_KG * body_mass,
        "neutral": float(neutral),
        "mass": PROSTHETIC_FOOT_MASS_FRAC * body_mass,
    }
    validate_prosthesis(sec, f"a passive ankle for a {body_mass:g} kg body")
    return sec


def powered_ankle(
    side: str, data: dict[str, Any], neutral: float = 0.0, law: str = "impedance"
) -> dict[str, Any]:
    """The prosthesis section of a powered ankle on side of the body of the parameter file
    data, from the literature values above scaled to its body.mass [kg]; neutral: the stance
    impedance's equilibrium ankle pitch [rad] (robian walk gives the standing posture's);
    law: "impedance" | "track". The track gains are the intact leg servo's
    (data['joint_control'] leg_kp [N m/rad], leg_kv [N m s/rad], the reference body's, times
    params.servo_scale of data's body.mass and body.height: the gains the builder gives that
    body's leg servos)."""
    body_mass = float(data["body"]["mass"])
    jc = data["joint_control"]
    # the file's gains are the 25 kg / 1.10 m reference body's: unscaled, a 75 kg, 1.78 m
    # adult's ideal ankle tracked on a fifth of its intact ankle servo's stiffness
    scale = servo_scale(body_mass, float(data["body"]["height"]))
    sec = {
        "side": side,
        "kind": "powered",
        "law": law,
        "stiffness": PASSIVE_STIFFNESS_PER_KG * body_mass,
        "damping": POWERED_DAMPING_PER_KG * body_mass,
        "neutral": float(neutral),
        "mass": PROSTHETIC_FOOT_MASS_FRAC * body_mass,
        "torque_limit": POWERED_TORQUE_PER_KG * body_mass,
        "push_off_torque": PUSH_OFF_TORQUE_PER_KG * body_mass,
        "push_off_angle": PUSH_OFF_ANGLE,
        "load_threshold": LOAD_THRESHOLD,
        "track_kp": float(jc["leg_kp"]) * scale,
        "track_kv": float(jc["leg_kv"]) * scale,
        "keel": 1,
    }
    validate_prosthesis(sec, f"a powered ankle for a {body_mass:g} kg body")
    return sec


def ideal_ankle(side: str, data: dict[str, Any], neutral: float = 0.0) -> dict[str, Any]:
    """The "ideal" powered ankle of the body of data: the law track (the leg command's ankle
    target with the intact servo's gains, its torque limit the intact servo's, data's
    actuators.ankle_pitch [N m/kg]) on the anatomical foot: its mass [kg], sole and toe."""
    body_mass = float(data["body"]["mass"])
    sec = powered_ankle(side, data, neutral, law="track")
    sec["mass"] = DE_LEVA_MALE["foot"].mass_pct / 100.0 * body_mass
    sec["torque_limit"] = float(data["actuators"]["ankle_pitch"]) * body_mass
    sec["keel"] = 0  # the anatomical foot's sole and sprung toe, not a keel
    validate_prosthesis(sec, f"an ideal ankle for a {body_mass:g} kg body")
    return sec


def esr_toe_stiffness(body_mass: float, height: float, hinge: float = ESR_HINGE) -> float:
    """The ESR forefoot hinge's stiffness [N m/rad] of a body of body_mass [kg] and height
    [m] with the hinge at hinge [-, of the foot's length from the heel]: the adult's
    forefoot keel stiffness ESR_FOREFOOT_STIFFNESS_ADULT [N/m] scaled by mass / foot length,
    times the squared lever [m] from the hinge to ESR_FOREFOOT_LOAD."""
    # robian_sim.models (its builder) imports this module: at the top it would be a cycle
    from robian_sim.models.geometry import body_dims  # lazy: an import cycle otherwise

    lf = body_dims(height).foot_length
    lf_adult = body_dims(ESR_ADULT_HEIGHT).foot_length
    k_lin = ESR_FOREFOOT_STIFFNESS_ADULT * (body_mass / ESR_ADULT_MASS) * (lf_adult / lf)
    return k_lin * ((ESR_FOREFOOT_LOAD - hinge) * lf) ** 2


def esr_foot(side: str, data: dict[str, Any], neutral: float = 0.0) -> dict[str, Any]:
    """The prosthesis section of an ESR foot on side of the body of the parameter file data
    (body.mass [kg], body.height [m]), from the literature values above; neutral: the
    near-rigid ankle's alignment [rad] (robian walk gives the standing posture's)."""
    body_mass, height = float(data["body"]["mass"]), float(data["body"]["height"])
    sec = {
        "side": side,
        "kind": "esr",
        "stiffness": ESR_ANKLE_STIFFNESS_PER_KG * body_mass,
        "damping": ESR_ANKLE_DAMPING_PER_KG * body_mass,
        "neutral": float(neutral),
        "mass": PROSTHETIC_FOOT_MASS_FRAC * body_mass,
        "toe_stiffness": esr_toe_stiffness(body_mass, height),
        "toe_damping": ESR_TOE_DAMPING_PER_KG * body_mass,
        "toe_rest": ESR_TOE_REST,
        "hinge": ESR_HINGE,
        "forefoot_mass": ESR_FOREFOOT_MASS,
    }
    validate_prosthesis(sec, f"an ESR foot for a {body_mass:g} kg, {height:g} m body")
    return sec


def section_of_choice(side: str, kind: str, data: dict[str, Any], neutral: float) -> dict:
    """The prosthesis section of robian walk's --prosthesis SIDE:KIND (parse_choice) for the
    body of the parameter file data; neutral: the standing posture's ankle pitch [rad]."""
    if kind == "passive":
        return passive_ankle(side, float(data["body"]["mass"]), neutral)
    if kind == "powered":
        sec = powered_ankle(side, data, neutral)
        return sec
    if kind == "esr":
        return esr_foot(side, data, neutral)
    return ideal_ankle(side, data, neutral)


def powered_side(data: dict[str, Any] | None) -> str | None:
    """The side of the powered prosthesis of a loaded parameter file (None: none, or not
    powered): the side the prosthesis_controller node commands."""
    pros = prosthesis_of(data or {})
    return pros["side"] if pros is not None and pros["kind"] == "powered" else None


def drive_damping(sec: dict[str, Any]) -> float:
    """The viscous damping [N m s/rad] a powered ankle's drive applies at the physics step:
    the law's damping term (law track: track_kv, the intact servo's; impedance: damping)."""
    return float(sec["track_kv"] if sec["law"] == "track" else sec["damping"])


def motor_name(side: str) -> str:
    """The MuJoCo actuator of side's powered ankle (the joint's servo keeps the joint's name)."""
    return f"{side}_ankle_pitch_motor"


def parse_choice(text: str) -> tuple[str, str]:
    """`SIDE:KIND` (e.g. "left:passive") -> (side, kind); ParameterError naming the allowed
    sides and kinds otherwise."""
    side, sep, kind = text.partition(":")
    if not sep or side not in PROSTHESIS_SIDES or kind not in KINDS:
        allowed = [f"{s}:{k}" for s in PROSTHESIS_SIDES for k in KINDS]
        raise ParameterError(f"--prosthesis {text!r}: allowed {', '.join(allowed)}")
    return side, kind


def prosthesis_of(data: dict[str, Any]) -> dict[str, Any] | None:
    """The prosthesis section of a loaded parameter file (None: both legs intact)."""
    return data.get("prosthesis") or None


def balance_description(data: dict[str, Any] | None) -> str | None:
    """What a run's summary says of its balance with a prosthesis (data: the run's loaded
    parameter file; None without a prosthesis): the intact controllers, or the
    prosthesis-aware balance the user asked for with prosthesis.balance = 1
    (robian_control.balance.prosthesis_balance)."""
    pros = prosthesis_of(data or {})
    if pros is None:
        return None
    if int(pros.get("balance", 0)) != 1:
        return "the intact controllers (prosthesis.balance 0)"
    side = pros["side"]
    sound = "right" if side == "left" else "left"
    return (
        f"prosthesis-aware (prosthesis.balance 1): the ankle strategy's sagittal share on "
        f"the sound {sound} ankle, the {side} sole's clearance in swing from hip and knee"
    )
