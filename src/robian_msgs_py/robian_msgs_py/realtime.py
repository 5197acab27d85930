"""Real-time monitoring for the Robian nodes (docs/architecture.md, 'Real time').

Plain Python, no DDS: the nodes call these from their callbacks and timers and
publish what they return on /diagnostics.

- `LatencyMonitor`: a controller's input-to-output latency [s] per tick and its
  deadline misses (deadline = one control period: the robot needs the command
  of tick k before it steps to tick k+1), per diagnostics window and over the run.
- `InputWatchdog`: a stream that went silent, on a steady clock (never sim
  time: a robot that stops publishing also stops the sim clock).
- `RealTimeMonitor`: a wall-paced loop (sim_node in real time): real-time
  factor per window and over the run, and the ticks that ended after their
  wall deadline.
- `timing_from_diagnostics` / `timing_lines`: the run's figures from the
  /diagnostics of a bag, for `robian walk`'s summary.

Keys published (values are strings, as DiagnosticStatus carries them):
latency_p50_us, latency_p99_us, latency_max_us, deadline_us, deadline_misses,
deadline_misses_per_s (the window), and the same with a `run_` prefix over the
run so far (run_ticks too); the watchdog adds robot_silent, robot_silences,
robot_silent_detected_ms; a real-time controller adds skipped_ticks and stale_inputs
(`NewestTicks`: it answers the newest waiting tick, never a backlog).
"""

from __future__ import annotations

import math
import time
from array import array
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from robian_msgs_py.hosted import HostedSubscription

#: Steady clock [s] used by default (CLOCK_MONOTONIC: never jumps, not sim time).
steady: Callable[[], float] = time.monotonic

#: Controllers whose timing `robian walk` reports, in graph order (prosthesis_controller: a
#: walk with a powered prosthesis).
CONTROLLERS = ("gait_player", "gse_node", "zmp_controller", "prosthesis_controller")


def received_ns(info: Mapping | None, now_ns: int | None = None) -> int:
    """When an input arrived [ns, system clock]: DDS's reception time if known, else now.

    info: the rclpy message info of the input (`received_timestamp` is when DDS
    handed the sample to the reader, so the wait in the executor's queue
    counts); now_ns: time.time_ns() at callback entry, used when the executor
    gives no message info (rclpy's EventsExecutor).
    """
    now = time.time_ns() if now_ns is None else now_ns
    rx = (info or {}).get("received_timestamp") or 0
    return rx if 0 < rx <= now else now


def latency_since(info: Mapping | None, fallback_ns: int) -> float:
    """Input-to-output latency [s] of an output published now (see received_ns)."""
    return max(0.0, (time.time_ns() - received_ns(info, fallback_ns)) * 1e-9)


@dataclass(frozen=True)
class LatencyStats:
    """Latency percentiles [s] and deadline misses over some ticks."""

    count: int
    p50_s: float
    p99_s: float
    max_s: float
    misses: int
    span_s: float  # steady time the ticks covered [s]

    @property
    def misses_per_s(self) -> float:
        """Deadline misses per second of steady time (0 for an empty window)."""
        return self.misses / self.span_s if self.span_s > 0 else 0.0

    def values(self, prefix: str = "") -> dict[str, str]:
        """Diagnostic key/values [us, counts, 1/s], keys prefixed with `prefix`."""
        return {
            f"{prefix}latency_p50_us": f"{1e6 * self.p50_s:.0f}",
            f"{prefix}latency_p99_us": f"{1e6 * self.p99_s:.0f}",
            f"{prefix}latency_max_us": f"{1e6 * self.max_s:.0f}",
            f"{prefix}deadline_misses": str(self.misses),
            f"{prefix}deadline_misses_per_s": f"{self.misses_per_s:.2f}",
        }


def _stats(lat: np.ndarray, deadline_s: float, span_s: float) -> LatencyStats:
    if lat.size == 0:
        return LatencyStats(0, 0.0, 0.0, 0.0, 0, span_s)
    return LatencyStats(
        count=int(lat.size),
        p50_s=float(np.percentile(lat, 50)),
        p99_s=float(np.percentile(lat, 99)),
        max_s=float(lat.max()),
        misses=int(np.count_nonzero(lat > deadline_s)),
        span_s=span_s,
    )


class LatencyMonitor:
    """Input-to-output latency and deadline misses of one controller.

    deadline_s: one control period [s] (a later output misses its tick);
    window: ticks per diagnostics window; clock: steady clock [s].
    Keeps every latency of the run (8 bytes a tick: 240 kB for 500 Hz x 60 s).
    """

    def __init__(self, deadline_s: float, window: int = 250, clock: Callable[[], float] = steady):
        if not (math.isfinite(deadline_s) and deadline_s > 0):
            raise ValueError(f"deadline_s = {deadline_s} must be a finite time > 0 s")
        if window < 1:
            raise ValueError(f"window = {window} must be >= 1 tick")
        self.deadline_s = float(deadline_s)
        self.window = int(window)
        self._clock = clock
        self._all = array("d")
        self._start = 0  # index of the window's first latency
        self._t_first: float | None = None
        self._t_window = 0.0

    @classmethod
    def for_rate(cls, rate_hz: float, **kwargs) -> LatencyMonitor:
        """A monitor whose deadline is one period of rate_hz [Hz]."""
        if not rate_hz > 0:
            raise ValueError(f"control rate {rate_hz} Hz must be > 0")
        return cls(1.0 / rate_hz, **kwargs)

    def record(self, latency_s: float) -> bool:
        """Add one tick's latency [s]; True when the diagnostics window is full."""
        now = self._clock()
        if self._t_first is None:
            self._t_first = self._t_window = now
        self._all.append(float(latency_s))
        return len(self._all) - self._start >= self.window

    @property
    def count(self) -> int:
        """Ticks recorded over the run."""
        return len(self._all)

    def window_stats(self) -> LatencyStats:
        """The current window's figures (does not close it)."""
        lat = np.frombuffer(self._all, dtype=float)[self._start :]
        return _stats(lat, self.deadline_s, self._clock() - self._t_window if lat.size else 0.0)

    def run_stats(self) -> LatencyStats:
        """The figures over the whole run so far."""
        lat = np.frombuffer(self._all, dtype=float)
        span = self._clock() - self._t_first if self._t_first is not None else 0.0
        return _stats(lat, self.deadline_s, span)

    def close_window(self) -> dict[str, str]:
        """Values of the window (plain keys) and of the run (`run_` keys); opens a new window."""
        out = {"deadline_us": f"{1e6 * self.deadline_s:.0f}"}
        out.update(self.window_stats().values())
        run = self.run_stats()
        out.update(run.values("run_"))
        out["run_ticks"] = str(run.count)
        self._start = len(self._all)
        self._t_window = self._clock()
        return out


class InputWatchdog:
    """Notices that an input stream stopped, on a steady clock.

    timeout_s: silence [s] after the last input that counts as "stopped";
    clock: steady clock [s]. Armed by the first input (a node that never got
    one has nothing to hold). One detection per silence; the next input ends it.
    """

    def __init__(self, timeout_s: float, clock: Callable[[], float] = steady):
        if not (math.isfinite(timeout_s) and timeout_s > 0):
            raise ValueError(f"timeout_s = {timeout_s} must be a finite time > 0 s")
        self.timeout_s = float(timeout_s)
        self._clock = clock
        self.last_input: float | None = None
        self.silent = False
        self.silences = 0
        self.detected_after_s: float | None = None  # silence when the last one was detected

    def feed(self) -> bool:
        """An input arrived; True if it ends a detected silence (the stream resumed)."""
        self.last_input = self._clock()
        if self.silent:
            self.silent = False
            return True
        return False

    def overdue(self) -> bool:
        """Whether the silence exceeds the timeout and is not yet reported (no side effect)."""
        if self.last_input is None or self.silent:
            return False
        return self._clock() - self.last_input > self.timeout_s

    def check(self) -> float | None:
        """The silence [s] if it just crossed the timeout (once per silence), else None."""
        if self.last_input is None or self.silent:
            return None
        quiet = self._clock() - self.last_input
        if quiet <= self.timeout_s:
            return None
        self.silent = True
        self.silences += 1
        self.detected_after_s = quiet
        return quiet

    def silence_s(self) -> float:
        """Steady time [s] since the last input (0 before the first)."""
        return 0.0 if self.last_input is None else self._clock() - self.last_input

    def values(self, what: str = "robot") -> dict[str, str]:
        """Diagnostic key/values: <what>_silent, <what>_silences, <what>_silent_detected_ms."""
        det = self.detected_after_s
        return {
            f"{what}_silent": str(self.silent).lower(),
            f"{what}_silences": str(self.silences),
            f"{what}_silent_detected_ms": "" if det is None else f"{1e3 * det:.1f}",
        }


class RealTimeMonitor:
    """Real-time factor and late ticks of a loop paced by wall time.

    period_s: one tick [s]; max_listed: late tick ranges kept for the report;
    clock: steady clock [s]. A tick is late when its work ended after its wall
    deadline (start + (k + 1) period): that tick could not hold real time.
    """

    def __init__(self, period_s: float, max_listed: int = 20, clock=time.perf_counter):
        if not period_s > 0:
            raise ValueError(f"period_s = {period_s} must be > 0 s")
        self.period_s = float(period_s)
        self.max_listed = int(max_listed)
        self._clock = clock
        self.start: float | None = None
        self.late_ticks = 0
        self.max_late_s = 0.0
        self._ranges: list[list[int]] = []
        self._w_tick = 0
        self._w_time = 0.0
        self._w_rtf: list[float] = []

    def begin(self, tick: int = 0) -> None:
        """Wall time 0 of the run is now, at tick `tick`."""
        self.start = self._w_time = self._clock()
        self._w_tick = tick

    def deadline(self, tick: int) -> float:
        """The wall time by which tick `tick` must have finished [clock s]."""
        return self.start + (tick + 1) * self.period_s

    def tick_done(self, tick: int) -> float:
        """Tick `tick`'s work ended now; returns the wall time left to its deadline [s]."""
        remaining = self.deadline(tick) - self._clock()
        if remaining < 0:
            self.late_ticks += 1
            self.max_late_s = max(self.max_late_s, -remaining)
            if self._ranges and self._ranges[-1][1] == tick - 1:
                self._ranges[-1][1] = tick
            elif len(self._ranges) < self.max_listed:
                self._ranges.append([tick, tick])
        return remaining

    def rtf(self, tick: int) -> float:
        """Simulated over wall time since begin() (tick ticks simulated)."""
        wall = self._clock() - self.start if self.start is not None else 0.0
        return tick * self.period_s / wall if wall > 0 else 0.0

    def close_window(self, tick: int) -> dict[str, str]:
        """Diagnostic values: window and run real-time factor, its spread, late ticks."""
        now = self._clock()
        wall = now - self._w_time
        if wall > 0 and tick > self._w_tick:
            self._w_rtf.append((tick - self._w_tick) * self.period_s / wall)
        self._w_tick, self._w_time = tick, now
        w = np.asarray(self._w_rtf) if self._w_rtf else np.zeros(1)
        return {
            "window_rtf": f"{w[-1]:.4f}",
            "window_rtf_min": f"{w.min():.4f}",
            "window_rtf_max": f"{w.max():.4f}",
            "window_rtf_std": f"{w.std():.4f}",
            "run_rtf": f"{self.rtf(tick):.4f}",
            "late_ticks": str(self.late_ticks),
            "max_late_ms": f"{1e3 * self.max_late_s:.2f}",
            "late_tick_ranges": self.late_ranges(),
        }

    def late_ranges(self) -> str:
        """The first late ticks as "12-15,40" (at most max_listed ranges; "..." if more)."""
        parts = [f"{a}" if a == b else f"{a}-{b}" for a, b in self._ranges]
        listed = sum(b - a + 1 for a, b in self._ranges)
        return ",".join(parts) + (",..." if listed < self.late_ticks else "")


def timing_from_diagnostics(
    statuses: Iterable[tuple[str, Mapping[str, str]]],
) -> dict[str, dict[str, str]]:
    """Per node, the values of its last /diagnostics status that has run figures.

    statuses: (status name, {key: value}) in time order, e.g. from
    robian_msgs_py.convert.diagnostic_values over a bag's /diagnostics.
    """
    out: dict[str, dict[str, str]] = {}
    for name, values in statuses:
        if "run_ticks" in values or "run_rtf" in values or "robot_silences" in values:
            merged = dict(out.get(name, {}))
            merged.update(values)
            out[name] = merged
    return out


def timing_lines(timing: Mapping[str, Mapping[str, str]]) -> list[str]:
    """Summary lines: per controller latency p50/p99/max and misses; sim_node's RTF."""
    lines = []
    for name in CONTROLLERS:
        v = timing.get(name)
        if not v or "run_ticks" not in v:
            continue
        line = (
            f"{name:<16} latency p50 {v['run_latency_p50_us']} / p99 {v['run_latency_p99_us']}"
            f" / max {v['run_latency_max_us']} us, deadline {v.get('deadline_us', '?')} us "
            f"missed {v['run_deadline_misses']} of {v['run_ticks']} "
            f"({v['run_deadline_misses_per_s']}/s)"
        )
        if "skipped_ticks" in v:  # real time: ticks not answered (a newer one was)
            line += f", skipped {v['skipped_ticks']} (stale inputs {v.get('stale_inputs', '0')})"
        if v.get("robot_silences", "0") != "0":
            line += (
                f", robot silent {v['robot_silences']}x "
                f"(detected after {v.get('robot_silent_detected_ms', '?')} ms)"
            )
        lines.append(line)
    sim = timing.get("sim_node")
    if sim and "run_rtf" in sim:
        lines.append(
            f"{'real time':<16} RTF {sim['run_rtf']} (windows {sim['window_rtf_min']}"
            f"..{sim['window_rtf_max']}, std {sim['window_rtf_std']}), late ticks "
            f"{sim['late_ticks']} (max {sim['max_late_ms']} ms late"
            + (f"; ticks {sim['late_tick_ranges']}" if sim.get("late_tick_ranges") else "")
            + ")"
        )
        if sim.get("command_silences", "0") != "0":
            lines.append(
                f"{'commands':<16} silent {sim['command_silences']}x, last command held "
                f"({sim.get('silent_commands', '')})"
            )
    return lines


# --------------------------------------------------------------------------
# Glue for the nodes (rclpy imported only when called)
# --------------------------------------------------------------------------
#: A robot silent this long [s] is "stopped": 5 control periods at 500 Hz, so that
#: with a check every half of it the detection comes within 15 ms (the real-time target: within 20
#: ms).
SILENCE_TIMEOUT_S = 0.010
CLOCK_MODES = ("lockstep", "realtime")


def declare_clock_mode(node) -> str:
    """Declare `clock_mode` (lockstep|realtime, default lockstep); its value (ValueError
    naming the allowed ones)."""
    node.declare_parameter("clock_mode", "lockstep")
    mode = node.get_parameter("clock_mode").value
    if mode not in CLOCK_MODES:
        raise ValueError(f"parameter 'clock_mode' = {mode!r}; allowed: {', '.join(CLOCK_MODES)}")
    return mode


def declare_realtime_parameters(node) -> tuple[str, float]:
    """Declare `clock_mode` (lockstep|realtime) and `silence_timeout` [s]; their values.

    The watchdogs run in real time only: in lockstep a missing message is the
    simulator's command timeout, and a safe command would break reproducibility.
    """
    mode = declare_clock_mode(node)
    node.declare_parameter("silence_timeout", SILENCE_TIMEOUT_S)
    timeout = float(node.get_parameter("silence_timeout").value)
    if not (math.isfinite(timeout) and timeout > 0):
        raise ValueError(f"parameter 'silence_timeout' = {timeout} s must be > 0")
    return mode, timeout


def take_waiting(subscription) -> bool:
    """Take one message waiting in subscription's queue and run its callback; True if one was.

    A node starved of CPU finds, when its timer fires, inputs that arrived but
    were not handled yet: the robot was not silent, the node was late.
    """
    if isinstance(subscription, HostedSubscription):  # a hosted peer's messages (hosted.py)
        taken = subscription.take()
        if taken is None:
            return False
        subscription.call(taken[0])
        return True
    with subscription.handle:
        taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
    if taken is None or taken[0] is None:
        return False
    from rclpy.subscription import Subscription

    msg, info = taken
    if subscription._callback_type is Subscription.CallbackType.MessageOnly:
        subscription.callback(msg)  # as rclpy's executor calls it
    else:
        subscription.callback(msg, info)
    return True


def start_watchdog(
    node, watchdog: InputWatchdog, on_silent: Callable[[float], None], subscription=None
):
    """A steady-clock timer on `node` checking `watchdog` every half timeout.

    on_silent(silence_s) is called once per detected silence. Steady, not ROS
    time: with use_sim_time a silent robot also stops /clock. subscription: the
    watched input's; before a silence is declared, what waits in its queue is
    handled first (take_waiting), so a late node does not call a robot silent.
    """
    from rclpy.clock import Clock, ClockType

    def check() -> None:
        if subscription is not None and watchdog.overdue():
            while take_waiting(subscription):
                pass
        quiet = watchdog.check()
        if quiet is not None:
            on_silent(quiet)

    return node.create_timer(
        watchdog.timeout_s / 2, check, clock=Clock(clock_type=ClockType.STEADY_TIME)
    )


def hold_stamp(last_stamp_ns: int, silence_s: float) -> int:
    """Stamp [ns] of a safe command: the robot time now, estimated from the last input."""
    return int(last_stamp_ns + round(silence_s * 1e9))


def publish_now(pub, msg) -> bool:
    """Publish a safe command without waiting; False if the writer's history is full.

    A robot that died without leaving the graph still holds its readers until
    its DDS lease expires: they never acknowledge, the reliable KEEP_ALL history
    fills, and a retrying publish (publishing.publish_reliably) would keep the
    controller from reporting for many seconds. A safe command is sent once, now.
    """
    from rclpy._rclpy_pybind11 import RCLError

    try:
        pub.publish(msg)
        return True
    except RCLError:
        return False


#: Real-time writers keep the last this many samples (0.5 s at 500 Hz) per reader.
REALTIME_DEPTH = 250


def stream_topic(topic, clock_mode: str):
    """The contract Topic to publish in clock_mode: in real time, KEEP_LAST.

    A lockstep run must lose nothing, so the contract's streams are reliable
    KEEP_ALL. In real time that is a hazard: a reader killed without leaving the
    graph (SIGKILL) holds its writers' histories until its DDS lease expires,
    and a full KEEP_ALL history blocks the writer, so a dead controller would
    stop the robot's publishing (and a dead robot the controllers'). KEEP_LAST
    (still reliable, QoS-compatible with every contract reader) overwrites the
    oldest sample instead: the writer never waits, a reader more than
    REALTIME_DEPTH samples behind loses the oldest (the recorder counts them).
    """
    import dataclasses

    if clock_mode != "realtime" or topic.qos.history != "keep_all":
        return topic
    qos = dataclasses.replace(topic.qos, history="keep_last", depth=REALTIME_DEPTH)
    return dataclasses.replace(topic, qos=qos)


class NewestTicks:
    """Which ticks a real-time controller answered and which it skipped (plain Python).

    A controller that cannot keep up must answer the newest state, not work through a
    backlog. Each input is `admit`ted by its tick's stamp [ns]: one older than (or of)
    the newest answered tick is stale (False, counted in `stale_inputs`); the others
    wait. `answer(stamp)` marks a tick answered: every waiting tick older than it will
    never be answered and counts once in `skipped` (a tick, not an input message).
    """

    def __init__(self) -> None:
        self.answered_ns: int | None = None
        self.skipped = 0
        self.stale_inputs = 0
        self._waiting: set[int] = set()

    def admit(self, stamp_ns: int) -> bool:
        """Whether an input of tick stamp_ns [ns] can still be answered (False: stale)."""
        if self.answered_ns is not None and stamp_ns <= self.answered_ns:
            self.stale_inputs += 1
            return False
        self._waiting.add(stamp_ns)
        return True

    def answer(self, stamp_ns: int) -> None:
        """Tick stamp_ns [ns] was answered: the older waiting ticks are skipped."""
        older = [s for s in self._waiting if s <= stamp_ns]
        self._waiting.difference_update(older)
        self.skipped += sum(1 for s in older if s != stamp_ns)
        self.answered_ns = stamp_ns

    def take_newest(
        self,
        pending: dict[int, dict[str, object]],
        inputs: Iterable[tuple[str, int, object, int]],
        n_inputs: int,
    ) -> tuple[int, dict[str, object]] | None:
        """Join a batch into pending's per-tick slots and answer the newest complete tick.

        inputs: (topic, stamp [ns], message, received [ns]) each; an admitted one goes
        into pending[stamp] (topic -> message, "t0": the earliest reception [ns]). A slot
        with all n_inputs topics is complete: the newest complete one is popped, answered,
        and the older slots are dropped. Returns (stamp, slot), None when none is complete.
        """
        for topic, stamp, msg, received_ns in inputs:
            if self.admit(stamp):
                slot = pending.setdefault(stamp, {"t0": int(received_ns)})
                slot["t0"] = min(slot["t0"], int(received_ns))
                slot[topic] = msg
        complete = [s for s, slot in pending.items() if len(slot) == n_inputs + 1]
        if not complete:
            return None
        stamp = max(complete)
        slot = pending.pop(stamp)
        self.answer(stamp)
        for s in [s for s in pending if s < stamp]:
            del pending[s]
        return stamp, slot

    def values(self) -> dict[str, str]:
        """Diagnostic key/values over the run: skipped_ticks, stale_inputs."""
        return {"skipped_ticks": str(self.skipped), "stale_inputs": str(self.stale_inputs)}


def drain(subscription) -> list[tuple[object, object]]:
    """Take every message waiting in subscription's queue, without running its callback.

    Returns [(message, message info)] in arrival order. A real-time controller's callback
    calls it to see the whole backlog at once and answer only the newest tick (taking
    is cheap; the control law is not). The executor later finds those queues empty,
    which rclpy's executors handle (a take that returns nothing runs no callback); a hosted
    subscription's queue (robian_msgs_py.hosted) is drained the same way, its info None.
    """
    if isinstance(subscription, HostedSubscription):
        return subscription.take_all()
    out = []
    while True:
        with subscription.handle:
            taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
        if taken is None or taken[0] is None:
            return out
        out.append(taken)
