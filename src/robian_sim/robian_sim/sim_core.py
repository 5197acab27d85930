"""The MuJoCo simulation core behind sim_node: plain Python, no ROS.

One control tick = `substeps` physics steps (mj_step), so that the joint PD (MuJoCo
position actuators, see robian_sim.models.pd_ctrl) and the contact model run in C. Python
touches the simulation once per tick and physics step: it writes the actuator set-points,
steps, sums the joints' torques of each step (the tick's mean effort) and reads what a
robot's sensors would report (`Observation`).

Besides the walking model, the core owns the *embedded* realistic upper body
(paper III.A): the 13-DOF upper part welded at the down-torso centre of mass
and animated with the upper-body joint laws. Its wrench at the embedding point
is computed by MuJoCo's inverse dynamics (`mj_inverse`, which also evaluates
the force/torque sensors at the embedding site) from the laws' (q, q', q'').
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from robian_msgs_py import contract
from robian_sim import models
from robian_sim.fall import is_fallen, tilt_rad
from robian_sim.models import standing_state
from robian_sim.prosthesis import motor_name
from robian_sim.rppp_model import RpppFeedForward

#: Foot bodies whose subtree (foot + toe) carries the sole's contact points.
FOOT_BODIES = {"left": "left_foot", "right": "right_foot"}
SIDE_ORDER = ("left", "right")
#: MuJoCo warnings that mean the state was unstable and has been reset.
_DIVERGENCE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


class SimulationError(RuntimeError):
    """The simulation diverged (NaN state, MuJoCo warnings) or was misconfigured."""


def substeps_per_tick(dt: float, control_rate: float) -> int:
    """Physics steps per control tick; must be a whole number.

    dt: physics timestep [s]; control_rate: control ticks per second [Hz].
    """
    if not dt > 0:
        raise ValueError(f"physics timestep must be > 0 s, got {dt}")
    if not control_rate > 0:
        raise ValueError(f"control rate must be > 0 Hz, got {control_rate}")
    k = contract.whole_substeps(dt, control_rate)
    if k is None:
        raise ValueError(
            f"1 / (control_rate * dt) = {1.0 / (control_rate * dt):.6g} physics sub-steps "
            f"per tick is not a whole number (control_rate {control_rate} Hz, dt {dt} s); "
            "choose rates that divide"
        )
    return k


@dataclass
class Observation:
    """What the robot reports at one control tick (SI units, REP-103 axes)."""

    time_ns: int
    joint_names: tuple[str, ...]
    q: np.ndarray
    qd: np.ndarray
    effort: np.ndarray
    imu_quat_wxyz: np.ndarray
    imu_gyro: np.ndarray
    imu_accel: np.ndarray
    foot_wrench: dict[str, np.ndarray]  # ground on foot, foot frame, about the sole site
    base_pos: np.ndarray  # ground truth, for evaluation only (/odom)
    base_quat_wxyz: np.ndarray
    base_linvel: np.ndarray  # world frame
    base_angvel: np.ndarray  # body frame
    in_walk_wrench: np.ndarray | None = None  # human25: down-torso on upper part
    # per foot: total contact normal force [N] and loaded contact points; only with
    # observe(contact_detail=True) (no node publishes them: they cost a per-contact pass)
    foot_normal_force: dict[str, float] | None = None
    foot_loaded_points: dict[str, int] | None = None
    extras: dict[str, float] = field(default_factory=dict)


def _joint_indices(m: mujoco.MjModel, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    qadr, dadr = [], []
    for n in names:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)
        if jid < 0:
            raise SimulationError(f"joint {n!r} is not in the model")
        qadr.append(m.jnt_qposadr[jid])
        dadr.append(m.jnt_dofadr[jid])
    return np.array(qadr, dtype=int), np.array(dadr, dtype=int)


def _actuator_indices(m: mujoco.MjModel, names: Sequence[str]) -> np.ndarray:
    ids = []
    for n in names:
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n)
        if aid < 0:
            raise SimulationError(f"no actuator named {n!r} (actuators are named as joints)")
        ids.append(aid)
    return np.array(ids, dtype=int)


def _subtree_bodies(m: mujoco.MjModel, root: int) -> set[int]:
    out = {root}
    for b in range(m.nbody):
        p = b
        while p > 0:
            if p == root:
                out.add(b)
                break
            p = m.body_parentid[p]
    return out


class EmbeddedUpperBody:
    """The realistic upper part welded at the embedding point (paper III.A).

    Animated kinematically with the upper-body joint laws; its wrench at the
    embedding point is MuJoCo's inverse dynamics of those laws, read from the
    force/torque sensors at the embedding site (contract sign: the lower limbs'
    wrench on the upper part, +m_upper g vertical at rest; REP-103 axes).
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.data = mujoco.MjData(model)
        self.joint_names = contract.UPPER_JOINTS
        self._qadr, self._dadr = _joint_indices(model, self.joint_names)
        self._fadr = model.sensor_adr[model.sensor("embedding_force").id]
        self._tadr = model.sensor_adr[model.sensor("embedding_torque").id]
        self._site = model.site("torso_embedding").id

    def wrench(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """[Fx Fy Fz Mx My Mz] at the embedding point [N, N m] for the laws' (q, q', q'')."""
        d = self.data
        d.qpos[self._qadr] = q
        d.qvel[self._dadr] = qd
        d.qacc[self._dadr] = qdd
        mujoco.mj_inverse(self.model, d)
        r = d.site_xmat[self._site].reshape(3, 3)
        f = r @ d.sensordata[self._fadr : self._fadr + 3]
        t = r @ d.sensordata[self._tadr : self._tadr + 3]
        return np.concatenate([f, t])

    @classmethod
    def build(
        cls, mass: float | None = None, height: float | None = None, params: dict | None = None
    ) -> EmbeddedUpperBody:
        """The upper body of the manikin of mass [kg] and height [m] (None: the parameter
        file's), from params (a loaded parameter file; None: the shipped one)."""
        spec = models.build_spec("upper_body", mass=mass, height=height, params=params)
        return cls(spec.compile())


class UpperBodyLaws:
    """The upper-body joints' laws of a gait, in contract.UPPER_JOINTS order: what animates
    the embedded upper body (paper III.A).

    gait: robian_sim.gait laws with (at least) the upper-body joints.
    """

    def __init__(self, gait):
        self.gait = gait
        names = list(gait.joint_names)
        self._idx = np.array([names.index(n) for n in contract.UPPER_JOINTS])

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q', q'') of the upper-body joints at schedule time t [s]."""
        q, qd, qdd = self.gait.evaluate(t)
        i = self._idx
        return np.asarray(q)[i], np.asarray(qd)[i], np.asarray(qdd)[i]


class Simulation:
    """A walking model (human25 or robian16) on flat ground, stepped tick by tick.

    model: a compiled MjModel from robian_sim.models (actuators named as joints,
    sites "imu", "torso_embedding", foot bodies "left_foot"/"right_foot").
    kind: "human25" | "robian16"; control_rate [Hz].
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        kind: str,
        control_rate: float = contract.CONTROL_RATE_HZ,
        embedded: EmbeddedUpperBody | None = None,
        rppp_feedforward: RpppFeedForward | None = None,
    ):
        #: the RPPP servos' feed-forward of the commanded q'' (None: a PD on (q, q') only)
        self.rppp_feedforward = rppp_feedforward
        self.model = model
        self.data = mujoco.MjData(model)
        self.kind = kind
        self.joint_names = contract.joint_state_names(kind)
        self.actuated = (
            contract.HUMAN25_ACTUATED if kind == "human25" else contract.ROBIAN16_ACTUATED
        )
        self.control_rate = float(control_rate)
        self.dt = float(model.opt.timestep)
        self.substeps = substeps_per_tick(self.dt, self.control_rate)
        self.tick = 0
        # the joints' torque [N m or N] averaged over the last tick's physics steps, and the
        # tick it belongs to (observe's effort; None before the first step)
        self._effort_mean: np.ndarray | None = None
        self._effort_tick = -1
        self._effort_acc = np.zeros(model.nv)
        self.embedded = embedded
        self._qadr, self._dadr = _joint_indices(model, self.joint_names)
        self._act = _actuator_indices(model, self.actuated)
        self._act_of_joint = {n: i for i, n in enumerate(self.actuated)}
        # joint -> actuator id of a powered prosthesis's motor (its /prosthesis/command)
        self._motor_of_joint = {
            n: int(model.actuator(motor_name(n.split("_", 1)[0])).id)
            for n in self.actuated
            if n.endswith("_ankle_pitch")
            and mujoco.mj_name2id(
                model, mujoco.mjtObj.mjOBJ_ACTUATOR, motor_name(n.split("_", 1)[0])
            )
            >= 0
        }
        self.kp = model.actuator_gainprm[self._act, 0].copy()
        self.kv = -model.actuator_biasprm[self._act, 2].copy()
        if np.any(self.kp <= 0):
            bad = [self.actuated[i] for i in np.flatnonzero(self.kp <= 0)]
            raise SimulationError(f"actuators {bad} are not position servos (kp <= 0)")
        # per command group: (indices into actuated, actuator ids, kv / kp)
        self._cmd_cache: dict[tuple[str, ...], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._act_qadr = _joint_indices(model, self.actuated)[0]
        self._div_idx = np.array([int(w) for w in _DIVERGENCE_WARNINGS], dtype=int)
        lo, hi = int(self._div_idx.min()), int(self._div_idx.max()) + 1
        if hi - lo != len(self._div_idx):  # MuJoCo's enum order; a slice needs them adjacent
            raise SimulationError(f"divergence warnings {self._div_idx} are not adjacent")
        # views into MjData's buffers (fixed for its lifetime): a cached view and a list read
        # cost a fifth of d.warning.number[...] per tick
        self._div_counts = self.data.warning.number[lo:hi]
        self._qpos, self._qvel = self.data.qpos, self.data.qvel
        self._imu_site = model.site("imu").id
        self._base_body = model.body("pelvis").id
        fj = model.body_jntadr[self._base_body]
        self._base_qadr = model.jnt_qposadr[fj]
        self._base_dadr = model.jnt_dofadr[fj]
        self._foot_body = {s: model.body(b).id for s, b in FOOT_BODIES.items()}
        self._foot_site = {s: model.site(f"{b}_sole").id for s, b in FOOT_BODIES.items()}
        self._foot_geoms: dict[str, set[int]] = {}
        self._geom_side = np.full(model.ngeom, -1, dtype=int)  # geom -> SIDE_ORDER index
        for side, bid in self._foot_body.items():
            bodies = _subtree_bodies(model, bid)
            self._foot_geoms[side] = {
                g for g in range(model.ngeom) if model.geom_bodyid[g] in bodies
            }
            self._geom_side[sorted(self._foot_geoms[side])] = SIDE_ORDER.index(side)
        self._foot_bodies_roots = {
            side: [
                (b, int(model.body_rootid[b]))
                for b in sorted(_subtree_bodies(model, self._foot_body[side]))
            ]
            for side in SIDE_ORDER
        }
        # foot_wrench's gathers: the feet's bodies and their trees' roots as rows, and per
        # side its (body row, root row) pairs in the per-body order
        foot_bodies = [b for side in SIDE_ORDER for b, _ in self._foot_bodies_roots[side]]
        foot_roots = sorted({r for side in SIDE_ORDER for _, r in self._foot_bodies_roots[side]})
        self._foot_rows = (
            np.array(foot_bodies, dtype=int),
            np.array(foot_roots, dtype=int),
            [
                [
                    (foot_bodies.index(b), foot_roots.index(r))
                    for b, r in self._foot_bodies_roots[side]
                ]
                for side in SIDE_ORDER
            ],
        )
        self._feet_sites = np.array([self._foot_site[s] for s in SIDE_ORDER], dtype=int)
        self._elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._gyro = self._sensor_adr("imu_gyro")
        self._accel = self._sensor_adr("imu_accel")
        self._inwalk_f = self._sensor_adr("embedding_force")
        self._inwalk_t = self._sensor_adr("embedding_torque")
        self._embed_site = model.site("torso_embedding").id
        self.standing_height = float("nan")
        self.estop = False

    def _sensor_adr(self, name: str) -> int | None:
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        return None if sid < 0 else int(self.model.sensor_adr[sid])

    # ------------------------------------------------------------------ state
    @property
    def motor_joints(self) -> list[str]:
        """The joints driven by a motor (a powered prosthesis's ankle), [] for none."""
        return sorted(self._motor_of_joint)

    @property
    def time_ns(self) -> int:
        """Simulated time of the current tick [ns], exact (tick / rate)."""
        return round(self.tick * 1_000_000_000 / self.control_rate)

    def reset_standing(self) -> None:
        """The neutral double stance at rest on the ground, servos holding it.

        robian_sim.models.standing_state: legs leaning so the CoM is over the
        soles, the base settled on the contact springs and the servo set-points
        including their static deflection, so tick 0 starts without a sway.
        """
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        qpos, ctrl = standing_state(m)
        d.qpos[:] = qpos
        d.ctrl[:] = ctrl
        mujoco.mj_forward(m, d)
        self.standing_height = float(d.qpos[self._base_qadr + 2])
        self.tick = 0

    def hold_current_posture(self) -> None:
        """Set every servo to the current joint positions (zero velocity)."""
        self.data.ctrl[self._act] = self.data.qpos[self._act_qadr]

    # --------------------------------------------------------------- commands
    def apply_command(
        self,
        names: Sequence[str],
        q: np.ndarray,
        qd: np.ndarray,
        qdd: np.ndarray | None = None,
    ) -> None:
        """Joint targets (q [rad|m], qd) of a group of actuated joints, through the PD.

        qdd: the commanded accelerations [rad/s^2 | m/s^2]; with rppp_feedforward, the RPPP
        joints' servos add the force that motion needs (ctrl += tau_ff / kp), the others
        ignore it.
        """
        key = tuple(names)
        cached = self._cmd_cache.get(key)
        if cached is None:
            try:
                idx = np.array([self._act_of_joint[n] for n in key], dtype=int)
            except KeyError as exc:
                raise ValueError(f"joint {exc.args[0]!r} is not actuated in {self.kind}") from None
            # models.pd_ctrl's kv / kp once per group: the same set-points, computed as it does
            cached = (idx, self._act[idx], self.kv[idx] / self.kp[idx])
            self._cmd_cache[key] = cached
        if self.estop:
            return
        idx, act, ratio = cached
        ctrl = np.asarray(q, dtype=float) + ratio * np.asarray(qd, dtype=float)
        if qdd is not None and self.rppp_feedforward is not None:
            tau = self.rppp_feedforward.forces(key, q, qd, qdd)
            if tau is not None:
                ctrl = ctrl + tau / self.kp[idx]
        self.data.ctrl[act] = ctrl

    def apply_effort(self, names: Sequence[str], effort: np.ndarray) -> None:
        """Motor torques effort [N m] of the joints names (a powered prosthesis's ankle, its
        actuator robian_sim.prosthesis.motor_name); MuJoCo clips them to its torque limit."""
        for n, tau in zip(names, effort, strict=True):
            a = self._motor_of_joint.get(n)
            if a is None:
                raise ValueError(
                    f"joint {n!r} has no motor in this {self.kind}; motors: "
                    f"{sorted(self._motor_of_joint) or 'none'}"
                )
            if not self.estop:
                self.data.ctrl[a] = float(tau)

    def set_estop(self, engaged: bool) -> None:
        """Emergency stop: joint damping only (tau = -Kv qd), commands ignored until released."""
        self.estop = bool(engaged)

    # -------------------------------------------------------------- stepping
    def step(self) -> None:
        """Advance one control tick (substeps physics steps in C)."""
        m, d = self.model, self.data
        if self.estop:
            d.ctrl[self._act] = d.qpos[self._act_qadr]
            for a in self._motor_of_joint.values():  # a motor's drive damping alone
                d.ctrl[a] = 0.0
        # one step at a time, summing each step's joint torques: /joint_states' effort is
        # their mean over the tick, the torque that acted on the joint over it (effort x the
        # joint's motion is its work). The last step's torque alone is not: a servo's PD
        # follows q within the tick, a powered ankle's commanded torque is held over it, so
        # the two sides of the prosthesis check measured different things (the intact ankle's
        # push-off work read 0.95 J where its tick-mean torque does 1.29 J: docs/prosthesis.md)
        acc = self._effort_acc
        acc[:] = 0.0
        for _ in range(self.substeps):
            mujoco.mj_step(m, d)
            # the forward pass of this step: the torques that acted over it (whole vectors,
            # in place: cheaper than indexing the joints at every step)
            acc += d.qfrc_actuator
            acc += d.qfrc_passive
        self._effort_mean = acc[self._dadr] / self.substeps
        self.tick += 1
        self._effort_tick = self.tick
        # MuJoCo resets the state silently (with a warning counter) when it
        # meets a NaN or huge value: a reset robot must not pass for a walk.
        # One read of the counters and one dot product per state vector (NaN and inf
        # propagate through it; MuJoCo bounds finite values at 1e10, so the squares
        # cannot overflow): a fraction of per-element checks' cost.
        qp, qv = self._qpos, self._qvel
        if any(self._div_counts.tolist()) or not math.isfinite(float(qp @ qp + qv @ qv)):
            names = [w.name for w in _DIVERGENCE_WARNINGS if d.warning[w].number]
            raise SimulationError(
                f"simulation diverged at tick {self.tick} (t = {self.time_ns * 1e-9:.4f} s): "
                f"{', '.join(names) or 'NaN state'}"
            )

    # ----------------------------------------------------------- observation
    def foot_wrench(self) -> dict[str, np.ndarray]:
        """Ground-on-foot wrench [Fx Fy Fz Mx My Mz] per foot [N, N m], in the foot's sole
        frame about its sole site.

        The sum of MuJoCo's cfrc_ext over the foot's bodies (foot and toe; the feet touch
        nothing but the ground), each a spatial force about its tree's subtree CoM, moved to
        the sole site: computed in C by mj_rnePostConstraint, 7x cheaper than a per-contact
        sum and equal to it to rounding (tested against mj_contactForce). The moment arms
        and sums are plain floats: on 3-vectors numpy's per-call cost (1-2 us) was 80 % of
        the physics core's overhead; each operation and its order are those of the former
        vectorised pass, so the wrenches are the same to the bit.
        """
        m, d = self.model, self.data
        mujoco.mj_rnePostConstraint(m, d)
        bodies, roots, rows = self._foot_rows
        cfrc = d.cfrc_ext[bodies].tolist()
        com = d.subtree_com[roots].tolist()
        sites = d.site_xpos[self._feet_sites].tolist()
        xmat = d.site_xmat
        out = {}
        for k, side in enumerate(SIDE_ORDER):
            px, py, pz = sites[k]
            tx = ty = tz = fx = fy = fz = 0.0
            for i, j in rows[k]:
                ax, ay, az, bx, by, bz = cfrc[i]
                cx, cy, cz = com[j]
                rx, ry, rz = cx - px, cy - py, cz - pz
                tx += ax + ry * bz - rz * by
                ty += ay + rz * bx - rx * bz
                tz += az + rx * by - ry * bx
                fx += bx
                fy += by
                fz += bz
            # into the sole frame: [f; t]^T R = (R^T f, R^T t), one matmul (numpy's BLAS
            # rounding; equal to the two R^T @ v products to rounding, test_sim_core)
            rot = xmat[self._foot_site[side]].reshape(3, 3)
            out[side] = (np.array([[fx, fy, fz], [tx, ty, tz]]) @ rot).ravel()
        return out

    def foot_contact(self) -> tuple[dict[str, np.ndarray], dict[str, float], dict[str, int]]:
        """(foot_wrench(), total contact normal force [N], number of loaded contact points)
        per foot; the loaded points are those whose normal force is above 1e-6 N."""
        m, d = self.model, self.data
        wrench = self.foot_wrench()
        n = d.ncon
        c = d.contact
        if self._elliptic:
            fn_all = d.efc_force[c.efc_address[:n]] if n else np.zeros(0)
        else:
            f6 = np.zeros(6)
            fn_all = np.zeros(n)
            for i in range(n):
                mujoco.mj_contactForce(m, d, i, f6)
                fn_all[i] = f6[0]
        s1 = self._geom_side[c.geom1[:n]]
        s2 = self._geom_side[c.geom2[:n]]
        loaded_mask = fn_all > 1e-6
        normal, loaded = {}, {}
        for k, side in enumerate(SIDE_ORDER):
            sel = ((s1 == k) | (s2 == k)) & loaded_mask
            normal[side] = float(fn_all[sel].sum())
            loaded[side] = int(np.count_nonzero(sel))
        return wrench, normal, loaded

    def observe(self, contact_detail: bool = False) -> Observation:
        """The robot's report for the current tick; contact_detail: also each foot's
        contact normal force and loaded points (foot_contact)."""
        d = self.data
        # q and q' are exact at t_k. Sensors and contact forces come from the
        # forward pass of the tick's last physics step, i.e. t_k - dt: one
        # physics step of sensor latency, as a robot's sensors have, instead of
        # a second forward pass per tick that would cost a third of the physics.
        q = d.qpos[self._qadr]  # index arrays: numpy copies already
        qd = d.qvel[self._dadr]
        if self._effort_tick == self.tick and self._effort_mean is not None:
            effort = self._effort_mean.copy()  # the mean over the tick's physics steps
        else:  # before the first step (tick 0): the torques at the current state
            effort = d.qfrc_actuator[self._dadr] + d.qfrc_passive[self._dadr]
        b = self._base_qadr
        quat = d.qpos[b + 3 : b + 7].copy()
        bd = self._base_dadr
        gyro = (
            d.sensordata[self._gyro : self._gyro + 3].copy()
            if self._gyro is not None
            else (d.qvel[bd + 3 : bd + 6].copy())
        )
        accel = (
            d.sensordata[self._accel : self._accel + 3].copy()
            if self._accel is not None
            else np.zeros(3)
        )
        if contact_detail:
            wrench, normal, loaded = self.foot_contact()
        else:
            wrench, normal, loaded = self.foot_wrench(), None, None
        in_walk = None
        if self._inwalk_f is not None and self.kind == "human25":
            r = d.site_xmat[self._embed_site].reshape(3, 3)
            f = r @ d.sensordata[self._inwalk_f : self._inwalk_f + 3]
            t = r @ d.sensordata[self._inwalk_t : self._inwalk_t + 3]
            in_walk = np.concatenate([f, t])
        return Observation(
            time_ns=self.time_ns,
            joint_names=self.joint_names,
            q=q,
            qd=qd,
            effort=effort,
            imu_quat_wxyz=quat,
            imu_gyro=gyro,
            imu_accel=accel,
            foot_wrench=wrench,
            foot_normal_force=normal,
            foot_loaded_points=loaded,
            base_pos=d.qpos[b : b + 3].copy(),
            base_quat_wxyz=quat,
            base_linvel=d.qvel[bd : bd + 3].copy(),
            base_angvel=d.qvel[bd + 3 : bd + 6].copy(),
            in_walk_wrench=in_walk,
        )

    def base_tilt(self) -> float:
        """Angle between the pelvis z axis and the vertical [rad]."""
        return float(tilt_rad(self.data.qpos[self._base_qadr + 3 : self._base_qadr + 7]))

    def fallen(self) -> bool:
        """The fall criterion (robian_sim.fall) on the current pelvis pose."""
        h = float(self.data.qpos[self._base_qadr + 2])
        return is_fallen(self.base_tilt(), h, self.standing_height)


def _add_imu_sensors(spec: mujoco.MjSpec) -> None:
    """A gyro and an accelerometer at the pelvis "imu" site, unless the model has them."""
    names = {s.name for s in spec.sensors}
    if "imu_gyro" not in names:
        spec.add_sensor(
            name="imu_gyro",
            type=mujoco.mjtSensor.mjSENS_GYRO,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname="imu",
        )
    if "imu_accel" not in names:
        spec.add_sensor(
            name="imu_accel",
            type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname="imu",
        )


def build_simulation(
    kind: str = "robian16",
    mass: float | None = None,
    height: float | None = None,
    params: dict | None = None,
    dt: float = contract.PHYSICS_DT,
    control_rate: float = contract.CONTROL_RATE_HZ,
    with_embedded: bool = True,
    rppp_feedforward: bool = True,
) -> tuple[Simulation, str]:
    """The walking model of `kind` ready to step, and its MJCF text.

    mass [kg], height [m]: None for the parameter file's; dt: physics timestep
    [s]; control_rate [Hz]; with_embedded: also build the embedded upper body
    (the GSE's wrench source); rppp_feedforward: robian16's RPPP servos add the force of
    the commanded q'' (robian_sim.rppp_model.RpppFeedForward).
    """
    if kind not in contract.MODELS:
        raise ValueError(f"model must be one of {contract.MODELS}, got {kind!r}")
    substeps_per_tick(dt, control_rate)  # fail early, before building anything
    spec = models.build_spec(kind, mass=mass, height=height, params=params)
    _add_imu_sensors(spec)
    spec.option.timestep = dt
    model = spec.compile()
    xml = spec.to_xml()
    embedded = EmbeddedUpperBody.build(mass, height, params) if with_embedded else None
    ff = None
    if kind == "robian16" and rppp_feedforward:
        ff = RpppFeedForward(
            models.build_spec("rppp", mass=mass, height=height, params=params).compile()
        )
    sim = Simulation(
        model, kind, control_rate=control_rate, embedded=embedded, rppp_feedforward=ff
    )
    return sim, xml
