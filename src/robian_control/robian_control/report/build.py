"""build_report: every figure the bag's topics allow, summary.json and index.html.

The figures' catalogue (FIGURES: captions in index order; FIGURE_FUNCS: drawing
functions) is here; each figure lives in its own module of this package.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robian_control.evaluation import (
    CYCLES_S,
    read_run_state,
    realtime_verdict,
    summarize,
    timing_of,
)
from robian_control.report.bag import BagData, FigureSkipped, ReportError
from robian_control.report.fig_base import fig_base
from robian_control.report.fig_comparison import COMPARISON_CAPTION, fig_comparison, run_label
from robian_control.report.fig_coupling import fig_wrench_embedded, fig_wrench_inwalk
from robian_control.report.fig_equivalence import fig_equivalence_forces, fig_equivalence_moments
from robian_control.report.fig_ground_reaction import fig_ground_reaction
from robian_control.report.fig_human import fig_human_likeness, fig_moving_masses
from robian_control.report.fig_joints import (
    CYCLE_STAGE_TOL_S,
    fig_gait_cycles,
    fig_joint_kinetics,
)
from robian_control.report.fig_prosthesis import CAPTION as PROSTHESIS_CAPTION
from robian_control.report.fig_prosthesis import compare_prosthesis, intact_of
from robian_control.report.fig_rppp import fig_rppp_motions
from robian_control.report.fig_tracking import fig_tracking
from robian_control.report.fig_zmp import fig_zmp
from robian_control.report.index import render_index
from robian_msgs_py import contract
from robian_msgs_py.decoded import read_decoded

#: Every figure the report knows, in index order, with its caption.
FIGURES: dict[str, str] = {
    "wrench_embedded": (
        "Embedded upper body: the six components of the wrench of the lower limbs on the "
        "upper part at the embedding point, in the paper's axes (x forward, y up, z right), "
        "and the coupling fits of paper eq. 1 as fitted by least squares with an intercept: "
        "Mx = k1 Fz + c1 and Mz = k2 Fx + c2 (the paper writes them through the origin; the "
        "intercepts say how far the data are from that). Topic /torso/wrench."
    ),
    "wrench_inwalk": (
        "The same interaction measured in the walking manikin (it includes the inertial "
        "effects of the moving pelvis that embedding ignores), paper axes, with the same "
        "fits. Topic /torso/wrench/in_walk."
    ),
    "equivalence_forces": (
        "Realistic upper body versus RPPP: forces, paper axes (paper Fig. 6). The RPPP's "
        "wrench is measured in MuJoCo on the embedded RPPP driven along the recorded GSE "
        "joint laws, not recomputed from the GSE's equations."
    ),
    "equivalence_moments": (
        "Realistic upper body versus RPPP: moments, paper axes (paper Fig. 7). Paper My "
        "is a GSE input; Mx and Mz follow from the couplings."
    ),
    "rppp_motions": (
        "RPPP joint motions q1 (rotation) and q2..q4 (forward, vertical, lateral sliders) "
        "with their strokes (dash-dot), velocities and accelerations (paper Fig. 8). Red "
        "shading: the ticks where the executed command sits at a stroke limit (the GSE law "
        "asked for more than the stroke; the count is in the panel's title; the controller "
        "limits the slider commands 10 mm inside the stroke, so the held command sits below "
        "the dash-dot line and the measured mass overshoots it by a few mm). Accelerations: "
        "thin, as recorded (differences of one tick amplify noise and contact impacts); "
        "thick, low-passed (4th-order Butterworth, zero phase, cut-off in the legend). "
        "Right: the actuator loads the masses need for these motions, from the low-passed "
        "accelerations: each slider F = m a, the vertical one F = m (a + g) as it also holds "
        "its mass against gravity (m: the slider's mass, paper Table I's m3, m4, m5, in the "
        "panel's label), and the rotation \u03c4 = I \u03b1 with I = Iy + m3 q2\u00b2 + "
        "m5 q4\u00b2 (the sliders' masses move away from the axis). They leave out the "
        "platform's own motion with the walking pelvis; thin grey: the loads the simulator's "
        "actuators applied (joint efforts), which include it. The peaks are in summary.json."
    ),
    "moving_masses": (
        "The moving masses within their strokes: the three RPPP sliders' measured positions "
        "and executed commands against their strokes (dash-dot) and the ZMP controller's "
        "command limit 10 mm inside them (dotted; red shading: the command at it), "
        "the least margin to the stroke in each panel's title; right: the forces their "
        "servos applied in the simulator (joint efforts; the vertical one also holds its "
        "mass against gravity)."
    ),
    "zmp": (
        "ZMP with the outline of the supporting sole(s) (paper Fig. 9): top view, x and y "
        "against the outline's extent over time, and the signed margin to the outline "
        "(positive inside). The outline is the convex hull of the loaded soles of the "
        "walking model, placed by forward kinematics from the measured pelvis pose and "
        "joint angles. Three ZMPs are drawn: the ground truth from the measured foot "
        "wrenches, the same low-passed as the controller low-passes its own (the summary's "
        "figure), and the controller's estimate from its leg odometry (/zmp/filtered, "
        "raw /zmp faint) when recorded. Grey lines: support switches (a foot's heel strike "
        "or toe-off). The summary's ZMP margin is the share of the supported ticks (and of "
        "the walking cycles) in which the low-passed ground-truth ZMP lies at least 10 mm "
        "inside the outline (the title gives it and the worst margin). Every margin dips at "
        "the support switches: the outline jumps when a foot is loaded or unloaded while "
        "the ZMP moves continuously, and a low-passed ZMP lags behind the jump."
    ),
    "ground_reaction": (
        "Ground reaction per foot in body weights (BW) in the sole frame (normal; fore-aft, "
        "+ forward; lateral, + left), heel strikes and toe-offs from the load threshold "
        "with hysteresis and minimum stance and swing times, and left/right symmetry. Each "
        "stance's peak normal force is marked and compared with the 1.1-1.2 BW of the two "
        "humps of human walking on force plates: the simulated feet are rigid, so heel "
        "strikes make short impact peaks far above that range."
    ),
    "joint_kinetics": (
        "Sagittal joint angles, moments (joint efforts) and powers (effort x velocity) per "
        "kg of body mass, as gait labs plot them: hip and knee flexion, ankle dorsiflexion "
        "positive; hip and knee extensor, ankle plantarflexor moments positive; power "
        "positive when generated. Stages of the schedule shaded. The walking pattern "
        "(footsteps by inverse kinematics, the default) carries the swing foot level, so in "
        "swing the ankle dorsiflexes by as much as the shank leans back, more than a human "
        "ankle does (the human gait law's peak is 20 deg, in terminal stance); where an "
        "angle passes the model's joint range, the bound is drawn dash-dot."
    ),
    "gait_cycles": (
        "The same sagittal curves over the normalised gait cycle (0-100 %, heel strike to "
        "the next heel strike of the same foot; thin: each complete cycle, thick: their "
        "mean, the legend says how many; dashed: the commanded angle), with the mean "
        "toe-off, as gait labs report them. Only the cycles of the established walking are "
        "averaged: those that start and end within the schedule's cycles stage "
        f"({CYCLES_S[0]:g}-{CYCLES_S[1]:g} s, give or take {CYCLE_STAGE_TOL_S:g} s), not "
        "the launch's or the stop's steps. Events from the foot "
        "load with hysteresis and minimum stance and swing times, so a chattering contact "
        "makes no extra cycle."
    ),
    "human_likeness": (
        "The legs against the human laws they copy: per leg joint (hip and knee flexion, "
        "ankle dorsiflexion positive), the walked angle over the run (black) and the "
        "normative human law over each whole gait period of the established walking "
        f"({CYCLES_S[0]:g}-{CYCLES_S[1]:g} s, dashed), with the correlation r and the RMS "
        "difference over those cycles in the legend: the pairing of the walk summary's "
        "human-likeness (its figures average both legs)."
    ),
    "tracking": (
        "Joint tracking: the command of tick k against the measured position at tick k+1 "
        "(leg, upper body and RPPP commands, whichever the run has)."
    ),
    "base": (
        "The walk (paper Fig. 10): the pelvis (floating base) from the simulator's ground "
        "truth: forward and lateral position, height relative to standing, and tilt from "
        "the vertical with the 30 deg fall limit."
    ),
}


#: The heading a reader sees for each figure (index.html), the paper's names where the
#: paper has the figure; FIGURES' keys stay the file names and summary.json's keys.
TITLES: dict[str, str] = {
    "wrench_embedded": "Fig. 3: torso wrench of the embedded upper body and its couplings",
    "wrench_inwalk": "Fig. 3 in the walk: torso wrench measured in the walking manikin",
    "equivalence_forces": "Fig. 6: equivalence of the RPPP and the realistic upper body, forces",
    "equivalence_moments": "Fig. 7: equivalence of the RPPP and the realistic upper body, moments",
    "rppp_motions": "Fig. 8: RPPP motions",
    "moving_masses": "The moving masses within their strokes, and their servo forces",
    "zmp": "Fig. 9: ZMP and the support polygon",
    "ground_reaction": "Ground reaction forces and gait events",
    "joint_kinetics": "Sagittal joint angles, moments and powers over time",
    "gait_cycles": "Sagittal joint curves over the gait cycle",
    "human_likeness": "The legs against the human laws they copy",
    "tracking": "Joint tracking",
    "base": "Fig. 10: the walk, pelvis position and tilt",
    "comparison": "Runs compared",
    "prosthesis_compare": "The prosthesis against the intact walk: torso wrench and RPPP strokes",
    "walk_summary": "Walk summary",
}


#: Figure name -> drawing function, in index order (FIGURES has the captions).
FIGURE_FUNCS: dict[str, Callable[[BagData, Path], dict]] = {
    "wrench_embedded": fig_wrench_embedded,
    "wrench_inwalk": fig_wrench_inwalk,
    "equivalence_forces": fig_equivalence_forces,
    "equivalence_moments": fig_equivalence_moments,
    "rppp_motions": fig_rppp_motions,
    "moving_masses": fig_moving_masses,
    "zmp": fig_zmp,
    "ground_reaction": fig_ground_reaction,
    "joint_kinetics": fig_joint_kinetics,
    "gait_cycles": fig_gait_cycles,
    "human_likeness": fig_human_likeness,
    "tracking": fig_tracking,
    "base": fig_base,
}


@dataclass
class Report:
    """What build_report wrote: figure name -> PNG path, skipped name -> reason, summary."""

    out: Path
    figures: dict[str, Path]
    skipped: dict[str, str]
    summary: dict[str, Any]

    @property
    def summary_path(self) -> Path:
        """summary.json."""
        return self.out / "summary.json"

    @property
    def index_path(self) -> Path:
        """index.html."""
        return self.out / "index.html"


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    return x


def build_report(
    bag: str | Path,
    out: str | Path,
    only: list[str] | None = None,
    log=print,
    compare: list[Path] | None = None,
) -> Report:
    """Write every figure the bag's topics allow, summary.json and index.html into out.

    bag: rosbag2 directory or .mcap file; out: output directory (created); only: a
    subset of FIGURES to draw (default all); log: progress printer (None: quiet);
    compare: other runs' bags, drawn with this one in comparison.png and tabulated.
    Raises ReportError if the bag cannot be read at all, or a compared bag has no walk
    summary; a figure that cannot be drawn is skipped with its reason in the summary and
    the index.
    """
    names = list(FIGURES) if only is None else list(only)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ValueError(f"unknown figures {unknown}; known: {', '.join(FIGURES)}")
    data = BagData(bag)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    log = log or (lambda *_: None)
    figures: dict[str, Path] = {}
    skipped: dict[str, str] = {}
    numbers: dict[str, Any] = {}
    for name in names:
        try:
            numbers[name] = FIGURE_FUNCS[name](data, out)
            figures[name] = out / f"{name}.png"
            log(f"  {name}.png")
        except FigureSkipped as exc:
            skipped[name] = str(exc)
            log(f"  {name}: skipped ({exc})")
        except Exception as exc:  # noqa: BLE001 - one broken figure must not lose the others
            skipped[name] = f"failed: {type(exc).__name__}: {exc}"
            log(f"  {name}: FAILED ({type(exc).__name__}: {exc})")
    # the run's state first (completed, or aborted and why), then its real-time verdict
    run = read_run_state(Path(bag))
    run_d = {**asdict(run), "aborted": run.aborted, "line": run.line()}
    run_d["no_verdict"] = run.no_verdict() if run.aborted else None
    summary: dict[str, Any] = {
        "run": run_d,
        "realtime_verdict": None,
        "bag": str(Path(bag)),
        "model": data.model_kind(),
        "topics": {t: len(m) for t, m in sorted(data.msgs.items())},
    }
    walk = None
    try:
        walk = summarize(Path(bag))
        summary["walk"] = walk.to_dict()
        summary["realtime_verdict"] = walk.realtime_verdict
    except Exception as exc:  # noqa: BLE001 - a bag without /odom has no walk summary
        summary["walk"] = None
        skipped["walk_summary"] = f"{type(exc).__name__}: {exc}"
        summary["realtime_verdict"] = realtime_verdict(
            timing_of(read_decoded(bag, {contract.DIAGNOSTICS.name})), None, run.clock
        )
    if compare:
        if walk is None:
            raise ReportError(f"{bag}: no walk summary to compare ({skipped['walk_summary']})")
        runs = {run_label(Path(bag)): walk}
        for other in compare:
            label = run_label(other)
            if label in runs:
                raise ReportError(f"two compared runs are both named {label!r}: rename one")
            try:
                runs[label] = summarize(Path(other))
            except Exception as exc:  # noqa: BLE001 - say which bag, then stop
                raise ReportError(f"{other}: cannot compare: {exc}") from None
        summary["comparison"] = fig_comparison(runs, out)
        figures["comparison"] = out / "comparison.png"
        numbers["comparison"] = {"runs": list(runs)}
        log("  comparison.png")
        # a walk with a prosthesis beside the intact walk (the first compared bag without one)
        intact = intact_of([Path(b) for b in compare])
        if (data.run_params() or {}).get("prosthesis") and intact is not None:
            pc = compare_prosthesis(Path(bag), intact, out)
            summary["prosthesis_comparison"] = pc
            figures["prosthesis_compare"] = out / "prosthesis_compare.png"
            numbers["prosthesis_compare"] = {"intact": run_label(intact)}
            log("  prosthesis_compare.png")
    summary["coupling"] = {
        variant: numbers[name]["coupling"]
        for variant, name in (("embedded", "wrench_embedded"), ("inwalk", "wrench_inwalk"))
        if name in numbers
    }
    captions = {
        **FIGURES,
        "comparison": COMPARISON_CAPTION,
        "prosthesis_compare": PROSTHESIS_CAPTION,
    }
    summary["figures"] = {
        n: {
            "file": figures[n].name,
            "title": TITLES[n],
            "caption": captions[n],
            "numbers": numbers[n],
        }
        for n in figures
    }
    summary["skipped"] = skipped
    summary["titles"] = TITLES
    summary = _jsonable(summary)
    out.joinpath("summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    out.joinpath("index.html").write_text(render_index(summary))
    return Report(out, figures, skipped, summary)
