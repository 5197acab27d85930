"""Markdown table of a `robian bench --json` result (for bench/README.md).

    python bench/table.py RESULT.json [MORE.json ...]

One row per figure: median, spread over the runs, n, the ratio to the same run's
physics-only baseline, the target and whether it was met, the 1-minute load average
before -> after and the CPU share stolen by the hypervisor during the figure.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _fmt(x) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        if x != x:  # NaN
            return "n/a"
        return f"{x:.3g}" if abs(x) < 1e5 else f"{x:.3e}"
    return str(x)


def table(result: dict) -> str:
    """The figures of one result as a markdown table, with a header line on the machine."""
    m = result["machine"]
    b = result["baseline"]
    code = m.get("code", {})
    lines = [
        f"Machine: {m['nproc']} x {m['cpu_model']}, Python {m['python']}, MuJoCo "
        f"{m['mujoco']}; load average at start {m['loadavg'][0]:.2f} / {m['loadavg'][1]:.2f} "
        f"/ {m['loadavg'][2]:.2f}, at end {result['loadavg_end'][0]:.2f}; {m['time_utc']}; "
        f"code {code.get('commit', '?')} ({code.get('tree', '?')})"
        + (f", edited: {', '.join(code['edited'])}" if code.get("edited") else ""),
        "",
        f"Baseline (ratio = 1): {b['what']}: {b['rtf']:.3g}x real time, {b['tick_us']:.0f} us "
        f"per tick (load {b['load1'][0]}, steal {b['cpu']['steal']:.0%}).",
        "",
        "| figure | median | unit | spread | n | ratio | target | met | load | steal |",
        "|---|---:|---|---:|---:|---:|---|---|---|---:|",
    ]
    for f in result["figures"]:
        met = {True: "yes", False: "**no**", None: ""}[f["meets"]]
        load = f"{f['load'][0]}->{f['load'][1]}" if f["load"] else ""
        lines.append(
            f"| {f['name']} | {_fmt(f['median'])} | {f['unit']} | {f['spread']:.0%} | "
            f"{len(f['runs'])} | {_fmt(f['ratio'])} | {f['target']} | {met} | {load} | "
            f"{f['cpu'].get('steal', 0):.0%} |"
        )
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    """Print the table of each result file."""
    for p in argv:
        print(table(json.loads(Path(p).read_text())))
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
