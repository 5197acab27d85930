"""The Robian walk without ROS: the graph's cores stepped in one process (tests, tuning).

The same data flow as `robian walk --scenario robian` in lockstep (sim_node, gait_player,
gse_node, zmp_controller), tick by tick: the simulator's tick-k observation and embedded
torso wrench -> GSE laws of tick k -> BalanceController (zmp_controller's defaults,
robian_control.balance.controller_for) -> the pattern's leg targets plus the leg-strategy
offsets (gait_player with leg_correction) and the RPPP command -> one control period of
physics. The only contact with the world is MuJoCo's ground contact.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robian_msgs_py import contract


@dataclass
class OfflineWalk:
    """Figures of an offline walk (SI units; angles in degrees).

    fell_at_s: first time the base tilt exceeded 30 deg or the pelvis dropped below 80 %
    of its standing height (None: no fall); max_tilt_deg; min_height_ratio; distance_m:
    base x travelled; final_speed_mps: mean horizontal base speed over the last 0.5 s;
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
    from robian_control.balance import controller_for
    from robian_control.player import GaitPlayer
    from robian_gse.gse import Gse, GseConfig
    from robian_sim.gait import load_gait
    from robian_sim.params import load_params, rppp_params
    from robian_sim.sim_core import build_simulation

    params = load_params() if params is None else params
    dt = 1.0 / contract.CONTROL_RATE_HZ
    sim, _ = build_simulation("robian16", params=params)
    sim.reset_standing()
    player = GaitPlayer("robian16", pattern, gait_source)
    if leg_laws is not None:
        player.leg_laws = leg_laws
    upper = load_gait(gait_source)
    ui = [list(upper.joint_names).index(n) for n in contract.UPPER_JOINTS]
    gse = Gse(rppp_params(params), GseConfig(dt=dt), np.zeros(4), static_start=True)
    laws = player.leg_laws
    if laws is None:  # the raw human replay: the controller still needs a reference
        from robian_control.pattern import retarget

        laws = retarget(load_gait(gait_source))
    kw = {"enabled": zmp, "ankle_dcm": 1.0 if ankle else 0.0, **(controller or {})}
    ctrl = controller_for(params, laws, dt=dt, **kw)
    t_end = player.duration if duration is None else float(duration)
    n = int(round(t_end / dt))
    from robian_control.evaluation import (
        CYCLES_S,
        WALK_S,
        ZMP_CUTOFF_HZ,
        margin_share,
        sole_margin,
        sole_outline,
    )
    from robian_control.zmp import FootWrench, LowPass

    m, d = sim.model, sim.data
    sites = {s: m.site(f"{s}_foot_sole").id for s in contract.SIDES}
    weight = float(np.sum(m.body_mass)) * 9.81
    outline = sole_outline()
    lp = LowPass(ZMP_CUTOFF_HZ, dt)
    margins: list[float] = []
    h0 = x0 = 0.0
    g_last = None
    fell = None
    tilt_max, ratio_min = 0.0, 1.0
    vel: list[tuple[float, float]] = []
    rppp: list[np.ndarray] = []
    for k in range(n + 1):
        o = sim.observe()
        t = o.time_ns * 1e-9
        if k == 0:
            player.start_from(t, dict(zip(o.joint_names, o.q, strict=True)))
            h0, x0 = float(o.base_pos[2]), float(o.base_pos[0])
        tilt = sim.base_tilt()
        ratio = float(o.base_pos[2]) / h0
        tilt_max, ratio_min = max(tilt_max, tilt), min(ratio_min, ratio)
        if fell is None and (tilt > np.radians(30.0) or ratio < 0.8):
            fell = t
        vel.append((t, float(np.linalg.norm(o.base_linvel[:2]))))
        feet = {
            s: FootWrench(
                d.site_xpos[i].copy(), d.site_xmat[i].reshape(3, 3).copy(), o.foot_wrench[s]
            )
            for s, i in sites.items()
        }
        margins.append(sole_margin(feet, weight, outline, lp))
        if k == n or (fell is not None and t - fell > 0.3):
            break
        q, qd, qdd = (np.asarray(a) for a in upper.evaluate(t))
        g = gse.step(o.time_ns, sim.embedded.wrench(q[ui], qd[ui], qdd[ui])) or g_last
        g_last = g
        out = ctrl.update(
            t,
            o.joint_names,
            o.q,
            o.imu_quat_wxyz,
            dict(o.foot_wrench),
            contract.RPPP_JOINTS,
            g.q,
            g.qd,
            g.qdd,
        )
        leg = player.targets(t)[contract.LEG_COMMAND.name]
        q_leg = np.array(leg.q, dtype=float)
        for name, dq in out.leg_offsets.items():
            q_leg[list(leg.names).index(name)] += dq
        sim.apply_command(leg.names, q_leg, leg.qd)
        sim.apply_command(out.rppp_names, out.rppp_q, out.rppp_qd)
        sim.step()
        rppp.append(np.array([o.q[list(o.joint_names).index(j)] for j in contract.RPPP_JOINTS]))
    v = np.array(vel)
    last = v[:, 0] >= v[-1, 0] - 0.5
    r = np.array(rppp) if rppp else np.zeros((1, 4))
    o = sim.observe()
    return OfflineWalk(
        duration_s=float(v[-1, 0]),
        fell_at_s=fell,
        max_tilt_deg=float(np.degrees(tilt_max)),
        min_height_ratio=ratio_min,
        distance_m=float(o.base_pos[0]) - x0,
        final_speed_mps=float(v[last, 1].mean()),
        clamped_ticks=ctrl.clamp_count,
        zmp_margin_share_cycles=margin_share(v[:, 0], np.array(margins), CYCLES_S),
        zmp_margin_share_walk=margin_share(v[:, 0], np.array(margins), WALK_S),
        margins=np.column_stack([v[:, 0], margins]),
        rppp_range={
            j: (float(r[:, i].min()), float(r[:, i].max()))
            for i, j in enumerate(contract.RPPP_JOINTS)
        },
    )
