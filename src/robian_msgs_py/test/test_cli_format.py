"""The CLI's message formats without DDS: YAML and CSV as ros2 prints them, YAML
into messages as `ros2 topic pub` reads it, hz statistics, field paths."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from robian_msgs_py import convert
from robian_msgs_py.cli import graph
from robian_msgs_py.cli.common import CliError
from robian_msgs_py.cli.topic import HzMeter, format_hz


def test_yaml_of_a_message_is_ros2s_layout():
    msg = convert.joint_state_msg(1_500_000_000, ["a", "b"], [1.0, 2.5], [0.0, -1.0], [3.0, 4.0])
    text = graph.message_to_yaml(msg)
    assert text.startswith(
        "header:\n  stamp:\n    sec: 1\n    nanosec: 500000000\n  frame_id: ''\nname:\n- a\n- b\n"
        "position:\n- 1.0\n- 2.5\n"
    )
    back = yaml.safe_load(text)
    assert back["effort"] == [3.0, 4.0]
    # fixed-size arrays (numpy inside rclpy) print as plain lists of floats
    imu = yaml.safe_load(graph.message_to_yaml(Imu()))
    assert imu["orientation_covariance"] == [0.0] * 9


def test_truncation_as_ros2():
    msg = String(data="x" * 200)
    assert graph.message_to_yaml(msg, truncate_length=5) == "data: xxxxx...\n"
    js = JointState(position=[float(i) for i in range(10)])
    assert yaml.safe_load(graph.message_to_yaml(js, truncate_length=3))["position"] == [
        0.0, 1.0, 2.0, "...",
    ]  # fmt: skip


def test_csv_flattens_in_field_order():
    msg = convert.wrench_msg(2_000_000_001, "f", np.arange(6.0))
    assert graph.message_to_csv(msg) == "2,1,f,0.0,1.0,2.0,3.0,4.0,5.0"
    assert graph.message_to_csv([1.0, 2.0]) == "1.0,2.0"


def test_field_paths():
    assert graph.resolve_field(WrenchStamped, "wrench.force.x") == ["wrench", "force", "x"]
    msg = convert.wrench_msg(0, "f", [1, 2, 3, 4, 5, 6])
    assert graph.select_field(msg, ["wrench", "torque", "y"]) == 5.0
    with pytest.raises(CliError, match="'wrench' has no field 'forse'"):
        graph.resolve_field(WrenchStamped, "wrench.forse")
    with pytest.raises(CliError, match="has no sub-fields"):
        graph.resolve_field(WrenchStamped, "header.frame_id.x")
    with pytest.raises(CliError, match="invalid field"):
        graph.resolve_field(WrenchStamped, "..")


def test_set_message_fields_from_yaml():
    values = graph.parse_yaml_values(
        "{joint_names: [q1, q2], points: [{positions: [1, 2.5], time_from_start: {sec: 1}}]}"
    )
    msg = graph.set_message_fields(JointTrajectory(), values)
    assert msg.joint_names == ["q1", "q2"]
    assert list(msg.points[0].positions) == [1.0, 2.5]  # ints promoted to float
    assert msg.points[0].time_from_start.sec == 1
    # `data: 1` is a string for a string field, as with ros2 pub
    assert graph.set_message_fields(String(), {"data": 1}).data == "1"


def test_stamp_keywords():
    setters: list = []
    msg = graph.set_message_fields(
        WrenchStamped(),
        {"header": "auto", "wrench": {"force": {"z": 9.81}}},
        stamp_setters=setters,
    )
    assert len(setters) == 1 and msg.wrench.force.z == 9.81
    setters[0](convert.ns_to_time(3_000_000_007))
    assert convert.time_to_ns(msg.header.stamp) == 3_000_000_007


@pytest.mark.parametrize(
    "values,match",
    [
        ({"wrench": {"force": {"x": "big"}}}, "'wrench.force.x' is a double"),
        ({"wrench": {"forse": {}}}, "no field 'wrench.forse'"),
        ({"header": {"stamp": {"sec": 1.5}}}, "'header.stamp.sec' is an integer"),
        ({"header": 3}, "header must be a mapping"),
    ],
)
def test_set_message_fields_errors_name_the_field(values, match):
    with pytest.raises(CliError, match=match):
        graph.set_message_fields(WrenchStamped(), values)


def test_bad_yaml_and_types():
    with pytest.raises(CliError, match="invalid YAML"):
        graph.parse_yaml_values("{data: [x")
    with pytest.raises(CliError, match="unknown message type"):
        graph.message_class("std_msgs/msg/Nope")
    with pytest.raises(CliError, match="invalid message type"):
        graph.message_class("std_msgs")
    assert graph.message_class("std_msgs/String") is String


def test_hz_meter_statistics():
    meter = HzMeter(window=4)
    for t in (0, 10, 30, 40, 60, 70):  # [ms]; the window keeps the last 4 intervals
        meter.add(t * 1_000_000)
    rate, lo, hi, std, n = meter.stats()
    assert n == 4
    assert rate == pytest.approx(1000.0 / 15.0)  # intervals 20, 10, 20, 10 ms
    assert (lo, hi) == pytest.approx((0.010, 0.020))
    assert std == pytest.approx(0.005)
    assert format_hz(meter.stats()) == (
        "average rate: 66.667\n\tmin: 0.010s max: 0.020s std dev: 0.00500s window: 4"
    )
    meter.add(0)  # time went backwards (a restarted simulation): counters reset
    assert meter.stats() is None
    with pytest.raises(CliError, match="window"):
        HzMeter(0)
