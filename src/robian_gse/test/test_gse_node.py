"""gse_node over real DDS: a synthetic wrench stream in, one joint command per input out.

gse_node runs as a separate process; this test process publishes /torso/wrench (the
wrench of a known RPPP motion from robian_gse.rppp) and records /gse/joint_command and
/diagnostics. The first half of the stream is sent in lockstep (publish, wait for the
answer), the second half as a burst (real-time style; reliable KEEP_ALL must lose
nothing). One sample is NaN: the node must hold the last valid input and count it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from robian_gse.gse import integrate_stream  # noqa: E402
from robian_gse.rppp import wrench  # noqa: E402
from robian_gse.synthetic import smooth_motion  # noqa: E402
from robian_msgs_py import contract  # noqa: E402
from robian_msgs_py import convert as cv  # noqa: E402
from robian_sim.params import rppp_params  # noqa: E402

RATE = 500.0
N = 1200  # 2.4 s: positioning and launching stages
NAN_AT = 333
TIMEOUT_S = 60.0  # a failure guard only, never a pass criterion


def _spin_until(node, cond, what: str, proc=None) -> None:
    deadline = time.monotonic() + TIMEOUT_S
    while not cond():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"gse_node exited with {proc.returncode} while {what}")
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {TIMEOUT_S} s while {what}")
        rclpy.spin_once(node, timeout_sec=0.05)


@pytest.fixture()
def gse_process():
    log = tempfile.NamedTemporaryFile(prefix="gse_node_", suffix=".log", delete=False)  # noqa: SIM115
    cmd = [
        sys.executable,
        "-m",
        "robian_gse.gse_node",
        "--ros-args",
        "-p",
        f"control_rate:={RATE}",
        "-p",
        "diagnostics_every:=100000",
    ]
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=os.environ.copy())
    yield proc, log.name
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    log.close()
    os.unlink(log.name)


def test_gse_node_reproduces_motion_one_output_per_input(gse_process):
    proc, log_path = gse_process
    params = rppp_params()
    t = np.arange(N) / RATE
    stamps = np.round(t * 1e9).astype(np.int64) + 1_000_000_000  # start at 1 s
    q, qd, qdd = smooth_motion(t)
    w = wrench(q, qd, qdd, params)
    w[NAN_AT, 3] = np.nan

    rclpy.init()
    node = rclpy.create_node("test_gse_node_driver")
    try:
        got: dict[int, tuple] = {}
        order: list[int] = []
        diags: list[dict] = []

        def on_cmd(msg):
            s, names, cq, cqd, cqdd = cv.joint_trajectory_arrays(msg)
            assert names == list(contract.RPPP_JOINTS)
            order.append(s)
            got[s] = (cq, cqd, cqdd)

        def on_diag(msg):
            vals = cv.diagnostic_values(msg)
            if "gse_node" in vals:
                diags.append(vals["gse_node"])

        pub = node.create_publisher(
            contract.TORSO_WRENCH.msg_class,
            contract.TORSO_WRENCH.name,
            contract.TORSO_WRENCH.qos.to_rclpy(),
        )
        sub = node.create_subscription(
            contract.GSE_COMMAND.msg_class,
            contract.GSE_COMMAND.name,
            on_cmd,
            contract.GSE_COMMAND.qos.to_rclpy(),
        )
        node.create_subscription(
            contract.DIAGNOSTICS.msg_class,
            contract.DIAGNOSTICS.name,
            on_diag,
            contract.DIAGNOSTICS.qos.to_rclpy(),
        )
        run_pub = node.create_publisher(
            contract.RUN_STATE.msg_class,
            contract.RUN_STATE.name,
            contract.RUN_STATE.qos.to_rclpy(),
        )
        _spin_until(
            node,
            lambda: pub.get_subscription_count() >= 1 and sub.get_publisher_count() >= 1,
            "waiting for gse_node to match",
            proc,
        )
        frame = contract.FRAME_EMBEDDING
        half = N // 2
        # Lockstep: each tick waits for its command.
        for k in range(half):
            pub.publish(cv.wrench_msg(int(stamps[k]), frame, w[k]))
            _spin_until(node, lambda k=k: int(stamps[k]) in got, f"waiting for tick {k}", proc)
        # Real-time style burst.
        for k in range(half, N):
            pub.publish(cv.wrench_msg(int(stamps[k]), frame, w[k]))
        _spin_until(node, lambda: len(order) >= N, "waiting for the burst's answers", proc)
        # A stamp going backwards: rejected, no answer.
        pub.publish(cv.wrench_msg(int(stamps[10]), frame, w[10]))
        _spin_until(
            node,
            lambda: any(d.get("rejected_stamp") == "1" for d in diags),
            "waiting for the rejection to be reported",
            proc,
        )
        # Only now end the run: run_state travels on another topic and could overtake.
        run_pub.publish(cv.string_msg("done"))
        _spin_until(node, lambda: proc.poll() is not None, "waiting for gse_node to exit")
        proc.wait(timeout=TIMEOUT_S)
        assert proc.returncode == 0, open(log_path).read()
        # Drain anything still in flight so an extra answer would be seen.
        for _ in range(5):
            rclpy.spin_once(node, timeout_sec=0.01)
    finally:
        node.destroy_node()
        rclpy.shutdown()

    # Exactly one output per input, in order, with the input's stamp.
    assert order == [int(s) for s in stamps]
    Q = np.array([got[int(s)][0] for s in stamps])
    QD = np.array([got[int(s)][1] for s in stamps])
    QDD = np.array([got[int(s)][2] for s in stamps])
    assert np.all(np.isfinite(Q)) and np.all(np.isfinite(QDD))
    # The node is the core: bit for bit the offline integration of the same stream.
    q_core, qd_core, qdd_core, core = integrate_stream(stamps, w, params)
    np.testing.assert_array_equal(Q, q_core)
    np.testing.assert_array_equal(QD, qd_core)
    np.testing.assert_array_equal(QDD, qdd_core)
    # And it reproduces the motion. The one held (NaN) tick leaves a velocity error of
    # dt * dU / m that then integrates: about 6e-4 over the remaining 1.7 s; without it
    # the error is 3e-7 (test_gse).
    assert np.abs(Q - q).max() < 2e-3
    final = diags[-1]
    assert final["rejected_nonfinite"] == "1"
    assert final["rejected_stamp"] == "1"
    assert final["ticks"] == str(N)
    assert final["clamps"] == "0"
    assert core.counters.rejected_nonfinite == 1
