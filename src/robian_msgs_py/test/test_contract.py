"""The topic contract: unique names, importable types, and numpy <-> message
round trips for every contract type through robian_msgs_py.convert."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from robian_msgs_py import contract, convert


def test_topic_names_unique_and_absolute():
    names = [t.name for t in contract.TOPICS]
    assert len(names) == len(set(names))
    assert all(n.startswith("/") for n in names)
    assert set(contract.TOPICS_BY_NAME) == set(names)


def test_topic_lookup_errors_name_the_topic():
    assert contract.topic("/imu") is contract.IMU
    with pytest.raises(KeyError, match="/no_such"):
        contract.topic("/no_such")


@pytest.mark.parametrize("t", contract.TOPICS, ids=lambda t: t.name)
def test_topic_types_import_and_qos_builds(t):
    cls = t.msg_class
    pkg, kind, name = t.type.split("/")
    assert kind == "msg" and cls.__name__ == name
    assert importlib.import_module(f"{pkg}.msg") is not None
    qos = t.qos.to_rclpy()
    assert qos.depth == t.qos.depth


def test_joint_names_unique():
    for names in (
        contract.LEG_JOINTS,
        contract.UPPER_JOINTS,
        contract.RPPP_JOINTS,
        contract.TOE_JOINTS,
        contract.HUMAN25_JOINT_STATES,
        contract.ROBIAN16_JOINT_STATES,
    ):
        assert len(names) == len(set(names)), names
    # the two models share the legs only
    assert set(contract.UPPER_JOINTS).isdisjoint(contract.RPPP_JOINTS)
    assert len(contract.HUMAN25_ACTUATED) == 25 and len(contract.ROBIAN16_ACTUATED) == 16
    with pytest.raises(ValueError, match="middle"):
        contract.leg_joints("middle")
    with pytest.raises(ValueError, match="robot7"):
        contract.joint_state_names("robot7")


def _serialise_round_trip(msg):
    """Through CDR too, as the message travels: what convert builds must serialise."""
    from rclpy.serialization import deserialize_message, serialize_message

    return deserialize_message(serialize_message(msg), type(msg))


RNG = np.random.default_rng(11)
STAMP = 12_345_678_901_234  # [ns], not a whole second


def test_time_round_trip():
    assert convert.time_to_ns(convert.ns_to_time(STAMP)) == STAMP
    with pytest.raises(ValueError, match="-1"):
        convert.ns_to_time(-1)
    assert convert.time_to_ns(_serialise_round_trip(convert.clock_msg(STAMP)).clock) == STAMP


def test_joint_state_round_trip():
    names = contract.ROBIAN16_JOINT_STATES
    q, qd, e = (RNG.normal(size=len(names)) for _ in range(3))
    msg = _serialise_round_trip(convert.joint_state_msg(STAMP, names, q, qd, e))
    stamp, n2, q2, qd2, e2 = convert.joint_state_arrays(msg)
    assert stamp == STAMP and n2 == list(names)
    for a, b in ((q, q2), (qd, qd2), (e, e2)):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="position"):
        convert.joint_state_msg(STAMP, names, q[:-1], qd, e)


@pytest.mark.parametrize(
    "topic", [t for t in contract.TOPICS if t.type == "geometry_msgs/msg/WrenchStamped"],
    ids=lambda t: t.name,
)  # fmt: skip
def test_wrench_round_trip(topic):
    w = RNG.normal(size=6) * 100.0
    msg = convert.wrench_msg(STAMP, contract.FRAME_EMBEDDING, w)
    assert isinstance(msg, topic.msg_class)
    msg = _serialise_round_trip(msg)
    np.testing.assert_array_equal(convert.wrench_array(msg), w)
    assert convert.time_to_ns(msg.header.stamp) == STAMP
    assert msg.header.frame_id == contract.FRAME_EMBEDDING


def test_joint_trajectory_round_trip():
    names = contract.RPPP_JOINTS
    q, qd, qdd = (RNG.normal(size=len(names)) for _ in range(3))
    msg = convert.joint_trajectory_msg(STAMP, names, q, qd, qdd)
    assert isinstance(msg, contract.RPPP_COMMAND.msg_class)
    stamp, n2, q2, qd2, qdd2 = convert.joint_trajectory_arrays(_serialise_round_trip(msg))
    assert stamp == STAMP and n2 == list(names)
    for a, b in ((q, q2), (qd, qd2), (qdd, qdd2)):
        np.testing.assert_array_equal(a, b)
    # q only: missing derivatives come back as zeros
    _, _, _, qd3, _ = convert.joint_trajectory_arrays(convert.joint_trajectory_msg(0, names, q))
    np.testing.assert_array_equal(qd3, np.zeros(len(names)))


def test_point_vector_imu_odometry_round_trips():
    p = RNG.normal(size=3)
    msg = _serialise_round_trip(convert.point_msg(STAMP, contract.FRAME_WORLD, p))
    assert isinstance(msg, contract.ZMP.msg_class)
    np.testing.assert_array_equal(convert.point_array(msg), p)

    v = RNG.normal(size=3)
    msg = _serialise_round_trip(convert.vector3_msg(STAMP, contract.FRAME_BASE, v))
    assert isinstance(msg, contract.ZMP_MASS_ACCEL.msg_class)
    np.testing.assert_array_equal(convert.vector3_array(msg), v)

    quat = RNG.normal(size=4)
    quat /= np.linalg.norm(quat)
    gyro, acc = RNG.normal(size=3), RNG.normal(size=3)
    msg = _serialise_round_trip(convert.imu_msg(STAMP, contract.FRAME_IMU, quat, gyro, acc))
    assert isinstance(msg, contract.IMU.msg_class)
    for a, b in zip((quat, gyro, acc), convert.imu_arrays(msg), strict=True):
        np.testing.assert_array_equal(a, b)

    pos, lin, ang = (RNG.normal(size=3) for _ in range(3))
    msg = convert.odometry_msg(
        STAMP, contract.FRAME_ODOM, contract.FRAME_BASE, pos, quat, lin, ang
    )
    assert isinstance(msg, contract.ODOM.msg_class)
    msg = _serialise_round_trip(msg)
    assert msg.child_frame_id == contract.FRAME_BASE
    for a, b in zip((pos, quat, lin, ang), convert.odometry_arrays(msg), strict=True):
        np.testing.assert_array_equal(a, b)


def test_string_bool_diagnostics_round_trips():
    msg = _serialise_round_trip(convert.string_msg("running"))
    assert isinstance(msg, contract.RUN_STATE.msg_class) and msg.data == "running"
    assert set(contract.RUN_STATE_FINAL) <= set(contract.RUN_STATES)
    msg = _serialise_round_trip(convert.bool_msg(True))
    assert isinstance(msg, contract.ESTOP.msg_class) and msg.data is True
    values = {"rate_hz": 500.0, "deadline_misses": 0}
    msg = convert.diagnostic_msg(STAMP, "sim_node", values, level=1, message="slow")
    assert isinstance(msg, contract.DIAGNOSTICS.msg_class)
    msg = _serialise_round_trip(msg)
    assert convert.diagnostic_values(msg) == {
        "sim_node": {"rate_hz": "500.0", "deadline_misses": "0"}
    }
    assert msg.status[0].level == bytes([1])


def test_every_contract_type_has_a_converter():
    """Every type the contract uses is built by some convert function above."""
    built = {
        type(m).__module__.split(".")[0] + "/msg/" + type(m).__name__
        for m in (
            convert.clock_msg(0),
            convert.joint_state_msg(0, [], [], [], []),
            convert.imu_msg(0, "", [1, 0, 0, 0], [0, 0, 0], [0, 0, 0]),
            convert.wrench_msg(0, "", np.zeros(6)),
            convert.odometry_msg(0, "", "", [0] * 3, [1, 0, 0, 0], [0] * 3, [0] * 3),
            convert.string_msg(""),
            convert.joint_trajectory_msg(0, [], []),
            convert.point_msg(0, "", np.zeros(3)),
            convert.vector3_msg(0, "", np.zeros(3)),
            convert.bool_msg(False),
            convert.diagnostic_msg(0, "", {}),
        )
    }
    assert {t.type for t in contract.TOPICS} <= built
