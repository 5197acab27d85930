"""`robian study plot STORE`: a stored study (robian_control.study_store) as pictures.

- stability_map.png: of a study of bodies (it varies body.mass or body.height, and no --x /
  --y is given), the body map of robian_control.study_map (height x mass, friction as the
  marker, body-mass index lines); else each run at its values of two dimensions (--x, --y;
  default the first two numeric ones), a filled circle if it stood the whole run and a
  cross if it fell, the cross's colour the time of the fall, the nominal run ringed.
- <figure>_vs_<dimension>.png: each outcome figure (forward distance, lateral drift, max
  tilt, fall time) against each numeric dimension, stood and fell marked as on the map.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from robian_control.report.common import _plt, _save, readable
from robian_control.study import StudyRow, with_prosthesis
from robian_control.study_map import BODY_KEYS, draw_stability_map
from robian_control.study_store import DEFINITION_FILE, read_runs
from robian_msgs_py.cli.common import UsageError, parser
from robian_sim.params import load_params

#: outcome column -> the axis label a reader sees
FIGURES = {
    "distance_m": "forward distance walked [m]",
    "lateral_m": "lateral drift, + left [m]",
    "max_tilt_deg": "largest trunk tilt [deg]",
    "fell_at_s": "time of the fall [s]",
}
#: A study with a prosthesis (its runs' rows carry these, study_trace.PROSTHESIS_FIELDS):
#: drawn when a run has the figure (a walk that fell before a complete prosthetic stance
#: has none, and is not drawn at a made-up value).
PROSTHESIS_FIGURES = {
    "push_off_p_j": "prosthetic ankle push-off work per stance [J]",
    "si_grf_peak_pct": "GRF peak symmetry index, prosthetic against sound [%]",
    "si_stance_time_pct": "stance time symmetry index [%]",
}


def _axis(key: str) -> str:
    units = {
        "body.mass": " [kg]",
        "body.height": " [m]",
        "contact.friction": " [-]",
        "prosthesis.stiffness": " [N m/rad]",
        "prosthesis.damping": " [N m s/rad]",
    }
    return readable(key).replace(".", " ") + units.get(key, "")


def numeric_dimensions(runs: list[dict[str, Any]]) -> list[str]:
    """The dimension keys of a store whose values are numbers, in column order."""
    keys = [k[4:] for k in (runs[0] if runs else {}) if k.startswith("dim:")]
    return [k for k in keys if any(isinstance(r[f"dim:{k}"], float) for r in runs)]


def _value(run: dict[str, Any], key: str, nominal: dict[str, float]) -> float | None:
    v = run.get(f"dim:{key}")
    return v if isinstance(v, float) else nominal.get(key)


def stability_map(runs: list[dict[str, Any]], x: str, y: str, path: Path, nominal: dict) -> None:
    """Draw the stands/falls map of runs over dimensions x and y into path (PNG)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ok = [r for r in runs if r["status"] == "ok"]
    stood = [r for r in ok if r["fell_at_s"] is None]
    fell = [r for r in ok if r["fell_at_s"] is not None]
    if stood:
        ax.scatter(
            [_value(r, x, nominal) for r in stood], [_value(r, y, nominal) for r in stood],
            marker="o", color="tab:green", label=f"stands ({len(stood)})",
        )  # fmt: skip
    if fell:
        sc = ax.scatter(
            [_value(r, x, nominal) for r in fell], [_value(r, y, nominal) for r in fell],
            c=[r["fell_at_s"] for r in fell], cmap="autumn", marker="X", s=60,
            label=f"falls ({len(fell)})",
        )  # fmt: skip
        fig.colorbar(sc, ax=ax, label="time of the fall [s]")
    base = [r for r in ok if r["label"] == "(nominal)"]
    if base:
        ax.scatter(
            [_value(base[0], x, nominal)], [_value(base[0], y, nominal)],
            s=220, facecolors="none", edgecolors="k", label="nominal run",
        )  # fmt: skip
    ax.set_xlabel(_axis(x))
    ax.set_ylabel(_axis(y))
    ax.set_title(f"Does the walk stand? {len(stood)} of {len(ok)} runs stand")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    _save(fig, path)


def figure_against(runs: list, key: str, figure: str, path: Path, nominal: dict) -> None:
    """Draw one outcome figure of runs against dimension key into path (PNG)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for fell, style in ((False, dict(marker="o", color="tab:green", label="stands")),
                        (True, dict(marker="X", color="tab:red", label="falls"))):  # fmt: skip
        pts = [
            (_value(r, key, nominal), r[figure])
            for r in runs
            if r["status"] == "ok" and (r["fell_at_s"] is not None) == fell
            and r.get(figure) is not None and _value(r, key, nominal) is not None
        ]  # fmt: skip
        if pts:
            ax.scatter(*zip(*pts, strict=True), **style)
    label = {**FIGURES, **PROSTHESIS_FIGURES}[figure]
    ax.set_xlabel(_axis(key))
    ax.set_ylabel(label)
    ax.set_title(f"{label.split(' [')[0]} against {_axis(key).split(' [')[0]}")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, path)


def plot_store(store: Path, out: Path, x: str | None = None, y: str | None = None) -> list[Path]:
    """Every picture of the study in store, written into out; returns the files.

    x, y: the map's dimensions (None: the first two numeric ones). ValueError naming the
    known dimensions for an unknown one.
    """
    runs = read_runs(store)
    dims = numeric_dimensions(runs)
    for k in (x, y):
        if k is not None and k not in dims:
            raise ValueError(f"{k!r} is no numeric dimension of this study; known: {dims}")
    params = load_params()
    choice = _definition(store).get("prosthesis")
    if choice:  # the nominal run's prosthesis (study --prosthesis): its section's numbers
        params = with_prosthesis(params, choice)
    nominal = {k: _leaf(params, k) for k in dims}
    out.mkdir(parents=True, exist_ok=True)
    files = []
    if x is None and y is None and any(k in BODY_KEYS for k in dims):
        files.append(out / "stability_map.png")
        ok = [StudyRow.from_record(r) for r in runs if r["status"] == "ok"]
        draw_stability_map(ok, files[-1])
        x = y = ""  # drawn
    x = x if x is not None else next((d for d in dims if d != y), None)
    y = y if y is not None else next((d for d in dims if d != x), None)
    if x and y and x != y:
        files.append(out / "stability_map.png")
        stability_map(runs, x, y, files[-1], nominal)
    fell = any(r["status"] == "ok" and r["fell_at_s"] is not None for r in runs)
    shown = list(FIGURES) + [
        f for f in PROSTHESIS_FIGURES if any(r.get(f) is not None for r in runs)
    ]
    for key in dims:
        for figure in shown:
            if figure == "fell_at_s" and not fell:
                continue  # no run fell: nothing to draw
            files.append(out / f"{figure}_vs_{key.replace('.', '_')}.png")
            figure_against(runs, key, figure, files[-1], nominal)
    return files


def _definition(store: Path) -> dict[str, Any]:
    """The store's study.json (how the study was asked for; {} if there is none)."""
    root = Path(store) if Path(store).is_dir() else Path(store).parent  # DIR or its runs.csv
    try:
        return json.loads((root / DEFINITION_FILE).read_text())
    except (OSError, ValueError):
        return {}


def _leaf(params: dict, key: str) -> float | None:
    node: Any = params
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return float(node) if isinstance(node, (int, float)) and math.isfinite(node) else None


def main(argv: list[str], prog: str) -> int:
    """Entry point of `robian study plot`; returns the exit status."""
    p = parser(prog, "Draw a stored study: a stability map and each figure per dimension.")
    p.add_argument("store", type=Path, help="the study's --store directory")
    p.add_argument("--x", help="the map's horizontal dimension (default: the first)")
    p.add_argument("--y", help="the map's vertical dimension (default: the second)")
    p.add_argument("--out", type=Path, help="write the PNGs here (default: STORE)")
    args = p.parse_args(argv)
    try:
        files = plot_store(args.store, args.out or args.store, args.x, args.y)
    except (FileNotFoundError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    for f in files:
        print(f)
    return 0
