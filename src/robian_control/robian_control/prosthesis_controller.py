"""prosthesis_controller: the powered prosthesis's law, commanding its motor tick by tick.

A pure reaction, as the other controllers: the /joint_states, the prosthetic side's
/foot_contact and the /leg/joint_command of tick k are answered by the motor torque of
tick k on /prosthesis/command (sensor_msgs/JointState: the ankle pitch joint's name and its
effort [N m]), stamped with the same time, which sim_node waits for in lockstep
(robian_control.prosthesis_tick, robian_control.prosthesis_law). It reads the law from the
params_file's prosthesis section (kind powered, on its side). Exits when /robian/run_state
says done or aborted.

A lab's own controller replaces this node: same inputs, the same /prosthesis/command.
"""

from __future__ import annotations

import sys

from rclpy.node import Node

from robian_control.prosthesis_tick import ProsthesisTick, inputs_of
from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py import realtime as rt
from robian_msgs_py.lifecycle import HostedNode, host_until_finished, make_executor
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
        self._inputs = [
            self.create_subscription(
                t.msg_class,
                t.name,
                lambda msg, n=t.name: self._on_input(n, msg),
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

    def _on_input(self, topic: str, msg) -> None:
        if not self._gate.ready():
            return
        for _, cmd in self.reaction.on_input(topic, msg):
            publish_reliably(self.pub, cmd)
            self.answered += 1
            self._last_stamp = cv.time_to_ns(cmd.header.stamp)

    def _on_run_state(self, msg) -> None:
        if msg.data in contract.RUN_STATE_FINAL and not self.finished:
            law = self.reaction.law
            values = {
                "answered_ticks": self.answered,
                "dropped_ticks": self.reaction.dropped,
                "push_offs": law.push_offs,
                "clock_mode": self.clock_mode,
            }
            publish_reliably(
                self.pub_diag,
                cv.diagnostic_msg(self._last_stamp, NODE_NAME, values, 0, f"run {msg.data}"),
            )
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
