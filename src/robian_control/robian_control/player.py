"""The gait player's core: joint targets of the gait laws at a given time (no ROS).

A pure function of time: given the tick's stamp it returns the targets
(q, q', q'') of each joint group, so a lockstep run is reproducible and a node
replayed against a bag answers exactly as live.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robian_msgs_py import contract

PATTERNS = ("retargeted", "human")


@dataclass(frozen=True)
class JointTargets:
    """Targets of one joint group: names, q [rad|m], qd [/s], qdd [/s^2]."""

    names: tuple[str, ...]
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


class GaitPlayer:
    """Evaluates the leg (and, for human25, upper-body) laws of a walk.

    model: "human25" | "robian16"; pattern: "retargeted" (robian16's
    ZMP-consistent pattern, DESIGN 7.1) or "human" (the raw human replay, the
    paper's open-loop baseline); gait_source: "normative" or a recording.
    """

    def __init__(
        self, model: str = "robian16", pattern: str = "retargeted", gait_source: str = "normative"
    ):
        from robian_sim.gait import load_gait

        if model not in contract.MODELS:
            raise ValueError(f"model must be one of {contract.MODELS}, got {model!r}")
        if pattern not in PATTERNS:
            raise ValueError(f"pattern must be one of {PATTERNS}, got {pattern!r}")
        self.model = model
        self.pattern = pattern
        self.gait = load_gait(gait_source)
        names = list(self.gait.joint_names)
        self._leg_idx = np.array([names.index(n) for n in contract.LEG_JOINTS])
        self._upper_idx = np.array([names.index(n) for n in contract.UPPER_JOINTS])
        self.leg_laws = None
        if pattern == "retargeted":
            from robian_control.pattern import retarget

            self.leg_laws = retarget(self.gait)

    @property
    def duration(self) -> float:
        """Length of the schedule [s]."""
        return float(self.gait.duration)

    def targets(self, t: float) -> dict[str, JointTargets]:
        """Targets at time t [s], by command topic name."""
        out: dict[str, JointTargets] = {}
        q, qd, qdd = (np.asarray(a) for a in self.gait.evaluate(t))
        if self.leg_laws is not None:
            lq, lqd, lqdd = (np.asarray(a) for a in self.leg_laws.evaluate(t))
            leg = JointTargets(tuple(self.leg_laws.joint_names), lq, lqd, lqdd)
        else:
            i = self._leg_idx
            leg = JointTargets(contract.LEG_JOINTS, q[i], qd[i], qdd[i])
        out[contract.LEG_COMMAND.name] = leg
        if self.model == "human25":
            i = self._upper_idx
            out[contract.UPPER_COMMAND.name] = JointTargets(
                contract.UPPER_JOINTS, q[i], qd[i], qdd[i]
            )
        return out
