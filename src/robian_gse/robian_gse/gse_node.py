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
from rclpy.node import Node

from robian_gse.gse_tick import NODE_NAME, GseTick, build_gse, default_parameters
from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py import realtime as rt
from robian_msgs_py.lifecycle import HostedNode, host_until_finished, make_executor
from robian_msgs_py.publishing import (
    AdvertiseWhenMatched,
    create_contract_publisher,
    declare_expected_readers,
    publish_reliably,
)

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
        for name, value in default_parameters().items():
            self.declare_parameter(name, value)
        p = {n: self.get_parameter(n).value for n in PARAMETERS}
        # the per-tick reaction, shared with the composed runner (robian_control.composed)
        self.reaction = GseTick(build_gse(p), int(p["diagnostics_every"]))
        self.gse = self.reaction.gse
        self.params = self.gse.params
        config = self.gse.config
        rate = 1.0 / config.dt
        self.input_timeout = float(p["input_timeout"])
        self.exit_on_done = bool(p["exit_on_done"])

        self.finished = False
        self._last_wall: float | None = None
        self._timed_out = False
        # real time (docs/architecture.md, 'Real time'): latency per tick, hold the RPPP when the
        # input goes silent
        self.clock_mode, silence = rt.declare_realtime_parameters(self)
        self.monitor = rt.LatencyMonitor(config.dt, window=self.reaction.diag_every)
        self.watchdog = rt.InputWatchdog(silence)
        self.reaction.extra_values = self._realtime_values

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
        # Subscriptions first, the command publisher last (publishing.AdvertiseWhenMatched):
        # zmp_controller advertises the commands sim_node starts tick 0 on only after this one.
        self._least = declare_expected_readers(self)
        self.pub_cmd = None
        self.pub_diag = create_contract_publisher(
            self, rt.stream_topic(contract.DIAGNOSTICS, self.clock_mode)
        )
        self._gate = AdvertiseWhenMatched(
            self, [self._wrench_sub], self._create_command_publisher, on_ready=self._start_watchdog
        )
        # Wall-clock watchdog (real time): a lockstep simulator that stalls shows up too.
        self.create_timer(0.25, self._watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f"GSE ready: RPPP mass {self.params.total_mass:.4f} kg "
            f"(m1+m2 = {self.params.m12:.4f} kg), {rate:g} Hz ticks, "
            f"centring {config.centring_omega:g} rad/s, input {config.interpolation}"
        )

    def _create_command_publisher(self):
        self.pub_cmd = create_contract_publisher(
            self,
            rt.stream_topic(contract.GSE_COMMAND, self.clock_mode),
            self._least.get(contract.GSE_COMMAND.name, 0),
        )
        return self.pub_cmd

    def _start_watchdog(self) -> None:
        if self.clock_mode == "realtime":
            rt.start_watchdog(self, self.watchdog, self._on_input_silent, self._wrench_sub)

    # ------------------------------------------------------------------
    def _on_wrench(self, msg) -> None:
        t_in = time.time_ns()
        if not self._gate.ready():
            return
        if self.watchdog.feed():
            self.publish_diagnostics(message="/torso/wrench again: GSE resumed")
        self._last_wall = time.monotonic()
        self._timed_out = False
        if self.clock_mode == "realtime":  # answer the newest waiting sample, skip the backlog
            outputs = self.reaction.on_batch([msg] + [m for m, _ in rt.drain(self._wrench_sub)])
        else:
            outputs = self.reaction.on_wrench(msg)
        for topic, out in outputs:
            publish_reliably(
                self.pub_cmd if topic == contract.GSE_COMMAND.name else self.pub_diag, out
            )
            if topic == contract.GSE_COMMAND.name:
                # the latency up to the command's publication (a diagnostics message the
                # same tick was built before: this tick counts in the next window)
                self.monitor.record(rt.latency_since(None, t_in))

    def _on_run_state(self, msg) -> None:
        if msg.data in contract.RUN_STATE_FINAL and self.exit_on_done:
            self.publish_diagnostics(message=f"run {msg.data}")
            self.finished = True

    def _watchdog(self) -> None:
        if self._last_wall is None or self._timed_out:
            return
        if time.monotonic() - self._last_wall > self.input_timeout:
            self._timed_out = True
            self.reaction.input_timeouts += 1
            self.publish_diagnostics(
                level=1, message=f"no /torso/wrench for {self.input_timeout:g} s"
            )

    def _on_input_silent(self, silence_s: float) -> None:
        """Safe command: the RPPP laws hold their last position, at rest."""
        last_q = self.reaction.last_q
        if last_q is not None:
            zero = np.zeros(len(contract.RPPP_JOINTS))
            stamp = rt.hold_stamp(self.reaction.last_stamp, silence_s)
            msg = cv.joint_trajectory_msg(stamp, contract.RPPP_JOINTS, last_q, zero, zero)
            rt.publish_now(self.pub_cmd, msg)
        self.publish_diagnostics(
            level=1, message=f"robot silent for {1e3 * silence_s:.1f} ms: RPPP laws held"
        )

    def publish_diagnostics(self, level: int = 0, message: str = "") -> None:
        """Publish the counters on /diagnostics (level 0 OK, 1 WARN)."""
        publish_reliably(self.pub_diag, self.reaction.diagnostics_msg(level, message))

    def _realtime_values(self) -> dict[str, object]:
        """Real-time /diagnostics values: latency window, input silence, clock mode."""
        values: dict[str, object] = dict(self.monitor.close_window())
        values.update(self.watchdog.values())
        values["clock_mode"] = self.clock_mode
        if self.clock_mode == "realtime":
            values.update(self.reaction.ticks.values())
        return values


#: gse_node as a process hosts it (its own main, robian_control.controllers)
HOSTED = HostedNode(
    GseNode,
    lambda node: [p for p in (node.pub_cmd, node.pub_diag) if p is not None],
    flush_timeout_s=2.0,
    delivers=(contract.GSE_COMMAND.name,),  # to zmp_controller, in-process when both are hosted
)


def main(args: list[str] | None = None) -> int:
    """Start gse_node; spin until the run is done (or Ctrl-C). Its own process always takes
    rclpy's EventsExecutor (SingleThreadedExecutor where rclpy has none)."""
    return host_until_finished([HOSTED], NODE_NAME, args, lambda: make_executor("events"))


if __name__ == "__main__":
    sys.exit(main())
