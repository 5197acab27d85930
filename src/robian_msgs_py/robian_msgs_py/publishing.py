"""Publishing on reliable KEEP_ALL streams without losing or crashing.

A reliable KEEP_ALL publish() raises RCLError ("cannot publish data") once a
slow reader (a lagging recorder) leaves the writer's history full for Fast
DDS's max_blocking_time (100 ms). For the contract's streams that means "wait":
the publisher is throttled to the slowest reader, which is what keeps a
lockstep run lossless (docs/architecture.md, 'Measured figures'). Only a reader that stays stuck
for `timeout_s` is an error.
"""

from __future__ import annotations

import time

from robian_msgs_py import hosted


class PublishTimeout(RuntimeError):
    """A reader kept the history full for longer than the timeout."""


#: Publishers whose discovered readers were all matched at their first publish.
_MATCHED: set[int] = set()


def wait_matched(pub, timeout_s: float = 10.0) -> bool:
    """Wait until every reader the graph shows for pub's topic is matched to pub.

    A reliable volatile writer delivers only to readers it has matched, so the
    first messages of a run (tick 0's commands) would silently miss a recorder
    that was discovered but not yet matched. Checked once per publisher; returns
    whether all were matched within timeout_s [s] (the publish goes ahead anyway).
    """
    key = id(pub)
    if key in _MATCHED:
        return True
    node = getattr(pub, "_robian_node", None)
    # readers hosted in this process take their copy from the bus, not from DDS (hosted.py)
    hosted = getattr(pub, "_robian_hosted_readers", None)
    least = getattr(pub, "_robian_min_readers", 0) - (hosted() if hosted else 0)
    deadline = time.monotonic() + timeout_s
    ok = False
    while time.monotonic() < deadline:
        discovered = node.count_subscribers(pub.topic_name) if node else 0
        if pub.get_subscription_count() >= max(discovered, least):
            ok = True
            break
        time.sleep(0.002)
    _MATCHED.add(key)
    return ok


def create_contract_publisher(node, topic, min_readers: int = 0):
    """node.create_publisher for a contract Topic, with its QoS, ready for publish_reliably.

    The publisher remembers its node so that wait_matched can ask the graph for
    the readers that exist; min_readers: readers to wait for at the first
    publish even if discovery has not shown them yet (a recorder started
    before the graph, say; see expected_readers). In a process hosting several nodes
    (robian_msgs_py.hosted) the publisher also hands its messages to the hosted subscribers.
    """
    pub = node.create_publisher(topic.msg_class, topic.name, topic.qos.to_rclpy())
    pub._robian_node = node
    pub._robian_min_readers = int(min_readers)
    bus = hosted.active()
    if bus is not None:  # nodes hosted together: hand this topic's messages over in-process
        bus.attach(pub)
    return pub


def inputs_matched(subscriptions) -> bool:
    """True once every one of subscriptions (rclpy Subscriptions) has matched a publisher.

    Matched on the reader's side: a writer that has matched this reader (what the writer's
    node can see) may still be unknown to it, and a reader drops what an unknown writer
    sends. A lockstep node advertises its commands (what sim_node starts tick 0 on) only
    once its inputs are matched here, so that no input of tick 0 is lost: CI once saw a
    human walk whose gait_player never had tick 0's leg correction (sim_node: "no command
    for tick 0 within 30 s"), its reader discovered by zmp_controller's writer but not the
    other way round.
    """
    return all(sub.get_publisher_count() > 0 for sub in subscriptions)


class AdvertiseWhenMatched:
    """Tick 0's gate: a command node's publishers, created once every input has matched.

    sim_node starts tick 0 when it sees the command publishers of the graph, so a command
    node (gse_node, zmp_controller, gait_player, prosthesis_controller) creates them only
    once its inputs are matched on its own side (inputs_matched): a tick-0 input it lost
    would be a dead lockstep graph. A steady-clock timer asks every period_s (with
    use_sim_time a ROS-time timer would wait for a /clock that cannot start before these
    publishers exist), and the node's input callbacks ask too (`ready`), since in real time
    the robot's state can arrive first.

    node: the rclpy node; inputs: its input Subscriptions; create: makes the publishers
    and returns them (kept as `publishers`); on_ready: called once after create (a real-time
    watchdog's start, say); period_s: the timer's period [s].
    """

    def __init__(self, node, inputs, create, on_ready=None, period_s: float = 0.02) -> None:
        from rclpy.clock import Clock, ClockType

        self._inputs = list(inputs)
        self._create = create
        self._on_ready = on_ready
        self.publishers = None
        self._timer = node.create_timer(
            period_s, self.ready, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )

    def ready(self) -> bool:
        """Create the publishers if every input is matched now; True once they exist."""
        if self.publishers is not None:
            return True
        if not inputs_matched(self._inputs):
            return False
        self.publishers = self._create()
        self._timer.cancel()
        if self._on_ready is not None:
            self._on_ready()
        return True


def declare_expected_readers(node) -> dict[str, int]:
    """Declare the node's `expected_readers` parameter (["/topic:count"]) and parse it.

    Readers each publisher waits for at its first publish, so that a recorder
    started before the graph does not miss tick 0 (robian walk sets them).
    """
    from rclpy.parameter import Parameter

    node.declare_parameter("expected_readers", Parameter.Type.STRING_ARRAY)
    value = node.get_parameter_or(
        "expected_readers", Parameter("expected_readers", Parameter.Type.STRING_ARRAY, [])
    ).value
    return expected_readers(value)


def expected_readers(values) -> dict[str, int]:
    """Parse an `expected_readers` parameter: ["topic:count", ...] -> {topic: count}.

    Raises ValueError naming the bad entry.
    """
    out: dict[str, int] = {}
    for v in values or []:
        topic, sep, count = str(v).rpartition(":")
        if not sep or not topic.startswith("/") or not count.isdigit():
            raise ValueError(f"expected_readers entry {v!r} is not '/topic:count'")
        out[topic] = int(count)
    return out


def publish_reliably(pub, msg, timeout_s: float = 30.0) -> int:
    """Publish msg on pub, retrying while the history is full; returns the retries.

    timeout_s: how long [s] a full history is tolerated before PublishTimeout.
    """
    from rclpy._rclpy_pybind11 import RCLError

    wait_matched(pub)
    retries = 0
    deadline = None
    while True:
        try:
            pub.publish(msg)
            return retries
        except RCLError as exc:
            now = time.monotonic()
            if deadline is None:
                deadline = now + timeout_s
            elif now > deadline:
                raise PublishTimeout(
                    f"{pub.topic_name}: a subscriber kept the reliable history full for "
                    f"more than {timeout_s} s ({exc})"
                ) from None
            retries += 1


def flush(publishers, timeout_s: float = 3.0) -> None:
    """Wait until every matched reader acknowledged what was published (reliable QoS).

    A node that exits on run_state "done" right after its last publish would
    otherwise take the last tick's messages with it before a slower reader (the
    recorder) has them. timeout_s [s] bounds the wait for each publisher.
    """
    from rclpy.duration import Duration

    for pub in publishers:
        try:
            pub.wait_for_all_acked(Duration(seconds=timeout_s))
        except Exception:  # noqa: BLE001 - shutting down: best effort, never a crash
            pass
