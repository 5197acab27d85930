"""The recorder: messages per second it takes without loss from a flooding publisher.

A separate process publishes N WrenchStamped on a contract stream (its QoS: reliable
KEEP_ALL, so DDS throttles the publisher instead of dropping) as fast as it can, once
the recorder's subscription is matched, then waits until every message is
acknowledged. The sustained rate is the recorder's: messages over the span of their
receive times in the bag (``--time-source wall`` stamps each with its arrival), i.e.
DDS delivery, the recorder's executor and the MCAP writer end to end; the publisher
cannot go faster than that for long, since KEEP_ALL blocks it. The bag's message count
is compared with N. (The publisher's own time to the last acknowledgement is kept too;
it includes Fast DDS's heartbeat period, up to about 3 s for the last messages.)
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

from robian_msgs_py import contract

TOPIC = contract.FOOT_CONTACT_LEFT


def publish(n: int, timeout: float = 60.0) -> dict:
    """Child process side: publish n messages once matched; times [s] as JSON-able dict."""
    import numpy as np
    import rclpy

    from robian_msgs_py import convert as cv

    rclpy.init()
    node = rclpy.create_node("bench_flood")
    pub = node.create_publisher(TOPIC.msg_class, TOPIC.name, TOPIC.qos.to_rclpy())
    deadline = time.monotonic() + timeout
    while pub.get_subscription_count() < 1:
        if time.monotonic() > deadline:
            raise TimeoutError(f"no subscriber on {TOPIC.name} after {timeout} s")
        rclpy.spin_once(node, timeout_sec=0.01)
    msgs = [
        cv.wrench_msg((k + 1) * 2_000_000, contract.FRAME_LEFT_FOOT, np.full(6, float(k)))
        for k in range(n)
    ]
    t0 = time.perf_counter()
    for m in msgs:
        pub.publish(m)
    t_pub = time.perf_counter() - t0
    acked = pub.wait_for_all_acked(rclpy.duration.Duration(seconds=timeout))
    t_ack = time.perf_counter() - t0
    node.destroy_node()
    rclpy.shutdown()
    return {"n": n, "publish_s": t_pub, "acked_s": t_ack, "acked": bool(acked)}


def bag_times(bag: Path, topic: str) -> tuple[int, int, int]:
    """(count, first, last log time [ns]) of `topic`'s messages in the bag."""
    from mcap.reader import make_reader

    n, first, last = 0, None, None
    for f in sorted(bag.glob("*.mcap")):
        with open(f, "rb") as fh:
            for _, _, msg in make_reader(fh).iter_messages(topics=[topic], log_time_order=False):
                n += 1
                first = msg.log_time if first is None else min(first, msg.log_time)
                last = msg.log_time if last is None else max(last, msg.log_time)
    return n, first or 0, last or 0


def flood(n: int, out: Path, bench_run: Path) -> dict:
    """Recorder on TOPIC, a flooding publisher process; rate and the counts compared."""
    from robian_msgs_py.launch import NodeProcess, find_executable

    rec = NodeProcess(
        "recorder",
        [
            str(find_executable("robian_msgs_py", "recorder")),
            TOPIC.name,
            "-o",
            str(out),
            "--time-source",
            "wall",
            "--no-stop-on-run-state",
        ],
        out.parent / f"{out.name}.recorder.log",
    )
    try:
        res = subprocess.run(
            [sys.executable, str(bench_run), "--child", "flood", str(n)],
            capture_output=True,
            text=True,
            timeout=300,
            check=False,
        )
    finally:
        rec.stop(grace_s=30.0)
    if res.returncode != 0:
        raise RuntimeError(f"flood publisher failed: {res.stderr[-1500:]}")
    pub = json.loads(res.stdout.strip().splitlines()[-1])
    got, first, last = bag_times(out, TOPIC.name)
    span = (last - first) * 1e-9
    return {
        **pub,
        "recorded": got,
        "lost": n - got,
        "msg_per_s": (got - 1) / span if span > 0 else float("nan"),
        "msg_per_s_to_ack": n / pub["acked_s"],
        "bag_bytes_per_msg": sum(f.stat().st_size for f in out.glob("*.mcap")) / max(1, got),
    }
