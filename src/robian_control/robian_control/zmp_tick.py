"""zmp_controller's per-tick reaction, without the transport (no rclpy node, no DDS).

`ZmpTick.on_input` collects the inputs of each tick by stamp (/joint_states, /imu,
both /foot_contact and /gse/joint_command) and, once a tick is complete, runs the
BalanceController and returns the output messages of that tick. The zmp_controller
node (over DDS) and the composed runner (robian_control.composed) both call it, so
that both give the same bag bit for bit.

With the leg strategy on (the core's `legs`: the DCM ankle strategy and the stance-hip
pelvis attitude feedback), each tick also gives the leg target offsets on
/zmp_controller/leg_correction (all 12 contract.LEG_JOINTS, 0 where none), which
GaitPlayerTick adds to the pattern's /leg/joint_command of the same tick.

The real-time concerns stay in the node: its own latency monitor and /diagnostics
(`diagnostics=False` here), and, while the robot is silent, `holding` (a tick that
completes then is dropped: the node's safe command stands).
"""

from __future__ import annotations

import time

import numpy as np

from robian_control.balance import (
    DEFAULT_ANKLE_DCM,
    DEFAULT_ODOMETRY,
    DEFAULT_PELVIS_ATTITUDE,
    BalanceController,
    controller_for,
)
from robian_control.pattern import walk_pattern
from robian_control.zmp import MassLawGains
from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py.realtime import NewestTicks
from robian_sim.gait import load_gait
from robian_sim.params import load_params

INPUTS = (
    contract.JOINT_STATES,
    contract.IMU,
    contract.FOOT_CONTACT_LEFT,
    contract.FOOT_CONTACT_RIGHT,
    contract.GSE_COMMAND,
)
#: human25's inputs: no GSE laws, since the manikin has no RPPP (no /rppp, no mass accelerations
#: out either: only the ZMP estimates and the leg correction)
HUMAN_INPUTS = INPUTS[:-1]
#: Latency statistics go out on /diagnostics every this many controlled ticks.
LATENCY_WINDOW_TICKS = 250


def _pattern(gait_source: str, cycles: int = 2):
    return walk_pattern(load_gait(gait_source, cycles=cycles))


def build_balance_controller(
    params_file: str | None,
    gait_source: str,
    control_rate: float,
    cutoff_hz: float,
    gains: MassLawGains,
    enabled: bool,
    odometry: str = DEFAULT_ODOMETRY,
    ankle_dcm: float = DEFAULT_ANKLE_DCM,
    pelvis_attitude: float = DEFAULT_PELVIS_ATTITUDE,
    ref_follows_feet: bool = True,
    params: dict | None = None,
    pattern=None,
    cycles: int = 2,
    **extra,
) -> BalanceController:
    """The ZMP controller core of the Robian model of `params_file` (None: the shipped one).

    gait_source: the gait whose retargeted pattern is the reference; control_rate [Hz];
    cutoff_hz: the ZMP low-pass cut-off [Hz]; gains: the moving-mass law's gains;
    enabled: ZMP control on (off: the GSE laws pass unchanged); odometry: "anchored" |
    "planned"; ankle_dcm: DCM ankle strategy gain [-] (0: off); pelvis_attitude:
    stance-hip pelvis attitude share [-]; ref_follows_feet: references follow the feet's
    landing offsets. Tuning (robian_control.walk_offline): params, a loaded parameter
    file instead of params_file; pattern, a RetargetedPattern instead of gait_source's;
    extra, other keywords of robian_control.balance.controller_for (legs_extra,
    stroke_margin); cycles: established cycles of the gait's schedule (the paper's 2). The
    controller is controller_for's.
    """
    return controller_for(
        load_params(params_file or None) if params is None else params,
        _pattern(gait_source, cycles) if pattern is None else pattern,
        dt=1.0 / float(control_rate),
        enabled=bool(enabled),
        cutoff_hz=float(cutoff_hz),
        gains=gains,
        odometry=str(odometry),
        ankle_dcm=float(ankle_dcm),
        pelvis_attitude=float(pelvis_attitude),
        ref_follows_feet=bool(ref_follows_feet),
        **extra,
    )


class ZmpTick:
    """Answers each complete tick of inputs with the outputs of that tick.

    core: the BalanceController; diagnostics: add the latency /diagnostics every
    LATENCY_WINDOW_TICKS ticks (a node with its own real-time monitor passes False).
    Inputs of older ticks still incomplete when a newer tick completes are dropped and
    counted (`dropped`). inputs: the topics a tick needs (HUMAN_INPUTS for human25's
    human_balance.HumanBalanceController).
    """

    def __init__(self, core: BalanceController, diagnostics: bool = True, inputs=INPUTS):
        self.core = core
        self.inputs = tuple(inputs)
        self.diagnostics = bool(diagnostics)
        self.pending: dict[int, dict[str, object]] = {}
        self.dropped = 0
        self.latency: list[float] = []
        self.holding = False  # set by a real-time node while the robot is silent
        self.completed_t0_ns: int | None = None  # first input of the last completed tick
        # real time only (on_batch): the newest complete tick answered, older ones skipped
        self.ticks = NewestTicks()

    def on_input(
        self, topic: str, msg, received_ns: int | None = None
    ) -> list[tuple[str, object]]:
        """Take one input message; returns the outputs (topic, message) it completes.

        received_ns: when the transport received it [ns, wall clock] (None: now); the
        first input of a tick starts its latency.
        """
        stamp = cv.time_to_ns(msg.header.stamp)
        t0 = time.time_ns() if received_ns is None else int(received_ns)
        slot = self.pending.setdefault(stamp, {"t0": t0})
        slot[topic] = msg
        if len(slot) != len(self.inputs) + 1:
            return []
        del self.pending[stamp]
        if self.holding:  # a late tick of a silent robot: the node's hold stands
            self.dropped += 1
            return []
        self.completed_t0_ns = slot["t0"]
        out = self.control(stamp, slot)
        stale = [s for s in self.pending if s < stamp]
        for s in stale:
            del self.pending[s]
        self.dropped += len(stale)
        return out

    def on_batch(self, inputs: list) -> list[tuple[str, object]]:
        """Real time: every waiting input at once; the outputs of the newest complete tick.

        inputs: [(topic, message, received_ns)], all that waited in the queues. Inputs of
        ticks at or before the newest answered one are dropped (stale); only the newest
        complete tick is controlled, the older waiting ones are skipped (`ticks`) and
        their inputs dropped. [] when no tick is complete yet.
        """
        batch = ((t, cv.time_to_ns(m.header.stamp), m, r) for t, m, r in inputs)
        newest = self.ticks.take_newest(self.pending, batch, len(self.inputs))
        if newest is None:
            return []
        stamp, slot = newest
        if self.holding:  # a late tick of a silent robot: the node's hold stands
            return []
        self.completed_t0_ns = slot["t0"]
        return self.control(stamp, slot)

    def control(self, stamp: int, slot: dict) -> list[tuple[str, object]]:
        """The outputs of one complete tick (slot: input topic -> message, "t0")."""
        js = slot[contract.JOINT_STATES.name]
        imu_q, _, _ = cv.imu_arrays(slot[contract.IMU.name])
        feet = {
            "left": cv.wrench_array(slot[contract.FOOT_CONTACT_LEFT.name]),
            "right": cv.wrench_array(slot[contract.FOOT_CONTACT_RIGHT.name]),
        }
        gse = slot.get(contract.GSE_COMMAND.name)
        if gse is None:  # human25: no RPPP
            gnames, gq = (), np.zeros(0)
            gqd = gqdd = gq
        else:
            _, gnames, gq, gqd, gqdd = cv.joint_trajectory_arrays(gse)
        out = self.core.update(
            stamp * 1e-9, js.name, np.asarray(js.position), imu_q, feet, gnames, gq, gqd, gqdd
        )
        # REP-105 odom (continuous, may drift from the true world): the walking pattern's
        # frame, located by leg odometry on the planned footholds, moved so that the base
        # starts at its origin, as the simulator's ground-truth /odom does.
        frame = contract.FRAME_ODOM
        odom = self.core.odom_point
        msgs: list[tuple[str, object]] = []
        if out.zmp is not None:
            msgs.append((contract.ZMP.name, cv.point_msg(stamp, frame, odom(out.zmp))))
        if out.zmp_filtered is not None:
            zf = odom(out.zmp_filtered)
            msgs.append((contract.ZMP_FILTERED.name, cv.point_msg(stamp, frame, zf)))
        if gse is not None:
            msgs.append(
                (contract.ZMP_MASS_ACCEL.name, cv.vector3_msg(stamp, frame, out.mass_accel))
            )
        if self.core.legs is not None:
            off = np.array([out.leg_offsets.get(n, 0.0) for n in contract.LEG_JOINTS])
            z = np.zeros(len(off))
            msgs.append(
                (
                    contract.LEG_CORRECTION.name,
                    cv.joint_trajectory_msg(stamp, contract.LEG_JOINTS, off, z, z),
                )
            )
        if gse is not None:
            rppp = cv.joint_trajectory_msg(
                stamp, out.rppp_names, out.rppp_q, out.rppp_qd, out.rppp_qdd
            )
            msgs.append((contract.RPPP_COMMAND.name, rppp))
        if not self.diagnostics:
            return msgs
        self.latency.append((time.time_ns() - slot["t0"]) * 1e-9)
        if len(self.latency) >= LATENCY_WINDOW_TICKS:
            lat = np.array(self.latency) * 1e6
            self.latency.clear()
            msgs.append(
                (
                    contract.DIAGNOSTICS.name,
                    cv.diagnostic_msg(
                        stamp,
                        "zmp_controller",
                        {
                            "latency_p50_us": f"{np.percentile(lat, 50):.0f}",
                            "latency_p99_us": f"{np.percentile(lat, 99):.0f}",
                            "latency_max_us": f"{lat.max():.0f}",
                            "stroke_clamps": self.core.clamp_count,
                            "dropped_ticks": self.dropped,
                            "zmp_enabled": self.core.enabled,
                        },
                    ),
                )
            )
        return msgs
