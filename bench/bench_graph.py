"""The whole graph as separate processes with the recorder: `robian walk`, timed from its bag.

Each run is `robian walk --scenario S --duration D --rate R --dt DT --clock C --out DIR` in
a child process (the product's default graph: recorder, gait_player, sim_node and for
Robian gse_node and zmp_controller, over Fast DDS). Figures come from the bag:

- sim_node's last /diagnostics status: real_time_factor (simulated / wall time from
  tick 0, i.e. without process start and discovery), ticks, late_ticks (realtime
  clock: ticks that started after their deadline), step_cost_us (physics per tick);
- zmp_controller's /diagnostics windows of 250 ticks: latency_p50/p99/max_us, from
  the first input of a tick arriving to its command being published;
- the bag's size per simulated second.

The CPU seconds of all node processes together (RUSAGE_CHILDREN of the walk, start-up
included) per simulated second are recorded too: unlike wall time they do not depend
on how much of the machine other work takes.

`--composed` runs the same graph in one process (robian_control.composed: the node
cores wired directly, no DDS); its figures come from its bag the same way.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import time
from pathlib import Path

from robian_msgs_py import contract

ROBIAN = "import sys; from robian_msgs_py.cli import main; sys.exit(main())"


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def walk(
    scenario: str,
    rate: float,
    dt: float,
    duration: float,
    out: Path,
    clock: str = "lockstep",
    timeout: float = 900.0,
    composed: bool = False,
) -> dict:
    """One `robian walk` run (composed: `--composed`, one process); its figures."""
    from robian_msgs_py import convert as cv
    from robian_msgs_py.decoded import read_decoded

    cmd = [
        sys.executable,
        "-c",
        ROBIAN,
        "walk",
        "--scenario",
        scenario,
        "--duration",
        str(duration),
        "--rate",
        str(rate),
        "--dt",
        str(dt),
        "--clock",
        clock,
        "--out",
        str(out),
        *(["--composed"] if composed else []),
    ]
    cpu0 = _children_cpu()
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    wall = time.perf_counter() - t0
    cpu = _children_cpu() - cpu0
    result: dict = {
        "status": res.returncode,
        "wall_total_s": wall,
        "cpu_total_s": cpu,
        "out": str(out),
    }
    if not out.exists():
        result["error"] = res.stderr[-1500:]
        return result
    diags = read_decoded(out, {contract.DIAGNOSTICS.name}).get(contract.DIAGNOSTICS.name, [])
    sim: dict = {}
    zmp: list[dict] = []
    for d in diags:
        vals = cv.diagnostic_values(d)
        if "sim_node" in vals:
            sim = vals["sim_node"]
        if "zmp_controller" in vals:
            zmp.append(vals["zmp_controller"])
    sim_s = float(sim.get("sim_time_s", 0.0))
    size = sum(f.stat().st_size for f in out.iterdir() if f.is_file())
    result.update(
        {
            "rtf": float(sim.get("real_time_factor", "nan")),
            "sim_s": sim_s,
            "ticks": int(sim.get("ticks", 0)),
            "late_ticks": int(sim.get("late_ticks", 0)),
            "step_cost_us": float(sim.get("step_cost_us", "nan")),
            "fell": sim.get("fell", ""),
            "bag_mb": size / 2**20,
            "bag_mb_per_sim_s": size / 2**20 / sim_s if sim_s > 0 else float("nan"),
            "cpu_per_sim_s": cpu / sim_s if sim_s > 0 else float("nan"),
            # a status published between windows (robot silent / again) closes an empty
            # window, reported as 0 us: not a latency (it made the median window's p50 0)
            "zmp_windows": [
                {k: float(w[k]) for k in ("latency_p50_us", "latency_p99_us", "latency_max_us")}
                for w in zmp
                if "latency_p50_us" in w and float(w.get("latency_max_us", 0)) > 0
            ],
            "zmp_dropped_ticks": int(zmp[-1].get("dropped_ticks", 0)) if zmp else None,
        }
    )
    if not composed and clock == "lockstep" and result["ticks"] > 2:
        from tick_timeline import timeline

        try:  # where the tick's wall time goes, hop by hop (tick_timeline.py)
            result["timeline"] = timeline(out, skip_s=min(0.5, duration / 4))
        except (OSError, ValueError) as exc:
            result["timeline_error"] = str(exc)
    if res.returncode != 0:
        result["error"] = res.stderr[-1500:]
    return result


def record_rate(out: Path, ticks: int) -> dict:
    """The composed runner's recording path alone: BagRecorder.record (serialise, wire
    bytes, log time, MCAP write) of one robian16 tick's state messages, `ticks` times."""
    from robian_control.composed import BagRecorder
    from robian_sim.gait import load_gait
    from robian_sim.sim_core import build_simulation
    from robian_sim.sim_tick import SimTick

    sim, _ = build_simulation("robian16")
    sim.reset_standing()
    msgs = SimTick(sim, load_gait("normative"), 1.0).state_messages(sim.observe())
    rec = BagRecorder(out)
    t0 = time.perf_counter()
    for _ in range(ticks):
        for topic, msg in msgs:
            rec.record(topic, msg)
    wall = time.perf_counter() - t0
    rec.close()
    n = ticks * len(msgs)
    return {"msg_per_s": n / wall, "us_per_msg": 1e6 * wall / n, "msgs_per_tick": len(msgs)}
