"""The Robian walk without ROS: the graph's cores stepped in one process (tests, tuning).

The walk of `robian walk --scenario robian` in lockstep, run by the composed runner
(robian_control.composed.run_composed: the reactions of sim_node, gait_player with the
leg correction, gse_node and zmp_controller, wired in-process, no bag), tick by tick:
the simulator's tick-k observation and embedded torso wrench -> GSE laws of tick k ->
BalanceController (zmp_controller's defaults, robian_control.balance.controller_for) ->
the pattern's leg targets plus the leg-strategy offsets and the RPPP command -> one
control period of physics. This module adds the walk's figures, taken from each tick's
observation. The only contact with the world is MuJoCo's ground contact.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robian_control.composed import run_composed
from robian_control.evaluation import (
    CYCLES_S,
    WALK_S,
    human_pairing,
    margin_share,
    sole_margin,
    sole_outline,
)
from robian_control.outcome import OutcomeWatch
from robian_control.zmp import ZMP_CUTOFF_HZ, FootWrench, LowPass
from robian_msgs_py import contract
from robian_msgs_py.physics import model_gravity
from robian_sim.gait import load_gait
from robian_sim.params import load_params


@dataclass
class OfflineWalk:
    """Figures of an offline walk (SI units; angles in degrees).

    fell_at_s: first time of the fall criterion (robian_sim.fall; None: no fall), from the
    composed runs' outcome collector (robian_control.outcome.OutcomeWatch); max_tilt_deg;
    min_height_ratio; distance_m: base x travelled; final_speed_mps: mean horizontal base
    speed over the last 0.5 s;
    clamped_ticks: control ticks with a slider command limited by its stroke;
    zmp_margin_share_cycles / _walk: robian_control.evaluation's ZMP margin shares;
    rppp_range: {joint: (min, max)} of the executed RPPP positions [m|rad].
    """

    duration_s: float
    fell_at_s: float | None
    max_tilt_deg: float
    min_height_ratio: float
    distance_m: float
    final_speed_mps: float
    clamped_ticks: int
    zmp_margin_share_cycles: float | None = None
    zmp_margin_share_walk: float | None = None
    rppp_range: dict[str, tuple[float, float]] = field(default_factory=dict)
    #: the walk summary's human-likeness (evaluation.human_pairing over the cycles):
    #: {"hip_pitch"|"knee_pitch"|"ankle_pitch": {"corr": r, "rms_deg": RMS [deg]}}
    human_likeness: dict[str, dict[str, float]] = field(default_factory=dict)
    #: (N, 2): time [s], ZMP margin [m] (NaN: no ZMP or no loaded sole) per tick
    margins: np.ndarray | None = None


def run_offline_walk(
    pattern: str = "retargeted",
    zmp: bool = True,
    ankle: bool = True,
    duration: float | None = None,
    params: dict | None = None,
    gait_source: str = "normative",
    leg_laws=None,
    controller: dict | None = None,
) -> OfflineWalk:
    """Walk robian16 through the schedule (or duration [s]) and return its figures.

    pattern: "retargeted" | "human" (gait_player's); zmp: ZMP control on; ankle: the leg
    strategy of zmp_controller (DCM ankle + pelvis attitude) on; params: a loaded
    parameter file (None: the shipped one); gait_source: "normative" or a marker file;
    leg_laws: a RetargetedPattern replacing the default one (tuning); controller: keyword
    overrides of robian_control.balance.controller_for.
    """
    params = load_params() if params is None else params
    dt = 1.0 / contract.CONTROL_RATE_HZ
    t_end = float(load_gait(gait_source).duration) if duration is None else float(duration)
    n = int(round(t_end / dt))
    # the sole of the body that walks (params), not the shipped body's
    outline = sole_outline("robian16", params)
    lp = LowPass(ZMP_CUTOFF_HZ, dt)
    margins: list[float] = []
    vel: list[tuple[float, float]] = []
    rppp: list[np.ndarray] = []
    joints: list[np.ndarray] = []
    # the outcome (fall, tilt, height, displacement) by the one collector of the composed
    # runs; the walk goes on 0.3 s past a fall so that the figures show it
    watch = OutcomeWatch(stop_after_fall_s=0.3)
    w = {"k": 0}

    def on_tick(sim, o) -> bool:
        """The figures of tick k; True ends the walk (its schedule, or 0.3 s after a fall)."""
        m, d = sim.model, sim.data
        if w["k"] == 0:
            w["sites"] = {s: m.site(f"{s}_foot_sole").id for s in contract.SIDES}
            w["weight"] = float(np.sum(m.body_mass)) * model_gravity(m)
            w["names"] = list(o.joint_names)
        end = watch(sim, o)
        vel.append((o.time_ns * 1e-9, float(np.linalg.norm(o.base_linvel[:2]))))
        joints.append(np.array(o.q, dtype=float))
        feet = {
            s: FootWrench(
                d.site_xpos[i].copy(), d.site_xmat[i].reshape(3, 3).copy(), o.foot_wrench[s]
            )
            for s, i in w["sites"].items()
        }
        margins.append(sole_margin(feet, w["weight"], outline, lp))
        if w["k"] == n or end:
            return True
        w["k"] += 1
        rppp.append(np.array([o.q[list(o.joint_names).index(j)] for j in contract.RPPP_JOINTS]))
        return False

    # the graph's reactions themselves (sim_node, gait_player with the leg correction,
    # gse_node, zmp_controller), composed in-process without a bag
    run = run_composed(
        None,
        scenario="robian",
        pattern=pattern,
        zmp_enabled=zmp,
        ankle=ankle,
        duration=t_end,
        gait_source=gait_source,
        stop_after_fall=-1.0,  # this walk's own fall criterion ends it
        params=params,
        leg_laws=leg_laws,
        controller=controller,
        on_tick=on_tick,
    )
    if run.status != 0:
        raise RuntimeError(f"offline walk aborted at tick {run.ticks}: {run.error}")
    v = np.array(vel)
    last = v[:, 0] >= v[-1, 0] - 0.5
    r = np.array(rppp) if rppp else np.zeros((1, 4))
    pairing = human_pairing(v[:, 0], np.array(joints), w["names"])
    return OfflineWalk(
        duration_s=float(v[-1, 0]),
        fell_at_s=watch.fell_at_s,
        max_tilt_deg=watch.max_tilt_deg,
        min_height_ratio=watch.min_height_ratio,
        distance_m=float(watch.displacement()[0]),
        final_speed_mps=float(v[last, 1].mean()),
        clamped_ticks=run.clamped_ticks,
        zmp_margin_share_cycles=margin_share(v[:, 0], np.array(margins), CYCLES_S),
        zmp_margin_share_walk=margin_share(v[:, 0], np.array(margins), WALK_S),
        margins=np.column_stack([v[:, 0], margins]),
        rppp_range={
            j: (float(r[:, i].min()), float(r[:, i].max()))
            for i, j in enumerate(contract.RPPP_JOINTS)
        },
        human_likeness={} if pairing is None else pairing.summary(),
    )
