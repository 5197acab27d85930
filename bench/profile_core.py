"""Where the core's tick goes (a profiling aid).

    python bench/profile_core.py [robian16|human25] [N]

Times each part of the core's tick (apply_command, step = mj_step + divergence check,
observe, of which foot_contact, and the embedded wrench) over N ticks, against the
bare mj_step of the same sub-steps. (Its cfrc_ext foot-wrench prototype, 7x cheaper
than the per-contact sum, is now Simulation.foot_contact itself.)
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
warnings.filterwarnings("ignore", message="Attaching a spec with an empty prefix")

import bench_physics as bp  # noqa: E402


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
    """Print the per-part costs [us per tick]."""
    kind = argv[0] if argv else "robian16"
    n = int(argv[1]) if len(argv) > 1 else 2000
    sim = bp.build(kind)
    laws = bp.upper_laws(sim.control_rate)
    sim.reset_standing()
    groups = [(names, q, np.zeros_like(q)) for names, q in bp.standing_groups(sim)]
    for _ in range(50):  # settle onto the contacts
        sim.step()
    m, d = sim.model, sim.data
    uq, uqd, uqdd = laws
    parts = {
        "apply_command (all groups)": lambda: [sim.apply_command(*g) for g in groups],
        "step (mj_step + checks)": sim.step,
        f"bare mj_step nstep={sim.substeps}": lambda: mujoco.mj_step(m, d, nstep=sim.substeps),
        "observe": sim.observe,
        "  of which foot_contact": sim.foot_contact,
        "embedded wrench (mj_inverse)": lambda: sim.embedded.wrench(uq[0], uqd[0], uqdd[0]),
    }
    print(f"{kind}, {sim.substeps} sub-steps per 500 Hz tick, {d.ncon} contacts, {n} calls")
    for name, us in _time_all(parts, n).items():
        print(f"  {name:<38} {us:8.1f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
