"""sim_node rejects bad commands (NaN, unknown joints, a stamp from another tick) and
counts them on /diagnostics, applying only the valid ones (lockstep, real DDS)."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy

from robian_msgs_py import contract
from robian_msgs_py import convert as cv

REPO = Path(__file__).resolve().parents[1]
SIM = REPO / "ros_ws" / "install" / "robian_sim" / "lib" / "robian_sim" / "sim_node"

pytestmark = [pytest.mark.dds]


def test_bad_commands_are_rejected_and_counted():
    rclpy.init()
    node = rclpy.create_node("bad_commander")
    pubs = {
        t.name: node.create_publisher(t.msg_class, t.name, t.qos.to_rclpy())
        for t in (contract.LEG_COMMAND, contract.RPPP_COMMAND)
    }
    states, diags = [], []
    node.create_subscription(
        contract.JOINT_STATES.msg_class,
        contract.JOINT_STATES.name,
        states.append,
        contract.JOINT_STATES.qos.to_rclpy(),
    )
    node.create_subscription(
        contract.DIAGNOSTICS.msg_class,
        contract.DIAGNOSTICS.name,
        diags.append,
        contract.DIAGNOSTICS.qos.to_rclpy(),
    )
    proc = subprocess.Popen(
        [str(SIM), "--ros-args", "-p", "duration:=0.02", "-p", "lockstep_timeout:=20.0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    answered = 0
    bad_sent = 0
    try:
        deadline = time.monotonic() + 90.0
        while proc.poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
            while answered < len(states):
                js = states[answered]
                stamp = cv.time_to_ns(js.header.stamp)
                idx = {n: i for i, n in enumerate(js.name)}
                leg_q = np.array([js.position[idx[n]] for n in contract.LEG_JOINTS])
                rppp_q = np.zeros(4)
                if answered == 0:  # three bad commands before the good ones
                    nan_q = leg_q.copy()
                    nan_q[0] = np.nan
                    bad = [
                        (contract.LEG_COMMAND.name, contract.LEG_JOINTS, nan_q, stamp),
                        (contract.LEG_COMMAND.name, ("elbow",) * 12, leg_q, stamp),
                        (contract.RPPP_COMMAND.name, contract.RPPP_JOINTS, rppp_q, stamp + 1),
                    ]
                    for topic, names, q, st in bad:
                        pubs[topic].publish(
                            cv.joint_trajectory_msg(st, names, q, np.zeros(len(q)))
                        )
                        bad_sent += 1
                for topic, names, q in (
                    (contract.LEG_COMMAND.name, contract.LEG_JOINTS, leg_q),
                    (contract.RPPP_COMMAND.name, contract.RPPP_JOINTS, rppp_q),
                ):
                    pubs[topic].publish(cv.joint_trajectory_msg(stamp, names, q, np.zeros(len(q))))
                answered += 1
        out, _ = proc.communicate(timeout=30)
        for _ in range(40):  # the final diagnostics may still be in flight
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
        rclpy.shutdown()
    assert proc.returncode == 0, out[-2000:]
    assert answered == round(0.02 * contract.CONTROL_RATE_HZ) + 1
    final = [cv.diagnostic_values(d).get("sim_node") for d in diags]
    final = [v for v in final if v]
    assert final, "no diagnostics from sim_node"
    last = final[-1]
    assert int(last["rejected_commands"]) == bad_sent == 3
    assert int(last["rejected_nan"]) == 1
    assert int(last["rejected_joint_names"]) == 1
    assert int(last["rejected_stamp"]) == 1
