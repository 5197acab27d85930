"""Parameter studies of a walk: does it still stand when the model changes?

The manikin is parametric (body mass and height, docs/architecture.md, 'The manikin') and the
contact model has its own numbers; a walk tuned at the nominal Robian II (25 kg, 1.10 m) may stand
there only. A study runs the composed walk graph (robian_control.composed: the same reactions and
bits as the DDS graph, no bag) once at the nominal parameter file and once per point of its
design (robian_control.study_design), each point setting numeric leaves of the parameter file
(dotted paths, e.g. body.mass) and possibly the scenario and gait source, and tabulates the
outcome. Lockstep runs are deterministic, so a table is reproducible bit for bit wherever the
runs go (robian_control.study_ray runs them as Ray tasks).
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from robian_control.composed import run_composed
from robian_control.human_balance import DEFAULT_SETUP
from robian_control.outcome import OutcomeWatch
from robian_control.study_design import CATEGORICAL, Point, unit_latin_hypercube
from robian_control.study_trace import (
    SoleTrace,
    fell_towards,
    prosthesis_figures,
    walk_figures,
)
from robian_control.walk_params import aligned_neutral, keep_with_bag, write_params
from robian_sim.gait import load_gait
from robian_sim.gait.schedule import CYCLES
from robian_sim.models.builder import check_body
from robian_sim.params import PROSTHESIS_SIDES, ParameterError, load_params, validate
from robian_sim.prosthesis import KINDS, section_of_choice

#: The study `robian study` runs without --vary: body mass +/-2 and 4 %, height +/-1 and
#: 4.5 %, sole friction 0.7-1.0 (the shipped 0.9 is a rubber sole on a hard floor).
DEFAULT_VARIATIONS: tuple[tuple[str, float], ...] = (
    ("body.mass", 24.0),
    ("body.mass", 24.5),
    ("body.mass", 25.5),
    ("body.mass", 26.0),
    ("body.height", 1.05),
    ("body.height", 1.09),
    ("body.height", 1.11),
    ("body.height", 1.15),
    ("contact.friction", 0.7),
    ("contact.friction", 0.8),
    ("contact.friction", 1.0),
)


@dataclass(frozen=True)
class StudyRow:
    """One run of a study: the parameter changed (key "" for the nominal) and its value; fell_at_s
    [s] (None: stood the whole run); sim_s [s] simulated; distance_m / lateral_m: pelvis
    displacement, forward / left [m]; max_tilt_deg [deg]; model_mass_kg: the compiled
    model's total mass [kg] (shows that the variation reached the model); wall_s [s];
    body_mass_kg [kg], height_m [m], friction [-]: the run's parameter file's body.mass,
    body.height and contact.friction; zmp_cycles / zmp_walk: share [-] of the cycles' / the
    walk's ticks with the ZMP >= 10 mm inside the loaded soles (the walk summary's figure,
    study_trace; the ticks after a fall count as outside; None: no tick there);
    max_slip_mm [mm]: the largest slip of a stance. With a prosthesis in the run's parameter
    file, its figures (study_trace.PROSTHESIS_FIELDS: stances, symmetry indices [%], GRF
    peaks [BW], push-off work [J] and peak ankle power [W] of the prosthetic / sound side,
    which way it fell); None without one, or where the walk did not give the figure;
    fell_towards, which way the pelvis went at the fall, for every run that fell (without a
    prosthesis the side plainly, e.g. "to the left and forward")."""

    key: str
    value: float | None
    fell_at_s: float | None
    sim_s: float
    distance_m: float
    lateral_m: float
    max_tilt_deg: float
    model_mass_kg: float
    wall_s: float
    body_mass_kg: float = math.nan
    height_m: float = math.nan
    friction: float = math.nan
    zmp_cycles: float | None = None
    zmp_walk: float | None = None
    max_slip_mm: float = math.nan
    stances_p: int | None = None
    stances_s: int | None = None
    si_stance_time_pct: float | None = None
    si_grf_peak_pct: float | None = None
    si_step_length_pct: float | None = None
    si_ankle_range_pct: float | None = None
    grf_peak_p_bw: float | None = None
    grf_peak_s_bw: float | None = None
    push_off_p_j: float | None = None
    push_off_s_j: float | None = None
    peak_power_p_w: float | None = None
    peak_power_s_w: float | None = None
    fell_towards: str | None = None

    @property
    def outcome(self) -> str:
        """ "stands" or "fell at T s"."""
        return "stands" if self.fell_at_s is None else f"fell at {self.fell_at_s:.2f} s"

    def to_dict(self) -> dict[str, Any]:
        """Plain dict for JSON."""
        return asdict(self) | {"outcome": self.outcome}

    @classmethod
    def from_record(cls, record: Mapping[str, Any]) -> StudyRow:
        """A row read back from a study store's record (robian_control.study_store: its
        cells as strings or numbers, empty for None); unlabelled (key "", value None)."""

        def cell(name: str) -> float | int | str | None:
            v = record.get(name)
            if v is None or v == "":
                return None
            if name in TEXT_FIELDS:
                return str(v)
            return int(float(v)) if name in COUNT_FIELDS else float(v)

        return cls("", None, **{f: cell(f) for f in OUTCOME_FIELDS})


def numeric_keys(params: dict[str, Any], prefix: str = "") -> list[str]:
    """Every numeric leaf of a parameter file, as dotted paths (what a study can vary)."""
    keys = []
    for k, v in params.items():
        path = f"{prefix}{k}"
        if isinstance(v, dict):
            keys += numeric_keys(v, f"{path}.")
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            keys.append(path)
    return keys


def varied(params: dict[str, Any], key: str, value: float) -> dict[str, Any]:
    """A copy of params with the numeric leaf `key` (dotted path) set to value, validated as a
    parameter file (robian_sim.params.validate: ParameterError with the allowed range) and
    as a body (models.builder.check_body: the body-mass index range).

    Raises ValueError naming the key and the keys that exist when key is no numeric leaf.
    """
    return varied_many(params, ((key, value),))


def varied_many(params: dict[str, Any], changes: Sequence[tuple[str, float]]) -> dict[str, Any]:
    """A copy of params with every (key, value) of changes set, then validated as varied's
    (all at once: a body's mass and height change together, its BMI checked once)."""
    allowed = numeric_keys(params)
    out = copy.deepcopy(params)
    for key, value in changes:
        if key not in allowed:
            raise ValueError(
                f"{key!r} is no numeric parameter of the parameter file; allowed: "
                + ", ".join(allowed)
            )
        *sections, leaf = key.split(".")
        node = out
        for s in sections:
            node = node[s]
        node[leaf] = float(value)
    what = ", ".join(f"{k} = {v:g}" for k, v in changes)
    validate(out, source=what)
    # the pair too (the model builder would refuse it in the run, after the others started)
    check_body(float(out["body"]["mass"]), float(out["body"]["height"]))
    return out


#: The sweep's box (robian study --sample): body height [m], body-mass index [kg/m^2],
#: body mass [kg] (the sample's BMI x height^2 clipped to it) and sole friction [-].
SWEEP_HEIGHT_M = (1.0, 1.95)
SWEEP_BMI = (15.0, 35.0)
SWEEP_MASS_KG = (20.0, 110.0)
SWEEP_FRICTION = (0.6, 1.0)
#: Bodies every sweep includes: the paper's 75 kg, 1.78 m adult and Robian II's 25 kg, 1.10 m.
REFERENCE_BODIES = ((75.0, 1.78), (25.0, 1.10))


def latin_hypercube(n: int, seed: int = 0) -> list[tuple[tuple[str, float], ...]]:
    """n bodies of a Latin-hypercube sample over height, BMI and friction (SWEEP_*; one
    sample in each n-th of each range, study_design.unit_latin_hypercube), then the
    REFERENCE_BODIES at the middle friction: each a tuple of (key, value) changes of the
    parameter file (body.mass [kg] to 0.01 kg, body.height [m] to 1 mm, contact.friction
    to 1e-4: readable, and finer than a stratum of 40). ValueError for n < 1."""
    if n < 1:
        raise ValueError(f"a sweep needs n >= 1 samples, got {n}")
    rng = np.random.default_rng(seed)
    u = unit_latin_hypercube(n, 3, rng)  # the one Latin hypercube (study_design)
    box = np.array([SWEEP_HEIGHT_M, SWEEP_BMI, SWEEP_FRICTION])
    height, bmi, friction = (box[:, 0] + u * (box[:, 1] - box[:, 0])).T
    mass = np.clip(bmi * height**2, *SWEEP_MASS_KG)
    out = [
        (("body.mass", round(float(m), 2)), ("body.height", round(float(h), 3)),
         ("contact.friction", round(float(f), 4)))
        for m, h, f in zip(mass, height, friction, strict=True)
    ]  # fmt: skip
    mid = round(sum(SWEEP_FRICTION) / 2, 2)
    out += [
        (("body.mass", m), ("body.height", h), ("contact.friction", mid))
        for m, h in REFERENCE_BODIES
    ]
    return out


#: The study dimension that puts a prosthesis on the body (study_design.CATEGORICAL), its
#: value for both legs intact, and the prefix of the prosthesis's numeric parameters.
PROSTHESIS_DIM = "prosthesis"
NO_PROSTHESIS = "none"
PROSTHESIS_PREFIX = "prosthesis."


def prosthesis_choices() -> list[str]:
    """The values of the prosthesis dimension: none, then robian walk's --prosthesis
    SIDE:KIND for every side and kind."""
    return [NO_PROSTHESIS] + [f"{s}:{k}" for s in PROSTHESIS_SIDES for k in KINDS]


def with_prosthesis(params: dict[str, Any], choice: str) -> dict[str, Any]:
    """A copy of params with the prosthesis of choice ("none": both legs intact, the
    section removed; "SIDE:KIND": robian walk --prosthesis's section for this body, its
    literature values scaled to body.mass and aligned to its standing posture, replacing any
    section params had). ParameterError naming the value and the allowed ones."""
    out = copy.deepcopy(params)
    out.pop(PROSTHESIS_DIM, None)
    if choice == NO_PROSTHESIS:
        return out
    side, _, kind = str(choice).partition(":")
    if choice not in prosthesis_choices():
        raise ParameterError(
            f"prosthesis = {choice!r}; allowed: {', '.join(prosthesis_choices())}"
        )
    out[PROSTHESIS_DIM] = section_of_choice(side, kind, out, aligned_neutral(out, side))
    return out


def varied_point(params: dict[str, Any], point: Point) -> dict[str, Any]:
    """A copy of params with the dimensions of point set (each checked): first the numeric
    parameters outside the prosthesis section (varied_many, at once), then the prosthesis
    choice (with_prosthesis, for the varied body), then the prosthesis's own numeric
    parameters (prosthesis.stiffness etc., on that section: a run must have a prosthesis,
    from the point or the study's --prosthesis / --params). The scenario and gait are not
    parameters: run_point's."""
    numeric = [(k, float(v)) for k, v in point.items() if k not in CATEGORICAL]
    body = [(k, v) for k, v in numeric if not k.startswith(PROSTHESIS_PREFIX)]
    pros = [(k, v) for k, v in numeric if k.startswith(PROSTHESIS_PREFIX)]
    out = varied_many(params, body) if body else copy.deepcopy(params)
    if PROSTHESIS_DIM in point:
        out = with_prosthesis(out, str(point[PROSTHESIS_DIM]))
    if pros:
        if not out.get(PROSTHESIS_DIM):
            raise ValueError(
                f"{pros[0][0]} = {pros[0][1]:g}: the run has no prosthesis (prosthesis = "
                f"{point.get(PROSTHESIS_DIM, NO_PROSTHESIS)}); give one with --prosthesis "
                "SIDE:KIND or a dimension prosthesis=SIDE:KIND"
            )
        sec = out[PROSTHESIS_DIM]
        if any(k == f"{PROSTHESIS_PREFIX}balance" for k, _ in pros):
            sec.setdefault("balance", 0)  # optional, absent = 0: a leaf to vary
        out = varied_many(out, pros)
    return out


def check_study(
    params: dict[str, Any],
    variations: Sequence[tuple[str, float]] | Sequence[Point],
    duration: float,
    jobs: int,
) -> None:
    """Raise ValueError (ParameterError for a value out of range) for what a study cannot run:
    a variation (key, value) or a point params cannot take, a scenario that does not exist,
    duration [s] not > 0, jobs < 1."""
    if not duration > 0:
        raise ValueError(f"duration must be > 0 s, got {duration}")
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    for v in variations:
        point = v if isinstance(v, Mapping) else {v[0]: v[1]}
        varied_point(params, point)
        scenario = point.get("scenario")
        if scenario is not None and scenario not in SCENARIOS:
            raise ValueError(f"scenario {scenario!r} is none of {', '.join(SCENARIOS)}")


#: The scenarios a study point may name (as robian walk's --scenario).
SCENARIOS = ("robian", "human")


def run_variation(
    scenario: str,
    params: dict[str, Any],
    key: str = "",
    value: float | None = None,
    duration: float = 9.0,
    human_setup: str | None = None,
    gait_source: str = "normative",
    bag: Path | None = None,
    cycles: int = CYCLES,
    prosthetic_side: str | None = None,
) -> StudyRow:
    """One composed walk of scenario ("robian" | "human") with params, until duration [s] or
    the first fallen tick; key/value only label the row. human_setup: a
    human_balance.SETUPS name for the human scenario (None: its default, balanced);
    gait_source: "normative" or a recording (robian walk --gait); bag: record the walk
    into this bag directory (None: no bag); cycles: established cycles of the schedule
    (the paper's 2); prosthetic_side: the side an intact walk's prosthesis figures read as
    "prosthetic" (the study's prosthesis=none beside its prosthetic runs; None: an intact
    walk has none)."""
    if not duration > 0:
        raise ValueError(f"duration must be > 0 s, got {duration}")
    watch = OutcomeWatch()
    trace = SoleTrace()  # the ZMP margin and slip, as the walk summary scores a bag

    def on_tick(sim, obs) -> bool:
        trace(sim, obs)
        return watch(sim, obs)

    t0 = time.perf_counter()
    run = run_composed(
        bag,
        scenario=scenario,
        duration=duration,
        gait_source=gait_source,
        stop_after_fall=-1.0,  # the first fallen tick ends it (OutcomeWatch)
        params=params,
        on_tick=on_tick,
        human_setup=(human_setup or DEFAULT_SETUP) if scenario == "human" else None,
        cycles=cycles,
    )
    if run.status != 0:
        raise RuntimeError(f"{scenario} walk with {key or 'nominal'} aborted: {run.error}")
    if bag is not None and Path(bag).is_dir():
        # the bag says which body walked (and with which prosthesis), as robian walk's does:
        # its summary and report read their figures for that body (evaluation.run_params)
        keep_with_bag(str(write_params(params, Path(f"{bag}.logs"))), Path(bag))
    d = watch.displacement()
    # a fallen run's missing ticks count as outside the sole (until the run's duration)
    stages = load_gait(gait_source, cycles=cycles).stages
    fig = walk_figures(trace.poses(), stages, params, duration)
    side = (params.get(PROSTHESIS_DIM) or {}).get("side", prosthetic_side)
    # an intact body's fall is named too (which way, for the sweep's explanation of a fall)
    pfig = (
        prosthesis_figures(trace, side, watch.fell_at_s)
        if side
        else {"fell_towards": fell_towards(trace, watch.fell_at_s)}
    )
    return StudyRow(
        key, value, watch.fell_at_s, watch.sim_s, float(d[0]), float(d[1]),
        watch.max_tilt_deg, watch.model_mass_kg, time.perf_counter() - t0,
        body_mass_kg=float(params["body"]["mass"]), height_m=float(params["body"]["height"]),
        friction=float(params["contact"]["friction"]), zmp_cycles=fig.zmp_cycles,
        zmp_walk=fig.zmp_walk, max_slip_mm=fig.max_slip_mm, **pfig,
    )  # fmt: skip


def run_point(
    scenario: str,
    params: dict[str, Any],
    point: Point,
    duration: float = 9.0,
    human_setup: str | None = None,
    gait_source: str = "normative",
    bag: Path | None = None,
    cycles: int = CYCLES,
) -> StudyRow:
    """One composed walk at a study point: params with the point's numeric dimensions set,
    its scenario and gait (if it names them, else scenario and gait_source); duration [s];
    bag: record it there (None: no bag); cycles: as run_variation's.
    A one-dimension numeric point labels the row (key, value); others carry no label.
    An intact point (prosthesis=none) of a study whose params have a prosthesis gets the
    prosthesis figures with that prosthesis's side read as "prosthetic": the intact walk's
    reference for the study's other rows."""
    p = varied_point(params, point)
    base_side = (params.get(PROSTHESIS_DIM) or {}).get("side")
    numeric = [(k, v) for k, v in point.items() if k not in CATEGORICAL]
    key, value = (
        (numeric[0][0], float(numeric[0][1])) if len(point) == 1 and numeric else ("", None)
    )
    return run_variation(
        str(point.get("scenario", scenario)), p, key, value, duration, human_setup,
        str(point.get("gait", gait_source)), bag, cycles, base_side,
    )  # fmt: skip


#: The outcome columns of a StudyRow (what a study store records of each run).
OUTCOME_FIELDS = tuple(f.name for f in fields(StudyRow) if f.name not in ("key", "value"))
#: The outcome columns that are text / counts (the others are numbers).
TEXT_FIELDS = ("fell_towards",)
COUNT_FIELDS = ("stances_p", "stances_s")


def run_study(
    scenario: str,
    variations: Sequence[tuple[str, float]] = DEFAULT_VARIATIONS,
    params: dict[str, Any] | None = None,
    duration: float = 9.0,
    human_setup: str | None = None,
    progress: Callable[[StudyRow, int, int], None] | None = None,
    cycles: int = CYCLES,
) -> list[StudyRow]:
    """The nominal run and one run per (key, value) variation, in that order, in this process
    (robian_control.study_ray runs a study's walks as Ray tasks).

    params: a loaded parameter file (None: the shipped one); duration [s] per run;
    progress(row, done, total) after each run; cycles: as run_variation's. Every variation
    is checked (varied) before any walk starts.
    """
    base = load_params() if params is None else params
    check_study(base, variations, duration, 1)  # now, not after an hour of runs
    points: list[Point] = [{}] + [{k: v} for k, v in variations]
    rows = []
    for i, point in enumerate(points):
        rows.append(run_point(scenario, base, point, duration, human_setup, cycles=cycles))
        if progress is not None:
            progress(rows[-1], i + 1, len(points))
    return rows


def format_table(rows: Sequence[StudyRow], labels: Sequence[str] | None = None) -> str:
    """The study as a text table, one run per line; labels: each row's point
    (study_design.label), in place of the parameter and value columns of a
    one-at-a-time study (the first row is the nominal run)."""
    if labels is not None:
        width = max([len("point")] + [len(x) for x in labels])
        head = f"{'point':<{width}}"
        cells = [f"{x:<{width}}" for x in labels]
    else:
        head = f"{'parameter':<22} {'value':>8}"
        cells = [
            f"{r.key or '(nominal)':<22} {'' if r.value is None else f'{r.value:g}':>8}"
            for r in rows
        ]
    units = " " * len(head)
    lines = [
        f"{head}  {'outcome':<16} {'forward':>8} {'lateral':>8} {'tilt':>6} {'mass':>7} "
        f"{'height':>6} {'mu':>4} {'ZMP ok':>7} {'slip':>6}  fell towards",
        f"{units}  {'':<16} {'[m]':>8} {'[m]':>8} {'[deg]':>6} {'[kg]':>7} "
        f"{'[m]':>6} {'':>4} {'[%]':>7} {'[mm]':>6}",
    ]
    for cell, r in zip(cells, rows, strict=True):
        zmp = "-" if r.zmp_walk is None else f"{100.0 * r.zmp_walk:.0f}"
        lines.append(
            f"{cell}  {r.outcome:<16} {r.distance_m:>+8.3f} "
            f"{r.lateral_m:>+8.3f} {r.max_tilt_deg:>6.1f} {r.model_mass_kg:>7.2f} "
            f"{r.height_m:>6.2f} {r.friction:>4.2f} {zmp:>7} {r.max_slip_mm:>6.1f}  "
            f"{r.fell_towards or '-'}"
        )
    stood = sum(r.fell_at_s is None for r in rows[1:])
    lines.append(f"variations standing: {stood} of {len(rows) - 1}")
    lines.append(
        "ZMP ok: share of the walk's ticks (launching to stopping; after a fall: outside) "
        "with the ZMP >= 10 mm inside the loaded soles of the body that ran; slip: the "
        "largest over its stances"
    )
    if any(r.stances_p is not None for r in rows):
        lines += prosthesis_table(rows, cells, head)
    return "\n".join(lines)


def prosthesis_table(rows: Sequence[StudyRow], cells: Sequence[str], head: str) -> list[str]:
    """format_table's lines of the prosthesis figures (study_trace.PROSTHESIS_FIELDS), one
    run per line (cells: each row's first column, head its title); "-" where a run has no
    prosthesis or the walk did not give the figure (no complete stance of a side)."""

    def f(v: float | None, spec: str) -> str:
        return "-" if v is None else format(v, spec)

    def pair(a: float | None, b: float | None, spec: str) -> str:
        return f"{f(a, spec)}/{f(b, spec)}"

    lines = [
        "",
        f"{head}  {'stances':>7} {'SI stance':>9} {'SI GRF':>7} {'SI step':>8} "
        f"{'SI ankle':>8} {'GRF peak':>11} {'push-off':>11} {'peak power':>11}  fell towards",
        f"{' ' * len(head)}  {'P/S':>7} {'[%]':>9} {'[%]':>7} {'[%]':>8} {'[%]':>8} "
        f"{'P/S [BW]':>11} {'P/S [J]':>11} {'P/S [W]':>11}",
    ]
    for cell, r in zip(cells, rows, strict=True):
        lines.append(
            f"{cell}  {pair(r.stances_p, r.stances_s, 'd'):>7} "
            f"{f(r.si_stance_time_pct, '+.1f'):>9} {f(r.si_grf_peak_pct, '+.1f'):>7} "
            f"{f(r.si_step_length_pct, '+.1f'):>8} {f(r.si_ankle_range_pct, '+.1f'):>8} "
            f"{pair(r.grf_peak_p_bw, r.grf_peak_s_bw, '.2f'):>11} "
            f"{pair(r.push_off_p_j, r.push_off_s_j, '.2f'):>11} "
            f"{pair(r.peak_power_p_w, r.peak_power_s_w, '.0f'):>11}  "
            f"{r.fell_towards or ('-' if r.fell_at_s is None else 'n/a')}"
        )
    lines.append(
        "prosthesis: P the prosthetic side, S the sound side, over their complete stances "
        "before a fall (robian_control.prosthesis_gait); SI Robinson's symmetry index, "
        "100 (P - S) / mean; '-': no prosthesis, or no complete stance of that side"
    )
    return lines
