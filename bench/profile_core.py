"""Where the core's tick goes, and what a C-side foot wrench would save (a profiling aid).

    python bench/profile_core.py [robian16|human25] [N]

Times each part of the core's tick (apply_command, step = mj_step + divergence check,
observe, of which foot_contact, and the embedded wrench) over N ticks, against the
bare mj_step of the same sub-steps, and a prototype of Simulation.foot_contact that
takes each foot's wrench from MuJoCo's own per-body external forces
(mj_rnePostConstraint, then d.cfrc_ext of the foot and toe bodies moved from the
subtree centre of mass to the sole site) instead of summing r x f over the contacts
in numpy. The prototype is checked against foot_contact on the same state. It is a
measurement for the owner of robian_sim.sim_core, not a replacement of it.
"""

from __future__ import annotations

import math
import sys
import time
import warnings
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
warnings.filterwarnings("ignore", message="Attaching a spec with an empty prefix")

import bench_physics as bp  # noqa: E402

from robian_sim import sim_core  # noqa: E402


class FastFootWrench:
    """Ground-on-foot wrench per foot from cfrc_ext (C), in the sole frame about the site."""

    def __init__(self, sim: sim_core.Simulation):
        m = sim.model
        self.sim = sim
        self.bodies = {
            s: sorted(sim_core._subtree_bodies(m, sim._foot_body[s])) for s in sim_core.SIDE_ORDER
        }
        self.root = {s: [int(m.body_rootid[b]) for b in bs] for s, bs in self.bodies.items()}

    def __call__(self) -> tuple[dict, dict, dict]:
        sim = self.sim
        m, d = sim.model, sim.data
        mujoco.mj_rnePostConstraint(m, d)
        wrench, normal, loaded = {}, {}, {}
        n = d.ncon
        c = d.contact
        adr = c.efc_address[:n]
        fn_all = d.efc_force[adr] if n else np.zeros(0)
        s1 = sim._geom_side[c.geom1[:n]]
        s2 = sim._geom_side[c.geom2[:n]]
        cfrc = d.cfrc_ext
        com = d.subtree_com
        for k, side in enumerate(sim_core.SIDE_ORDER):
            site = sim._foot_site[side]
            px, py, pz = d.site_xpos[site].tolist()
            tx = ty = tz = fx = fy = fz = 0.0
            # Plain floats: on 3-vectors numpy's per-call overhead (np.cross) dominates.
            for b, r in zip(self.bodies[side], self.root[side], strict=True):
                ax, ay, az, bx, by, bz = cfrc[b].tolist()
                cx, cy, cz = com[r].tolist()
                rx, ry, rz = cx - px, cy - py, cz - pz
                tx += ax + ry * bz - rz * by
                ty += ay + rz * bx - rx * bz
                tz += az + rx * by - ry * bx
                fx, fy, fz = fx + bx, fy + by, fz + bz
            rot = d.site_xmat[site].reshape(3, 3)
            wrench[side] = rot.T @ np.array([[fx, tx], [fy, ty], [fz, tz]])
            wrench[side] = wrench[side].T.reshape(6)
            fn = fn_all[(s1 == k) | (s2 == k)]
            normal[side] = float(fn[fn > 1e-6].sum())
            loaded[side] = int(np.count_nonzero(fn > 1e-6))
        return wrench, normal, loaded


def _time_all(parts: dict, n: int, rounds: int = 20) -> dict[str, float]:
    """Median over rounds of each part's mean cost [us]; parts interleaved round by round,
    so that a burst of load from elsewhere hits every part alike."""
    per = max(1, n // rounds)
    samples: dict[str, list[float]] = {k: [] for k in parts}
    for _ in range(rounds):
        for name, fn in parts.items():
            t0 = time.perf_counter()
            for _ in range(per):
                fn()
            samples[name].append(1e6 * (time.perf_counter() - t0) / per)
    return {k: sorted(v)[len(v) // 2] for k, v in samples.items()}


def main(argv: list[str]) -> int:
    """Print the per-part costs [us per tick] and the prototype's agreement."""
    kind = argv[0] if argv else "robian16"
    n = int(argv[1]) if len(argv) > 1 else 2000
    sim = bp.build(kind)
    laws = bp.upper_laws(sim.control_rate)
    sim.reset_standing()
    groups = [(names, q, np.zeros_like(q)) for names, q in bp.standing_groups(sim)]
    for _ in range(50):  # settle onto the contacts
        sim.step()
    fast = FastFootWrench(sim)
    ref = sim.foot_contact()
    got = fast()
    err = max(float(np.abs(ref[0][s] - got[0][s]).max()) for s in sim_core.SIDE_ORDER)
    scale = max(float(np.abs(ref[0][s]).max()) for s in sim_core.SIDE_ORDER)
    same_counts = ref[2] == got[2] and all(
        math.isclose(ref[1][s], got[1][s], rel_tol=1e-9) for s in sim_core.SIDE_ORDER
    )
    m, d = sim.model, sim.data
    uq, uqd, uqdd = laws
    parts = {
        "apply_command (all groups)": lambda: [sim.apply_command(*g) for g in groups],
        "step (mj_step + checks)": sim.step,
        f"bare mj_step nstep={sim.substeps}": lambda: mujoco.mj_step(m, d, nstep=sim.substeps),
        "observe": sim.observe,
        "  of which foot_contact": sim.foot_contact,
        "  prototype foot wrench (cfrc_ext)": fast,
        "embedded wrench (mj_inverse)": lambda: sim.embedded.wrench(uq[0], uqd[0], uqdd[0]),
    }
    print(f"{kind}, {sim.substeps} sub-steps per 500 Hz tick, {d.ncon} contacts, {n} calls")
    for name, us in _time_all(parts, n).items():
        print(f"  {name:<38} {us:8.1f} us")
    print(
        f"  prototype vs foot_contact: max |wrench diff| {err:.2e} (of {scale:.1f}), "
        f"normal forces and loaded counts {'equal' if same_counts else 'DIFFER'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
