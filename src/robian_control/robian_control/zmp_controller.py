"""zmp_controller: the moving-mass ZMP controller node (paper section IV).

Collects, for each tick, /joint_states, /imu, /foot_contact/left and /right and
/gse/joint_command with the same stamp (the lockstep sim publishes them all for
tick k), runs robian_control.balance.BalanceController, and publishes /zmp,
/zmp/filtered, /zmp_controller/mass_accel and the command the robot executes,
/rppp/joint_command. It never subscribes to /odom: hardware has none.

With the leg strategy on (parameter ankle_dcm > 0, the default: the DCM ankle strategy,
driven by the DCM error, never by the ZMP error, which is positive feedback, and the stance-hip
pelvis attitude feedback of SIMBICON, Yin et al. 2007, from the IMU), it also publishes the leg
target offsets of each tick on /zmp_controller/leg_correction (all 12 contract.LEG_JOINTS, 0
where none); gait_player (parameter leg_correction) adds them to the pattern's
/leg/joint_command of the same tick, so the robot still executes one leg command, from one
node.

For the human manikin (parameter model "human25", with human_setup naming a
robian_control.human_balance.SETUPS entry, e.g. "balanced"): no moving masses and no GSE
laws; the inputs are /joint_states, /imu and both /foot_contact, the core is
human_balance.HumanBalanceController (the setup's leg strategies and foot roll compensation),
and the outputs /zmp, /zmp/filtered and /zmp_controller/leg_correction (no /rppp).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from rclpy.node import Node

from robian_control.balance import DEFAULT_ANKLE_DCM, DEFAULT_ODOMETRY, DEFAULT_PELVIS_ATTITUDE
from robian_control.human_balance import human_controller, human_setup
from robian_control.zmp import ZMP_CUTOFF_HZ, MassLawGains
from robian_control.zmp_tick import HUMAN_INPUTS, INPUTS, ZmpTick, build_balance_controller
from robian_msgs_py import contract, hosted
from robian_msgs_py import convert as cv
from robian_msgs_py import realtime as rt
from robian_msgs_py.lifecycle import HostedNode, executor_kind, host_until_finished, make_executor
from robian_msgs_py.publishing import (
    AdvertiseWhenMatched,
    create_contract_publisher,
    declare_expected_readers,
    publish_reliably,
)
from robian_sim.params import load_params

OUTPUTS = (
    contract.ZMP,
    contract.ZMP_FILTERED,
    contract.ZMP_MASS_ACCEL,
    contract.RPPP_COMMAND,
    contract.DIAGNOSTICS,
)
#: What zmp_controller does not publish for human25 (no moving masses, no RPPP)
HUMAN_ABSENT = (contract.ZMP_MASS_ACCEL, contract.RPPP_COMMAND)


def _load(path: str) -> dict:
    return load_params(path)


class ZmpControllerNode(Node):
    """Answers each complete tick of inputs with the RPPP command of that tick."""

    def __init__(self, **kwargs):
        super().__init__("zmp_controller", **kwargs)
        self._min_readers = declare_expected_readers(self)
        self.declare_parameter("zmp_enabled", True)
        self.declare_parameter("cutoff_hz", ZMP_CUTOFF_HZ)
        self.declare_parameter("k_zmp", MassLawGains.k_zmp)
        self.declare_parameter("k_p", MassLawGains.k_p)
        self.declare_parameter("k_v", MassLawGains.k_v)
        self.declare_parameter("control_rate", contract.CONTROL_RATE_HZ)
        self.declare_parameter("pattern", "retargeted")
        self.declare_parameter("gait_source", "normative")
        self.declare_parameter("params_file", "")
        # leg odometry: "anchored" (feet fixed where they touched down) or "planned"
        self.declare_parameter("odometry", DEFAULT_ODOMETRY)
        # DCM ankle strategy gain [-] (0: off, the moving masses alone) and the stance-hip
        # pelvis attitude share [-] that goes with it (LegStrategyGains); both need ZMP on
        self.declare_parameter("ankle_dcm", DEFAULT_ANKLE_DCM)
        self.declare_parameter("pelvis_attitude", DEFAULT_PELVIS_ATTITUDE)
        # references follow the feet's landing offsets (BalanceController._feet_shift)
        self.declare_parameter("ref_follows_feet", True)
        # "robian16" or "human25" (with human_setup, a human_balance.SETUPS name)
        self.declare_parameter("model", "robian16")
        self.declare_parameter("human_setup", "balanced")
        self.declare_parameter("cycles", 2)  # established cycles of the gait's schedule
        gp = self.get_parameter
        cycles = int(gp("cycles").value)
        gains = MassLawGains(k_zmp=gp("k_zmp").value, k_p=gp("k_p").value, k_v=gp("k_v").value)
        self.model = str(gp("model").value)
        if self.model not in contract.MODELS:
            raise ValueError(f"parameter 'model' = {self.model!r}; allowed: {contract.MODELS}")
        inputs = INPUTS
        if self.model == "human25":
            self.core = human_controller(
                human_setup(str(gp("human_setup").value)),
                gp("gait_source").value,
                float(gp("control_rate").value),
                params=None if not gp("params_file").value else _load(gp("params_file").value),
                cycles=cycles,
            )
            inputs = HUMAN_INPUTS
        else:
            self.core = build_balance_controller(
                gp("params_file").value or None,
                gp("gait_source").value,
                float(gp("control_rate").value),
                float(gp("cutoff_hz").value),
                gains,
                bool(gp("zmp_enabled").value),
                odometry=str(gp("odometry").value),
                ankle_dcm=float(gp("ankle_dcm").value),
                pelvis_attitude=float(gp("pelvis_attitude").value),
                ref_follows_feet=bool(gp("ref_follows_feet").value),
                cycles=cycles,
            )
        # the per-tick reaction, shared with the composed runner (robian_control.composed);
        # its /diagnostics are this node's, with the real-time monitor below
        self.reaction = ZmpTick(self.core, diagnostics=False, inputs=inputs)
        # real time: latency from the tick's first input to /rppp, a watchdog
        self.clock_mode, silence = rt.declare_realtime_parameters(self)
        self.latency = rt.LatencyMonitor.for_rate(float(gp("control_rate").value))
        self.watchdog = rt.InputWatchdog(silence)
        self._last_js = None
        self._subs = {}
        # the EventsExecutor cannot pass message info (ROBIAN_EXECUTOR=events)
        with_info = executor_kind() != "events"
        for t in inputs:
            # /gse/joint_command in-process from gse_node when both are hosted (hosted.py)
            self._subs[t.name] = hosted.create_subscription(
                self,
                t,
                (lambda m, info, n=t.name: self._on_input(n, m, info))
                if with_info
                else (lambda m, n=t.name: self._on_input(n, m)),
            )
        self.create_subscription(
            contract.RUN_STATE.msg_class,
            contract.RUN_STATE.name,
            self._on_run_state,
            contract.RUN_STATE.qos.to_rclpy(),
        )
        # Subscriptions first, command publishers last (publishing.AdvertiseWhenMatched,
        # gse_node's /gse/command among the inputs): sim_node starts tick 0 when it sees
        # /rppp/joint_command.
        self.pubs: dict = {}
        self._gate = AdvertiseWhenMatched(
            self,
            [self._subs[t.name] for t in self.reaction.inputs],
            self._create_command_publishers,
            on_ready=self._start_watchdog,
        )
        self.finished = False
        self.get_logger().info(
            f"ZMP control {'on' if self.core.enabled else 'off'}, ankle strategy "
            f"{'on' if self.core.legs is not None else 'off'}, odometry {self.core.odometry}"
        )

    def _create_command_publishers(self) -> dict:
        outputs = OUTPUTS + ((contract.LEG_CORRECTION,) if self.core.legs is not None else ())
        if self.model == "human25":  # no moving masses
            outputs = tuple(t for t in outputs if t not in HUMAN_ABSENT)
        self.pubs = {
            t.name: create_contract_publisher(
                self, rt.stream_topic(t, self.clock_mode), self._min_readers.get(t.name, 0)
            )
            for t in outputs
        }
        return self.pubs

    def _start_watchdog(self) -> None:
        if self.clock_mode == "realtime":
            rt.start_watchdog(
                self, self.watchdog, self._on_robot_silent, self._subs[contract.JOINT_STATES.name]
            )

    def _on_run_state(self, msg) -> None:
        if msg.data in contract.RUN_STATE_FINAL:
            if not self.finished and self.latency.count and self.pubs:
                self._diagnostics(0, f"run {msg.data}")
            self.finished = True

    def _on_robot_silent(self, silence_s: float) -> None:
        """Safe command: the RPPP holds its last measured position, zero mass accelerations."""
        stamp = rt.hold_stamp(cv.time_to_ns(self._last_js.header.stamp), silence_s)
        frame = contract.FRAME_ODOM
        if self.model == "human25":  # no RPPP: gait_player holds the legs
            self._diagnostics(1, f"robot silent for {1e3 * silence_s:.1f} ms")
            return
        rt.publish_now(
            self.pubs[contract.ZMP_MASS_ACCEL.name], cv.vector3_msg(stamp, frame, np.zeros(3))
        )
        measured = dict(zip(self._last_js.name, self._last_js.position, strict=True))
        names = list(contract.RPPP_JOINTS)
        q = [measured.get(n, 0.0) for n in names]
        zero = [0.0] * len(q)
        rt.publish_now(
            self.pubs[contract.RPPP_COMMAND.name],
            cv.joint_trajectory_msg(stamp, names, q, zero, zero),
        )
        self._diagnostics(1, f"robot silent for {1e3 * silence_s:.1f} ms: RPPP held")

    def _diagnostics(self, level: int = 0, message: str = "", stamp: int | None = None) -> None:
        values = {**self.latency.close_window(), **self.watchdog.values()}
        values.update(
            stroke_clamps=self.core.clamp_count,
            dropped_ticks=self.reaction.dropped,
            zmp_enabled=self.core.enabled,
            clock_mode=self.clock_mode,
        )
        if self.clock_mode == "realtime":
            values.update(self.reaction.ticks.values())
        if stamp is None:
            stamp = cv.time_to_ns(self._last_js.header.stamp) if self._last_js else 0
        publish_reliably(
            self.pubs[contract.DIAGNOSTICS.name],
            cv.diagnostic_msg(stamp, "zmp_controller", values, level, message or "ok"),
        )

    def _newest(self, topic: str, msg, info) -> list:
        """Real time: with what else waits in the input queues, the newest complete tick's
        outputs (ZmpTick.on_batch): a controller behind the robot skips, never lags."""
        now = time.time_ns()
        batch = [(topic, msg, rt.received_ns(info, now))]
        for name, sub in self._subs.items():
            batch += [(name, m, rt.received_ns(i, now)) for m, i in rt.drain(sub)]
        js = [m for t, m, _ in batch if t == contract.JOINT_STATES.name]
        if js:
            self._last_js = max(js, key=lambda m: cv.time_to_ns(m.header.stamp))
        return self.reaction.on_batch(batch)

    def _on_input(self, topic: str, msg, info=None) -> None:
        if not self.pubs:  # real time: the robot runs before our publishers exist
            return
        if topic == contract.JOINT_STATES.name:
            self._last_js = msg
            if self.watchdog.feed() and self.pubs:
                self._diagnostics(0, "robot publishing again: control resumed")
        self.reaction.holding = self.watchdog.silent
        if self.clock_mode == "realtime":
            outputs = self._newest(topic, msg, info)
        else:
            outputs = self.reaction.on_input(topic, msg, rt.received_ns(info))
        if not outputs:
            return
        stamp = cv.time_to_ns(msg.header.stamp)
        if self.clock_mode == "realtime":  # the tick answered, maybe newer than msg's
            stamp = self.reaction.ticks.answered_ns
        for name, out in outputs:
            publish_reliably(self.pubs[name], out)
        t0 = self.reaction.completed_t0_ns
        if self.latency.record((time.time_ns() - t0) * 1e-9):
            self._diagnostics(stamp=stamp)


#: zmp_controller as a process hosts it (its own main, robian_control.controllers)
HOSTED = HostedNode(
    ZmpControllerNode,
    lambda node: node.pubs.values(),
    delivers=tuple(
        t.name for t in (*OUTPUTS, contract.LEG_CORRECTION) if t is not contract.DIAGNOSTICS
    ),
)


def main(args: list[str] | None = None) -> int:
    """Start zmp_controller; spin until the run is done or Ctrl-C."""
    return host_until_finished([HOSTED], "zmp_controller", args, make_executor)


if __name__ == "__main__":
    sys.exit(main())
