"""Node processes for the bag tests (run as scripts: `python bag_procs.py ROLE ...`).

Roles (each prints one JSON line on stdout when done):

- ``flood N [lossy] [period_ns]``: publishes N (/clock, /torso/wrench) pairs as fast as
  DDS lets it (a KEEP_ALL publish that times out is retried: the reader throttles it),
  wrench i stamped (i + 1) * period, force.z = i; then run_state "done" unless
  ``nodone``. ``lossy``: the wrench publisher is reliable KEEP_LAST depth 1.
- ``listen TOPIC N``: receives N messages (raw), prints receipt times and stamps.
- ``echo N [SUBS]``: the node under test, answering once SUBS listeners are matched:
  each /torso/wrench in, one /zmp out with the same stamp and x = 2 fx + fz / 3,
  y = sin(fy) (a pure function of the input).
- ``late_tail N K PAUSE``: a robot whose last ticks come late: /clock of ticks 1..K, then
  sim_node's "done" status naming tick N and run_state "done", then PAUSE s of silence,
  then /clock of ticks K+1..N (none if PAUSE < 0).
"""

from __future__ import annotations

import json
import math
import sys
import time

import rclpy
from rclpy._rclpy_pybind11 import RCLError

from robian_msgs_py import contract as c


def publish(pub, msg) -> int:
    """Publish, retrying while a KEEP_ALL history is full; returns the retries."""
    retries = 0
    while True:
        try:
            pub.publish(msg)
            return retries
        except RCLError:
            retries += 1


def flood(n: int, lossy: bool, period_ns: int, done: bool, wrench_readers: int = 1) -> None:
    from geometry_msgs.msg import WrenchStamped
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    rclpy.init()
    node = rclpy.create_node("flood")
    q = (
        QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE
        )
        if lossy
        else c.TORSO_WRENCH.qos.to_rclpy()
    )
    pw = node.create_publisher(WrenchStamped, c.TORSO_WRENCH.name, q)
    pc = node.create_publisher(Clock, c.CLOCK.name, c.CLOCK.qos.to_rclpy())
    pr = node.create_publisher(String, c.RUN_STATE.name, c.RUN_STATE.qos.to_rclpy())
    # every reader of the wrench (a recorder, an echo node) must be matched first:
    # a volatile sample sent before is lost to it
    while (
        min(p.get_subscription_count() for p in (pc, pr)) < 1
        or pw.get_subscription_count() < wrench_readers
    ):
        rclpy.spin_once(node, timeout_sec=0.01)
    publish(pr, String(data="running"))
    m, ck = WrenchStamped(), Clock()
    retries = 0
    t0 = time.perf_counter()
    for i in range(n):
        ck.clock.sec, ck.clock.nanosec = divmod((i + 1) * period_ns, 1_000_000_000)
        retries += publish(pc, ck)
        m.header.stamp = ck.clock
        m.wrench.force.z = float(i)
        retries += publish(pw, m)
    dt = time.perf_counter() - t0
    pw.wait_for_all_acked()
    pc.wait_for_all_acked()
    out = {"/torso/wrench": n, "/clock": n, "publish_s": dt, "retries": retries}
    if done:
        publish(pr, String(data="done"))
        pr.wait_for_all_acked()
        out["/robian/run_state"] = 2
    else:
        out["/robian/run_state"] = 1
    print(json.dumps(out), flush=True)
    node.destroy_node()
    rclpy.shutdown()


def late_tail(n: int, k: int, pause_s: float, period_ns: int = 2_000_000) -> None:
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    from robian_msgs_py import convert as cv

    rclpy.init()
    node = rclpy.create_node("late_tail")
    pc = node.create_publisher(Clock, c.CLOCK.name, c.CLOCK.qos.to_rclpy())
    pr = node.create_publisher(String, c.RUN_STATE.name, c.RUN_STATE.qos.to_rclpy())
    pd = node.create_publisher(
        c.DIAGNOSTICS.msg_class, c.DIAGNOSTICS.name, c.DIAGNOSTICS.qos.to_rclpy()
    )
    while min(p.get_subscription_count() for p in (pc, pr, pd)) < 1:
        rclpy.spin_once(node, timeout_sec=0.01)
    publish(pr, String(data="running"))

    def clocks(ticks) -> None:
        ck = Clock()
        for i in ticks:
            ck.clock.sec, ck.clock.nanosec = divmod(i * period_ns, 1_000_000_000)
            publish(pc, ck)
        pc.wait_for_all_acked()

    clocks(range(1, k + 1))
    final = n * period_ns
    publish(pd, cv.diagnostic_msg(final, "sim_node", {"sim_time_s": f"{final * 1e-9:.6f}"},
                                  0, "done"))  # fmt: skip
    pd.wait_for_all_acked()
    publish(pr, String(data="done"))
    pr.wait_for_all_acked()
    if pause_s >= 0:
        time.sleep(pause_s)
        clocks(range(k + 1, n + 1))
    print(json.dumps({"/clock": n if pause_s >= 0 else k}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


def listen(topic: str, n: int, timeout: float) -> None:
    from robian_msgs_py.record_core import cdr_stamp_ns

    t = c.topic(topic)
    rclpy.init()
    node = rclpy.create_node("listener")
    got: list[tuple[float, int]] = []
    node.create_subscription(
        t.msg_class, t.name, lambda d: got.append((time.perf_counter(), cdr_stamp_ns(d))),
        t.qos.to_rclpy(), raw=True,
    )  # fmt: skip
    print(json.dumps({"ready": True}), flush=True)
    deadline = None
    while len(got) < n:
        rclpy.spin_once(node, timeout_sec=0.1)
        if got and deadline is None:
            deadline = time.monotonic() + timeout
        if deadline is not None and time.monotonic() > deadline:
            break
    print(json.dumps({"recv": [g[0] for g in got], "stamps": [g[1] for g in got]}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


def echo(n: int, subscribers: int) -> None:
    from geometry_msgs.msg import PointStamped, WrenchStamped

    rclpy.init()
    node = rclpy.create_node("echo")
    pub = node.create_publisher(PointStamped, c.ZMP.name, c.ZMP.qos.to_rclpy())
    count = [0]

    def on_wrench(w: WrenchStamped) -> None:
        out = PointStamped()
        out.header = w.header
        out.point.x = 2.0 * w.wrench.force.x + w.wrench.force.z / 3.0
        out.point.y = math.sin(w.wrench.force.y)
        publish(pub, out)
        count[0] += 1

    node.create_subscription(
        WrenchStamped, c.TORSO_WRENCH.name, on_wrench, c.TORSO_WRENCH.qos.to_rclpy()
    )
    # Answer only once every listener of the output (recorder, player) is matched:
    # a volatile output sent before would be lost to it.
    while pub.get_subscription_count() < subscribers:
        time.sleep(0.005)  # polling the match count; no callback may run yet
    while count[0] < n:
        rclpy.spin_once(node, timeout_sec=0.1)
    pub.wait_for_all_acked()
    print(json.dumps({"echoed": count[0]}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    role, rest = sys.argv[1], sys.argv[2:]
    if role == "flood":
        flood(
            int(rest[0]),
            "lossy" in rest,
            int(next((r for r in rest[1:] if r.isdigit()), 2_000_000)),
            "nodone" not in rest,
            int(next((r[5:] for r in rest if r.startswith("subs=")), 1)),
        )
    elif role == "late_tail":
        late_tail(int(rest[0]), int(rest[1]), float(rest[2]))
    elif role == "listen":
        listen(rest[0], int(rest[1]), float(rest[2]) if len(rest) > 2 else 30.0)
    elif role == "echo":
        echo(int(rest[0]), int(rest[1]) if len(rest) > 1 else 1)
    else:
        raise SystemExit(f"unknown role {role!r}")
