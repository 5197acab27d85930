"""Physics only: the project's simulation core against a bare mj_step loop of the same model.

The core's tick is what sim_node does per control tick, without DDS: PD set-points of
every command group through `Simulation.apply_command`, `Simulation.step()` (the
sub-steps in one `mj_step(m, d, nstep)` call), `Simulation.observe()` (joint state,
IMU, foot wrenches from the contacts) and the embedded upper body's wrench
(`sim.embedded.wrench`, one `mj_inverse`). The robot stands on its soles holding the
standing set-points, so every contact point is loaded; the upper-body laws are the
normative gait's, evaluated beforehand over one schedule (sim_node evaluates them per
tick; that cost belongs to the gait module, not to the physics).

The bare loop is `mujoco.mj_step(m, d, nstep=N)` of the same compiled model from the
same standing state: the engine's limit for that model and contact set.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
from bench_common import peak_rss_mb, rss_mb

from robian_msgs_py import contract
from robian_sim import sim_core

GROUPS = (contract.LEG_JOINTS, contract.UPPER_JOINTS, contract.RPPP_JOINTS)


def upper_laws(rate: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Upper-body (q, q', q'') of the normative gait at each tick of one schedule, (N, 13)."""
    from robian_sim.gait import load_gait

    laws = load_gait("normative")
    upper = laws.subset(contract.UPPER_JOINTS)
    t = np.arange(0.0, laws.duration, 1.0 / rate)
    q, qd, qdd = (np.asarray(a, dtype=float) for a in upper.evaluate(t))
    if q.shape[0] != len(t):
        q, qd, qdd = q.T, qd.T, qdd.T
    return q, qd, qdd


def standing_groups(sim: sim_core.Simulation) -> list[tuple[tuple[str, ...], np.ndarray]]:
    """(joint names, set-points) of each command group the model actuates, at standing."""
    out = []
    ctrl = {n: float(sim.data.ctrl[sim._act[i]]) for i, n in enumerate(sim.actuated)}
    for group in GROUPS:
        names = tuple(n for n in group if n in ctrl)
        if names:
            out.append((names, np.array([ctrl[n] for n in names])))
    return out


def core_run(sim: sim_core.Simulation, seconds: float, laws) -> dict:
    """Run the core for `seconds` of simulated time from standing; wall, RTF, per tick [us]."""
    sim.reset_standing()
    groups = [(names, q, np.zeros_like(q)) for names, q in standing_groups(sim)]
    n = int(round(seconds * sim.control_rate))
    uq, uqd, uqdd = laws
    period = len(uq)
    emb = sim.embedded
    rss0 = rss_mb()
    c0 = time.process_time()
    t0 = time.perf_counter()
    for k in range(n):
        for names, q, qd in groups:
            sim.apply_command(names, q, qd)
        sim.step()
        sim.observe()
        j = k % period
        emb.wrench(uq[j], uqd[j], uqdd[j])
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    sim_s = n / sim.control_rate
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "sim_s": sim_s,
        "rtf": sim_s / wall,
        "cpu_rtf": sim_s / cpu,
        "tick_us": 1e6 * wall / n,
        "rss_start_mb": rss0,
        "rss_end_mb": rss_mb(),
        "peak_rss_mb": peak_rss_mb(),
        "ncon": int(sim.data.ncon),
        "fell": bool(sim.fallen()),
    }


def bare_run(sim: sim_core.Simulation, seconds: float) -> dict:
    """mj_step(m, d, nstep=N) of the same model from the same standing state."""
    sim.reset_standing()
    m = sim.model
    d = mujoco.MjData(m)
    d.qpos[:] = sim.data.qpos
    d.ctrl[:] = sim.data.ctrl
    mujoco.mj_forward(m, d)
    n = int(round(seconds / m.opt.timestep))
    c0 = time.process_time()
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=n)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    sim_s = n * m.opt.timestep
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "sim_s": sim_s,
        "rtf": sim_s / wall,
        "cpu_rtf": sim_s / cpu,
        "step_us": 1e6 * wall / n,
    }


def build(kind: str, rate: float = contract.CONTROL_RATE_HZ, dt: float = contract.PHYSICS_DT):
    """The core's Simulation of `kind` (robian_sim.sim_core.build_simulation)."""
    sim, _ = sim_core.build_simulation(kind, dt=dt, control_rate=rate)
    return sim


def contact_grid_simulation(
    per_foot: int, rate: float = contract.CONTROL_RATE_HZ, dt: float = contract.PHYSICS_DT
) -> sim_core.Simulation:
    """robian16 with `per_foot` contact spheres per sole (4, 8, 16, 32...).

    The builder's grid (robian_sim.models.builder.CONTACT_ROWS x CONTACT_COLUMNS, 4 x 3
    = 12 per foot) is a module constant, not a parameter of the YAML file, so this
    rebuilds it on the compiled spec: the builder's spheres are deleted and a rows x
    columns grid spanning the same heel-to-toe and medial-to-lateral extent is added,
    each sphere copying the builder's sphere on the same body (size, solref, solimp,
    friction). Rows ahead of the toe joint go on the toe body, as the builder does.
    """
    from robian_sim import models

    shapes = {4: (2, 2), 8: (4, 2), 12: (4, 3), 16: (4, 4), 24: (6, 4), 32: (8, 4)}
    if per_foot not in shapes:
        raise ValueError(
            f"contact points per foot must be one of {sorted(shapes)}, got {per_foot}"
        )
    rows, cols = shapes[per_foot]
    spec = models.build_spec("robian16")
    for side in contract.SIDES:
        foot = spec.body(f"{side}_foot")
        toes = spec.body(f"{side}_toes")
        toe_off = np.array(toes.pos, dtype=float)
        olds = [g for g in spec.geoms if g.name.startswith(f"{side}_contact_")]
        on_toes = {g.name: g.parent.name == toes.name for g in olds}
        # Template sphere per body and the grid's extent in the foot frame.
        tmpl = {}
        xs, ys = [], []
        for g in olds:
            p = np.array(g.pos, dtype=float) + (toe_off if on_toes[g.name] else 0.0)
            xs.append(p[0])
            ys.append(p[1])
            tmpl.setdefault(on_toes[g.name], g)
        props = {
            k: (
                np.array(g.size),
                np.array(g.pos, dtype=float)[2],
                np.array(g.solref),
                np.array(g.solimp),
                np.array(g.friction),
            )
            for k, g in tmpl.items()
        }
        for g in olds:
            spec.delete(g)
        for i, x in enumerate(np.linspace(min(xs), max(xs), rows)):
            # rows ahead of the toe joint on the toe body, if the builder's grid has any
            # there (robian16's sole plate since b0f0d5e has all its points on the foot)
            toe = bool(x > toe_off[0]) and True in props
            body = toes if toe else foot
            size, z, solref, solimp, friction = props[toe]
            for k, y in enumerate(np.linspace(min(ys), max(ys), cols)):
                g = body.add_geom()
                g.name = f"{side}_contact_{i}{k}"
                g.type = mujoco.mjtGeom.mjGEOM_SPHERE
                g.size = size
                g.pos = [x - (toe_off[0] if toe else 0.0), y, z]
                g.contype, g.conaffinity, g.condim = 1, 0, 3
                g.mass = 0.0
                g.friction = friction
                g.solmix = 1.0
                g.solref = solref
                g.solimp = solimp
    sim_core._add_imu_sensors(spec)  # as build_simulation does
    spec.option.timestep = dt
    model = spec.compile()
    return sim_core.Simulation(
        model, "robian16", control_rate=rate, embedded=sim_core.EmbeddedUpperBody.build()
    )


def child_length(kind: str, seconds: float) -> dict:
    """One run of `seconds` through the core in this (fresh) process, with memory."""
    sim = build(kind)
    laws = upper_laws(sim.control_rate)
    return core_run(sim, seconds, laws)


def child_contacts(per_foot: int, seconds: float, repeats: int) -> dict:
    """Core and bare RTF of robian16 with `per_foot` contact points per sole."""
    sim = contact_grid_simulation(per_foot)
    laws = upper_laws(sim.control_rate)
    core, bare = [], []
    for _ in range(repeats):  # interleaved: the machine's load hits both alike
        core.append(core_run(sim, seconds, laws))
        bare.append(bare_run(sim, seconds))
    return {
        "core_rtf": [r["rtf"] for r in core],
        "bare_rtf": [r["rtf"] for r in bare],
        "core_cpu_rtf": [r["cpu_rtf"] for r in core],
        "bare_cpu_rtf": [r["cpu_rtf"] for r in bare],
        "ncon": core[-1]["ncon"],
        "fell": core[-1]["fell"],
        "ngeom_contact": int(
            sum("_contact_" in sim.model.geom(i).name for i in range(sim.model.ngeom))
        ),
    }
