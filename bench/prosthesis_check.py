"""The prosthesis check: walks with a prosthesis beside the intact walk (docs/prosthesis.md).

    .venv/bin/python bench/prosthesis_check.py INTACT_BAG BAG [BAG...] [--side left]

For each bag: the walk's figures (fell at, distance, the pelvis's largest distance from the
intact walk's at the same tick) and
robian_control.prosthesis_gait's prosthetic / sound figures (the intact bag's with --side as
the "prosthetic" side); then, per bag, each figure's difference from the intact walk's and
whether it is within TOLERANCE (robian_control.prosthesis_check, shared with `robian bag
report BAG --compare INTACT`). Prints markdown tables (docs/prosthesis.md's). Exit 0.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

# the check itself is robian_control's, shared with `robian bag report BAG --compare INTACT`
from robian_control.prosthesis_check import FIGS, TOLERANCE, figures, pelvis_off_mm, within

__all__ = ["FIGS", "TOLERANCE", "figures", "pelvis_off_mm", "within"]


def _fmt(v: float, digits: int) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.{digits}f}"


def row(name: str, f: dict) -> str:
    """One markdown row of a bag's figures."""
    p, s = f["pros"]["prosthetic"], f["pros"]["sound"]
    fell = "no" if f["fell_at_s"] is None else f"{f['fell_at_s']:.2f}"
    cells = [name, fell, _fmt(f["distance_m"], 3), f"{p['stances']}/{s['stances']}"]
    for k, d in zip(FIGS, (2, 2, 3, 1, 2), strict=True):
        cells.append(f"{_fmt(p[k], d)} / {_fmt(s[k], d)}")
    cells.append(f"{_fmt(p['peak_ankle_power_w'], 0)} / {_fmt(s['peak_ankle_power_w'], 0)}")
    return "| " + " | ".join(cells) + " |"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("intact", type=Path)
    ap.add_argument("bags", type=Path, nargs="+")
    ap.add_argument("--side", default="left", choices=("left", "right"))
    a = ap.parse_args()
    ref = figures(a.intact, a.side)
    head = (
        "| run | fell at [s] | distance [m] | stances P/S | stance time P/S [s] | "
        "GRF peak P/S [BW] | step P/S [m] | ankle range P/S [deg] | push-off P/S [J] | "
        "peak ankle power P/S [W] |"
    )
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    print(row(f"intact ({a.intact.name})", ref))
    verdicts = []
    for bag in a.bags:
        f = figures(bag, a.side)
        print(row(bag.name, f))
        verdicts.append((bag.name, *within(ref, f)))
    print()
    for (name, ok, off), bag in zip(verdicts, a.bags, strict=True):
        mm, at = pelvis_off_mm(a.intact, bag)
        where = "never 1 cm off" if at is None else f"1 cm off at {at:.2f} s"
        print(f"{name}: pelvis up to {mm:.1f} mm off the intact walk's ({where})")
        print(f"  {'within the tolerance' if ok else 'outside: ' + '; '.join(off)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
