"""sim_node: the MuJoCo robot behind the Robian contract (docs/architecture.md, 'Node graph').

Thin glue around `robian_sim.sim_core`: parameters, publishers, command
subscriptions and the clock. Two clock modes:

- lockstep (default): publish the state of tick k, wait for the commands of
  tick k (matched by header stamp), step, repeat. A command that does not come
  within `lockstep_timeout` aborts the run with a clear error: never a silent
  freeze.
- realtime: the same loop paced by wall time; the latest valid command is held.

The embedded upper body's wrench (/torso/wrench, the GSE's input) is computed
here from the upper-body gait laws of `gait_source`, because it belongs to the
tick's state: the GSE must see tick k's wrench before the RPPP command of
tick k can exist.
"""

from __future__ import annotations

import signal
import sys
import time

import numpy as np
import rclpy
import rclpy.signals
from rclpy.node import Node
from rclpy.parameter import Parameter

from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py import realtime as rt
from robian_msgs_py.launch import STOPPED_AT
from robian_msgs_py.lifecycle import make_executor
from robian_msgs_py.publishing import (
    PublishTimeout,
    create_contract_publisher,
    declare_expected_readers,
    publish_reliably,
)
from robian_sim.fall import STOP_AFTER_FALL_S
from robian_sim.gait import load_gait
from robian_sim.gait.schedule import CYCLES
from robian_sim.params import load_params
from robian_sim.sim_core import SimulationError, build_simulation
from robian_sim.sim_tick import DIAG_EVERY_TICKS, SimTick, run_ticks  # noqa: F401 - re-exported


class SimNode(Node):
    """Publishes the robot's state tick by tick and applies the joint commands."""

    def __init__(self, **kwargs):
        super().__init__("sim_node", **kwargs)
        self._min_readers = declare_expected_readers(self)
        self.declare_parameter("model", "robian16")
        self.declare_parameter("mass", 0.0)  # [kg], 0: from the parameter file
        self.declare_parameter("height", 0.0)  # [m], 0: from the parameter file
        self.declare_parameter("params_file", "")
        self.declare_parameter("physics_dt", contract.PHYSICS_DT)
        self.declare_parameter("control_rate", contract.CONTROL_RATE_HZ)
        self.declare_parameter("clock_mode", "lockstep")
        self.declare_parameter("gait_source", "normative")
        self.declare_parameter("cycles", CYCLES)  # established cycles of the schedule
        self.declare_parameter("duration", 0.0)  # [s], 0: the whole gait schedule
        self.declare_parameter("lockstep_timeout", contract.LOCKSTEP_TIMEOUT_S)
        self.declare_parameter("start_timeout", 30.0)  # [s] to discover the graph, tick 0
        self.declare_parameter("expected_subscribers", 1)  # on /joint_states before tick 0
        self.declare_parameter("stop_after_fall", STOP_AFTER_FALL_S)  # [s] of sim time, <0: never
        self.declare_parameter(
            "lockstep_commands", Parameter.Type.STRING_ARRAY
        )  # default depends on the model

        self.kind = self._param_choice("model", contract.MODELS)
        self.clock_mode = self._param_choice("clock_mode", ("lockstep", "realtime"))
        mass = self.get_parameter("mass").value or None
        height = self.get_parameter("height").value or None
        rate = float(self.get_parameter("control_rate").value)
        dt = float(self.get_parameter("physics_dt").value)
        params_file = self.get_parameter("params_file").value or None

        params = load_params(params_file)
        self.sim, self.xml = build_simulation(
            self.kind, mass=mass, height=height, params=params, dt=dt, control_rate=rate
        )
        self.gait = self._load_gait(self.get_parameter("gait_source").value)
        duration = float(self.get_parameter("duration").value)
        self.duration = duration if duration > 0 else float(self.gait.duration)
        self.n_ticks = round(self.duration * rate)
        # the per-tick reaction, shared with the composed runner (robian_control.composed)
        self.reaction = SimTick(
            self.sim,
            self.gait,
            self.duration,
            float(self.get_parameter("stop_after_fall").value),
            self.clock_mode,
        )
        self.pending = self.reaction.pending
        self.timeout = float(self.get_parameter("lockstep_timeout").value)

        default_cmds = (
            [contract.LEG_COMMAND.name, contract.RPPP_COMMAND.name]
            if self.kind == "robian16"
            else [contract.LEG_COMMAND.name, contract.UPPER_COMMAND.name]
        )
        cmds = self.get_parameter_or(
            "lockstep_commands", Parameter("x", Parameter.Type.STRING_ARRAY, default_cmds)
        ).value
        self.command_topics = list(cmds) if cmds else default_cmds

        qos = {t.name: t.qos.to_rclpy() for t in contract.TOPICS}
        self.pub = {
            t.name: create_contract_publisher(
                self, rt.stream_topic(t, self.clock_mode), self._min_readers.get(t.name, 0)
            )
            for t in (
                contract.CLOCK,
                contract.JOINT_STATES,
                contract.IMU,
                contract.FOOT_CONTACT_LEFT,
                contract.FOOT_CONTACT_RIGHT,
                contract.ODOM,
                contract.ROBOT_DESCRIPTION,
                contract.TORSO_WRENCH,
                contract.TORSO_WRENCH_IN_WALK,
                contract.RUN_STATE,
                contract.DIAGNOSTICS,
            )
        }
        commands = [contract.LEG_COMMAND, contract.UPPER_COMMAND, contract.RPPP_COMMAND]
        if self.sim.motor_joints:  # a powered prosthesis: its motor's torque command
            commands.append(contract.PROSTHESIS_COMMAND)
        for t in commands:
            self.create_subscription(
                t.msg_class, t.name, lambda msg, n=t.name: self._on_command(n, msg), qos[t.name]
            )
        self.create_subscription(
            contract.ESTOP.msg_class, contract.ESTOP.name, self._on_estop, qos[contract.ESTOP.name]
        )
        self.wall_start = 0.0
        self.late_ticks = 0  # realtime: ticks that started after their deadline
        self.throttled = 0  # publishes retried while a reader's history was full
        # real time (docs/architecture.md, 'Real time'): RTF and late ticks; a command that stops
        # is held, at rest
        self.declare_parameter("silence_timeout", rt.SILENCE_TIMEOUT_S)
        silence = float(self.get_parameter("silence_timeout").value)
        self.rt = rt.RealTimeMonitor(1.0 / rate)
        self.cmd_watch = {t: rt.InputWatchdog(silence) for t in self.command_topics}
        self.get_logger().info(
            f"{self.kind}: {self.sim.model.nu} actuators, dt {dt} s, {rate} Hz control "
            f"({self.sim.substeps} sub-steps), {self.clock_mode}, {self.duration:.3f} s"
        )

    # ------------------------------------------------------------ parameters
    def _param_choice(self, name: str, allowed: tuple[str, ...]) -> str:
        value = self.get_parameter(name).value
        if value not in allowed:
            raise ValueError(f"parameter {name!r} = {value!r}; allowed: {', '.join(allowed)}")
        return value

    def _load_gait(self, source: str):
        return load_gait(source, cycles=int(self.get_parameter("cycles").value))

    # -------------------------------------------------------------- commands
    def _on_command(self, topic: str, msg) -> None:
        if self.reaction.accept_command(topic, msg) is not None:
            return  # rejected (counted by the reaction)
        if topic in self.cmd_watch and self.cmd_watch[topic].feed():
            self.get_logger().info(f"{topic} again: commands applied")
            self._publish_diagnostics(message=f"{topic} again")

    def _on_estop(self, msg) -> None:
        self.sim.set_estop(bool(msg.data))
        self.get_logger().warn(f"emergency stop {'engaged' if msg.data else 'released'}")

    # ------------------------------------------------------------ publishing
    def _publish(self, pub, msg) -> None:
        self.throttled += publish_reliably(pub, msg)

    def _publish_messages(self, messages: list[tuple[str, object]]) -> None:
        for topic, msg in messages:
            self._publish(self.pub[topic], msg)

    def _publish_diagnostics(self, level: int = 0, message: str = "") -> None:
        values = self.reaction.diagnostic_values(
            time.perf_counter() - self.wall_start,
            late_ticks=self.late_ticks,
            throttled_publishes=self.throttled,
        )
        # real time: latency window and command silences, a transport concern
        if self.clock_mode == "realtime" and self.rt.start is not None:
            values.update(self.rt.close_window(self.sim.tick))
            silent = [t for t, w in self.cmd_watch.items() if w.silent]
            values["silent_commands"] = ",".join(silent)
            values["command_silences"] = sum(w.silences for w in self.cmd_watch.values())
        self._publish(
            self.pub[contract.DIAGNOSTICS.name],
            cv.diagnostic_msg(self.sim.time_ns, "sim_node", values, level, message, self.kind),
        )

    def set_run_state(self, state: str) -> None:
        """Publish running | done | aborted on /robian/run_state."""
        self._publish(self.pub[contract.RUN_STATE.name], cv.string_msg(state))

    # ------------------------------------------------------------------ run
    def _unmatched_readers(self) -> list[str]:
        """Topics this node publishes whose discovered readers are not all matched yet.

        A reliable volatile writer delivers only to readers it has matched; a
        tick published before that is lost for them, and in lockstep a lost
        tick is a dead graph. So every reader the graph shows must be matched.
        /robot_description is latched and reaches a late reader too, but the
        recorder logs it at the /clock it has then: matched before tick 0, it is
        logged at 0 (a recorder matched late under load logged it at 0.098 s,
        and the DDS walk's bag differed from the composed run's).
        """
        out = []
        for name, pub in self.pub.items():
            if pub.get_subscription_count() < self.count_subscribers(name):
                out.append(name)
        return out

    def wait_for_graph(self, executor) -> None:
        """Block until the graph can run tick 0 without losing it.

        Lockstep: a publisher on every command topic, every discovered reader of
        every state topic matched, at least `expected_subscribers` on
        /joint_states, and all of it still true after a short settle (nodes
        create their subscriptions before their command publishers).
        """
        timeout = float(self.get_parameter("start_timeout").value)
        deadline = time.monotonic() + timeout
        want_subs = int(self.get_parameter("expected_subscribers").value)
        js = self.pub[contract.JOINT_STATES.name]
        settle_until = None
        while True:
            lockstep = self.clock_mode == "lockstep"
            missing = [t for t in self.command_topics if self.count_publishers(t) == 0]
            unmatched = self._unmatched_readers()
            ready = js.get_subscription_count() >= want_subs and (
                not lockstep or not (missing or unmatched)
            )
            now = time.monotonic()
            if ready:
                if settle_until is None:
                    settle_until = now + 0.2
                elif now >= settle_until:
                    return
            else:
                settle_until = None
            if now > deadline:
                raise TimeoutError(
                    f"graph not ready after {timeout} s: no publisher on {missing or '-'}; "
                    f"readers not matched on {unmatched or '-'}; /joint_states has "
                    f"{js.get_subscription_count()} of {want_subs} expected subscribers"
                )
            executor.spin_once(timeout_sec=0.01)

    def run(self, executor) -> int:
        """Run the schedule; returns the process exit status (0 done, 1 aborted)."""
        self.sim.reset_standing()
        self._publish(self.pub[contract.ROBOT_DESCRIPTION.name], cv.string_msg(self.xml))
        period = 1.0 / self.sim.control_rate
        try:
            self.wait_for_graph(executor)
            self.set_run_state("running")
            self.wall_start = time.perf_counter()
            self.rt.begin(self.sim.tick)
            lockstep = self.clock_mode == "lockstep"
            # the loop's order of operations is the composed runner's (sim_tick.run_ticks);
            # here the commands come over DDS: lockstep waits for them, real time takes
            # what came while it paces
            run_ticks(
                self.reaction,
                publish=self._publish_messages,
                diagnostics=self._publish_diagnostics,
                collect=(lambda: self._await_commands(executor)) if lockstep else lambda: None,
                pace=lambda: self._pace(executor, period),
                on_stop=lambda: self.get_logger().warn(
                    f"fell at {self.reaction.fell_at:.3f} s; run stopped"
                ),
                on_fall=lambda: self.get_logger().warn(
                    f"the robot fell at t = {self.reaction.fell_at:.3f} s"
                ),
            )
        except (SimulationError, TimeoutError, PublishTimeout) as exc:
            self.get_logger().error(str(exc))
            self._publish_diagnostics(level=2, message=str(exc))
            self.set_run_state("aborted")
            return 1
        self._publish_diagnostics(message="done")
        self.set_run_state("done")
        wall = time.perf_counter() - self.wall_start
        self.get_logger().info(
            f"done: {self.sim.tick} ticks, {self.sim.time_ns * 1e-9:.3f} s simulated in "
            f"{wall:.2f} s (real-time factor {self.sim.time_ns * 1e-9 / wall:.2f})"
            + ("" if self.reaction.fell_at is None else f", fell at {self.reaction.fell_at:.3f} s")
        )
        return 0

    def _pace(self, executor, period: float) -> None:
        """Hold the tick to its wall-clock deadline (tick + 1) * period [s] from the start
        (both clock modes), taking the commands that come meanwhile."""
        target = self.wall_start + (self.sim.tick + 1) * period
        executor.spin_once(timeout_sec=0.0)  # take commands even when late
        remaining = self.rt.tick_done(self.sim.tick)
        self.late_ticks = self.rt.late_ticks
        if self.clock_mode == "realtime":  # lockstep: the command timeout
            self._check_commands(executor)
        while remaining > 0:
            executor.spin_once(timeout_sec=remaining)
            remaining = target - time.perf_counter()

    def _check_commands(self, executor) -> None:
        """Real time: a command topic gone silent is reported and held at rest."""
        for _ in range(16):  # a late tick first takes what is queued: late is not silent
            if not any(w.overdue() for w in self.cmd_watch.values()):
                break
            executor.spin_once(timeout_sec=0.0)
        for topic, watch in self.cmd_watch.items():
            quiet = watch.check()
            if quiet is not None and topic in self.pending:
                stamp, names, q, qd, _ = self.pending[topic]  # held at rest: no q''
                if topic == contract.PROSTHESIS_COMMAND.name:  # a torque: not held, zeroed
                    self.pending[topic] = (stamp, names, np.zeros_like(q), qd, None)
                    msg = f"no {topic} for {1e3 * quiet:.1f} ms: motor torque zero"
                else:
                    self.pending[topic] = (stamp, names, q, np.zeros_like(qd), None)
                    msg = f"no {topic} for {1e3 * quiet:.1f} ms: holding its last position"
                self.get_logger().warn(msg)
                self._publish_diagnostics(level=1, message=msg)

    def _await_commands(self, executor) -> None:
        # tick 0's answers carry each controller's first-call work (a loaded machine took
        # over 5 s for the human graph's chain): the start-up budget, then the steady one
        timeout = self.timeout
        if self.sim.tick == 0:
            timeout = max(timeout, float(self.get_parameter("start_timeout").value))
        deadline = time.monotonic() + timeout
        while any(t not in self.pending for t in self.command_topics):
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                missing = [t for t in self.command_topics if t not in self.pending]
                raise TimeoutError(
                    f"lockstep: no command on {', '.join(missing)} for tick {self.sim.tick} "
                    f"(t = {self.sim.time_ns * 1e-9:.4f} s) within {timeout:g} s; "
                    "is the controller running?"
                )
            executor.spin_once(timeout_sec=min(remaining, 0.1))

    def flush(self, timeout_s: float = 5.0, run_state_timeout_s: float | None = None) -> None:
        """Wait until subscribers have acknowledged what was published (reliable QoS).

        timeout_s [s] is for all publishers together: a reader that was killed never
        acknowledges, and every publisher it was matched with would wait in full.
        /robian/run_state is waited for first, with a budget of its own
        (run_state_timeout_s [s], default timeout_s): it is what the other nodes leave on,
        and with a killed reader still matched (until its lease ends) an earlier topic
        would spend the shared budget, and "aborted" could go down with this process
        before a controller restarted by hand had it (seen under load).
        """
        run_state = self.pub[contract.RUN_STATE.name]
        wait_s = timeout_s if run_state_timeout_s is None else run_state_timeout_s
        try:
            run_state.wait_for_all_acked(rclpy.duration.Duration(seconds=wait_s))
        except Exception:  # noqa: BLE001 - best effort at shutdown
            pass
        deadline = time.monotonic() + timeout_s
        for pub in self.pub.values():
            if pub is run_state:
                continue
            left = max(0.05, deadline - time.monotonic())
            try:
                pub.wait_for_all_acked(rclpy.duration.Duration(seconds=left))
            except Exception:  # noqa: BLE001 - best effort at shutdown
                pass


def _raise_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def main(args: list[str] | None = None) -> int:
    """Start sim_node, run the schedule, exit 0 when done and 1 when aborted."""
    # rclpy's own SIGINT handler would shut the context down before we could
    # publish "aborted" (the recorder closes the bag on it); SIGTERM does the same.
    rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    status = 1
    node = None
    try:
        node = SimNode()
        executor = make_executor()  # $ROBIAN_EXECUTOR (robian_msgs_py.lifecycle)
        executor.add_node(node)
        status = node.run(executor)
        node.flush()
    except KeyboardInterrupt:
        if node is not None:
            # first, before the flush's waits: robian walk names a dead controller's time
            # from this line
            node.get_logger().warn(STOPPED_AT.format(t=node.sim.time_ns * 1e-9))
            node.set_run_state("aborted")
            # a killed reader never acknowledges, so this waits in full then; "aborted" lost
            # under load is sent again at the writer's next heartbeat (Fast DDS: every 3 s),
            # which a 2 s wait missed for a controller restarted by hand (a CI run)
            node.flush(2.0, run_state_timeout_s=5.0)
        status = 130
    except (ValueError, KeyError) as exc:
        print(f"sim_node: error: {exc}", file=sys.stderr)
        status = 2
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return status


if __name__ == "__main__":
    sys.exit(main())
