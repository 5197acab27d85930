"""The recorder node: every contract topic (or a chosen list, or the whole graph) to a bag.

    recorder [-a | TOPIC ...] [-o DIR] [--compression {none,zstd,lz4}]
             [--time-source {auto,sim,wall}] [--no-stop-on-run-state] [--ros-args ...]

Writes the rosbag2 layout with MCAP storage (robian_msgs_py.bag.writer) from raw
(still serialised) subscriptions with the contract QoS (reliable KEEP_ALL for
streams, so that a lockstep run loses nothing: docs/architecture.md, 'Measured figures').

Log time (the bag time of each message), ``--time-source auto``:

- sim time once /clock runs: a message whose type starts with a ``std_msgs/Header``
  (or a ``rosgraph_msgs/Clock``) is stamped with that header stamp, read from the CDR
  bytes without deserialising; headerless messages (String, Bool, ...)
  and stamps more than 10 s away from /clock get the latest /clock time. All messages
  of a lockstep tick therefore share the tick's stamp, whatever order DDS delivers
  them in, which is what ``robian bag play --lockstep`` groups ticks by;
- wall time (receive time, as ``ros2 bag record``) when no /clock publisher shows up.
  Messages that arrive before the decision (at most ``clock_wait`` s) are held back
  and stamped as above once it is made.

Losses are counted in real time, never silent (``--loss-check auto``, the default):
every message is taken with its DDS message info, and a jump in its publisher's
publication sequence number is counted as lost messages (a KEEP_LAST history overflow or
a best-effort drop shows as a gap; a first number above 1 means messages went out before
the recorder matched the publisher). This works per topic while it has a single
publisher (with several, numbers interleave: the topic is reported as unchecked). A
missing *tail* (messages never delivered at all before the bag closed) has no later
number to reveal it: after run_state "done" the recorder waits (at most ``drain_tail``
s) until /clock reaches the final sim time that sim_node's "done" status names, and a
tail that never came is stored as ``robian.tail_short_s``. Known lossy publisher QoS
(KEEP_LAST, best effort) is also warned about when seen on the graph. Losses are logged
when they happen, published on /diagnostics each second once the time source is known
(status "recorder", stamped with the last /clock on sim time, values ``received
<topic>`` and ``lost <topic>``) and stored in metadata.yaml custom_data
(``robian.lost``, ``robian.unchecked``). ``--loss-check off`` trusts the QoS (reliable
KEEP_ALL cannot lose in DDS, the publisher blocks instead: docs/architecture.md,
'Recording') and takes messages on the EventsExecutor without info, which is faster.

The bag is closed (summary, footer, metadata.yaml) on SIGINT, SIGTERM and, unless
disabled, when /robian/run_state says "done" or "aborted"; the node then exits 0.
"""

from __future__ import annotations

import argparse
import signal
import struct
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from robian_msgs_py import contract
from robian_msgs_py.bag import default_bag_dir
from robian_msgs_py.bag.qos import qos_dict_from_rclpy, qos_dict_from_spec
from robian_msgs_py.bag.writer import BagWriter
from robian_msgs_py.record_core import (  # noqa: F401
    WALL_NEAR_NS,
    cdr_stamp_ns,
    has_leading_stamp,
    log_time_ns,
    msg_class,
    write_message,
)

#: After a wake-up that took messages, the recorder sleeps this long [s] before the next
#: one, so that a wake-up takes a batch (see main); a bag's content does not depend on it.
BATCH_S = 0.002


def cdr_string(data: bytes) -> str:
    """The first string field of a CDR message (std_msgs/String.data)."""
    if len(data) < 8:
        return ""
    fmt = "<I" if data[1] in (1, 3) else ">I"
    (n,) = struct.unpack_from(fmt, data, 4)
    return data[8 : 8 + max(0, n - 1)].decode("utf-8", "replace")


#: The name of the recorder's own status on /diagnostics.
STATUS_NAME = "recorder"


def diagnostic_names(data: bytes) -> list[str]:
    """The status names of a serialized /diagnostics DiagnosticArray ([] if malformed)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    try:
        return [st.name for st in deserialize_message(data, DiagnosticArray).status]
    except Exception:  # noqa: BLE001 - a malformed status is no status
        return []


def sim_node_status(data: bytes) -> tuple[bool, int | None]:
    """From a serialized /diagnostics DiagnosticArray: whether it holds a status of
    sim_node, and the run's final sim time [ns] when that status says "done" (its
    sim_time_s is the last tick's), else None. The statuses come at 1-2 Hz per node, so
    decoding them costs nothing."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    try:
        msg = deserialize_message(data, DiagnosticArray)
    except Exception:  # noqa: BLE001 - a malformed status is no status
        return False, None
    for status in msg.status:
        if status.name != "sim_node":
            continue
        if status.message != "done":
            return True, None
        values = {kv.key: kv.value for kv in status.values}
        try:
            return True, round(float(values["sim_time_s"]) * 1e9)
        except (KeyError, ValueError):
            return True, None
    return False, None


@dataclass
class TopicState:
    """Per-topic bookkeeping of the recorder."""

    name: str
    type: str
    stamped: bool
    received: int = 0
    lost: int = 0
    last_seq: int | None = None
    single_publisher: bool = True
    #: publishers that can lose messages were seen: take sequence numbers too
    checked: bool = False
    #: checked but with several publishers: gaps cannot be attributed
    unchecked: bool = False
    warned: bool = False
    seen_numbered: bool = False  #: a sequence number was seen on this topic


class Recorder:
    """The recorder node (a class around an rclpy Node, created in __init__).

    output: bag directory; topics: names to record (empty: every contract topic);
    all_topics: record everything discovered on the graph (re-scanned each
    ``rescan_period`` s); compression: "none" | "zstd" | "lz4"; time_source: "auto" |
    "sim" | "wall"; stop_on_run_state: close on /robian/run_state done|aborted.
    """

    def __init__(self, node_name: str = "recorder", **overrides) -> None:
        from rclpy.node import Node

        self.node = node = Node(node_name)
        defaults = {
            "output": "",
            "topics": [""],
            "all_topics": False,
            "compression": "none",
            "time_source": "auto",
            "stop_on_run_state": True,
            # "auto": publication sequence numbers checked on every topic; "off": trust
            # the QoS, take messages on the fast path (EventsExecutor) only
            "loss_check": "auto",
            "rescan_period": 1.0,  # [s] wall
            "flush_period": 0.25,  # [s] wall: bounds what SIGKILL loses on a slow graph
            # [s] wall: messages are held this long for /clock; none and no /clock
            # publisher on the graph by then: wall time
            "clock_wait": 2.0,
            # [s] wall, see should_stop(): 0.3 s once closed a lockstep bag 63 ticks short of
            # the robot's last state on a machine loaded past its cores (the robot's writers
            # stalled longer than that after run_state done), and the tail is no counted loss
            "drain_quiet": 1.0,
            "drain_max": 60.0,  # [s] wall
            # [s] wall: how long past drain_quiet the recorder waits for /clock to reach
            # the final sim time sim_node's "done" status names (its last tick)
            "drain_tail": 10.0,
        }
        for name, value in defaults.items():
            node.declare_parameter(name, overrides.get(name, value))
        p = {n: node.get_parameter(n).value for n in defaults}
        if not p["output"]:
            raise ValueError("parameter 'output' (the bag directory) must be set")
        if p["loss_check"] not in ("auto", "off"):
            raise ValueError(f"loss_check must be auto|off, got {p['loss_check']!r}")
        if p["time_source"] not in ("auto", "sim", "wall"):
            raise ValueError(f"time_source must be auto|sim|wall, got {p['time_source']!r}")
        self.params = p
        self.writer = BagWriter(p["output"], compression=p["compression"])
        self.topics: dict[str, TopicState] = {}
        self.subs = {}
        self.mode = {"auto": None, "sim": "sim", "wall": "wall"}[p["time_source"]]
        self.clock_ns: int | None = None
        self.t_start = time.monotonic()
        self.closed = False
        self.messages_taken = 0  # every message a callback took (the main loop's batching)
        self.stop_reason: str | None = None
        self.stop_time: float | None = None
        self.final_clock_ns: int | None = None  # sim_node's last tick, from its "done"
        self.sim_node_seen = False  # a sim_node status came: its "done" will name the end
        self.tail_short_ns = 0  # how far /clock ended short of it when the bag closed
        self.last_msg_wall = time.monotonic()
        self.unresolved: list = []  # messages held until the time source is known
        wanted = [t for t in p["topics"] if t]
        self.wanted = wanted or [t.name for t in contract.TOPICS]
        for name in self.wanted:
            self._subscribe_contract_or_graph(name)
        if self.mode == "sim":
            self._use_sim_time()
        if p["all_topics"]:
            self._rescan()
            self._wall_timer(p["rescan_period"], self._rescan)
        self._wall_timer(p["flush_period"], self._tick)
        self._wall_timer(p["rescan_period"], self._recheck)
        self.diag_pub = node.create_publisher(
            contract.DIAGNOSTICS.msg_class,
            contract.DIAGNOSTICS.name,
            contract.DIAGNOSTICS.qos.to_rclpy(),
        )
        self._wall_timer(1.0, self._publish_diagnostics)
        node.get_logger().info(
            f"recording {len(self.subs)} topics to {p['output']} (time source {p['time_source']})"
        )

    # ------------------------------------------------------------ subscribing
    def _subscribe_contract_or_graph(self, name: str) -> None:
        if name in contract.TOPICS_BY_NAME:
            t = contract.TOPICS_BY_NAME[name]
            self._subscribe(name, t.type, t.qos.to_rclpy())
            return
        types = dict(self.node.get_topic_names_and_types()).get(name)
        if types:
            self._subscribe(name, types[0], None)
        else:
            # Not in the contract and not on the graph yet: -a style re-scan finds it.
            self.pending_names = getattr(self, "pending_names", set()) | {name}
            if not self.params["all_topics"]:
                self._wall_timer(self.params["rescan_period"], self._rescan_wanted)

    def _wall_timer(self, period_s: float, callback) -> None:
        """A timer on the steady clock, period_s [s wall].

        The recorder's periods (flush, rescan, status) are wall time whatever the node's
        clock: under use_sim_time a ROS-time timer would follow /clock, flush a slow
        lockstep run less often and stop altogether when the simulator stops.
        """
        from rclpy.clock import Clock, ClockType

        self.node.create_timer(period_s, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _use_sim_time(self) -> None:
        """Let the node's clock follow /clock: the bag is on sim time, so are its stamps."""
        from rclpy.parameter import Parameter

        if not self.node.get_parameter("use_sim_time").value:
            self.node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])

    def _adapted_qos(self, name: str):
        """Subscriber QoS matching the publishers (as ros2 bag record adapts), KEEP_ALL."""
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        pubs = self.node.get_publishers_info_by_topic(name)
        reliable = bool(pubs) and all(
            i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in pubs
        )
        latched = bool(pubs) and all(
            i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in pubs
        )
        return QoSProfile(
            history=HistoryPolicy.KEEP_ALL,
            depth=1000,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )

    def _subscribe(self, name: str, type_name: str, qos) -> None:
        if name in self.subs:
            return
        try:
            cls = msg_class(type_name)
        except (ImportError, AttributeError, ValueError):
            self.node.get_logger().warning(
                f"{name}: type {type_name} is not installed here; not recorded"
            )
            self.subs[name] = None
            return
        qos = qos or self._adapted_qos(name)
        self.topics[name] = TopicState(name, type_name, has_leading_stamp(type_name))
        if self.params["loss_check"] == "off":  # EventsExecutor: no message info

            def callback(data, n=name):
                self._on_raw(n, data, None)
        else:

            def callback(data, info, n=name):
                self._on_raw(n, data, info)

        self.subs[name] = self.node.create_subscription(cls, name, callback, qos, raw=True)
        self._update_checked(self.topics[name])

    def _rescan(self) -> None:
        for name, types in self.node.get_topic_names_and_types():
            if name not in self.subs and types:
                if name in contract.TOPICS_BY_NAME:
                    self._subscribe_contract_or_graph(name)
                else:
                    self._subscribe(name, types[0], None)

    def _recheck(self) -> None:
        for st in self.topics.values():
            self._update_checked(st)

    def _rescan_wanted(self) -> None:
        names = dict(self.node.get_topic_names_and_types())
        for name in list(getattr(self, "pending_names", set())):
            if names.get(name):
                self._subscribe(name, names[name][0], None)
                self.pending_names.discard(name)

    def _update_checked(self, st: TopicState) -> None:
        """Note (and warn once about) publishers whose QoS can drop: KEEP_LAST, best effort."""
        from rclpy.qos import HistoryPolicy, ReliabilityPolicy

        pubs = self.node.get_publishers_info_by_topic(st.name)
        if self.params["loss_check"] == "off":
            lossy, warn = [], []
        else:
            # Fast DDS reports history UNKNOWN in graph queries: that could be KEEP_LAST,
            # so it is checked too (quietly); a known lossy QoS is also warned about.
            lossy = [
                i
                for i in pubs
                if i.qos_profile.history != HistoryPolicy.KEEP_ALL
                or i.qos_profile.reliability != ReliabilityPolicy.RELIABLE
            ]
            warn = [
                i
                for i in lossy
                if i.qos_profile.history == HistoryPolicy.KEEP_LAST
                or i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
            ]
        if warn and not st.warned:
            q = warn[0].qos_profile
            self.node.get_logger().warning(
                f"{st.name}: publisher {warn[0].node_name} offers {q.reliability.name} "
                f"{q.history.name} depth {q.depth}, which can drop under load: counting losses "
                "by sequence number"
            )
            st.warned = True
        st.checked = st.checked or bool(lossy)
        st.single_publisher = len(pubs) <= 1

    # -------------------------------------------------------------- messages
    def _on_raw(self, name: str, data: bytes, info: dict | None) -> None:
        """Executor callback: one message; with message info, drain the rest too.

        Draining every ready message of this subscription, then of every other one, in
        one callback saves a wait-set round per message (the wait-set executor's main
        cost: a lockstep tick brings 14 messages on 14 topics, and one spin_once per
        message made the recorder the graph's busiest process). The executor copes with
        a subscription it found ready and then finds empty (its take returns None).
        Every per-tick topic has a header stamp, so the order of the topics taken here
        does not move a log time.
        """
        if info is None:  # --loss-check off: the fast path, nothing to check
            self._on_message(name, data, {})
            return
        self._on_message(name, data, info)
        self._drain(name)
        for other in list(self.subs):
            if other != name:
                self._drain(other)

    def _drain(self, name: str) -> None:
        """Take and handle every message queued on subscription `name` (with info)."""
        sub = self.subs[name]
        if sub is None:  # a type not installed here: not subscribed
            return
        with sub.handle:
            while (taken := sub.handle.take_message(sub.msg_type, True)) is not None:
                self._on_message(name, taken[0], taken[1])

    def _on_message(self, name: str, data: bytes, info: dict) -> None:
        self.messages_taken += 1
        if self.closed:
            return
        recv = time.time_ns()
        # the recorder's own 1 Hz status comes back to it: no sign of a run still going,
        # and with drain_quiet 1.0 s it kept a replay's recorder from closing for 30 s
        if name != contract.DIAGNOSTICS.name or diagnostic_names(data) != [STATUS_NAME]:
            self.last_msg_wall = time.monotonic()
        st = self.topics[name]
        st.received += 1
        if "publication_sequence_number" in info:
            self._check_sequence(st, int(info["publication_sequence_number"] or 0))
        if name == contract.CLOCK.name:
            self.clock_ns = cdr_stamp_ns(data)
            if self.mode is None:
                self.mode = "sim"
                self._use_sim_time()
                self._release_unresolved()
        if self.mode is None:
            self.unresolved.append((name, data, info, recv, time.monotonic()))
        else:
            self._write(st, data, info, recv)
        if name == contract.DIAGNOSTICS.name and self.final_clock_ns is None:
            seen, self.final_clock_ns = sim_node_status(data)
            self.sim_node_seen = self.sim_node_seen or seen
        if name == contract.RUN_STATE.name and self.params["stop_on_run_state"]:
            state = cdr_string(data)
            if state in contract.RUN_STATE_FINAL and self.stop_reason is None:
                self.node.get_logger().info(f"run_state {state!r}: closing the bag")
                self.stop_reason = f"run_state {state}"
                self.stop_time = time.monotonic()

    def _check_sequence(self, st: TopicState, seq: int) -> None:
        """Count a jump in the publisher's sequence numbers as lost messages."""
        if st.received % 200 == 1:  # a graph query: not for every message
            st.single_publisher = self.node.count_publishers(st.name) <= 1
        if not st.single_publisher or seq <= 0:
            st.unchecked = True
            st.last_seq = None
            return
        if st.last_seq is not None and seq > st.last_seq + 1:
            gap = seq - st.last_seq - 1
            st.lost += gap
            self.node.get_logger().warning(
                f"{st.name}: {gap} messages lost before publication #{seq} "
                f"({st.lost} lost on this topic so far)"
            )
        elif st.last_seq is None and not st.seen_numbered and seq > 1:
            # The first numbered message of the topic is not its publisher's first: the
            # ones before went out before this subscription matched (volatile QoS), or a
            # KEEP_LAST queue overwrote them before the first take.
            st.lost += seq - 1
            self.node.get_logger().warning(
                f"{st.name}: the first {seq - 1} messages were published before the "
                "recorder matched the publisher or took its first message; not in the bag"
            )
        st.seen_numbered = True
        st.last_seq = seq  # a smaller number: a new publisher (restart), not a loss

    def _log_time(self, st: TopicState, data: bytes, recv: int) -> int:
        # shared with the composed runner (robian_control.composed)
        stamp = cdr_stamp_ns(data) if st.stamped else None
        return log_time_ns(self.mode, self.clock_ns, stamp, recv)

    def _write(self, st: TopicState, data: bytes, info: dict, recv: int) -> None:
        if not self.writer.has_topic(st.name):
            self._add_topic(st)
        write_message(self.writer, st.name, data, self._log_time(st, data, recv), info, recv)

    def _add_topic(self, st: TopicState) -> None:
        pubs = self.node.get_publishers_info_by_topic(st.name)
        profiles = [qos_dict_from_rclpy(i.qos_profile) for i in pubs]
        digest = None
        for i in pubs:
            h = i.topic_type_hash
            if getattr(h, "version", -1) > 0:
                digest = f"RIHS{h.version:02d}_{bytes(h.value).hex()}"
                break
        if not profiles and st.name in contract.TOPICS_BY_NAME:
            profiles = [qos_dict_from_spec(contract.TOPICS_BY_NAME[st.name].qos)]
        self.writer.add_topic(st.name, st.type, profiles, topic_type_hash=digest)

    def _release_unresolved(self) -> None:
        held, self.unresolved = self.unresolved, []
        for name, data, info, recv, _ in held:
            self._write(self.topics[name], data, info, recv)

    # ---------------------------------------------------------------- timers
    def _tick(self) -> None:
        if self.closed:
            return
        if self.mode is None and self.unresolved:
            waited = time.monotonic() - self.unresolved[0][4]
            if waited > self.params["clock_wait"] and not self.node.count_publishers(
                contract.CLOCK.name
            ):
                self.mode = "wall"
                self._release_unresolved()
        self.writer.flush()

    def _publish_diagnostics(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        if self.mode is None:  # a stamp needs the time source: sim or wall is not known yet
            return
        lost = sum(t.lost for t in self.topics.values())
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK if lost == 0 else DiagnosticStatus.WARN,
            name=STATUS_NAME,
            message=f"{self.writer.stats.message_count} written, {lost} lost",
            hardware_id=self.node.get_name(),
        )
        for t in self.topics.values():
            if t.received:
                status.values.append(KeyValue(key=f"received {t.name}", value=str(t.received)))
                status.values.append(KeyValue(key=f"lost {t.name}", value=str(t.lost)))
        msg = DiagnosticArray(status=[status])
        if self.mode == "wall":
            msg.header.stamp = self.node.get_clock().now().to_msg()
        else:
            # on sim time: the last /clock this recorder took, 0 before it; the node's clock
            # would give a wall stamp until use_sim_time takes effect, among the simulator's
            # sim-time stamps on /diagnostics (seen when a loaded graph took 3 s to start)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(
                self.clock_ns or 0, 1_000_000_000
            )
        self.diag_pub.publish(msg)

    # ----------------------------------------------------------------- close
    def should_stop(self) -> bool:
        """Whether the run ended and the late messages have drained.

        After run_state done/aborted the recorder keeps taking messages until none came
        for ``drain_quiet`` s: what DDS has already delivered to its readers (a backlog
        when the recorder lags) and the last tick's outputs of the other nodes; at most
        ``drain_max`` s, against a publisher that never stops.
        """
        if self.stop_time is None:
            return False
        now = time.monotonic()
        self.tail_short_ns = self._tail_short_ns()
        if now - self.stop_time > self.params["drain_max"]:
            return True
        if now - self.last_msg_wall <= self.params["drain_quiet"]:
            return False
        # quiet, but the robot's last ticks may still be on their way: sim_node's "done"
        # names its final sim time, and /clock (when recorded) must reach it. A reliable
        # sample lost on the way holds back every later one of its writer until the
        # writer's next heartbeat repairs it (Fast DDS: up to 3 s), longer than
        # drain_quiet. The bound counts from run_state, not from the last message: this
        # recorder's own 1 Hz status on /diagnostics comes back to it.
        if now - self.stop_time > self.params["drain_quiet"] + self.params["drain_tail"]:
            return True
        done_pending = (
            self.sim_node_seen
            and self.final_clock_ns is None
            and self.stop_reason == "run_state done"
            and contract.CLOCK.name in self.topics
        )
        return self.tail_short_ns == 0 and not done_pending

    def _tail_short_ns(self) -> int:
        """How far [ns] the last /clock taken is short of sim_node's final tick (0 when
        /clock is not recorded or no "done" status was seen)."""
        if self.final_clock_ns is None or contract.CLOCK.name not in self.topics:
            return 0
        short = self.final_clock_ns - (self.clock_ns or 0)
        return short if short > 1000 else 0  # the status prints the time to the microsecond

    def loss_report(self) -> dict[str, str]:
        """custom_data entries describing losses (rosbag2 custom_data is str -> str)."""
        lost = {t.name: t.lost for t in self.topics.values() if t.lost}
        unchecked = sorted(t.name for t in self.topics.values() if t.unchecked)
        return {
            "robian.recorder": "robian_msgs_py.recorder",
            "robian.time_source": self.mode or "sim",
            "robian.lost": ",".join(f"{k}={v}" for k, v in sorted(lost.items())) or "none",
            "robian.unchecked": ",".join(unchecked) or "none",
            # the robot's last ticks that never came ("0" when /clock reached its final time)
            "robian.tail_short_s": f"{self.tail_short_ns * 1e-9:.6f}",
        }

    def close(self) -> dict:
        """Write everything held back, close the bag; returns its metadata mapping."""
        if self.closed:
            return self.writer.info
        if self.unresolved:
            self.mode = self.mode or ("sim" if self.clock_ns is not None else "wall")
            self._release_unresolved()
        self.closed = True
        info = self.writer.close(custom_data=self.loss_report())
        lost = sum(t.lost for t in self.topics.values())
        tail = ""
        if self.tail_short_ns:
            tail = (
                f"; /clock ended {self.tail_short_ns * 1e-9:.3f} s short of the robot's last "
                f"tick ({self.final_clock_ns * 1e-9:.3f} s): its tail never came"
            )
        print(
            f"recorder: closed {self.params['output']}: {info['message_count']} messages on "
            f"{len(info['topics_with_message_count'])} topics, {lost} lost"
            + (f" ({self.stop_reason})" if self.stop_reason else "")
            + tail,
            file=sys.stderr,
        )
        return info


def parse_args(argv: list[str]) -> argparse.Namespace:
    """Command-line options of the recorder (see the module docstring)."""
    p = argparse.ArgumentParser(prog="recorder", description="record topics to a rosbag2 bag")
    p.add_argument("topics", nargs="*")
    p.add_argument("-a", "--all", action="store_true", help="every topic on the graph")
    p.add_argument("-o", "--output", default=None, help="bag directory")
    p.add_argument("--compression", default="none", choices=["none", "zstd", "lz4"])
    p.add_argument("--time-source", default="auto", choices=["auto", "sim", "wall"])
    p.add_argument("--stop-on-run-state", dest="stop", action="store_true", default=True)
    p.add_argument("--no-stop-on-run-state", dest="stop", action="store_false")
    p.add_argument("--loss-check", default="auto", choices=["auto", "off"])
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run the recorder until SIGINT/SIGTERM or run_state done|aborted; exit status 0."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    full = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(remove_ros_args(["recorder", *full])[1:])
    if not args.output:
        args.output = str(default_bag_dir())
    if Path(args.output).exists() and any(Path(args.output).iterdir()):
        print(f"recorder: error: {args.output} exists and is not empty", file=sys.stderr)
        return 1
    rclpy.init(args=["recorder", *full], signal_handler_options=SignalHandlerOptions.NO)
    stop = {"sig": None}

    def on_signal(signum, _frame):
        stop["sig"] = signal.Signals(signum).name

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    rec = None
    try:
        rec = Recorder(
            output=args.output,
            topics=args.topics or [""],
            all_topics=args.all,
            compression=args.compression,
            time_source=args.time_source,
            stop_on_run_state=args.stop,
            loss_check=args.loss_check,
        )
        # The EventsExecutor cannot give message info (its callbacks with info fail)
        # and taking extra messages beside it is unsafe (it counts the messages it
        # was told about); the checked default uses the wait-set executor.
        if args.loss_check == "off":
            executor = EventsExecutor()
        else:
            executor = SingleThreadedExecutor()
        executor.add_node(rec.node)
        while stop["sig"] is None and not rec.should_stop():
            before = rec.messages_taken
            executor.spin_once(timeout_sec=0.05)
            if rec.messages_taken != before:
                # Messages are flowing: let the next ones gather before the next wake-up.
                # A lockstep tick's 14 messages come one by one over the chain's hops, and
                # each wake-up of the executor costs more than the messages it takes (the
                # recorder was the graph's busiest process); the bag does not change, it
                # is written a few ms later.
                time.sleep(BATCH_S)
        if stop["sig"]:
            rec.stop_reason = stop["sig"]
    except ValueError as exc:
        print(f"recorder: error: {exc}", file=sys.stderr)
        return 1
    finally:
        if rec is not None:
            rec.close()
            rec.node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
