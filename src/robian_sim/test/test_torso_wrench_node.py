"""torso_wrench over real DDS: the embedded wrench of sim_node, for a robot without one.

A test node plays the robot (it publishes /joint_states only); the torso_wrench process
must answer each tick with /torso/wrench stamped with that tick and equal, bit for bit, to
what sim_node publishes for the same tick (robian_sim.sim_tick, the simulator's path).
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
import rclpy

from robian_msgs_py import contract as c
from robian_msgs_py import convert as cv
from robian_msgs_py.launch import NodeProcess
from robian_msgs_py.testing import spin_until
from robian_sim.gait import load_gait
from robian_sim.sim_core import build_simulation
from robian_sim.sim_tick import SimTick

STAMPS_NS = [0, 2_000_000, 1_000_000_000, 2_500_000_000, 3_302_000_000]


@pytest.fixture()
def torso_wrench(tmp_path):
    cmd = [sys.executable, "-m", "robian_sim.torso_wrench_node"]
    proc = NodeProcess("torso_wrench", cmd, tmp_path / "torso_wrench.log")
    yield proc
    proc.stop()


def expected(stamp_ns: int) -> np.ndarray:
    sim, _ = build_simulation("robian16")
    tick = SimTick(sim, load_gait("normative"), 7.0)
    q, qd, qdd = tick.upper_laws(stamp_ns * 1e-9)
    return sim.embedded.wrench(q, qd, qdd)


def test_answers_each_robot_tick_with_the_simulators_wrench(torso_wrench):
    rclpy.init()
    try:
        node = rclpy.create_node("fake_robot")
        got: dict[int, np.ndarray] = {}

        def on_wrench(msg) -> None:
            got[cv.time_to_ns(msg.header.stamp)] = cv.wrench_array(msg)
            assert msg.header.frame_id == c.FRAME_EMBEDDING

        node.create_subscription(
            c.TORSO_WRENCH.msg_class, c.TORSO_WRENCH.name, on_wrench, c.TORSO_WRENCH.qos.to_rclpy()
        )
        pub = node.create_publisher(
            c.JOINT_STATES.msg_class, c.JOINT_STATES.name, c.JOINT_STATES.qos.to_rclpy()
        )

        def alive() -> bool:
            return torso_wrench.returncode is None

        def both_matched() -> bool:
            return pub.get_subscription_count() > 0 and node.count_publishers(c.TORSO_WRENCH.name)

        matched = spin_until(node, both_matched, 60.0, alive)
        assert matched, torso_wrench.log_path.read_text()[-2000:]
        names = list(c.LEG_JOINTS)
        for stamp in STAMPS_NS:
            pub.publish(cv.joint_state_msg(stamp, names, np.zeros(12), np.zeros(12), np.zeros(12)))
        assert spin_until(node, lambda: len(got) == len(STAMPS_NS), 30.0, alive), sorted(got)
        for stamp in STAMPS_NS:
            np.testing.assert_array_equal(got[stamp], expected(stamp), err_msg=f"tick {stamp}")
        # at rest the lower limbs carry the upper part's weight, +m_upper g (contract sign)
        assert got[0][2] > 100.0 and abs(got[0][0]) < 1e-6
        node.destroy_node()
    finally:
        rclpy.shutdown()
