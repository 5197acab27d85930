"""gait_player: publishes the joint targets of the gait laws tick by tick.

A pure reaction to /joint_states: each state message of tick k is answered by
the targets of tick k, stamped with the same time, so the simulator's lockstep
can match them (docs/architecture.md, 'Lockstep'). Exits when /robian/run_state says done or
aborted.

With the parameter leg_correction (robian walk sets it when zmp_controller runs its DCM
ankle strategy), the /leg/joint_command of tick k waits for zmp_controller's
/zmp_controller/leg_correction of tick k and adds its offsets to the pattern's targets.

With the parameter human_setup (model human25; a robian_control.human_balance.SETUPS name,
e.g. "balanced"), the legs play that setup's retargeted pattern and the upper body its
scaled swing (human_balance.human_player); "" (default): the plain laws of `pattern`.
"""

from __future__ import annotations

import sys
import time

from rclpy.node import Node

from robian_control.human_balance import human_player, human_setup
from robian_control.player_tick import GaitPlayerTick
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
from robian_sim.gait.schedule import CYCLES


class GaitPlayerNode(Node):
    """Answers each /joint_states with the gait laws' targets at its stamp."""

    def __init__(self, **kwargs):
        super().__init__("gait_player", **kwargs)
        self._min_readers = declare_expected_readers(self)
        self.declare_parameter("model", "robian16")
        self.declare_parameter("pattern", "retargeted")
        self.declare_parameter("gait_source", "normative")
        self.declare_parameter("leg_correction", False)
        self.declare_parameter("human_setup", "")
        self.declare_parameter("cycles", CYCLES)  # established cycles of the schedule
        cycles = int(self.get_parameter("cycles").value)
        self.leg_correction = bool(self.get_parameter("leg_correction").value)
        model = self.get_parameter("model").value
        pattern = self.get_parameter("pattern").value
        setup = str(self.get_parameter("human_setup").value)
        # the per-tick reaction, shared with the composed runner (robian_control.composed);
        # a human setup replaces its player (so the default retargeting is not planned)
        self.reaction = GaitPlayerTick(
            model,
            "human" if setup else pattern,
            self.get_parameter("gait_source").value,
            self.leg_correction,
            cycles=cycles,
        )
        if setup:
            if model != "human25":
                raise ValueError(f"parameter 'human_setup' = {setup!r} needs model human25")
            self.reaction.player = human_player(
                human_setup(setup), self.get_parameter("gait_source").value, cycles=cycles
            )
        self.player = self.reaction.player
        # real time: latency per tick, and a hold command when the robot goes silent
        self.declare_parameter("control_rate", contract.CONTROL_RATE_HZ)
        self.clock_mode, silence = rt.declare_realtime_parameters(self)
        # real time: answer the newest waiting tick, skip the backlog (GaitPlayerTick.on_batch)
        self.reaction.realtime = self.clock_mode == "realtime"
        self._correction_sub = None
        self.latency = rt.LatencyMonitor.for_rate(self.get_parameter("control_rate").value)
        self.watchdog = rt.InputWatchdog(silence)
        self._last_state = None
        self._state_sub = self.create_subscription(
            contract.JOINT_STATES.msg_class,
            contract.JOINT_STATES.name,
            # the EventsExecutor cannot pass message info (ROBIAN_EXECUTOR=events)
            (lambda msg, info: self._on_state(msg, info))
            if executor_kind() != "events"
            else (lambda msg: self._on_state(msg)),
            contract.JOINT_STATES.qos.to_rclpy(),
        )
        if self.leg_correction:
            # in-process from zmp_controller when both are hosted (robian_msgs_py.hosted)
            self._correction_sub = hosted.create_subscription(
                self, contract.LEG_CORRECTION, self._on_correction
            )
        self.create_subscription(
            contract.RUN_STATE.msg_class,
            contract.RUN_STATE.name,
            self._on_run_state,
            contract.RUN_STATE.qos.to_rclpy(),
        )
        # Subscriptions first, command publishers last (publishing.AdvertiseWhenMatched):
        # sim_node starts tick 0 when it sees them.
        self.pubs: dict = {}
        self.pub_diag = create_contract_publisher(
            self, rt.stream_topic(contract.DIAGNOSTICS, self.clock_mode)
        )
        self._gate = AdvertiseWhenMatched(
            self,
            [self._state_sub]
            + ([self._correction_sub] if self._correction_sub is not None else []),
            self._create_command_publishers,
            on_ready=self._start_watchdog,
        )
        self.finished = False
        self.get_logger().info(
            f"{model}, pattern {pattern}, {self.player.duration:.2f} s schedule"
        )

    def _create_command_publishers(self) -> dict:
        self.pubs = {
            t.name: create_contract_publisher(
                self, rt.stream_topic(t, self.clock_mode), self._min_readers.get(t.name, 0)
            )
            for t in (contract.LEG_COMMAND, contract.UPPER_COMMAND)
        }
        return self.pubs

    def _start_watchdog(self) -> None:
        if self.clock_mode == "realtime":
            rt.start_watchdog(self, self.watchdog, self._on_robot_silent, self._state_sub)

    def _on_state(self, msg, info=None) -> None:
        t_in = time.time_ns()
        if not self._gate.ready():  # real time: a state before the
            return  # correction's publisher is matched, nothing to answer with yet
        if self.watchdog.feed():
            self._diagnostics(0, "robot publishing again: gait laws resumed")
        self._last_state = msg
        if self.reaction.realtime:
            self._publish(self._newest([(msg, (info, t_in))], []))
            return
        self._publish(self.reaction.on_state(msg, (info, t_in)))

    def _newest(self, states: list, corrections: list) -> list:
        """Real time: with what else waits in the queues, the newest complete tick's commands."""
        now = time.time_ns()
        states += [(m, (i, now)) for m, i in rt.drain(self._state_sub)]
        if self._correction_sub is not None:
            corrections += [m for m, _ in rt.drain(self._correction_sub)]
        if states:
            self._last_state = max(states, key=lambda s: cv.time_to_ns(s[0].header.stamp))[0]
        return self.reaction.on_batch(states, corrections)

    def _on_correction(self, msg) -> None:
        if not self._gate.ready():
            return
        if self.reaction.realtime:
            commands = self._newest([], [msg])
        else:
            commands = self.reaction.on_correction(msg)
        if self.watchdog.silent:  # a late correction of a silent robot's tick: the hold stands
            return
        self._publish(commands)

    def _publish(self, commands: list) -> None:
        if not commands:
            return
        for topic, cmd in commands:
            publish_reliably(self.pubs[topic], cmd)
        # latency from the robot's tick, the input the laws answer (the correction follows it)
        if self.latency.record(rt.latency_since(*self.reaction.completed_received)):
            self._diagnostics()

    def _on_robot_silent(self, silence_s: float) -> None:
        """Safe command: every joint holds its last measured position, at rest."""
        js = self._last_state
        stamp = rt.hold_stamp(cv.time_to_ns(js.header.stamp), silence_s)
        measured = dict(zip(js.name, js.position, strict=True))
        for topic, tg in self.player.targets(cv.time_to_ns(js.header.stamp) * 1e-9).items():
            q = [measured.get(n, q0) for n, q0 in zip(tg.names, tg.q, strict=True)]
            zero = [0.0] * len(q)
            rt.publish_now(
                self.pubs[topic], cv.joint_trajectory_msg(stamp, tg.names, q, zero, zero)
            )
        self._diagnostics(1, f"robot silent for {1e3 * silence_s:.1f} ms: holding position")

    def _diagnostics(self, level: int = 0, message: str = "") -> None:
        values = {**self.latency.close_window(), **self.watchdog.values()}
        values["clock_mode"] = self.clock_mode
        if self.reaction.realtime:
            values.update(self.reaction.ticks.values())
        stamp = cv.time_to_ns(self._last_state.header.stamp) if self._last_state else 0
        publish_reliably(
            self.pub_diag, cv.diagnostic_msg(stamp, "gait_player", values, level, message or "ok")
        )

    def _on_run_state(self, msg) -> None:
        if msg.data in contract.RUN_STATE_FINAL:
            if not self.finished and self.latency.count:
                self._diagnostics(0, f"run {msg.data}")
            self.finished = True


#: gait_player as a process hosts it (its own main, robian_control.controllers)
HOSTED = HostedNode(
    GaitPlayerNode,
    lambda node: [*node.pubs.values(), node.pub_diag],
    delivers=(contract.LEG_COMMAND.name, contract.UPPER_COMMAND.name),
)


def main(args: list[str] | None = None) -> int:
    """Start gait_player; spin until the run is done or Ctrl-C."""
    return host_until_finished([HOSTED], "gait_player", args, make_executor)


if __name__ == "__main__":
    sys.exit(main())
