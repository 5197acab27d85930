"""Where a lockstep tick's wall time goes in the DDS graph, read from its bag.

    python bench/tick_timeline.py BAG [--skip S] [--json FILE]

In lockstep every message of tick k carries the tick's sim time as its log time, and the
recorder stores each message's DDS source timestamp (the wall time its publisher wrote
it: robian_msgs_py.record_core.write_message) as the MCAP publish time. So for every tick
the publish times, relative to the tick's /clock, show the chain sim_node -> gse_node ->
zmp_controller -> gait_player -> sim_node hop by hop, without the recorder's own lag.
Prints, per topic, the median / p90 offset [us] from the tick's /clock, ordered by median,
and the tick period (/clock to the next /clock). Ticks of the first S seconds (default
0.5: start-up, discovery) are skipped. Read with the bench's load: each hop is a wake-up
of another process on a 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path

from mcap.reader import make_reader

CLOCK = "/clock"


def _quantile(values: list[float], q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, int(q * len(s)))]


def timeline(bag: Path, skip_s: float = 0.5) -> dict:
    """Per topic the offsets [us] of its publish time from its tick's /clock, and the
    tick period [us]; bag: a lockstep bag directory (or .mcap file)."""
    files = sorted(bag.glob("*.mcap")) if bag.is_dir() else [bag]
    if not files:
        raise FileNotFoundError(f"{bag}: no .mcap file")
    ticks: dict[int, dict[str, int]] = defaultdict(dict)
    for f in files:
        with open(f, "rb") as fh:
            for _, channel, message in make_reader(fh).iter_messages():
                if channel.topic == "/diagnostics":  # not stamped by tick
                    continue
                ticks[message.log_time].setdefault(channel.topic, message.publish_time)
    stamps = sorted(t for t, row in ticks.items() if CLOCK in row)
    if len(stamps) < 3:
        raise ValueError(f"{bag}: fewer than 3 ticks with {CLOCK}")
    t0 = stamps[0] + int(skip_s * 1e9)
    stamps = [t for t in stamps if t >= t0]
    offsets: dict[str, list[float]] = defaultdict(list)
    period = []
    for a, b in zip(stamps, stamps[1:], strict=False):
        base = ticks[a][CLOCK]
        for topic, pub in ticks[a].items():
            offsets[topic].append((pub - base) / 1e3)
        period.append((ticks[b][CLOCK] - base) / 1e3)
    rows = {
        topic: {
            "median_us": statistics.median(v),
            "p90_us": _quantile(v, 0.9),
            "ticks": len(v),
        }
        for topic, v in offsets.items()
    }
    return {
        "bag": str(bag),
        "ticks": len(period),
        "period_median_us": statistics.median(period),
        "period_p90_us": _quantile(period, 0.9),
        "topics": dict(sorted(rows.items(), key=lambda kv: kv[1]["median_us"])),
    }


def main(argv: list[str] | None = None) -> int:
    """Print the timeline of a bag's ticks; 0, or 2 on a bad bag."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bag", type=Path)
    ap.add_argument("--skip", type=float, default=0.5, help="seconds of ticks to skip [s]")
    ap.add_argument("--json", type=Path, help="also write the figures here")
    args = ap.parse_args(argv)
    try:
        out = timeline(args.bag, args.skip)
    except (OSError, ValueError) as exc:
        print(f"tick_timeline: error: {exc}", file=sys.stderr)
        return 2
    print(f"{out['bag']}: {out['ticks']} ticks; publish time after the tick's {CLOCK} [us]")
    print(f"  {'topic':<34} {'median':>8} {'p90':>8}")
    for topic, r in out["topics"].items():
        print(f"  {topic:<34} {r['median_us']:8.0f} {r['p90_us']:8.0f}")
    print(
        f"  {'tick period (next /clock)':<34} {out['period_median_us']:8.0f} "
        f"{out['period_p90_us']:8.0f}"
    )
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
