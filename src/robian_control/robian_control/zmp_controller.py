"""zmp_controller: the moving-mass ZMP controller node (paper section IV).

Collects, for each tick, /joint_states, /imu, /foot_contact/left and /right and
/gse/joint_command with the same stamp (the lockstep sim publishes them all for
tick k), runs robian_control.balance.BalanceController, and publishes /zmp,
/zmp/filtered, /zmp_controller/mass_accel and the command the robot executes,
/rppp/joint_command. It never subscribes to /odom: hardware has none.
"""

from __future__ import annotations

import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from robian_control.zmp import MassLawGains
from robian_control.zmp_tick import INPUTS, ZmpTick, build_balance_controller
from robian_msgs_py import contract
from robian_msgs_py.lifecycle import run_until_finished
from robian_msgs_py.publishing import (
    create_contract_publisher,
    declare_expected_readers,
    publish_reliably,
)

OUTPUTS = (
    contract.ZMP,
    contract.ZMP_FILTERED,
    contract.ZMP_MASS_ACCEL,
    contract.RPPP_COMMAND,
    contract.DIAGNOSTICS,
)


class ZmpControllerNode(Node):
    """Answers each complete tick of inputs with the RPPP command of that tick."""

    def __init__(self, **kwargs):
        super().__init__("zmp_controller", **kwargs)
        self._min_readers = declare_expected_readers(self)
        self.declare_parameter("zmp_enabled", True)
        self.declare_parameter("cutoff_hz", 10.0)
        self.declare_parameter("k_zmp", MassLawGains.k_zmp)
        self.declare_parameter("k_p", MassLawGains.k_p)
        self.declare_parameter("k_v", MassLawGains.k_v)
        self.declare_parameter("control_rate", contract.CONTROL_RATE_HZ)
        self.declare_parameter("pattern", "retargeted")
        self.declare_parameter("gait_source", "normative")
        self.declare_parameter("params_file", "")
        gp = self.get_parameter
        gains = MassLawGains(k_zmp=gp("k_zmp").value, k_p=gp("k_p").value, k_v=gp("k_v").value)
        self.core = build_balance_controller(
            gp("params_file").value or None,
            gp("gait_source").value,
            float(gp("control_rate").value),
            float(gp("cutoff_hz").value),
            gains,
            bool(gp("zmp_enabled").value),
        )
        # the per-tick reaction, shared with the composed runner (robian_control.composed)
        self.reaction = ZmpTick(self.core)
        for t in INPUTS:
            self.create_subscription(
                t.msg_class, t.name, lambda m, n=t.name: self._on_input(n, m), t.qos.to_rclpy()
            )
        self.create_subscription(
            contract.RUN_STATE.msg_class,
            contract.RUN_STATE.name,
            self._on_run_state,
            contract.RUN_STATE.qos.to_rclpy(),
        )
        # Subscriptions first, command publishers last, and only once every input
        # has a publisher (gse_node included): sim_node starts tick 0 when it sees
        # /rppp/joint_command, and a tick lost by an input is a dead lockstep graph.
        self.pubs: dict = {}
        # steady clock: with use_sim_time a ROS-time timer would wait for a /clock
        # that cannot start before this publisher exists
        self._ready_timer = self.create_timer(
            0.02, self._advertise_when_inputs_exist, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self.finished = False
        self.get_logger().info(f"ZMP control {'on' if self.core.enabled else 'off'}")

    def _advertise_when_inputs_exist(self) -> None:
        if any(self.count_publishers(t.name) == 0 for t in INPUTS):
            return
        self.pubs = {
            t.name: create_contract_publisher(self, t, self._min_readers.get(t.name, 0))
            for t in OUTPUTS
        }
        self._ready_timer.cancel()

    def _on_run_state(self, msg) -> None:
        if msg.data in contract.RUN_STATE_FINAL:
            self.finished = True

    def _on_input(self, topic: str, msg) -> None:
        for name, out in self.reaction.on_input(topic, msg):
            publish_reliably(self.pubs[name], out)


def main(args: list[str] | None = None) -> int:
    """Start zmp_controller; spin until the run is done or Ctrl-C."""
    return run_until_finished(
        ZmpControllerNode, "zmp_controller", lambda node: node.pubs.values(), args
    )


if __name__ == "__main__":
    sys.exit(main())
