"""The main() of a controller node (or of several hosted in one process: host_until_finished):
init, spin until the run ends, flush, shut down.

A controller (gait_player, gse_node, zmp_controller) lives as long as the run:
it spins until /robian/run_state says done or aborted (node.finished), lets
its last messages reach every reader (a recorder that lags must still get the
last tick), and exits 0; Ctrl-C ends it quietly, a bad parameter with one line
on stderr and status 2.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from robian_msgs_py import contract
from robian_msgs_py.hosted import HostedBus
from robian_msgs_py.hosted import install as install_bus
from robian_msgs_py.publishing import flush

#: The environment variable that picks the nodes' rclpy executor (bench/README.md):
#: "events" (the default: rclpy.experimental.EventsExecutor) or "single"
#: (rclpy's SingleThreadedExecutor, the fallback).
EXECUTOR_ENV = "ROBIAN_EXECUTOR"
EXECUTORS = ("single", "events")
#: The environment variable that switches the in-process delivery between hosted nodes
#: (robian_msgs_py.hosted): "on" (the default) or "off" (they talk over DDS, as before;
#: for benchmarks and bisecting).
INTRA_PROCESS_ENV = "ROBIAN_INTRA_PROCESS"


def intra_process() -> bool:
    """Whether hosted nodes hand each other their messages in-process ($ROBIAN_INTRA_PROCESS,
    on when unset); ValueError naming the allowed values."""
    value = os.environ.get(INTRA_PROCESS_ENV, "") or "on"
    if value not in ("on", "off"):
        raise ValueError(f"${INTRA_PROCESS_ENV} = {value!r}; allowed: on, off")
    return value == "on"


def shut_down_by_signal(exc: BaseException) -> bool:
    """Whether exc is rclpy's RCLError of a call made after Ctrl-C shut the context down.

    rclpy's SIGINT handler shuts the context down at once, wherever the process is: a
    publish in flight then fails ("publisher's context is invalid") instead of the loop
    seeing KeyboardInterrupt, and the node would end with a traceback and status 1 (seen
    for a 500 Hz talker in about one Ctrl-C of twelve).
    """
    import rclpy
    from rclpy._rclpy_pybind11 import RCLError

    return isinstance(exc, RCLError) and not rclpy.ok()


def executor_kind() -> str:
    """The executor the node processes use: $ROBIAN_EXECUTOR, "events" when unset.

    "events" is rclpy's EventsExecutor (docs/architecture.md, 'Measured figures': about 1.5x the
    lockstep cycles of the SingleThreadedExecutor; measured here 1.4-3x the lockstep walk's
    real-time factor), which cannot give callbacks the message info: the nodes then take each
    input's latency from the callback's entry instead of DDS's reception time. "single" is the
    SingleThreadedExecutor with the message info.
    """
    kind = os.environ.get(EXECUTOR_ENV, "") or "events"
    if kind not in EXECUTORS:
        raise ValueError(f"${EXECUTOR_ENV} = {kind!r}; allowed: {', '.join(EXECUTORS)}")
    return kind


def make_executor(kind: str | None = None):
    """A new rclpy executor of `kind` (None: executor_kind()), after rclpy.init.

    "events" falls back to the SingleThreadedExecutor where rclpy has no EventsExecutor.
    """
    from rclpy.executors import SingleThreadedExecutor

    if (kind or executor_kind()) == "events":
        try:
            from rclpy.experimental import EventsExecutor

            return EventsExecutor()
        except ImportError:  # older rclpy: the standard executor works, only slower
            pass
    return SingleThreadedExecutor()


#: How long [s] /robian/run_state may have no publisher at all, after it had one, before the
#: controllers leave: the robot (and whoever else spoke for the run) is gone without a final
#: state, which a reliable "aborted" lost under load can leave unsaid (a controller
#: restarted by hand never left after sim_node's Ctrl-C, in a clean-clone run).
RUN_STATE_GONE_S = 10.0


class RunStateWatch:
    """Whether the run's speakers have gone: /robian/run_state had a publisher and has had
    none for gone_s [s] (polled at most once a second; a graph query, no message)."""

    def __init__(self, node, gone_s: float = RUN_STATE_GONE_S):
        self.node = node
        self.gone_s = gone_s
        self.seen = False
        self.none_since: float | None = None
        self.fired = False  # gone() has said True
        self._next = 0.0

    def gone(self) -> bool:
        """True once the run_state publishers seen earlier have all been gone for gone_s."""
        now = time.monotonic()
        if now < self._next:
            return False
        self._next = now + 1.0
        if self.node.count_publishers(contract.RUN_STATE.name) > 0:
            self.seen, self.none_since = True, None
            return False
        if not self.seen:
            return False
        if self.none_since is None:
            self.none_since = now
        self.fired = now - self.none_since >= self.gone_s
        return self.fired


@dataclass(frozen=True)
class HostedNode:
    """One node as a process runs it: make_node builds it (after rclpy.init); publishers
    gives the node's publishers to flush before leaving, each waited for up to
    flush_timeout_s [s]; delivers: the topics whose one publisher on the graph is this
    node, which a process hosting it with others hands to their subscribers in-process
    (robian_msgs_py.hosted)."""

    make_node: Callable[[], object]
    publishers: Callable[[object], Iterable]
    flush_timeout_s: float = 3.0
    delivers: tuple[str, ...] = ()


def run_until_finished(
    make_node: Callable[[], object],
    name: str,
    publishers: Callable[[object], Iterable],
    args: list[str] | None = None,
    make_executor: Callable[[], object] | None = None,
    flush_timeout_s: float = 3.0,
) -> int:
    """Run a node until node.finished; returns the process exit status.

    make_node: builds the node (after rclpy.init); publishers: the node's
    publishers to flush before leaving; make_executor: builds the rclpy executor
    after rclpy.init (default: the global one of rclpy.spin_once); flush_timeout_s:
    wait per publisher [s].
    """
    return host_until_finished(
        [HostedNode(make_node, publishers, flush_timeout_s)], name, args, make_executor
    )


def host_until_finished(
    hosted: Sequence[HostedNode],
    name: str,
    args: list[str] | None = None,
    make_executor: Callable[[], object] | None = None,
) -> int:
    """Run the hosted nodes in this process, on one executor, until every one is finished;
    returns the process exit status (0; 2 with one line on stderr, prefixed with name, for a
    bad parameter). make_executor: builds the rclpy executor after rclpy.init (None: the
    global one of rclpy.spin_once, for a single node only).

    Several nodes share a robian_msgs_py.hosted.HostedBus: what one publishes on a topic it
    delivers (HostedNode.delivers) reaches the others' subscriptions in-process, after the
    executor step that published it, and still goes out over DDS ($ROBIAN_INTRA_PROCESS=off:
    over DDS only). The process's log says how many messages were handed over.
    """
    import rclpy

    if make_executor is None and len(hosted) != 1:
        raise TypeError(f"{name}: {len(hosted)} nodes need an executor (make_executor)")
    rclpy.init(args=args)
    nodes: list = []
    bus = None
    if len(hosted) > 1 and intra_process():  # before the nodes: they ask for it
        bus = HostedBus(t for h in hosted for t in h.delivers)
        install_bus(bus)
    try:
        for h in hosted:
            nodes.append(h.make_node())
        watch = RunStateWatch(nodes[0])
        if make_executor is None:
            while rclpy.ok() and not nodes[0].finished and not watch.gone():
                rclpy.spin_once(nodes[0], timeout_sec=0.1)
        else:
            executor = make_executor()
            for node in nodes:
                executor.add_node(node)
            while rclpy.ok() and not all(node.finished for node in nodes) and not watch.gone():
                executor.spin_once(timeout_sec=0.1)
                if bus is not None:  # what that step published to hosted peers, now
                    bus.deliver()
        if watch.fired:
            nodes[0].get_logger().warn(
                f"no {contract.RUN_STATE.name} publisher for {watch.gone_s:g} s and no final "
                "state heard: the run's robot has gone; leaving"
            )
        if bus is not None:
            topics = ", ".join(sorted(t for t in bus.carried if bus.readers(t))) or "none"
            nodes[0].get_logger().info(
                f"in-process delivery: {bus.taken()} messages taken by hosted subscribers "
                f"({topics})"
            )
        for h, node in zip(hosted, nodes, strict=True):
            if node.finished:  # says why the process leaves, on its log
                node.get_logger().info("the run has ended: leaving")
            flush(h.publishers(node), h.flush_timeout_s)
    except KeyboardInterrupt:
        pass
    except (ValueError, KeyError) as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:
        if not shut_down_by_signal(exc):
            raise
    finally:
        install_bus(None)
        for node in nodes:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0
