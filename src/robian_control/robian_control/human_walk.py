"""The human25 walk without ROS: the graph's lockstep loop in one process, for experiments.

sim_node + gait_player in lockstep are a pure function of the tick: observe tick
k, answer with the targets of tick k, step. This module runs that same loop on
robian_sim's Simulation and robian_control's GaitPlayer directly (the joint states
equal a lockstep bag's bit for bit, tested), ten times faster than the graph, so
leg strategies for the human manikin can be measured before they go into a node.

The human manikin has no moving masses; the one balance measure offered is the
ankle strategy of robian_control.balance driven by the DCM error (DESIGN 7: never
by the ZMP error), reported separately from the open-loop runs (DESIGN 7.1: "its
legs may follow the same retargeting, reported as such, with the raw replay as
its baseline").

`python -m robian_control.human_walk [--pattern human|retargeted] [--ankle-dcm K]`
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import asdict, dataclass

import numpy as np

from robian_control.player import GaitPlayer
from robian_msgs_py import contract


@dataclass
class HumanWalkResult:
    """Outcome of one run: fell_at_s (None: no fall) [s], sim_time_s [s], ticks,
    distance_m / lateral_m (pelvis displacement, x forward / y left) [m],
    max_tilt_deg (pelvis) [deg]."""

    pattern: str
    ankle_dcm: float
    fell_at_s: float | None
    sim_time_s: float
    ticks: int
    distance_m: float
    lateral_m: float
    max_tilt_deg: float

    def to_dict(self) -> dict:
        """Plain dict for JSON."""
        return asdict(self)


def run_human_walk(
    pattern: str = "human",
    duration: float | None = None,
    ankle_dcm: float = 0.0,
    gait_source: str = "normative",
    on_tick=None,
) -> HumanWalkResult:
    """Walk human25 in the graph's lockstep order until the schedule ends or it falls.

    pattern: "human" (raw replay by joint PD) or "retargeted" (the ZMP-consistent
    leg pattern of robian_control.pattern, planned for the legs human25 shares with
    robian16); duration: [s], None for the whole schedule; ankle_dcm: ZMP shift per
    DCM error [-] of the loaded ankles (LegStrategyGains.ankle_dcm; 0: open loop;
    needs pattern "retargeted", whose plan gives the reference DCM); on_tick:
    callback(observation) per tick (e.g. to collect joint states).
    """
    from robian_sim.sim_core import build_simulation

    if ankle_dcm < 0 or not math.isfinite(ankle_dcm):
        raise ValueError(f"ankle_dcm must be a finite number >= 0, got {ankle_dcm}")
    if ankle_dcm > 0 and pattern != "retargeted":
        raise ValueError(
            f"the ankle strategy needs the retargeted pattern's reference, got {pattern!r}"
        )
    sim, _ = build_simulation("human25", with_embedded=False)
    sim.reset_standing()
    player = GaitPlayer("human25", pattern, gait_source)
    total = float(duration) if duration is not None else player.duration
    if total <= 0:
        raise ValueError(f"duration must be > 0 s, got {total}")
    balance = None
    if ankle_dcm > 0:
        from robian_control.balance import (
            BalanceController,
            FootKinematics,
            LegStrategyGains,
            PatternReference,
        )

        kin = FootKinematics(sim.model)
        mass = float(np.sum(sim.model.body_mass))
        balance = BalanceController(
            kin,
            PatternReference(player.leg_laws, kin.sole_from_ankle),
            strokes={},
            dt=1.0 / sim.control_rate,
            enabled=False,  # no moving masses on the manikin
            legs=LegStrategyGains(ankle_dcm=ankle_dcm, mass=mass),
        )
    n = round(total * sim.control_rate)
    p0 = None
    fell = None
    max_tilt = 0.0
    empty = np.zeros(0)
    for k in range(n + 1):
        obs = sim.observe()
        if on_tick is not None:
            on_tick(obs)
        t = obs.time_ns * 1e-9
        if p0 is None:
            p0 = obs.base_pos.copy()
        max_tilt = max(max_tilt, math.degrees(sim.base_tilt()))
        if sim.fallen():
            fell = t
            break
        if k == n:
            break
        if k == 0:
            player.start_from(t, dict(zip(obs.joint_names, obs.q, strict=True)))
        targets = player.targets(t)
        leg = targets[contract.LEG_COMMAND.name]
        q = np.array(leg.q, dtype=float)
        if balance is not None:
            out = balance.update(
                t, obs.joint_names, obs.q, obs.imu_quat_wxyz, obs.foot_wrench, (), empty, empty,
                empty,
            )  # fmt: skip
            for name, off in out.leg_offsets.items():
                q[leg.names.index(name)] += off
        sim.apply_command(leg.names, q, leg.qd)
        up = targets[contract.UPPER_COMMAND.name]
        sim.apply_command(up.names, up.q, up.qd)
        sim.step()
    d = obs.base_pos - p0
    return HumanWalkResult(
        pattern, ankle_dcm, fell, t, sim.tick, float(d[0]), float(d[1]), max_tilt
    )


def main(argv: list[str] | None = None) -> int:
    """Print one run's outcome (JSON with --json)."""
    p = argparse.ArgumentParser(prog="python -m robian_control.human_walk", description=__doc__)
    p.add_argument("--pattern", choices=("human", "retargeted"), default="human")
    p.add_argument("--ankle-dcm", type=float, default=0.0)
    p.add_argument("--duration", type=float, default=None, help="[s], default: the schedule")
    p.add_argument("--gait", default="normative")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    try:
        r = run_human_walk(a.pattern, a.duration, a.ankle_dcm, a.gait)
    except ValueError as exc:
        print(f"{p.prog}: error: {exc}", file=sys.stderr)
        return 1
    if a.json:
        print(json.dumps(r.to_dict(), indent=2))
    else:
        print(
            f"human25, pattern {r.pattern}, ankle DCM gain {r.ankle_dcm:g}: "
            + (f"fell at {r.fell_at_s:.3f} s" if r.fell_at_s is not None else "no fall")
            + f" ({r.sim_time_s:.3f} s simulated), distance {r.distance_m:+.3f} m, lateral "
            f"{r.lateral_m:+.3f} m, max pelvis tilt {r.max_tilt_deg:.1f} deg"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
