"""gse_node: the GSE online (paper III.B-C), /torso/wrench in, /gse/joint_command out.

A pure reaction to each message: every /torso/wrench sample is integrated as one tick
(robian_gse.gse.Gse) and answered at once with one /gse/joint_command carrying q, q', q''
of the RPPP joints and the input's stamp. So the node works unchanged in lockstep (the
simulator waits for the command of tick k) and in real time (wall-clocked input); it
never reads a clock to integrate, only the stamps.

Health on /diagnostics (every ``diagnostics_every`` ticks, at once on a rejected input
or when the run ends): ticks, rejected inputs (non-finite, beyond the bounds, stamps not
increasing), missing ticks (gaps in the stamps), stroke clamps, the weight mismatch the
tare absorbed, processing latency. If no input arrives for ``input_timeout`` s of wall
time after the first, an input timeout is counted and reported (WARN).

Parameters (all with defaults): params_file ("" = robian_sim's shipped file),
body_mass [kg] (0 = the file's body.mass; set it like the simulator's), control_rate
[Hz], centring_omega [rad/s], centring_zeta, centre_yaw, force_bound [N], moment_bound
[N m], interpolation, tare_weight, q0 [rad, m, m, m], static_start (place q2, q4 by the
first sample's static moments instead of q0's), diagnostics_every, input_timeout [s],
exit_on_done (leave when /robian/run_state says done or aborted).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from robian_gse.gse import Gse, GseConfig
from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py import realtime as rt
from robian_msgs_py.lifecycle import run_until_finished
from robian_msgs_py.publishing import (
    create_contract_publisher,
    declare_expected_readers,
    publish_reliably,
)
from robian_sim.params import load_params, rppp_params

NODE_NAME = "gse_node"
PARAMETERS = (
    "params_file",
    "body_mass",
    "control_rate",
    "centring_omega",
    "centring_zeta",
    "centre_yaw",
    "force_bound",
    "moment_bound",
    "interpolation",
    "tare_weight",
    "q0",
    "static_start",
    "diagnostics_every",
    "input_timeout",
    "exit_on_done",
)


class GseNode(Node):
    """Answers each /torso/wrench sample with the RPPP joint laws of that tick."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        d = GseConfig()
        self.declare_parameter("params_file", "")
        self.declare_parameter("body_mass", 0.0)
        self.declare_parameter("control_rate", contract.CONTROL_RATE_HZ)
        self.declare_parameter("centring_omega", d.centring_omega)
        self.declare_parameter("centring_zeta", d.centring_zeta)
        self.declare_parameter("centre_yaw", d.centre_yaw)
        self.declare_parameter("force_bound", d.force_bound)
        self.declare_parameter("moment_bound", d.moment_bound)
        self.declare_parameter("interpolation", d.interpolation)
        self.declare_parameter("tare_weight", d.tare_weight)
        self.declare_parameter("q0", [0.0, 0.0, 0.0, 0.0])
        self.declare_parameter("static_start", True)
        self.declare_parameter("diagnostics_every", 250)
        self.declare_parameter("input_timeout", 2.0)
        self.declare_parameter("exit_on_done", True)
        p = {n: self.get_parameter(n).value for n in PARAMETERS}

        rate = float(p["control_rate"])
        if not 0.1 <= rate <= 1e5:
            raise ValueError(f"control_rate = {rate} Hz is outside [0.1, 1e5]")
        config = GseConfig(
            dt=1.0 / rate,
            centring_omega=float(p["centring_omega"]),
            centring_zeta=float(p["centring_zeta"]),
            centre_yaw=bool(p["centre_yaw"]),
            force_bound=float(p["force_bound"]),
            moment_bound=float(p["moment_bound"]),
            interpolation=str(p["interpolation"]),
            tare_weight=bool(p["tare_weight"]),
        )
        data = load_params(p["params_file"] or None)
        # The same RPPP as the simulated one: robian_sim builds it from this file and the
        # body mass of the run (the upper part's mass scales with it).
        mass = float(p["body_mass"])
        self.params = rppp_params(data, body_mass=mass if mass > 0.0 else None)
        q0 = np.asarray(p["q0"], dtype=float)
        if q0.shape != (4,):
            raise ValueError(f"q0 must have 4 values (RPPP_JOINTS), got {p['q0']!r}")
        self.gse = Gse(self.params, config, q0, static_start=bool(p["static_start"]))
        self.diag_every = int(p["diagnostics_every"])
        if self.diag_every < 1:
            raise ValueError(f"diagnostics_every = {self.diag_every} must be >= 1")
        self.input_timeout = float(p["input_timeout"])
        self.exit_on_done = bool(p["exit_on_done"])

        self.finished = False
        self.input_timeouts = 0
        self._last_wall: float | None = None
        self._timed_out = False
        self._latency: list[float] = []
        self._latency_max = 0.0
        self._last_stamp = 0
        self._rejections_reported = 0
        # real time (issue 10): latency per tick, hold the RPPP when the input goes silent
        self.clock_mode, silence = rt.declare_realtime_parameters(self)
        self.monitor = rt.LatencyMonitor(config.dt, window=self.diag_every)
        self.watchdog = rt.InputWatchdog(silence)
        self._last_q = None

        self._wrench_sub = self.create_subscription(
            contract.TORSO_WRENCH.msg_class,
            contract.TORSO_WRENCH.name,
            self._on_wrench,
            contract.TORSO_WRENCH.qos.to_rclpy(),
        )
        self.create_subscription(
            contract.RUN_STATE.msg_class,
            contract.RUN_STATE.name,
            self._on_run_state,
            contract.RUN_STATE.qos.to_rclpy(),
        )
        # Subscriptions first, command publishers last: sim_node starts tick 0 once
        # it sees the command publishers, so their inputs must exist by then.
        least = declare_expected_readers(self)
        self.pub_cmd = create_contract_publisher(
            self,
            rt.stream_topic(contract.GSE_COMMAND, self.clock_mode),
            least.get(contract.GSE_COMMAND.name, 0),
        )
        self.pub_diag = create_contract_publisher(self, contract.DIAGNOSTICS)
        # Wall-clock watchdog (real time): a lockstep simulator that stalls shows up too.
        self.create_timer(0.25, self._watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        if self.clock_mode == "realtime":
            rt.start_watchdog(self, self.watchdog, self._on_input_silent, self._wrench_sub)
        self.get_logger().info(
            f"GSE ready: RPPP mass {self.params.total_mass:.4f} kg "
            f"(m1+m2 = {self.params.m12:.4f} kg), {rate:g} Hz ticks, "
            f"centring {config.centring_omega:g} rad/s, input {config.interpolation}"
        )

    # ------------------------------------------------------------------
    def _rejected_total(self) -> int:
        c = self.gse.counters
        return c.rejected_nonfinite + c.rejected_bound + c.rejected_stamp

    def _on_wrench(self, msg) -> None:
        t0 = time.perf_counter()
        t_in = time.time_ns()
        if self.watchdog.feed():
            self.publish_diagnostics(message="/torso/wrench again: GSE resumed")
        self._last_wall = time.monotonic()
        self._timed_out = False
        stamp = cv.time_to_ns(msg.header.stamp)
        out = self.gse.step(stamp, cv.wrench_array(msg))
        if out is not None:
            publish_reliably(
                self.pub_cmd,
                cv.joint_trajectory_msg(stamp, contract.RPPP_JOINTS, out.q, out.qd, out.qdd),
            )
            self._last_stamp = stamp
            self._last_q = out.q
            self.monitor.record(rt.latency_since(None, t_in))
        lat = time.perf_counter() - t0
        self._latency.append(lat)
        self._latency_max = max(self._latency_max, lat)
        if self._rejected_total() != self._rejections_reported:
            self._rejections_reported = self._rejected_total()
            self.publish_diagnostics(level=1, message="rejected input(s), last valid one held")
        elif self.gse.counters.ticks % self.diag_every == 0:
            self.publish_diagnostics()

    def _on_run_state(self, msg) -> None:
        if msg.data in contract.RUN_STATE_FINAL and self.exit_on_done:
            self.publish_diagnostics(message=f"run {msg.data}")
            self.finished = True

    def _watchdog(self) -> None:
        if self._last_wall is None or self._timed_out:
            return
        if time.monotonic() - self._last_wall > self.input_timeout:
            self._timed_out = True
            self.input_timeouts += 1
            self.publish_diagnostics(
                level=1, message=f"no /torso/wrench for {self.input_timeout:g} s"
            )

    def _on_input_silent(self, silence_s: float) -> None:
        """Safe command: the RPPP laws hold their last position, at rest."""
        if self._last_q is not None:
            zero = np.zeros(len(contract.RPPP_JOINTS))
            stamp = rt.hold_stamp(self._last_stamp, silence_s)
            msg = cv.joint_trajectory_msg(stamp, contract.RPPP_JOINTS, self._last_q, zero, zero)
            rt.publish_now(self.pub_cmd, msg)
        self.publish_diagnostics(
            level=1, message=f"robot silent for {1e3 * silence_s:.1f} ms: RPPP laws held"
        )

    def publish_diagnostics(self, level: int = 0, message: str = "") -> None:
        """Publish the counters on /diagnostics (level 0 OK, 1 WARN)."""
        c = self.gse.counters
        values: dict[str, object] = dict(c.as_dict())
        values["rejected_inputs"] = self._rejected_total()
        values["input_timeouts"] = self.input_timeouts
        values["weight_mismatch_N"] = f"{self.gse.weight_mismatch_N:.6g}"
        lat = np.array(self._latency) * 1e6 if self._latency else np.zeros(1)
        values["latency_p50_us"] = f"{np.percentile(lat, 50):.0f}"
        values["latency_max_us"] = f"{self._latency_max * 1e6:.0f}"
        self._latency.clear()
        values.update(self.monitor.close_window())
        values.update(self.watchdog.values())
        values["clock_mode"] = self.clock_mode
        if level == 0 and (c.clamps or self._rejected_total() or self.input_timeouts):
            level = 1
        publish_reliably(
            self.pub_diag,
            cv.diagnostic_msg(
                self._last_stamp, NODE_NAME, values, level=level, message=message or "ok"
            ),
        )


def _executor():
    try:
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    except ImportError:  # older rclpy: the standard executor works, only slower
        return SingleThreadedExecutor()


def main(args: list[str] | None = None) -> int:
    """Start gse_node; spin until the run is done (or Ctrl-C)."""
    return run_until_finished(
        GseNode,
        NODE_NAME,
        lambda node: (node.pub_cmd, node.pub_diag),
        args,
        make_executor=_executor,
        flush_timeout_s=2.0,
    )


if __name__ == "__main__":
    sys.exit(main())
