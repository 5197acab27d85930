"""The main() of a controller node: init, spin until the run ends, flush, shut down.

A controller (gait_player, gse_node, zmp_controller) lives as long as the run:
it spins until /robian/run_state says done or aborted (node.finished), lets
its last messages reach every reader (a recorder that lags must still get the
last tick), and exits 0; Ctrl-C ends it quietly, a bad parameter with one line
on stderr and status 2.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable

from robian_msgs_py.publishing import flush

#: The environment variable that picks the nodes' rclpy executor (bench/README.md):
#: "events" (the default: rclpy.experimental.EventsExecutor) or "single"
#: (rclpy's SingleThreadedExecutor, the fallback).
EXECUTOR_ENV = "ROBIAN_EXECUTOR"
EXECUTORS = ("single", "events")


def executor_kind() -> str:
    """The executor the node processes use: $ROBIAN_EXECUTOR, "events" when unset.

    "events" is rclpy's EventsExecutor (DESIGN 8: about 1.5x the lockstep cycles of the
    SingleThreadedExecutor; measured here 1.4-3x the lockstep walk's real-time factor),
    which cannot give callbacks the message info: the nodes then take each input's
    latency from the callback's entry instead of DDS's reception time. "single" is the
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
    import rclpy

    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        if make_executor is None:
            while rclpy.ok() and not node.finished:
                rclpy.spin_once(node, timeout_sec=0.1)
        else:
            executor = make_executor()
            executor.add_node(node)
            while rclpy.ok() and not node.finished:
                executor.spin_once(timeout_sec=0.1)
        flush(publishers(node), flush_timeout_s)
    except KeyboardInterrupt:
        pass
    except (ValueError, KeyError) as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0
