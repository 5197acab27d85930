"""robian_msgs_py.realtime without DDS: latency percentiles and deadline misses, the
silence watchdog, the real-time factor and late ticks, the walk summary's lines.

The clocks are explicit inputs (a list of instants), so every figure is computed
from known times.
"""

from __future__ import annotations

import numpy as np
import pytest

from robian_msgs_py import realtime as rt


class Clock:
    """A steady clock that reads the time the test sets [s]."""

    def __init__(self, t: float = 100.0):
        self.t = t

    def __call__(self) -> float:
        return self.t


def test_latency_percentiles_and_misses_per_window_and_run():
    clock = Clock()
    mon = rt.LatencyMonitor.for_rate(500.0, window=100, clock=clock)
    assert mon.deadline_s == pytest.approx(0.002)
    rng = np.random.default_rng(1)
    lat = rng.uniform(0.0001, 0.0019, 100)
    lat[[10, 50, 90]] = [0.0025, 0.004, 0.010]  # three ticks beyond one period
    full = []
    for x in lat:
        full.append(mon.record(float(x)))
        clock.t += 0.002
    assert full == [False] * 99 + [True]
    v = mon.close_window()
    assert v["latency_p50_us"] == f"{1e6 * np.percentile(lat, 50):.0f}"
    assert v["latency_p99_us"] == f"{1e6 * np.percentile(lat, 99):.0f}"
    assert v["latency_max_us"] == "10000"
    assert v["deadline_us"] == "2000"
    assert v["deadline_misses"] == "3"
    # 100 ticks recorded over 99 periods of steady time (first record to close)
    assert float(v["deadline_misses_per_s"]) == pytest.approx(3 / 0.2, rel=0.02)
    # the next window is empty; the run keeps everything
    for _ in range(10):
        mon.record(0.003)
        clock.t += 0.002
    w = mon.window_stats()
    assert (w.count, w.misses) == (10, 10)
    run = mon.run_stats()
    assert (run.count, run.misses, run.max_s) == (110, 13, 0.010)
    v2 = mon.close_window()
    assert v2["run_ticks"] == "110" and v2["run_deadline_misses"] == "13"


def test_latency_monitor_rejects_bad_deadlines():
    with pytest.raises(ValueError, match="deadline_s = 0"):
        rt.LatencyMonitor(0.0)
    with pytest.raises(ValueError, match="control rate -5"):
        rt.LatencyMonitor.for_rate(-5.0)
    with pytest.raises(ValueError, match="window = 0"):
        rt.LatencyMonitor(0.002, window=0)


def test_received_timestamp_is_the_start_of_the_latency():
    assert rt.received_ns({"received_timestamp": 1_000}, now_ns=5_000) == 1_000
    # no info (EventsExecutor), a zero or a future reception time: callback entry
    assert rt.received_ns(None, now_ns=5_000) == 5_000
    assert rt.received_ns({"received_timestamp": 0}, now_ns=5_000) == 5_000
    assert rt.received_ns({"received_timestamp": 9_000}, now_ns=5_000) == 5_000


def test_watchdog_detects_a_silence_once_and_its_end():
    clock = Clock()
    dog = rt.InputWatchdog(0.010, clock=clock)
    clock.t += 1.0
    assert dog.check() is None, "not armed before the first input"
    for _ in range(5):  # inputs every 2 ms
        assert dog.feed() is False
        clock.t += 0.002
        assert dog.check() is None
    clock.t += 0.007  # 9 ms since the last input
    assert not dog.overdue() and dog.check() is None
    clock.t += 0.002  # 11 ms
    assert dog.overdue()
    assert dog.check() == pytest.approx(0.011)
    assert dog.silent and dog.silences == 1
    clock.t += 0.5
    assert dog.check() is None, "one detection per silence"
    assert dog.values() == {
        "robot_silent": "true",
        "robot_silences": "1",
        "robot_silent_detected_ms": "11.0",
    }
    assert dog.feed() is True, "the first input after a silence ends it"
    assert dog.values()["robot_silent"] == "false"
    with pytest.raises(ValueError, match="timeout_s = nan"):
        rt.InputWatchdog(float("nan"))


def test_realtime_monitor_counts_late_ticks_and_the_rtf_spread():
    clock = Clock(0.0)
    mon = rt.RealTimeMonitor(0.002, max_listed=2, clock=clock)
    mon.begin()
    for k in range(10):  # on time: each tick ends 1 ms after its start
        clock.t = k * 0.002 + 0.001
        assert mon.tick_done(k) == pytest.approx(0.001)
    clock.t = 0.020
    w1 = mon.close_window(10)
    assert w1["late_ticks"] == "0" and float(w1["run_rtf"]) == pytest.approx(1.0)
    # ticks 10-12 and 15 end 3 ms late, 20 too (a third range: beyond max_listed)
    for k in range(10, 25):
        late = 0.003 if k in (10, 11, 12, 15, 20) else -0.0005
        clock.t = (k + 1) * 0.002 + late
        mon.tick_done(k)
    clock.t = 0.080  # 15 ticks (30 ms) in 60 ms of wall time: RTF 0.5 for the window
    w2 = mon.close_window(25)
    assert w2["late_ticks"] == "5"
    assert w2["late_tick_ranges"] == "10-12,15,..."
    assert float(w2["max_late_ms"]) == pytest.approx(3.0)
    assert float(w2["window_rtf"]) == pytest.approx(0.5)
    assert float(w2["window_rtf_min"]) == pytest.approx(0.5)
    assert float(w2["window_rtf_max"]) == pytest.approx(1.0)
    assert float(w2["run_rtf"]) == pytest.approx(25 * 0.002 / 0.080)


def test_timing_lines_from_diagnostics():
    mon = rt.LatencyMonitor(0.002, clock=Clock())
    for x in (0.001, 0.001, 0.003):
        mon.record(x)
    gp = {**mon.close_window(), **rt.InputWatchdog(0.01).values()}
    sim = rt.RealTimeMonitor(0.002, clock=Clock(0.0))
    sim.begin()
    statuses = [
        ("gait_player", {"latency_p50_us": "1"}),  # no run figures: ignored
        ("gait_player", gp),
        ("sim_node", {"ticks": "3", **sim.close_window(0)}),
        ("recorder", {"lost": "0"}),
    ]
    timing = rt.timing_from_diagnostics(statuses)
    assert set(timing) == {"gait_player", "sim_node"}
    lines = rt.timing_lines(timing)
    assert lines[0].startswith("gait_player      latency p50 1000 / p99 ")
    assert "missed 1 of 3" in lines[0] and "robot silent" not in lines[0]
    assert lines[1].startswith("real time        RTF ")
    assert rt.hold_stamp(1_000_000, 0.012) == 13_000_000


def test_real_time_streams_keep_last_and_lockstep_keeps_all():
    from robian_msgs_py import contract as c

    assert rt.stream_topic(c.JOINT_STATES, "lockstep") is c.JOINT_STATES
    live = rt.stream_topic(c.JOINT_STATES, "realtime")
    assert (live.name, live.type) == (c.JOINT_STATES.name, c.JOINT_STATES.type)
    assert (live.qos.history, live.qos.depth) == ("keep_last", rt.REALTIME_DEPTH)
    # still what every contract reader asks for: reliable, volatile
    assert (live.qos.reliability, live.qos.durability) == ("reliable", "volatile")
    assert rt.stream_topic(c.RUN_STATE, "realtime") is c.RUN_STATE  # events stay latched
