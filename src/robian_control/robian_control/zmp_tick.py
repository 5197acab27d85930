"""zmp_controller's per-tick reaction, without the transport (no rclpy node, no DDS).

`ZmpTick.on_input` collects the inputs of each tick by stamp (/joint_states, /imu,
both /foot_contact and /gse/joint_command) and, once a tick is complete, runs the
BalanceController and returns the output messages of that tick. The zmp_controller
node (over DDS) and the composed runner (robian_control.composed) both call it, so
that both give the same bag bit for bit.
"""

from __future__ import annotations

import time

import numpy as np

from robian_control.balance import BalanceController, FootKinematics, PatternReference
from robian_control.zmp import MassLawGains
from robian_msgs_py import contract
from robian_msgs_py import convert as cv

INPUTS = (
    contract.JOINT_STATES,
    contract.IMU,
    contract.FOOT_CONTACT_LEFT,
    contract.FOOT_CONTACT_RIGHT,
    contract.GSE_COMMAND,
)
#: Latency statistics go out on /diagnostics every this many controlled ticks.
LATENCY_WINDOW_TICKS = 250


def _pattern(gait_source: str):
    from robian_control.pattern import retarget
    from robian_sim.gait import load_gait

    return retarget(load_gait(gait_source))


def build_balance_controller(
    params_file: str | None,
    gait_source: str,
    control_rate: float,
    cutoff_hz: float,
    gains: MassLawGains,
    enabled: bool,
) -> BalanceController:
    """The ZMP controller core of the Robian model of `params_file` (None: the shipped one).

    gait_source: the gait whose retargeted pattern is the reference; control_rate [Hz];
    cutoff_hz: the ZMP low-pass cut-off [Hz]; gains: the moving-mass law's gains;
    enabled: ZMP control on (off: the GSE laws pass unchanged).
    """
    from robian_sim import models
    from robian_sim.params import load_params, rppp_params

    params = load_params(params_file or None)
    rp = rppp_params(params)
    model = models.build_model("robian16", params=params)
    kinematics = FootKinematics(model)
    pattern = PatternReference(_pattern(gait_source), kinematics.sole_from_ankle)
    return BalanceController(
        kinematics,
        pattern,
        strokes={
            "rppp_slide_x": rp.stroke_x,
            "rppp_slide_y": rp.stroke_y,
            "rppp_slide_z": rp.stroke_z,
        },
        dt=1.0 / float(control_rate),
        cutoff_hz=float(cutoff_hz),
        gains=gains,
        enabled=bool(enabled),
    )


class ZmpTick:
    """Answers each complete tick of inputs with the outputs of that tick.

    core: the BalanceController. Inputs of older ticks still incomplete when a newer
    tick completes are dropped and counted (`dropped`).
    """

    def __init__(self, core: BalanceController):
        self.core = core
        self.pending: dict[int, dict[str, object]] = {}
        self.dropped = 0
        self.latency: list[float] = []

    def on_input(self, topic: str, msg) -> list[tuple[str, object]]:
        """Take one input message; returns the outputs (topic, message) it completes."""
        stamp = cv.time_to_ns(msg.header.stamp)
        slot = self.pending.setdefault(stamp, {"t0": time.perf_counter()})
        slot[topic] = msg
        if len(slot) != len(INPUTS) + 1:
            return []
        del self.pending[stamp]
        out = self.control(stamp, slot)
        stale = [s for s in self.pending if s < stamp]
        for s in stale:
            del self.pending[s]
        self.dropped += len(stale)
        return out

    def control(self, stamp: int, slot: dict) -> list[tuple[str, object]]:
        """The outputs of one complete tick (slot: input topic -> message, "t0")."""
        js = slot[contract.JOINT_STATES.name]
        imu_q, _, _ = cv.imu_arrays(slot[contract.IMU.name])
        feet = {
            "left": cv.wrench_array(slot[contract.FOOT_CONTACT_LEFT.name]),
            "right": cv.wrench_array(slot[contract.FOOT_CONTACT_RIGHT.name]),
        }
        _, gnames, gq, gqd, gqdd = cv.joint_trajectory_arrays(slot[contract.GSE_COMMAND.name])
        out = self.core.update(
            stamp * 1e-9, js.name, np.asarray(js.position), imu_q, feet, gnames, gq, gqd, gqdd
        )
        # The walking pattern's frame, located by leg odometry on the planned
        # footholds (REP-105 odom: continuous, may drift from the true world).
        frame = contract.FRAME_ODOM
        msgs: list[tuple[str, object]] = []
        if out.zmp is not None:
            msgs.append((contract.ZMP.name, cv.point_msg(stamp, frame, out.zmp)))
        if out.zmp_filtered is not None:
            msgs.append((contract.ZMP_FILTERED.name, cv.point_msg(stamp, frame, out.zmp_filtered)))
        msgs.append((contract.ZMP_MASS_ACCEL.name, cv.vector3_msg(stamp, frame, out.mass_accel)))
        msgs.append(
            (
                contract.RPPP_COMMAND.name,
                cv.joint_trajectory_msg(
                    stamp, out.rppp_names, out.rppp_q, out.rppp_qd, out.rppp_qdd
                ),
            )
        )
        self.latency.append(time.perf_counter() - slot["t0"])
        if len(self.latency) >= LATENCY_WINDOW_TICKS:
            lat = np.array(self.latency) * 1e6
            self.latency.clear()
            msgs.append(
                (
                    contract.DIAGNOSTICS.name,
                    cv.diagnostic_msg(
                        stamp,
                        "zmp_controller",
                        {
                            "latency_p50_us": f"{np.percentile(lat, 50):.0f}",
                            "latency_p99_us": f"{np.percentile(lat, 99):.0f}",
                            "latency_max_us": f"{lat.max():.0f}",
                            "stroke_clamps": self.core.clamp_count,
                            "dropped_ticks": self.dropped,
                            "zmp_enabled": self.core.enabled,
                        },
                    ),
                )
            )
        return msgs
