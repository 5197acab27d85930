"""A walk with a prosthesis beside the intact walk: the figures, their tolerance, the verdicts.

One implementation for `bench/prosthesis_check.py INTACT BAG...` and `robian bag report BAG
--compare INTACT` (robian_control.report.fig_prosthesis): each bag's walk and prosthesis
figures (evaluation.summarize; the intact bag read with the prosthetic side named, as it has
no prosthesis of its own), every figure's difference from the intact walk's against
TOLERANCE, and the pelvis's largest distance from the intact walk's at the same tick.

TOLERANCE is what "gives the intact walk's figures" means for the "ideal" prosthesis check
(docs/prosthesis.md): an ideal prosthesis is the removed segment's mass and inertia with its
joint following the gait's law, so its walk should differ from the intact one only by what
the swap of actuators does.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from robian_control import evaluation
from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py.decoded import read_decoded

#: What "gives the intact walk's figures" means here: per figure, the largest difference
#: from the intact walk allowed, absolute (in the figure's unit) or relative [-].
TOLERANCE: dict[str, tuple[str, float]] = {
    "distance_m": ("abs", 0.05),  # 5 cm over a 1.1 m walk
    "stance_time_s": ("abs", 0.05),  # 25 control ticks
    "grf_peak_bw": ("rel", 0.10),
    "step_length_m": ("abs", 0.02),
    "ankle_range_deg": ("abs", 3.0),
    "push_off_work_j": ("rel", 0.25),
}
#: The per-side figures checked (prosthesis_gait.SideGait's), in table order.
FIGS = ("stance_time_s", "grf_peak_bw", "step_length_m", "ankle_range_deg", "push_off_work_j")
#: What a reader sees for each checked figure: (name, unit of an absolute tolerance).
LABELS: dict[str, tuple[str, str]] = {
    "outcome": ("outcome", ""),
    "distance_m": ("distance walked", "m"),
    "stance_time_s": ("stance time", "s"),
    "grf_peak_bw": ("GRF peak", "BW"),
    "step_length_m": ("step length", "m"),
    "ankle_range_deg": ("ankle range", "deg"),
    "push_off_work_j": ("push-off work", "J"),
}


def figures(bag: Path, side: str) -> dict[str, Any]:
    """The walk's and the prosthesis figures of bag: fell_at_s [s] (None: no fall),
    distance_m and lateral_m [m], stands, and pros (prosthesis_gait.prosthesis_figures' dict;
    side "left" | "right" is read as the prosthetic one when the bag's parameter file has no
    prosthesis, e.g. the intact walk)."""
    s = evaluation.summarize(Path(bag), prosthetic_side=side)
    return {
        "fell_at_s": s.fell_at_s,
        "distance_m": s.distance_m,
        "lateral_m": s.lateral_drift_m,
        "stands": s.stands_at_end,
        "pros": s.prosthesis,
    }


def verdicts(ref: dict[str, Any], f: dict[str, Any]) -> list[dict[str, Any]]:
    """Each checked figure of f (figures()) against the intact walk's ref: {"figure" (a key
    of LABELS), "label" (its name and unit for a reader), "side" ("" for the walk's),
    "intact", "value", "difference" (value - intact, in the figure's unit), "relative"
    (difference / |intact|, None for intact 0), "tolerance" ("0.05 m", "10 %"...), "within"
    (True / False; None where either walk has no such figure)}; the first entry is the
    outcome (stands or falls in both)."""
    out = [
        {
            "figure": "outcome",
            "label": "outcome",
            "side": "",
            "intact": "falls" if ref["fell_at_s"] is not None else "stands",
            "value": "falls" if f["fell_at_s"] is not None else "stands",
            "difference": None,
            "relative": None,
            "tolerance": "the same",
            "within": (ref["fell_at_s"] is None) == (f["fell_at_s"] is None),
        }
    ]
    pairs = [("distance_m", "", ref["distance_m"], f["distance_m"])]
    for k in FIGS:
        for which in ("prosthetic", "sound"):
            pairs.append((k, which, ref["pros"][which][k], f["pros"][which][k]))
    for name, which, a, b in pairs:
        kind, tol = TOLERANCE[name]
        ok = math.isfinite(a) and math.isfinite(b)
        diff = b - a if ok else None
        rel = diff / abs(a) if ok and a != 0 else None
        off = (
            None if diff is None else abs(diff) if kind == "abs" else abs(diff) / max(abs(a), 1e-9)
        )
        label, unit = LABELS[name]
        out.append(
            {
                "figure": name,
                "label": f"{label} [{unit}]",
                "side": which,
                "intact": a if math.isfinite(a) else None,
                "value": b if math.isfinite(b) else None,
                "difference": diff,
                "relative": rel,
                "tolerance": f"{tol:g} {unit}" if kind == "abs" else f"{100 * tol:g} %",
                "within": None if off is None else bool(off <= tol),
            }
        )
    return out


def within(
    ref: dict[str, Any], f: dict[str, Any], readable: bool = False
) -> tuple[bool, list[str]]:
    """Whether f gives ref's figures within TOLERANCE, and the figures that do not (a figure
    one walk has and the other has not counts as outside), named by their keys (readable:
    by LABELS' names, for a report)."""
    out = []
    for v in verdicts(ref, f):
        what = LABELS[v["figure"]][0] if readable else v["figure"]
        name = f"{v['side']} {what}".strip()
        if v["figure"] == "outcome":
            if not v["within"]:
                out.append("fell" if v["value"] == "falls" else "stood")
        elif v["within"] is None:
            if (v["intact"] is None) != (v["value"] is None):
                out.append(f"{name} n/a")
        elif not v["within"]:
            out.append(f"{name} {v['intact']:.3g} -> {v['value']:.3g}")
    return not out, out


def pelvis_path(bag: Path) -> np.ndarray:
    """The pelvis positions [m] of bag's /odom, tick by tick."""
    odom = read_decoded(Path(bag), {contract.ODOM.name})[contract.ODOM.name]
    return np.array([cv.odometry_arrays(m)[0] for m in odom])


def pelvis_off_mm(ref: Path, bag: Path) -> tuple[float, float | None]:
    """The largest distance [mm] between the pelvis of bag and ref's at the same tick, and
    the time [s] it first exceeded 1 cm (None: never), over the ticks both have."""
    a, b = pelvis_path(ref), pelvis_path(bag)
    n = min(len(a), len(b))
    d = np.linalg.norm(a[:n] - b[:n], axis=1)
    over = np.flatnonzero(d > 0.01)
    rate = contract.CONTROL_RATE_HZ
    return float(d.max() * 1e3), (float(over[0] / rate) if len(over) else None)


def rms_differences(
    t_a: np.ndarray, a: np.ndarray, t_b: np.ndarray, b: np.ndarray, until_s: float | None
) -> np.ndarray:
    """Per column, the RMS of b - a [the columns' unit] over the samples of a (N, C) at
    stamps t_a [ns] and b (M, C) at t_b [ns] that share a stamp, up to until_s [s] (None:
    all of them; e.g. the first fall of the two walks, after which a difference is the
    fall's). NaN per column when no stamp is shared."""
    pos = {int(s): i for i, s in enumerate(t_b)}
    ia = [i for i, s in enumerate(t_a) if int(s) in pos]
    ib = [pos[int(t_a[i])] for i in ia]
    ia_, ib_ = np.array(ia, dtype=int), np.array(ib, dtype=int)
    if until_s is not None and len(ia_):
        keep = np.asarray(t_a)[ia_] * 1e-9 <= until_s
        ia_, ib_ = ia_[keep], ib_[keep]
    if not len(ia_):
        return np.full(np.asarray(a).shape[1], np.nan)
    d = np.asarray(b, dtype=float)[ib_] - np.asarray(a, dtype=float)[ia_]
    return np.sqrt(np.mean(d**2, axis=0))
