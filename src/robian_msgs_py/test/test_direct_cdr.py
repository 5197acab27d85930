"""record_core.DirectCdr (struct-packed CDR) against rclpy's serialize_message + WireCdr.

Every per-tick message type, with random values, negative and non-finite ones, other
frame ids and joint counts, and empty sequences: the bytes must be those a Fast DDS
publisher sends (rclpy's serialisation made canonical by WireCdr, the path the recorder
node's bags are compared with in tests/test_composed.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py.record_core import DirectCdr, WireCdr

RNG = np.random.default_rng(11)


def _messages():
    """(type, message) samples covering each encoder."""
    out = []
    for k in range(6):
        names = contract.joint_state_names("robian16" if k % 2 else "human25")[: 3 + 5 * k]
        n = len(names)
        v = RNG.normal(size=(3, n)) * 10.0 ** RNG.integers(-3, 4)
        if k == 3:
            v[0, 0], v[1, 1], v[2, 2] = np.nan, np.inf, -0.0
        w, quat = RNG.normal(size=6) * 50, RNG.normal(size=4)
        stamp = int(RNG.integers(0, 2**40))
        frame = ["", "a", "left_foot", "odom", "imu_link"][k % 5]
        out += [
            ("rosgraph_msgs/msg/Clock", cv.clock_msg(stamp)),
            ("sensor_msgs/msg/JointState", cv.joint_state_msg(stamp, names, *v, frame_id=frame)),
            ("sensor_msgs/msg/Imu", cv.imu_msg(stamp, frame, quat, w[:3], w[3:])),
            ("geometry_msgs/msg/WrenchStamped", cv.wrench_msg(stamp, frame, w)),
            ("geometry_msgs/msg/PointStamped", cv.point_msg(stamp, frame, w[:3])),
            ("geometry_msgs/msg/Vector3Stamped", cv.vector3_msg(stamp, frame, w[3:])),
            (
                "nav_msgs/msg/Odometry",
                cv.odometry_msg(stamp, frame, "base" * k, w[:3], quat, w[3:], -w[:3]),
            ),
            (
                "trajectory_msgs/msg/JointTrajectory",
                cv.joint_trajectory_msg(stamp, names, v[0], v[1] if k % 3 else None, v[2]),
            ),
            ("trajectory_msgs/msg/JointTrajectory", cv.joint_trajectory_msg(stamp, [], [], [])),
        ]
    return out


@pytest.mark.parametrize("i", range(len(_messages())))
def test_direct_cdr_equals_rclpy_made_canonical(i):
    type_name, msg = _messages()[i]
    wire = WireCdr()
    reference_calls = []

    def reference(topic, t, m):
        reference_calls.append(topic)
        return wire.wire(topic, t, serialize_message(m))

    direct = DirectCdr(reference, verify=0)  # no self-check: compare here
    topic = f"/t{i}"
    assert direct.encode(topic, type_name, msg) == reference(topic, type_name, msg)
    assert reference_calls == [topic]  # the direct path itself never called it


def test_direct_cdr_falls_back_when_its_check_fails():
    type_name, msg = _messages()[3]
    direct = DirectCdr(lambda topic, t, m: b"other", verify=2)
    assert direct.encode("/x", type_name, msg) == b"other"
    assert direct.fallbacks == {"/x"}
    assert direct.encode("/x", type_name, msg) == b"other"
