"""Test helpers for any project that ships a robot node: the contract as a fixture.

    from robian_msgs_py.testing import robot_conformance, assert_conforms

    def test_my_driver_conforms():
        assert_conforms(robot_conformance("ros2 run my_pkg my_driver"))

or, with pytest (`pytest_plugins = ["robian_msgs_py.testing"]` in a conftest.py),
the `conformance` fixture, a callable with the same arguments that fails the
test with every failed check's line.

The robot runs in the test process's ROS_DOMAIN_ID (isolate it, as the
project's conftest.py does).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from robian_msgs_py.conformance import ConformanceReport, Tolerances, check_robot

__all__ = [
    "ConformanceReport",
    "Tolerances",
    "assert_conforms",
    "robot_conformance",
    "spin_until",
]


def robot_conformance(
    command: str | Sequence[str], passive: bool = False, **kwargs
) -> ConformanceReport:
    """Start `command`, check it against the contract, stop it; the report.

    passive: only observe (a bag replayed as the robot); kwargs: as
    `robian_msgs_py.conformance.check_robot` (model, duration_s [s], rate_hz
    [Hz], effort_limits, tolerances, startup_timeout_s [s], env).
    """
    return check_robot(command, passive=passive, **kwargs)


def assert_conforms(report: ConformanceReport) -> None:
    """AssertionError listing every failed check (and the robot's last output)."""
    if not report.passed:
        lines = [c.line() for c in report.failures] or ["no check ran"]
        tail = f"\nrobot output:\n{report.robot_log}" if report.robot_log else ""
        raise AssertionError(
            f"{report.command!r} does not conform ({report.clock_mode}):\n  "
            + "\n  ".join(lines)
            + tail
        )


def spin_until(
    node, cond: Callable[[], bool], timeout_s: float, alive: Callable[[], bool] | None = None
) -> bool:
    """Serve node's callbacks until cond() holds (True) or timeout_s [s] of wall time pass
    (False); False at once when alive() turns false (the process under test ended)."""
    import rclpy

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if alive is not None and not alive():
            return False
        rclpy.spin_once(node, timeout_sec=0.05)
        if cond():
            return True
    return False


try:
    import pytest
except ImportError:  # pytest is optional: the helpers above work without it
    pytest = None

if pytest is not None:

    @pytest.fixture
    def conformance():
        """A callable `(command, passive=False, **kwargs) -> report` that asserts conformance."""

        def run(command: str | Sequence[str], passive: bool = False, **kwargs):
            report = robot_conformance(command, passive=passive, **kwargs)
            assert_conforms(report)
            return report

        return run


def mcap_payloads(bag) -> dict[str, list[bytes]]:
    """Raw CDR payloads per topic, in log-time order, of the one .mcap file in the bag
    directory, read with the independent mcap reader (not the project's bag reader)."""
    from collections import defaultdict
    from pathlib import Path

    from mcap.reader import make_reader

    out: dict[str, list[bytes]] = defaultdict(list)
    (mcap_file,) = Path(bag).glob("*.mcap")
    with open(mcap_file, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=True):
            out[channel.topic].append(bytes(message.data))
    return out
