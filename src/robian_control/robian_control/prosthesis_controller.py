"""prosthesis_controller: the powered prosthesis's law, commanding its motor tick by tick.

A pure reaction, as the other controllers: the /joint_states, the prosthetic side's
/foot_contact and the /leg/joint_command of tick k are answered by the motor torque of
tick k on /prosthesis/command (sensor_msgs/JointState: the ankle pitch joint's name and its
effort [N m]), stamped with the same time, which sim_node waits for in lockstep
(robian_control.prosthesis_tick, robian_control.prosthesis_law). It reads the law from the
params_file's prosthesis section (kind powered, on its side). Exits when /robian/run_state
says done or aborted.

In real time it answers the newest complete tick of what waits in its queues and counts
the older ones as skipped (ProsthesisTick.on_batch), as the other controllers do; its
latency and skipped ticks go on /diagnostics (each window and at the run's end) and into
robian walk's summary. Lockstep answers every tick in order, as before.

A lab's own controller replaces this node: same inputs, the same /prosthesis/command.
"""

from __future__ import annotations

import sys
import time

from rclpy.node import Node

from robian_control.prosthesis_tick import ProsthesisTick, inputs_of
from robian_msgs_py import contract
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

NODE_NAME = "prosthesis_controller"


class ProsthesisControllerNode(Node):
    """Answers each complete tick of its inputs with the law's motor torque."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self._min_readers = declare_expected_readers(self)
        self.declare_parameter("side", "left")  # the prosthetic side
        self.declare_parameter("params_file", "")  # "": the shipped file (has no prosthesis)
        self.declare_parameter("control_rate", contract.CONTROL_RATE_HZ)
        self.clock_mode, _silence = rt.declare_realtime_parameters(self)
        side = str(self.get_parameter("side").value)
        if side not in contract.SIDES:
            raise ValueError(f"parameter 'side' = {side!r}; allowed: {', '.join(contract.SIDES)}")
        params = load_params(str(self.get_parameter("params_file").value) or None)
        self.reaction = ProsthesisTick(params, side)
        # real time: latency per answered tick (the robot's tick to our command)
        self.latency = rt.LatencyMonitor.for_rate(self.get_parameter("control_rate").value)
        self._names = [t.name for t in inputs_of(side)]
        self._inputs = [
            self.create_subscription(
                t.msg_class,
                t.name,
                # the EventsExecutor cannot pass message info (ROBIAN_EXECUTOR=events)
                (lambda msg, info, n=t.name: self._on_input(n, msg, info))
                if executor_kind() != "events"
                else (lambda msg, n=t.name: self._on_input(n, msg)),
                t.qos.to_rclpy(),
            )
            for t in inputs_of(side)
        ]
        self.create_subscription(
            contract.RUN_STATE.msg_class,
            contract.RUN_STATE.name,
            self._on_run_state,
            contract.RUN_STATE.qos.to_rclpy(),
        )
        self.pub = None
        self.pub_diag = create_contract_publisher(
            self, rt.stream_topic(contract.DIAGNOSTICS, self.clock_mode)
        )
        # the command publisher last (publishing.AdvertiseWhenMatched): sim_node starts
        # tick 0 when it sees it
        self._gate = AdvertiseWhenMatched(self, self._inputs, self._create_command_publisher)
        self.finished = False
        self.answered = 0
        self._last_stamp = 0
        law = self.reaction.law
        self.get_logger().info(
            f"{side} powered ankle, law {law.law}, torque limit {law.limit:g} N m"
        )

    def _create_command_publisher(self):
        self.pub = create_contract_publisher(
            self,
            rt.stream_topic(contract.PROSTHESIS_COMMAND, self.clock_mode),
            self._min_readers.get(contract.PROSTHESIS_COMMAND.name, 0),
        )
        return self.pub

    def _on_input(self, topic: str, msg, info=None) -> None:
        if not self._gate.ready():
            return
        if self.clock_mode != "realtime":
            commands = self.reaction.on_input(topic, msg)
        else:  # with what else waits in the queues: the newest complete tick, never a backlog
            now = time.time_ns()
            batch = [(topic, msg, rt.received_ns(info, now))]
            for name, sub in zip(self._names, self._inputs, strict=True):
                batch += [(name, m, rt.received_ns(i, now)) for m, i in rt.drain(sub)]
            commands = self.reaction.on_batch(batch)
        for _, cmd in commands:
            publish_reliably(self.pub, cmd)
            self.answered += 1
            self._last_stamp = cv.time_to_ns(cmd.header.stamp)
        if commands and self.clock_mode == "realtime":
            late = max(0.0, (time.time_ns() - self.reaction.completed_t0_ns) * 1e-9)
            if self.latency.record(late):
                self._diagnostics(f"tick {self._last_stamp * 1e-9:.3f} s")

    def _diagnostics(self, message: str) -> None:
        law = self.reaction.law
        values = {
            "answered_ticks": self.answered,
            "dropped_ticks": self.reaction.dropped,
            "push_offs": law.push_offs,
            "clock_mode": self.clock_mode,
        }
        if self.clock_mode == "realtime":  # what the summary's timing lines read
            values.update(self.latency.close_window())
            values.update(self.reaction.ticks.values())
        publish_reliably(
            self.pub_diag, cv.diagnostic_msg(self._last_stamp, NODE_NAME, values, 0, message)
        )

    def _on_run_state(self, msg) -> None:
        if msg.data in contract.RUN_STATE_FINAL and not self.finished:
            self._diagnostics(f"run {msg.data}")
            self.finished = True


#: prosthesis_controller as a process hosts it
HOSTED = HostedNode(
    ProsthesisControllerNode,
    lambda node: [p for p in (node.pub, node.pub_diag) if p is not None],
    delivers=(contract.PROSTHESIS_COMMAND.name,),
)


def main(args: list[str] | None = None) -> int:
    """Start prosthesis_controller; spin until the run is done or Ctrl-C."""
    return host_until_finished([HOSTED], NODE_NAME, args, make_executor)


if __name__ == "__main__":
    sys.exit(main())
