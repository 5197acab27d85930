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

The retargeted walk's balance measures for the manikin (foot roll compensation, a scaled
upper-body swing, pattern options) are robian_control.human_balance's HumanWalkSetup.

`python -m robian_control.human_walk [--pattern human|retargeted] [--ankle-dcm K]
[--setup open|dcm|balanced] [--foot-roll G] [--upper-swing S] [--walk JSON] [--legs JSON]
[--options JSON] [--human-plan]`
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import asdict, dataclass, replace

import numpy as np

from robian_control.human_balance import SETUPS, HumanWalkSetup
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
    setup=None,
) -> HumanWalkResult:
    """Walk human25 in the graph's lockstep order until the schedule ends or it falls.

    pattern: "human" (raw replay by joint PD) or "retargeted" (the ZMP-consistent
    leg pattern of robian_control.pattern, planned for the legs human25 shares with
    robian16); duration: [s], None for the whole schedule; ankle_dcm: ZMP shift per
    DCM error [-] of the loaded ankles (LegStrategyGains.ankle_dcm; 0: open loop;
    needs pattern "retargeted", whose plan gives the reference DCM); on_tick:
    callback(observation) per tick (e.g. to collect joint states); setup: a
    human_balance.HumanWalkSetup (None: HumanWalkSetup(ankle_dcm=ankle_dcm); else its own
    ankle_dcm is used and the argument must be 0).
    """
    from robian_control.human_balance import FootRollCompensation, UpperSwing, human25_pattern
    from robian_sim.sim_core import build_simulation

    if ankle_dcm < 0 or not math.isfinite(ankle_dcm):
        raise ValueError(f"ankle_dcm must be a finite number >= 0, got {ankle_dcm}")
    if setup is None:
        setup = HumanWalkSetup(ankle_dcm=ankle_dcm)
    elif ankle_dcm != 0:
        raise ValueError(f"give ankle_dcm in the setup, not both (got {ankle_dcm})")
    ankle_dcm = setup.ankle_dcm
    if setup != HumanWalkSetup() and pattern != "retargeted":
        raise ValueError(
            f"the balance measures need the retargeted pattern's reference, got {pattern!r}"
        )
    sim, _ = build_simulation("human25", with_embedded=False)
    sim.reset_standing()
    player = GaitPlayer("human25", pattern, gait_source)
    if setup.retargets:
        player.leg_laws = human25_pattern(player.gait, setup)
    total = float(duration) if duration is not None else player.duration
    if total <= 0:
        raise ValueError(f"duration must be > 0 s, got {total}")
    balance = None
    if ankle_dcm > 0 or setup.legs:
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
            legs=LegStrategyGains(ankle_dcm=ankle_dcm, mass=mass, **setup.legs),
        )
    feet = None
    if setup.foot_roll > 0:
        from robian_control.balance import FootKinematics

        feet = FootRollCompensation(FootKinematics(sim.model), setup.foot_roll)
    launch = next(st.t0 for st in player.gait.stages if st.name == "launching")
    upper = UpperSwing(setup.upper_swing, launch)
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
        if feet is not None:
            offs = feet.offsets(obs.joint_names, obs.q, obs.imu_quat_wxyz, obs.foot_normal_force)
            for name, off in offs.items():
                q[leg.names.index(name)] += off
        sim.apply_command(leg.names, q, leg.qd)
        up = targets[contract.UPPER_COMMAND.name]
        sim.apply_command(up.names, *upper.apply(t, up.q, up.qd))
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
    p.add_argument(
        "--setup", choices=sorted(SETUPS), help="a HumanWalkSetup; the options below override it"
    )
    p.add_argument("--foot-roll", type=float, default=None)
    p.add_argument("--upper-swing", type=float, default=None)
    p.add_argument("--walk", type=json.loads, default=None, help="WalkParams overrides (JSON)")
    p.add_argument("--legs", type=json.loads, default=None, help="LegStrategyGains (JSON)")
    p.add_argument("--options", type=json.loads, default=None, help="PlanOptions (JSON)")
    p.add_argument("--human-plan", action="store_true", default=None)
    a = p.parse_args(argv)
    try:
        setup = SETUPS[a.setup] if a.setup else HumanWalkSetup()
        over = {
            k: v
            for k, v in (("foot_roll", a.foot_roll), ("upper_swing", a.upper_swing),
                         ("walk", a.walk), ("legs", a.legs), ("options", a.options),
                         ("human_plan", a.human_plan))
            if v is not None
        }  # fmt: skip
        if a.ankle_dcm or a.setup is None:
            over["ankle_dcm"] = a.ankle_dcm
        setup = replace(setup, **over)
        r = run_human_walk(a.pattern, a.duration, 0.0, a.gait, setup=setup)
    except (ValueError, TypeError) as exc:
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
