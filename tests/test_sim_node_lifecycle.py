"""sim_node as a process: Ctrl-C logs the sim time it stopped at, publishes "aborted" and
exits 130; a missing controller in lockstep aborts the run with a clear error instead of
freezing."""

from __future__ import annotations

import signal
import subprocess
from pathlib import Path

import pytest
import rclpy

from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py.launch import stopped_sim_time
from robian_msgs_py.testing import spin_until

REPO = Path(__file__).resolve().parents[1]
SIM = REPO / "ros_ws" / "install" / "robian_sim" / "lib" / "robian_sim" / "sim_node"

pytestmark = [pytest.mark.dds]


@pytest.fixture
def listener():
    rclpy.init()
    node = rclpy.create_node("lifecycle_listener")
    seen: dict[str, list] = {"state": [], "js": []}
    node.create_subscription(
        contract.RUN_STATE.msg_class,
        contract.RUN_STATE.name,
        lambda m: seen["state"].append(m.data),
        contract.RUN_STATE.qos.to_rclpy(),
    )
    node.create_subscription(
        contract.JOINT_STATES.msg_class,
        contract.JOINT_STATES.name,
        lambda m: seen["js"].append(m),
        contract.JOINT_STATES.qos.to_rclpy(),
    )
    yield node, seen
    node.destroy_node()
    rclpy.shutdown()


def test_sigint_aborts_cleanly(listener):
    node, seen = listener
    proc = subprocess.Popen(
        [str(SIM), "--ros-args", "-p", "clock_mode:=realtime", "-p", "duration:=60.0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert spin_until(node, lambda: len(seen["js"]) > 10, 60.0), "sim_node never ticked"
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, out[-2000:]
    assert spin_until(node, lambda: "aborted" in seen["state"], 10.0), seen["state"]
    assert "Traceback" not in out
    # the robot's own word on where it stopped: at or past the last state it published
    # (real time goes on stepping between the signal and the handler; the listener may lag)
    t_stop = stopped_sim_time(out)
    assert t_stop is not None, out[-2000:]
    t_last = max(cv.time_to_ns(m.header.stamp) for m in seen["js"]) * 1e-9
    assert t_last - 1e-9 <= t_stop <= t_last + 5.0, (t_stop, t_last)


def test_lockstep_without_controller_aborts_with_a_clear_error(listener):
    node, seen = listener
    proc = subprocess.run(
        [
            str(SIM),
            "--ros-args",
            "-p",
            "lockstep_timeout:=1.0",
            "-p",
            "start_timeout:=2.0",
            "-p",
            "expected_subscribers:=0",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1
    text = proc.stdout + proc.stderr
    assert "graph not ready" in text or "no command on" in text, text[-2000:]
    assert "Traceback" not in text
