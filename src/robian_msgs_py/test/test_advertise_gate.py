"""publishing.AdvertiseWhenMatched, tick 0's gate: a command node's publishers appear only
once its inputs are matched, exactly once, with their on_ready after them.

Real rclpy nodes over real DDS (a few seconds); the waits are bounded conditions, no timing.
"""

from __future__ import annotations

import time

from robian_msgs_py import contract
from robian_msgs_py.publishing import AdvertiseWhenMatched, create_contract_publisher


def test_publishers_created_once_after_every_input_matched():
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    state, command = contract.JOINT_STATES, contract.GSE_COMMAND
    context = rclpy.Context()
    rclpy.init(context=context)
    nodes = []
    try:
        node = rclpy.create_node("gate_under_test", context=context)
        robot = rclpy.create_node("gate_robot", context=context)
        nodes = [node, robot]
        sub = node.create_subscription(
            state.msg_class, state.name, lambda _msg: None, state.qos.to_rclpy()
        )
        made, ready_calls = [], []

        def create():
            made.append(create_contract_publisher(node, command))
            return made[-1]

        gate = AdvertiseWhenMatched(node, [sub], create, on_ready=lambda: ready_calls.append(1))
        executor = SingleThreadedExecutor(context=context)
        for n in nodes:
            executor.add_node(n)
        for _ in range(10):  # the gate's timer runs, with nobody publishing the input
            executor.spin_once(timeout_sec=0.03)
        assert gate.publishers is None and not made and not gate.ready()
        assert node.count_publishers(command.name) == 0  # nothing advertised: no tick 0

        create_contract_publisher(robot, state)
        deadline = time.monotonic() + 30.0
        while gate.publishers is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert gate.publishers is made[0]
        assert sub.get_publisher_count() >= 1
        for _ in range(10):  # the timer is cancelled: no second set of publishers
            executor.spin_once(timeout_sec=0.03)
        assert gate.ready() and len(made) == 1 and ready_calls == [1]
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.shutdown(context=context)
