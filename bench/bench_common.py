"""Shared helpers of the benchmarks: figures, medians, the machine and its load.

A figure is a plain dict (JSON as it is):

    {"name", "group", "unit", "median", "runs": [...], "spread", "load": [l1 before, l1 after],
     "cpu": {"busy", "idle", "steal"}, "ratio", "ratio_of", "target", "meets", "notes",
     "extra": {...}}

"spread" is (max - min) / median over the runs: how noisy the figure is on a machine
shared with other work. "ratio" is the figure against the physics-only baseline of the
same bench run (robian16 through the core at 500 Hz, 1 ms): a real-time factor divided
by the baseline's, a cost divided by the baseline's cost of one control tick, a rate
divided by the baseline's ticks per second of wall time (see bench/README.md).
"""

from __future__ import annotations

import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

BENCH_DIR = Path(__file__).resolve().parent
REPO = BENCH_DIR.parent


def load1() -> float:
    """The 1-minute load average (processes runnable or waiting on this machine)."""
    return float(os.getloadavg()[0])


def machine() -> dict:
    """nproc, CPU model, Python, MuJoCo and the load average now."""
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import mujoco

    return {
        "code": code_under_test(),
        "nproc": os.cpu_count(),
        "cpu_model": model,
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "loadavg": list(os.getloadavg()),
        "time_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def code_under_test() -> dict:
    """Where the measured packages come from: their install, its commit, edited files.

    The installed packages are what run (colcon copies src/ at `make build`), so the
    figures belong to the tree as it was at the last build; uncommitted edits there are
    listed. A snapshot tree (git archive) carries its commit in a COMMIT file.
    """
    import robian_sim

    here = Path(robian_sim.__file__).resolve()
    out: dict = {"robian_sim": str(here.parent)}
    for d in here.parents:
        if (d / "COMMIT").is_file():
            out["commit"] = (d / "COMMIT").read_text().strip()
            out["tree"] = str(d)
            break
        if (d / ".git").exists():
            out["tree"] = str(d)
            try:
                git = ["git", "-C", str(d)]
                out["commit"] = subprocess.run(
                    [*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True
                ).stdout.strip()
                out["edited"] = subprocess.run(
                    [*git, "status", "--short", "--", "src"], capture_output=True, text=True
                ).stdout.split("\n")[:-1]
            except OSError:
                pass
            break
    return out


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far [MB] (Linux ru_maxrss is in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def rss_mb() -> float:
    """Current resident memory of this process [MB]."""
    pages = int(Path("/proc/self/statm").read_text().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def figure(
    name: str,
    group: str,
    unit: str,
    runs: list[float],
    env: dict,
    *,
    target: str = "",
    meets: bool | None = None,
    notes: str = "",
    extra: dict | None = None,
) -> dict:
    """A figure from its repeated measurements (median, spread); ratio filled in later."""
    vals = [float(v) for v in runs if v is not None]
    med = statistics.median(vals) if vals else float("nan")
    spread = (max(vals) - min(vals)) / med if vals and med else float("nan")
    return {
        "name": name,
        "group": group,
        "unit": unit,
        "median": med,
        "runs": vals,
        "spread": spread,
        "load": env.get("load1", []),
        "cpu": env.get("cpu", {}),
        "ratio": None,
        "ratio_of": "",
        "target": target,
        "meets": meets,
        "notes": notes,
        "extra": extra or {},
    }


class Probe:
    """The machine's state over a measurement: 1-minute load before/after, CPU shares."""

    def __init__(self) -> None:
        self.l0 = load1()
        self.cpu = CpuStat()

    def env(self) -> dict:
        """{"load1": [before, after], "cpu": {"busy", "idle", "steal"}}."""
        return {"load1": [round(self.l0, 2), round(load1(), 2)], "cpu": self.cpu.shares()}


def repeat(fn: Callable[[], float], n: int) -> tuple[list[float], dict]:
    """Call fn n times; its return values and the machine's state over the calls."""
    probe = Probe()
    vals = [fn() for _ in range(n)]
    return vals, probe.env()


def run_child(args: list[str], timeout: float = 600.0) -> dict:
    """Run `python bench/run.py --child ...` in a fresh process; its JSON answer.

    A fresh process gives honest peak memory and keeps one measurement's garbage
    (and MuJoCo's buffers) out of the next.
    """
    cmd = [sys.executable, str(BENCH_DIR / "run.py"), "--child", *args]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    if res.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed ({res.returncode}): {res.stderr[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


class CpuStat:
    """Machine-wide CPU shares over an interval from /proc/stat: busy, idle and steal.

    steal is time the hypervisor gave this VM's CPUs to someone else: on a shared
    virtual machine it is what makes wall-clock figures noisy, so each figure records it.
    """

    def __init__(self) -> None:
        self.t0 = self._read()

    @staticmethod
    def _read() -> list[int]:
        with open("/proc/stat") as f:
            return [int(x) for x in f.readline().split()[1:]]

    def shares(self) -> dict[str, float]:
        """{"busy", "idle", "steal"} fractions of all CPU time since construction."""
        t1 = self._read()
        d = [b - a for a, b in zip(self.t0, t1, strict=False)]
        total = sum(d) or 1
        idle = d[3] + d[4]
        steal = d[7] if len(d) > 7 else 0
        return {
            "busy": round((total - idle - steal) / total, 3),
            "idle": round(idle / total, 3),
            "steal": round(steal / total, 3),
        }
