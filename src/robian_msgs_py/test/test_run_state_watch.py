"""RunStateWatch over a real DDS graph: the controllers' hosting loop leaves once the
/robian/run_state publishers it saw have been gone for gone_s, never before one was seen."""

from __future__ import annotations

import time

import pytest
import rclpy

from robian_msgs_py import contract
from robian_msgs_py.lifecycle import RunStateWatch
from robian_msgs_py.publishing import create_contract_publisher

pytestmark = [pytest.mark.dds]


def poll(watch: RunStateWatch, until, timeout_s: float) -> bool:
    """Call watch.gone() (its own 1 s pacing) until until() holds or timeout_s [s] passes."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        watch._next = 0.0  # every call a fresh graph query: the test waits on the graph
        watch.gone()
        if until():
            return True
        time.sleep(0.05)
    return False


def test_leaves_only_after_the_publishers_it_saw_have_gone():
    rclpy.init()
    try:
        watched = rclpy.create_node("watched_controller")
        robot = rclpy.create_node("run_state_speaker")
        watch = RunStateWatch(watched, gone_s=1.0)
        # nobody has spoken for the run yet: a controller started first waits for ever
        assert not poll(watch, lambda: watch.fired, 1.5)
        assert not watch.seen
        pub = create_contract_publisher(robot, contract.RUN_STATE)
        assert poll(watch, lambda: watch.seen, 30.0), "the publisher never showed"
        assert not watch.fired
        robot.destroy_publisher(pub)
        t0 = time.monotonic()
        assert poll(watch, lambda: watch.fired, 30.0), "gone() never said the robot left"
        assert time.monotonic() - t0 >= 1.0 - 1e-3  # not before gone_s without a publisher
        robot.destroy_node()
        watched.destroy_node()
    finally:
        rclpy.shutdown()
