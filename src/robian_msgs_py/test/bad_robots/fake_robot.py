"""A kinematic robot node for the conformance tests, conforming or with one fault.

`python fake_robot.py [--fault F[,F...]] [--mode lockstep|realtime] [--rate HZ] [--model M]`

Without a fault it is a minimal robot behind the contract: it publishes
/joint_states, /imu, /foot_contact/* and /clock at the control rate (stamps =
tick / rate), follows the joint commands with a first-order lag (tau 30 ms),
and under /robian/estop true damps its joints (speeds decay with tau 20 ms)
and ignores commands until released. In lockstep it waits, at each tick, for
the commands of that tick on the model's command topics.

Faults (each one deliberate contract violation):
  wrong_type      /joint_states is a std_msgs/Float64MultiArray
  wrong_order     the first two joints of /joint_states swapped (names and values)
  nan             the left knee position is NaN from tick 50 on
  rate_too_low    100 Hz instead of the contract's 500 Hz (real time)
  ignores_estop   the emergency stop is subscribed to and ignored
  non_monotonic   every 40th stamp goes one period back in time
  wrong_frame     /imu carries frame_id "imu" instead of contract.FRAME_IMU
  best_effort     /joint_states is published best effort (the contract: reliable)
  ignores_commands the joint commands are received (lockstep goes on) and not executed
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
import rclpy
from rclpy.qos import ReliabilityPolicy

from robian_msgs_py import contract as c
from robian_msgs_py import convert as cv

FAULTS = (
    "none",
    "wrong_type",
    "wrong_order",
    "nan",
    "rate_too_low",
    "ignores_estop",
    "non_monotonic",
    "wrong_frame",
    "best_effort",
    "ignores_commands",
)
TAU_FOLLOW = 0.03  # [s] first-order lag of the joints behind their command
TAU_DAMP = 0.02  # [s] decay of the joint speeds under the emergency stop
MASS = 25.0  # [kg] the weight shared by the two feet
G = 9.81  # [m/s^2]


class FakeRobot:
    """The robot's state and its node."""

    def __init__(self, faults: set[str], mode: str, rate: float, model: str):
        self.faults, self.mode, self.rate, self.model = faults, mode, rate, model
        self.names = list(c.joint_state_names(model))
        self.q = np.zeros(len(self.names))
        self.qd = np.zeros(len(self.names))
        self.target = self.q.copy()
        self.index = {n: i for i, n in enumerate(self.names)}
        self.estop = False
        self.tick = 0
        self.published = -1
        self.node = rclpy.create_node("fake_robot")
        qos = {t.name: t.qos.to_rclpy() for t in c.TOPICS}
        js_qos = qos[c.JOINT_STATES.name]
        if "best_effort" in faults:
            js_qos.reliability = ReliabilityPolicy.BEST_EFFORT
        if "wrong_type" in faults:
            from std_msgs.msg import Float64MultiArray

            self.js_pub = self.node.create_publisher(
                Float64MultiArray, c.JOINT_STATES.name, js_qos
            )
        else:
            self.js_pub = self.node.create_publisher(
                c.JOINT_STATES.msg_class, c.JOINT_STATES.name, js_qos
            )
        self.pubs = {
            t.name: self.node.create_publisher(t.msg_class, t.name, qos[t.name])
            for t in (c.CLOCK, c.IMU, c.FOOT_CONTACT_LEFT, c.FOOT_CONTACT_RIGHT)
        }
        self.cmd_topics = [c.LEG_COMMAND.name] + [
            c.RPPP_COMMAND.name if model == "robian16" else c.UPPER_COMMAND.name
        ]
        self.got: dict[str, int] = {}
        for name in self.cmd_topics:
            t = c.topic(name)
            self.node.create_subscription(
                t.msg_class, name, lambda m, n=name: self.on_command(n, m), qos[name]
            )
        self.node.create_subscription(
            c.ESTOP.msg_class, c.ESTOP.name, self.on_estop, qos[c.ESTOP.name]
        )

    @property
    def stamp(self) -> int:
        return round(self.tick * 1e9 / self.rate)

    def on_command(self, topic: str, msg) -> None:
        stamp, names, q, _, _ = cv.joint_trajectory_arrays(msg)
        self.got[topic] = stamp
        if self.estop or "ignores_commands" in self.faults:
            return
        for n, v in zip(names, q, strict=True):
            if n in self.index:
                self.target[self.index[n]] = v

    def on_estop(self, msg) -> None:
        if "ignores_estop" not in self.faults:
            self.estop = bool(msg.data)

    def publish(self) -> None:
        stamp = self.stamp
        if "non_monotonic" in self.faults and self.tick % 40 == 39:
            stamp -= round(1e9 / self.rate)
        names, q, qd = list(self.names), self.q.copy(), self.qd.copy()
        eff = np.clip(100.0 * (self.target - self.q), -20.0, 20.0)
        if "wrong_order" in self.faults:
            for arr in (names, q, qd, eff):
                arr[0], arr[1] = arr[1], arr[0]
        if "nan" in self.faults and self.tick >= 50:
            q[self.index[c.leg_joints("left")[3]]] = math.nan
        if "wrong_type" in self.faults:
            from std_msgs.msg import Float64MultiArray

            self.js_pub.publish(Float64MultiArray(data=q.tolist()))
        else:
            self.js_pub.publish(cv.joint_state_msg(stamp, names, q, qd, eff))
        self.published = stamp  # lockstep: the tick the commands must carry
        frame = "imu" if "wrong_frame" in self.faults else c.FRAME_IMU
        self.pubs[c.IMU.name].publish(
            cv.imu_msg(stamp, frame, np.array([1.0, 0, 0, 0]), np.zeros(3), np.array([0, 0, G]))
        )
        for t, f in (
            (c.FOOT_CONTACT_LEFT, c.FRAME_LEFT_FOOT),
            (c.FOOT_CONTACT_RIGHT, c.FRAME_RIGHT_FOOT),
        ):
            w = np.array([0, 0, MASS * G / 2, 0, 0, 0], dtype=float)
            self.pubs[t.name].publish(cv.wrench_msg(stamp, f, w))
        self.pubs[c.CLOCK.name].publish(cv.clock_msg(stamp))

    def step(self) -> None:
        dt = 1.0 / self.rate
        if self.estop:
            self.qd *= math.exp(-dt / TAU_DAMP)
            self.q = self.q + self.qd * dt
        else:  # the exact first-order step toward the target
            q = self.target + (self.q - self.target) * math.exp(-dt / TAU_FOLLOW)
            self.qd = (q - self.q) / dt
            self.q = q
        self.tick += 1

    def run(self) -> None:
        while self.js_pub.get_subscription_count() < 1 and "wrong_type" not in self.faults:
            rclpy.spin_once(self.node, timeout_sec=0.01)
        start = time.perf_counter()
        while True:
            self.publish()
            if self.mode == "lockstep":
                deadline = time.monotonic() + 10.0
                while any(self.got.get(t) != self.published for t in self.cmd_topics):
                    if time.monotonic() > deadline:
                        print(f"fake_robot: no commands for tick {self.tick}", file=sys.stderr)
                        return
                    rclpy.spin_once(self.node, timeout_sec=0.01)
            else:
                target = start + (self.tick + 1) / self.rate
                for _ in range(8):  # drain the commands even when late
                    rclpy.spin_once(self.node, timeout_sec=0.0)
                while (remaining := target - time.perf_counter()) > 0:
                    rclpy.spin_once(self.node, timeout_sec=remaining)
            self.step()


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--fault", default="none", help=f"comma-separated: {', '.join(FAULTS)}")
    ap.add_argument("--mode", default="lockstep", choices=("lockstep", "realtime"))
    ap.add_argument("--rate", type=float, default=c.CONTROL_RATE_HZ)
    ap.add_argument("--model", default="robian16", choices=c.MODELS)
    a = ap.parse_args()
    faults = set(a.fault.split(","))
    if faults - set(FAULTS):
        ap.error(f"unknown fault(s) {sorted(faults - set(FAULTS))}; known: {', '.join(FAULTS)}")
    rate = 100.0 if "rate_too_low" in faults else a.rate
    mode = "realtime" if "rate_too_low" in faults else a.mode
    rclpy.init()
    robot = FakeRobot(faults, mode, rate, a.model)
    try:
        robot.run()
    except KeyboardInterrupt:
        pass
    finally:
        robot.node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
