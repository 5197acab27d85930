"""Balance measures of the human25 manikin's retargeted walk.

The manikin's legs follow the same retargeted, ZMP-consistent pattern as robian16's (its raw
human replay falls and stays the open-loop baseline, reported separately): see
docs/architecture.md, "Why a retargeted pattern".

The manikin has no moving masses and the anthropometric foot (0.160 x 0.0605 m, sprung toe),
which is kept: everything here is control or pattern, never a force but ground contact.

Why the manikin falls sideways on the first step (measured with robian_control.human_walk):
the loaded narrow foot rolls on its contact springs (4 x 3 points at 50 kN/m: a roll stiffness
of about 150-190 N m/rad, near the body's toppling stiffness m g h = 147 N m/rad at 25 kg and
0.6 m), in series with the ankle servo (1000 N m/rad): the foot rolls onto its outer edge
(1 deg in the weight shift, 3 deg by mid-stance) and the whole body leans with it, 1-2 cm
beyond the planned CoM, which the ankle DCM law alone cannot bring back. The measures:

- foot_roll: the loaded ankles' roll targets follow a share of the sole's roll in the world
  (IMU orientation + joint encoders, FootKinematics), so the leg's attitude, not the foot's,
  is what the ankle servo holds (the ankle compliance compensation of position-controlled
  humanoids; gain 1 would leave the foot free on its edge, 0.5 is measured best);
- upper_swing: the human upper-body laws' motion about their posture at the start of the
  launching stage, scaled (the arms and trunk swing of a 0.43 m human step; the retargeted
  step is 0.25 m, and the full swing turned the narrow feet about the vertical: yaw drift);
- the pattern: wider steps (0.14 m between the feet's centres instead of 0.10), a lower heel
  rise at lift-off (10 deg instead of 20: the trailing foot's push-off on the narrow sprung
  foot jolted the stance) with the stance knee allowed to 45.8 deg (the lower heel rise needs
  more knee flexion, PatternError otherwise);
- the leg strategies of robian_control.balance: ankle DCM (1.2 in BALANCED, a narrow window)
  and stance-hip pelvis attitude (0.8, as robian16).

The stop's ZMP reference lies behind the soles' centres (WalkParams.stop_zmp_back in the
closing step's single support, stand_zmp_back in the standing after it) because the
anthropometric foot carries load rigidly from its heel row to its forefoot row (6-66 % of its
length from the heel, builder.CONTACT_ROWS), the sprung toe beyond: the middle of that is
22 mm behind the sole's centre, and with the reference at the centre (robian16's rigid plate)
the body braked too late and passed its toes. StandingLegLength shortens the leg away from the
lateral DCM error in the double stance after the closing step, which moves the load by the
stance width instead of the foot's 30 mm half-width (the perturbed bodies tipped over on the
first rock from foot to foot). The closing step lifts off only once the other foot carries
the load (LoadedLiftOff: its leg's pattern clock waits, bounded). The CoM velocity of the
DCM comes from leg kinematics (KinematicComVelocity) rather than from differencing the
planned-foothold odometry, whose estimate was off by 50-84 mm RMS.

With BALANCED the walk stands the whole schedule in the node graph (`robian walk --scenario
human --setup balanced`) and in robian_control.composed. What was measured on the way (fall
times of each variation, the robustness sweeps, what was tried and not kept) is the log in
docs/experiments/human_balance.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from robian_control.balance import (
    LEG_SUFFIXES,
    LOAD_THRESHOLD_N,
    BalanceController,
    FootKinematics,
    LegStrategyGains,
    PatternReference,
    leg_servo_kp,
    prosthesis_balance,
)
from robian_control.pattern import retarget
from robian_control.pattern.footsteps import WalkParams
from robian_control.pattern.geometry import robian16_geometry
from robian_control.pattern.ik import hip_offset, leg_ik, rot_y
from robian_control.pattern.retarget import PlanOptions, params_from_gait
from robian_control.pattern.wholebody import MujocoCoM
from robian_control.player import GaitPlayer, JointTargets
from robian_control.zmp import LowPass
from robian_msgs_py import contract
from robian_sim.gait import load_gait
from robian_sim.models import leg_geometry
from robian_sim.models.builder import build_model
from robian_sim.params import load_params

#: [N] a foot carries load above this for the foot roll compensation and the bounce check
#: (balance.LOAD_THRESHOLD_N's role, robian_sim.loads). A tuning choice of human25's
#: controller, not the 30 N of balance: at 30 N the balanced human walk falls at 5.9 s
#: (measured with robian walk --composed --scenario human).
FOOT_LOADED_N = 20.0


@dataclass(frozen=True)
class HumanWalkSetup:
    """The human25 retargeted walk's options (defaults: the open-loop retargeted replay).

    ankle_dcm: LegStrategyGains.ankle_dcm [-]; legs: other LegStrategyGains fields;
    walk: WalkParams overrides; options: PlanOptions overrides; human_plan: plan with
    human25's foot width and CoM model (upper body in its walking posture) instead of
    robian16's; foot_roll: share [-] of the loaded sole's world roll added to its ankle roll
    target (FootRollCompensation); upper_swing: scale [-] of the upper-body laws' motion about
    their posture at the launching stage's start (1: the human laws); kinematic_velocity: the
    DCM's CoM velocity from leg kinematics (KinematicComVelocity) instead of differencing the
    planned-foothold odometry; stand_leg_length: shortening [m] per metre of lateral DCM error
    [-] of the leg on the side away from the error, in the double stance after the stop's
    closing step has landed (StandingLegLength; 0: off); lift_load_share: the closing step
    lifts off only once the other foot carries this share [-] of the measured load, its
    leg's pattern clock held meanwhile for at most lift_hold_max [s] (LoadedLiftOff; 0: the
    pattern's clock alone).
    """

    ankle_dcm: float = 0.0
    legs: dict = field(default_factory=dict)
    walk: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)
    human_plan: bool = False
    foot_roll: float = 0.0
    upper_swing: float = 1.0
    kinematic_velocity: bool = False
    stand_leg_length: float = 0.0
    lift_load_share: float = 0.0
    #: [s] the pattern's double support (0.6 s x 0.2): the hold at most doubles it
    lift_hold_max: float = 0.12

    def __post_init__(self) -> None:
        for name, lo, hi in (("ankle_dcm", 0.0, 10.0), ("foot_roll", 0.0, 1.0),
                             ("upper_swing", 0.0, 1.0),
                             ("stand_leg_length", 0.0, 1.0), ("lift_load_share", 0.0, 1.0),
                             ("lift_hold_max", 0.0, 1.0)):  # fmt: skip
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"{name} must be a number in [{lo}, {hi}], got {v!r}")

    @property
    def retargets(self) -> bool:
        """Whether the leg pattern differs from GaitPlayer's default retargeting."""
        return bool(self.human_plan or self.walk or self.options)


#: The measured setup (robian walk --scenario human --setup balanced, or
#: robian_control.human_walk --pattern retargeted --setup balanced): the manikin walks the
#: whole schedule (7.0 s, 1.03 m, max pelvis tilt 4.3 deg) and still stands at 12 s (ankle
#: DCM alone: 3.41 s, sideways). Without the stop's ZMP offsets it fell at 5.96 s, forward.
#: The walk before the stop stays sensitive to the other gains (docs/experiments/human_balance.md,
#: session 4b).
BALANCED = HumanWalkSetup(
    # the DCM from the leg-kinematic CoM velocity, gains retuned on it
    # (docs/experiments/human_balance.md, session 4b: 5 of 8 single-gain +/-10 % variations stand,
    # against 0 of 8 on the odometry's velocity)
    kinematic_velocity=True,
    ankle_dcm=1.2,
    legs={"pelvis_attitude": 0.8},
    # the swing it was measured with (robian16's default until its late-landing swing, which
    # here falls at 3.94 s)
    walk={
        "step_width": 0.14,
        "toe_off_pitch": math.radians(10.0),
        "lift_exponents": (3.0, 5.0),
        "clearance": 0.05,
        # the stop's ZMP reference behind the soles' centres, over the rigid part of the
        # anthropometric foot (module docstring): 25 mm in the closing step's single support
        # (30 mm on the odometry's velocity), 20 mm in the standing after it
        "stop_zmp_back": 0.025,
        "stand_zmp_back": 0.02,
    },
    options={"knee_max": 0.8},
    foot_roll=0.5,
    upper_swing=0.5,
    # docs/experiments/human_balance.md, session 5: the standing after the closing step rocks onto
    # one foot; shortening the other leg by 0.1 x the lateral DCM error (<= 5 mm) stands 6 of the
    # 13 physical perturbations instead of 4 (the sign flipped: 0 of 13)
    stand_leg_length=0.1,
    # docs/experiments/human_balance.md, session 11 second round: the closing step lifts off
    # once the right foot carries 90 % of the load (held 8 ms past the plan's 4.92 s on this
    # body); on the 42-body sweep it holds in 7 bodies and stands 1 of 42, as without
    lift_load_share=0.9,
)

SETUPS = {"open": HumanWalkSetup(), "dcm": HumanWalkSetup(ankle_dcm=1.5), "balanced": BALANCED}
#: What `robian walk --scenario human` runs: the retargeted walk that stands the schedule
DEFAULT_SETUP = "balanced"


class StandingLegLength:
    """Leg joint offsets [rad] that shift the standing body's load sideways by leg length.

    In the double stance after the pattern's last step (the stop's closing step) has landed,
    the leg on the side away from the lateral DCM error e_y is shortened by
    min(gain |e_y|, limit) [m] (its planned ankle raised that much against the planned pelvis,
    leg_ik): the load moves onto the foot on the error's side, so the ZMP goes past the DCM
    and brings it back (the foot force difference control of position-controlled humanoids,
    Kajita et al., IROS 2010, in its simplest form). Between the feet this lever is the
    stance width, where the ankle strategy on the narrow anthropometric foot has its
    half-width (30 mm) only. Only shortening: the standing knees are nearly straight (1 cm
    of lengthening would take 10 deg of knee extension). gain [-] (m per m), limit [m].
    """

    def __init__(self, gain: float, limit: float = 0.005):
        if not (math.isfinite(gain) and gain >= 0 and math.isfinite(limit) and limit >= 0):
            raise ValueError(f"gain and limit must be finite and >= 0, got {gain}, {limit}")
        self.gain, self.limit = float(gain), float(limit)

    def rise(self, dcm_error_y: float) -> tuple[str, float] | None:
        """(side, rise [m]) of the leg to shorten for a lateral DCM error [m] (y left), or None."""
        dz = float(np.clip(self.gain * float(dcm_error_y), -self.limit, self.limit))
        if dz == 0.0:
            return None
        return ("left" if dz < 0 else "right"), abs(dz)

    def offsets(self, reference, t: float, dcm_error: np.ndarray) -> dict[str, float]:
        """{leg joint: offset [rad]} at t [s] for the DCM error (x, y) [m]; reference: the
        balance.PatternReference of the walk (its pattern's footsteps, pelvis, ankles, legs)."""
        steps = reference.pattern.footsteps
        if not steps or t < steps[-1].t_land or reference.swing(t) is not None:
            return {}
        r = self.rise(float(dcm_error[1]))
        if r is None:
            return {}

        side, dz = r
        base = reference.pelvis(t)
        plan_q = reference.legs(t)
        ankle = np.array(reference.ankle(t, side), dtype=float).copy()
        ankle[2] += dz
        qs = leg_ik(reference.geometry, side, base[None], np.eye(3)[None], ankle[None],
                    rot_y(np.array([reference.pitch(t, side)])))[0]  # fmt: skip
        i0 = 0 if side == "left" else 6
        off = qs - plan_q[i0 : i0 + 6]
        return {f"{side}_{suf}": float(off[j]) for j, suf in enumerate(LEG_SUFFIXES)}


class LoadedLiftOff:
    """The closing step's lift-off held until the other foot carries the load.

    The pattern lifts the closing foot at its planned time step.t_lift [s]; a body that
    comes into the stop late (the last cycle step landed late, the weight still on the
    closing foot) would then be left on no foot at all, or pushed over by the foot's
    push-off. Here the closing leg's own clock stops at t_lift until the measured normal
    force of the other foot (the stance foot of the closing step) is at least share [-] of
    both feet's, or the closing foot's own is below FOOT_LOADED_N, at most hold_max [s];
    from then on the leg plays its swing that much later (delay [s]). The rule is the load
    regulation of gait: the swing is not started while the limb still carries weight, i.e.
    until the contralateral limb has taken it (Duysens, Clarac & Cruse, Physiol. Rev. 80,
    2000, 83-133: unloading of the extensors as the condition for the stance-to-swing
    transition; Pearson, Prog. Brain Res. 143, 2004). Everything else keeps the pattern's
    clock (the CoM and ZMP references, the other leg): the time-indexed pattern is the
    reference, the lift-off follows the measured load.
    Its state follows from the loads fed tick by tick alone; step: the pattern's closing
    Footstep; share [-]; hold_max [s].
    """

    def __init__(self, step, share: float, hold_max: float):
        if not (math.isfinite(share) and 0.0 < share <= 1.0):
            raise ValueError(f"share must be in (0, 1], got {share!r}")
        if not (math.isfinite(hold_max) and hold_max >= 0.0):
            raise ValueError(f"hold_max must be finite and >= 0 s, got {hold_max!r}")
        self.step, self.share, self.hold_max = step, float(share), float(hold_max)
        self.stance = "right" if step.side == "left" else "left"
        #: [s] how much later than planned the closing leg plays its swing
        self.delay = 0.0
        #: whether the planned lift-off time has come / the lift-off has been decided (from
        #: then on the delay no longer grows)
        self.started = self.released = False
        #: [s] the first tick at or after the planned lift-off (where the leg's clock stops)
        self.t_hold = float(step.t_lift)

    def update(self, t: float, normal_force: dict[str, float]) -> float:
        """The closing leg's delay [s] after the tick at t [s]; normal_force: measured
        vertical load per foot [N] (contract.SIDES keys)."""
        if self.released or t < self.step.t_lift:
            return self.delay
        if not self.started:
            # held from the first tick at or after the planned lift-off: a load already on
            # the other foot then leaves the pattern's timing exactly as it is
            self.started, self.t_hold = True, float(t)
        load = {s: max(float(normal_force[s]), 0.0) for s in contract.SIDES}
        total = sum(load.values())
        held = t - self.t_hold
        # nothing to wait for once the closing foot itself is unloaded (FOOT_LOADED_N), even
        # if the other carries little either (a landing's bounce: both feet up for a few ms)
        closing = load[self.step.side]
        carried = total > 0.0 and load[self.stance] >= self.share * total
        if carried or closing < FOOT_LOADED_N or held >= self.hold_max:
            self.released = True
        self.delay = min(held, self.hold_max)
        return self.delay

    def holding(self) -> bool:
        """Whether the closing foot is being held on the ground past its planned lift-off."""
        return self.started and not self.released

    def leg_time(self, t: float, side: str) -> float:
        """The pattern time [s] side's leg plays at t [s] (t itself but for the closing leg)."""
        return t - self.delay if side == self.step.side else t


class _HeldReference(PatternReference):
    """A PatternReference whose closing leg keeps LoadedLiftOff's clock (hold): its planned
    ankle, pitch and sole, and the step's swing window, at the leg's own time, so the
    odometry and the leg strategies see the foot where it is held (the other series keep
    the pattern's clock).

    A foot held still while the planned pelvis moves on would soon be out of the leg's
    reach (the trailing leg is nearly straight at lift-off): while held, the foot turns
    further about its heel-off pivot on the floor (the pattern's pivot, the toe), as far
    as keeps the hip-to-ankle distance it had at the held time (the human's pre-swing:
    the heel rises while the other limb takes the weight), at most HOLD_PITCH_MAX; after
    the lift-off that extra pitch fades out linearly over the pattern's heel-up window
    (WalkParams.toe_off_window of the single support).
    """

    hold: LoadedLiftOff | None = None
    #: [rad] the most the held foot turns beyond the pattern's heel-up pitch
    HOLD_PITCH_MAX = 0.5

    def swing(self, t: float):
        """The step in the air at t (PatternReference.swing), the closing step's window
        shifted by the hold's delay, and none while it holds."""
        h = self.hold
        st = None if h is None else h.step
        if st is None or t < st.t_lift or (h.released and h.delay == 0.0):
            return super().swing(t)
        if h.holding():
            return None
        if t < st.t_land + h.delay:
            return st.side, st.t_lift + h.delay, st.t_land + h.delay
        return None

    def _pivot_arm(self, tl: float) -> np.ndarray:
        """The ankle seen from the swing's pivot in the foot frame (x, 0, z) [m] at the
        closing leg's time tl [s] (pattern.footsteps.foot_trajectories' r_p)."""
        g, wp, st = self.geometry, self.pattern.params, self.hold.step
        heel = g.foot_center_x - g.foot_length / 2
        sw = float(np.clip((tl - st.t_lift) / (st.t_land - st.t_lift), 0.0, 1.0))
        b = float(np.clip(sw / wp.swing_forward_share, 0.0, 1.0))
        b = b**3 * (10.0 - 15.0 * b + 6.0 * b * b)
        return np.array([-(g.pivot_x + (heel - g.pivot_x) * b), 0.0, g.ankle_height])

    def _turned(self, tl: float, extra: float) -> tuple[np.ndarray, float]:
        """(ankle [m], pitch [rad]) of the closing foot at its time tl, turned extra [rad]
        further about its pivot."""
        side = self.hold.step.side
        a = PatternReference.ankle(self, tl, side)
        th = PatternReference.pitch(self, tl, side)
        if extra == 0.0:
            return a, th
        arm = self._pivot_arm(tl)
        turn = rot_y(np.array([th + extra, th]))
        return a + (turn[0] - turn[1]) @ arm, th + extra

    def _hold_pitch(self, t: float) -> float:
        """The extra pitch [rad] that keeps the held leg's hip-to-ankle distance at t [s]
        (bisection; 0 if the leg is not stretched, HOLD_PITCH_MAX at most)."""
        h = self.hold
        side, t0 = h.step.side, h.leg_time(t, h.step.side)
        hip = hip_offset(self.geometry, side)
        length = np.linalg.norm(self.pelvis(t0) + hip - PatternReference.ankle(self, t0, side))
        base = self.pelvis(t) + hip

        def stretch(x: float) -> float:
            return float(np.linalg.norm(base - self._turned(t0, x)[0]) - length)

        lo, hi = 0.0, self.HOLD_PITCH_MAX
        if stretch(lo) <= 0.0:
            return 0.0
        if stretch(hi) > 0.0:
            return hi
        for _ in range(30):  # 0.5 rad / 2^30: far below the servos' resolution
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if stretch(mid) > 0.0 else (lo, mid)
        return hi

    def _held(self, t: float, side: str) -> tuple[np.ndarray, float] | None:
        """(ankle [m], pitch [rad]) of the held or late closing foot at t [s], or None where
        the pattern's own are meant (another side, no delay, the late swing landed)."""
        h = self.hold
        if h is None or h.delay == 0.0 or side != h.step.side:
            return None
        tl = h.leg_time(t, side)
        if tl >= h.step.t_land:
            return None
        if h.holding():
            return self._turned(tl, self._hold_pitch(t))
        t_rel = h.t_hold + h.delay  # the lift-off's tick (the leg's time: t_hold)
        if getattr(self, "_release", (None,))[0] != t_rel:
            self._release = (t_rel, self._hold_pitch(t_rel))
        window = self.pattern.params.toe_off_window * (h.step.t_land - h.step.t_lift)
        fade = max(0.0, 1.0 - (tl - h.t_hold) / window)
        return self._turned(tl, self._release[1] * fade)

    def ankle(self, t: float, side: str) -> np.ndarray:
        """Planned ankle [m] of side, the closing one where it is held."""
        held = self._held(t, side)
        return super().ankle(t, side) if held is None else held[0]

    def pitch(self, t: float, side: str) -> float:
        """Planned foot pitch [rad] of side, the closing one where it is held."""
        held = self._held(t, side)
        return super().pitch(t, side) if held is None else held[1]

    def foot_positions(self, t: float) -> dict[str, np.ndarray]:
        """Planned soles [m] per side, the closing one where it is held."""
        out = super().foot_positions(t)
        h = self.hold
        held = None if h is None else self._held(t, h.step.side)
        if held is not None:
            side = h.step.side
            out[side] = held[0] + rot_y(np.array(held[1])) @ self.sole_from_ankle[side]
        return out

    def held_offsets(self, t: float) -> dict[str, float]:
        """{closing leg joint: offset [rad]} that turn the pattern's targets at t into the
        held foot's: IK from the planned pelvis at t to the held ankle and pitch, less the
        IK to the planned ones at t (so no offset at all without a delay, and none once
        the late swing has landed)."""
        h = self.hold
        held = None if h is None else self._held(t, h.step.side)
        if held is None:
            return {}
        side = h.step.side
        base, rot = self.pelvis(t)[None], np.eye(3)[None]
        a = np.array([held[0], PatternReference.ankle(self, t, side)])
        p = np.array([held[1], PatternReference.pitch(self, t, side)])
        qs = leg_ik(self.geometry, side, np.repeat(base, 2, 0), np.repeat(rot, 2, 0), a, rot_y(p))
        off = qs[0] - qs[1]
        return {f"{side}_{suf}": float(off[j]) for j, suf in enumerate(LEG_SUFFIXES)}


class FootRollCompensation:
    """Ankle roll offsets [rad] that hold the leg's attitude instead of the foot's.

    kinematics: a balance.FootKinematics of the walking model; gain: share [-] of the sole's
    roll in the world added to the loaded ankle's roll target (an ankle roll turns the foot
    about +x relative to the shank, so foot roll = shank roll + ankle angle), weighted by the
    foot's share of the load; limit: offset bound [rad].
    """

    def __init__(self, kinematics, gain: float, limit: float = 0.1):
        self.kinematics, self.gain, self.limit = kinematics, float(gain), float(limit)

    def offsets(
        self,
        joint_names,
        q: np.ndarray,
        imu_quat_wxyz: np.ndarray,
        normal_force: dict[str, float],
    ) -> dict[str, float]:
        """{"<side>_ankle_roll": offset [rad]} for the loaded feet; q: joint positions [rad];
        normal_force: measured vertical load per foot [N]."""
        load = {s: max(float(normal_force[s]), 0.0) for s in contract.SIDES}
        total = sum(load.values())
        if total < FOOT_LOADED_N or self.gain == 0.0:
            return {}
        poses = self.kinematics.sole_poses(joint_names, q, imu_quat_wxyz)
        out = {}
        for s in contract.SIDES:
            if load[s] < FOOT_LOADED_N:
                continue
            rot = poses[s][1]
            roll = math.atan2(rot[2, 1], rot[2, 2])
            off = self.gain * load[s] / total * roll
            out[f"{s}_ankle_roll"] = float(np.clip(off, -self.limit, self.limit))
        return out


def human25_geometry():
    """human25's leg geometry for the planner [m]: robian16's legs (the same builder) with
    the anthropometric foot's width. The heel rise pivots at the toe tip as for robian16's
    rigid sole: pivoting at human25's metatarsal joint (toe_joint_x) fell earlier (measured:
    2.8 s against 3.4 s with the ankle DCM strategy at 1.5)."""
    params = dict(load_params())
    params.pop("robot_foot", None)  # human25 keeps the anthropometric foot
    width = float(leg_geometry(params=params)["foot_width"])
    return replace(robian16_geometry(), foot_width=width)


def human25_com_model(gait: Any):
    """Whole-body CoM of human25 for the planner, the upper body in the posture the human
    laws (gait) take at the start of the launching stage (trunk lean, arms), which the
    planner's default robian16 model (upright, the RPPP's masses) lacks."""
    import mujoco

    t0 = next(st.t0 for st in gait.stages if st.name == "launching")
    q, _, _ = gait.evaluate(t0)
    names = list(gait.joint_names)
    posture = {n: float(q[names.index(n)]) for n in contract.UPPER_JOINTS}

    class _PosedCoM(MujocoCoM):
        def set_state(self, pelvis_pos, q_legs):
            # qpos0 is MuJoCo's reference configuration (a hinge turns by qpos - qpos0), so
            # the posture goes into qpos, after the base class has set the legs.
            super().set_state(pelvis_pos, q_legs)
            for n, v in posture.items():
                self.data.qpos[self.model.jnt_qposadr[self.model.joint(n).id]] = v
            mujoco.mj_kinematics(self.model, self.data)
            mujoco.mj_comPos(self.model, self.data)

    return _PosedCoM(build_model("human25"), contract.LEG_JOINTS)


def human25_pattern(gait: Any, setup: HumanWalkSetup):
    """The retargeted leg pattern for human25: gait (robian_sim.gait laws) gives the timing;
    setup.walk / options override WalkParams / PlanOptions; setup.human_plan plans with
    human25's foot width and CoM model. Raises pattern.PatternError if no plan follows."""
    geom = human25_geometry() if setup.human_plan else robian16_geometry()
    com = human25_com_model(gait) if setup.human_plan else None
    params = params_from_gait(gait, geom, replace(WalkParams(), **setup.walk))
    opts = replace(PlanOptions(), **setup.options)
    return retarget(gait, geometry=geom, params=params, com_model=com, options=opts)


class UpperSwing:
    """The upper-body targets after t_from [s] scaled about the laws' posture q0 there:
    q0 + scale (q - q0), qd and qdd scaled alike (scale 1: unchanged). A pure function of
    the time and the laws (the same answer whichever ticks were asked before)."""

    def __init__(self, scale: float, t_from: float, q0: np.ndarray):
        self.scale, self.t_from = float(scale), float(t_from)
        self.q0 = np.asarray(q0, dtype=float)

    @classmethod
    def for_gait(cls, scale: float, gait: Any) -> UpperSwing:
        """From the start of gait's launching stage, about its upper-body posture there."""
        t0 = next(st.t0 for st in gait.stages if st.name == "launching")
        q, _, _ = gait.evaluate(t0)
        names = list(gait.joint_names)
        return cls(scale, t0, np.asarray(q)[[names.index(n) for n in contract.UPPER_JOINTS]])

    def apply(
        self, t: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q [rad], qd [rad/s], qdd [rad/s^2]) of contract.UPPER_JOINTS at time t [s]."""
        if self.scale == 1.0 or t <= self.t_from:
            return q, qd, qdd
        s = self.scale
        return self.q0 + s * (np.asarray(q) - self.q0), s * np.asarray(qd), s * np.asarray(qdd)


# -- the balanced walk as the node graph runs it (zmp_controller and gait_player for human25) --


def human_setup(name: str) -> HumanWalkSetup:
    """The HumanWalkSetup named name (a key of SETUPS); ValueError naming the allowed ones."""
    if name not in SETUPS:
        raise ValueError(f"human setup {name!r}: allowed {', '.join(sorted(SETUPS))}")
    return SETUPS[name]


def human_leg_laws(gait: Any, setup: HumanWalkSetup):
    """The retargeted leg pattern of setup (human25_pattern if it changes the plan, else
    GaitPlayer's default retargeting of gait)."""
    if setup.retargets:
        return human25_pattern(gait, setup)

    return retarget(gait)


class HumanBalanceController:
    """zmp_controller's core for human25: the leg strategies of a HumanWalkSetup, no masses.

    A robian_control.balance.BalanceController with the moving masses off and no strokes
    (human25 has no RPPP), odometry on the planned footholds, the setup's LegStrategyGains
    (ankle DCM, pelvis attitude, ...), plus FootRollCompensation: its offsets are added to
    the leg strategies' in BalanceOutput.leg_offsets, which zmp_controller publishes on
    /zmp_controller/leg_correction for gait_player to add to the pattern's /leg command.
    Inputs are what hardware has (joint positions, the pelvis IMU, the foot wrenches); the
    foot load is the wrench's normal force in the sole frame.

    kinematics: FootKinematics of human25; leg_laws: the RetargetedPattern gait_player plays;
    setup: the HumanWalkSetup; dt: control period [s]; mass: the manikin's mass [kg];
    prosthesis: LegStrategyGains fields of balance.prosthesis_balance (None: none).
    """

    def __init__(
        self,
        kinematics,
        leg_laws,
        setup: HumanWalkSetup,
        dt: float,
        mass: float,
        prosthesis: dict | None = None,
    ):
        self.setup = setup
        extra = {}
        controller_class = BalanceController
        if setup.kinematic_velocity:
            controller_class = _kinematic_velocity_controller(BalanceController)
            extra["com_velocity"] = KinematicComVelocity(setup.legs.get("com_cutoff_hz", 15.0), dt)
        reference = _HeldReference(leg_laws, kinematics.sole_from_ankle)
        #: the closing step's load-driven lift-off (None: the pattern's clock alone)
        self.lift = None
        if setup.lift_load_share > 0 and getattr(leg_laws, "footsteps", None):
            self.lift = LoadedLiftOff(
                leg_laws.footsteps[-1], setup.lift_load_share, setup.lift_hold_max
            )
            reference.hold = self.lift
        self.inner = controller_class(
            kinematics,
            reference,
            strokes={},
            dt=dt,
            enabled=False,  # no moving masses on the manikin
            legs=LegStrategyGains(
                ankle_dcm=setup.ankle_dcm,
                mass=mass,
                servo_kp=leg_servo_kp(kinematics.model),
                **setup.legs,
                **(prosthesis or {}),
            ),
            **extra,
        )
        self.feet = (
            FootRollCompensation(kinematics, setup.foot_roll) if setup.foot_roll > 0 else None
        )
        self.stand = (
            StandingLegLength(setup.stand_leg_length) if setup.stand_leg_length > 0 else None
        )
        self._last = None  # the output of the last tick with the feet loaded

    # what ZmpTick and zmp_controller read of a BalanceController
    @property
    def legs(self):
        """The LegStrategyGains (never None: the leg correction is always published)."""
        return self.inner.legs

    @property
    def enabled(self) -> bool:
        """ZMP control by moving masses: never on the manikin."""
        return False

    @property
    def clamp_count(self) -> int:
        """Slider clamps: none without sliders."""
        return 0

    @property
    def odometry(self) -> str:
        """The leg odometry of the inner controller ("planned")."""
        return self.inner.odometry

    def odom_point(self, p: np.ndarray) -> np.ndarray:
        """A plan-frame point p (3,) [m] in odom (BalanceController.odom_point)."""
        return self.inner.odom_point(p)

    def update(self, t, joint_names, q, imu_quat_wxyz, foot_wrenches, gse_names=(),
               gse_q=None, gse_qd=None, gse_qdd=None):  # fmt: skip
        """One tick at t [s] (BalanceController.update's arguments; no GSE laws): its
        BalanceOutput, leg_offsets including the foot roll compensation [rad]."""
        empty = np.zeros(0)
        if self.lift is not None:
            self.lift.update(t, {s: float(foot_wrenches[s][2]) for s in contract.SIDES})
        total = sum(max(0.0, float(foot_wrenches[s][2])) for s in contract.SIDES)
        if total < FOOT_LOADED_N and self._last is not None:
            # Both feet (nearly) unloaded: a landing foot's bounce, a few ms. The planned-
            # foothold odometry has no foot to stand on then (the pelvis estimate jumped to
            # the origin, a DCM error of metres that the CoM velocity filter kept for
            # ~0.1 s), so the last loaded tick's answer stands and the estimator skips it.
            return self._last
        out = self.inner.update(
            t, joint_names, q, imu_quat_wxyz, foot_wrenches, (), empty, empty, empty
        )
        self._last = out
        if self.lift is not None:
            for name, off in self.inner.pattern.held_offsets(t).items():
                out.leg_offsets[name] = out.leg_offsets.get(name, 0.0) + off
        if self.stand is not None and out.dcm_error is not None:
            for name, off in self.stand.offsets(self.inner.pattern, t, out.dcm_error).items():
                out.leg_offsets[name] = out.leg_offsets.get(name, 0.0) + off
        if self.feet is not None:
            load = {s: float(foot_wrenches[s][2]) for s in contract.SIDES}
            for name, off in self.feet.offsets(joint_names, q, imu_quat_wxyz, load).items():
                out.leg_offsets[name] = out.leg_offsets.get(name, 0.0) + off
        return out


def _kinematic_velocity_controller(base):
    """A subclass of balance.BalanceController (base) whose DCM uses the CoM velocity from
    leg kinematics (KinematicComVelocity) instead of differencing the odometry's CoM."""

    class _Controller(base):
        def __init__(self, *a, com_velocity: KinematicComVelocity, **k):
            super().__init__(*a, **k)
            self.kin_velocity = com_velocity
            self._wrenches = None

        def update(self, t, joint_names, q, imu_quat_wxyz, foot_wrenches, *rest):
            self._wrenches = foot_wrenches
            return super().update(t, joint_names, q, imu_quat_wxyz, foot_wrenches, *rest)

        def _dcm_error(self, t, com, com_vel):
            v = self.kin_velocity.update(self.kin, self._wrenches)
            return super()._dcm_error(t, com, v)

    return _Controller


class KinematicComVelocity:
    """The CoM velocity [m/s] from the legs: the rate of the CoM seen from each loaded sole
    (FootKinematics, world axes from the IMU), averaged by the feet's loads.

    The planned-foothold odometry puts each loaded foot at its planned spot; human25's feet
    land centimetres off them, so while the load moves between the feet (double support, a
    landing foot's bounce) the CoM estimate jumps by the feet's offset times the change of
    load share, and its difference quotient is a velocity of metres per second for a few
    ms, which the 15 Hz low-pass spreads into a DCM error of +/-5 cm that turns the ankle
    strategy over at each landing (measured). Seen from one sole over two ticks the CoM has
    no such jump (the sole does not move while loaded). Only feet loaded in both ticks count;
    with none, the last velocity stands. cutoff_hz: low-pass [Hz]; dt: control period [s].
    """

    def __init__(self, cutoff_hz: float, dt: float, threshold_n: float = LOAD_THRESHOLD_N):
        self.lowpass = LowPass(cutoff_hz, dt)
        self.dt, self.threshold = float(dt), float(threshold_n)
        self._prev: dict[str, np.ndarray] = {}
        self.v = np.zeros(3)

    def update(self, kinematics, foot_wrenches) -> np.ndarray:
        """The filtered velocity (3,) [m/s] after this tick (kinematics: the FootKinematics
        whose sole_poses and com_offset this tick's controller update has just called)."""
        d = kinematics.data
        com = d.subtree_com[kinematics._pelvis]
        rel = {s: com - d.site_xpos[i] for s, i in kinematics._sites.items()}
        num, den = np.zeros(3), 0.0
        for s, r in rel.items():
            w = max(0.0, float(foot_wrenches[s][2]))
            if w > self.threshold and s in self._prev:
                num += w * (r - self._prev[s]) / self.dt
                den += w
        self._prev = {
            s: r.copy() for s, r in rel.items() if float(foot_wrenches[s][2]) > self.threshold
        }
        if den > 0.0:
            self.v = self.lowpass(num / den)
        return self.v


def human_controller(
    setup: HumanWalkSetup,
    gait_source: str = "normative",
    control_rate: float = contract.CONTROL_RATE_HZ,
    params: dict | None = None,
    leg_laws=None,
    cycles: int = 2,
) -> HumanBalanceController:
    """zmp_controller's core for human25 with setup (what `robian walk --scenario human
    --setup NAME` runs). gait_source: the gait whose retargeting is the reference;
    control_rate [Hz]; params: a loaded parameter file (None: the shipped one); leg_laws: a
    RetargetedPattern instead of setup's (human_leg_laws); cycles: established cycles of
    the gait's schedule (the paper's 2)."""
    params = load_params(None) if params is None else params
    model = build_model("human25", params=params)
    if leg_laws is None:
        leg_laws = human_leg_laws(load_gait(gait_source, cycles=cycles), setup)
    return HumanBalanceController(
        FootKinematics(model), leg_laws, setup, 1.0 / float(control_rate),
        float(np.sum(model.body_mass)), prosthesis_balance(params),
    )  # fmt: skip


def human_player(
    setup: HumanWalkSetup, gait_source: str = "normative", leg_laws=None, cycles: int = 2
):
    """gait_player's GaitPlayer for human25 with setup: the setup's retargeted legs
    (human_leg_laws, or leg_laws) and the upper body's swing scaled by setup.upper_swing
    (UpperSwing) from the launching stage on; cycles: established cycles of the schedule."""

    class _SetupPlayer(GaitPlayer):
        def targets(self, t: float):
            out = super().targets(t)
            name = contract.UPPER_COMMAND.name
            tg = out[name]
            q, qd, qdd = self.upper_swing.apply(t, tg.q, tg.qd, tg.qdd)
            out[name] = JointTargets(tg.names, q, qd, qdd)
            return out

    player = _SetupPlayer("human25", "human", gait_source, cycles)  # legs replaced below
    player.pattern = "retargeted"
    player.leg_laws = human_leg_laws(player.gait, setup) if leg_laws is None else leg_laws
    player.upper_swing = UpperSwing.for_gait(setup.upper_swing, player.gait)
    return player
