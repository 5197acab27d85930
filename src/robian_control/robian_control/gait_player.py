"""gait_player: publishes the joint targets of the gait laws tick by tick.

A pure reaction to /joint_states: each state message of tick k is answered by
the targets of tick k, stamped with the same time, so the simulator's lockstep
can match them (DESIGN section 3). Exits when /robian/run_state says done or
aborted.
"""

from __future__ import annotations

import sys

from rclpy.node import Node

from robian_control.player_tick import GaitPlayerTick
from robian_msgs_py import contract
from robian_msgs_py.lifecycle import run_until_finished
from robian_msgs_py.publishing import (
    create_contract_publisher,
    declare_expected_readers,
    publish_reliably,
)


class GaitPlayerNode(Node):
    """Answers each /joint_states with the gait laws' targets at its stamp."""

    def __init__(self, **kwargs):
        super().__init__("gait_player", **kwargs)
        self._min_readers = declare_expected_readers(self)
        self.declare_parameter("model", "robian16")
        self.declare_parameter("pattern", "retargeted")
        self.declare_parameter("gait_source", "normative")
        model = self.get_parameter("model").value
        pattern = self.get_parameter("pattern").value
        # the per-tick reaction, shared with the composed runner (robian_control.composed)
        self.reaction = GaitPlayerTick(model, pattern, self.get_parameter("gait_source").value)
        self.player = self.reaction.player
        self.create_subscription(
            contract.JOINT_STATES.msg_class,
            contract.JOINT_STATES.name,
            self._on_state,
            contract.JOINT_STATES.qos.to_rclpy(),
        )
        self.create_subscription(
            contract.RUN_STATE.msg_class,
            contract.RUN_STATE.name,
            self._on_run_state,
            contract.RUN_STATE.qos.to_rclpy(),
        )
        # Subscriptions first, command publishers last: sim_node starts tick 0 once
        # it sees the command publishers, so their inputs must exist by then.
        self.pubs = {
            t.name: create_contract_publisher(self, t, self._min_readers.get(t.name, 0))
            for t in (contract.LEG_COMMAND, contract.UPPER_COMMAND)
        }
        self.finished = False
        self.get_logger().info(
            f"{model}, pattern {pattern}, {self.player.duration:.2f} s schedule"
        )

    def _on_state(self, msg) -> None:
        for topic, cmd in self.reaction.on_state(msg):
            publish_reliably(self.pubs[topic], cmd)

    def _on_run_state(self, msg) -> None:
        if msg.data in contract.RUN_STATE_FINAL:
            self.finished = True


def main(args: list[str] | None = None) -> int:
    """Start gait_player; spin until the run is done or Ctrl-C."""
    return run_until_finished(GaitPlayerNode, "gait_player", lambda node: node.pubs.values(), args)


if __name__ == "__main__":
    sys.exit(main())
