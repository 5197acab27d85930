"""`robian study`: does the walk still stand when the model changes? (robian_control.study)

    robian study [--scenario robian|human] [--vary KEY=V1,V2 | KEY=LOW:HIGH ...]
                 [--grid | --random N | --lhs N | --sample N] [--seed S] [--duration S]
                 [--params FILE] [--mass KG] [--height M] [--cycles N] [--gait SRC]
                 [--setup NAME] [--jobs N] [--address auto|HOST:PORT] [--store DIR]
                 [--record DIR] [--json FILE] [--map PNG]
    robian study plot STORE [--x KEY] [--y KEY] [--out DIR]

Composed walks (no DDS; a bag each with --record) at the nominal parameter file and at each
point of the study's design (robian_control.study_design), each a Ray task
(robian_control.study_ray): a local Ray runtime, or the cluster at --address. Prints each run
as it ends with the progress and an ETA, then a table (stands, or when it fell; distance,
lateral drift, max tilt, the compiled model's mass, the ZMP margin share and the largest foot
slip, robian_control.study_trace); --map draws the stability map over height x mass
(robian_control.study_map). --store keeps every run's row
(robian_control.study_store) so that a rerun skips what is done. Exit status 0 whatever the
outcomes: a fall is a finding, not an error; 1 when a run failed (its error is in the table
and the store).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from robian_control.cli_walk import SCENARIOS, add_body_arguments, add_cycles_argument, parse_body
from robian_control.human_balance import DEFAULT_SETUP, SETUPS
from robian_control.study import (
    DEFAULT_VARIATIONS,
    OUTCOME_FIELDS,
    StudyRow,
    check_study,
    format_table,
    latin_hypercube,
    varied_point,
)
from robian_control.study_design import Dimension, design, label, parse_dimension
from robian_control.study_map import BODY_KEYS, draw_stability_map
from robian_control.study_ray import Progress, StudyJob, run_jobs
from robian_control.study_store import StudyStore, run_id
from robian_control.walk_graph import SCENARIO_MODELS
from robian_control.walk_params import check_model
from robian_msgs_py.cli.common import UsageError, at_least, creatable_path, parser, positive
from robian_sim.gait import load_gait
from robian_sim.params import load_params

#: the verb's line in `robian -h` (read from here without importing the module)
DESCRIPTION = "does the walk stand when the model changes"


def _dimension(text: str) -> Dimension:
    try:
        return parse_dimension(text)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def main(argv: list[str], prog: str) -> int:
    """Entry point of `robian study`; returns the exit status."""
    if argv[:1] == ["plot"]:
        from robian_control.report import fig_study  # lazy: matplotlib only for the plot

        return fig_study.main(argv[1:], f"{prog} plot")
    p = parser(
        prog,
        "Parameter study of a walk: composed runs as Ray tasks. "
        f"`{prog} plot STORE` draws a stored study.",
    )
    p.add_argument("--scenario", choices=SCENARIOS, default="robian")
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY=V1[,V2...]|KEY=LOW:HIGH",
        help="a dimension: a numeric parameter of the parameter file (dotted path) with its "
        "values or (for --random/--lhs) its range, or scenario=robian,human, or "
        "gait=normative,FILE; repeatable (default: body.mass 24-26 kg, body.height "
        "1.05-1.15 m, contact.friction 0.7-1.0, one at a time)",
    )
    how = p.add_mutually_exclusive_group()
    how.add_argument("--grid", action="store_true", help="every combination of the values")
    how.add_argument("--random", type=at_least(1), metavar="N", help="N uniform points")
    how.add_argument("--lhs", type=at_least(1), metavar="N", help="N Latin-hypercube points")
    how.add_argument(
        "--sample",
        type=at_least(1),
        metavar="N",
        help="a body sweep: N bodies of a Latin hypercube over height 1.0-1.95 m, body-mass "
        "index 15-35 (mass 20-110 kg) and friction 0.6-1.0, and the 75 kg / 1.78 m and "
        "25 kg / 1.10 m bodies (--vary adds one-at-a-time runs to it)",
    )
    p.add_argument(
        "--seed", type=at_least(0), default=0, help="seed of --random/--lhs/--sample (default 0)"
    )
    p.add_argument(
        "--duration",
        type=positive("s"),
        default=None,
        help="[s] per run (default: the schedule and 2 s more, 9 s for 2 cycles)",
    )
    p.add_argument(
        "--setup",
        choices=sorted(SETUPS),
        default=DEFAULT_SETUP,
        help=f"human scenario: the balance setup (default {DEFAULT_SETUP})",
    )
    add_body_arguments(p)
    add_cycles_argument(p)
    p.add_argument("--gait", default="normative", help="gait source: normative or a file")
    p.add_argument(
        "--jobs",
        type=at_least(1),
        default=min(2, os.cpu_count() or 1),
        help="CPUs of the local Ray runtime: walks at once (default: min(2, cores))",
    )
    p.add_argument(
        "--address",
        help="run on this Ray cluster (auto, or HOST:PORT of its head) instead of a local "
        "runtime; --jobs is then the cluster's",
    )
    p.add_argument("--store", type=Path, help="keep every run's row here (resumable)")
    p.add_argument(
        "--record",
        type=Path,
        metavar="DIR",
        help="record each walk's bag into DIR/<run id> (on the machine that runs it)",
    )
    p.add_argument("--json", type=creatable_path, help="write the rows as JSON here")
    p.add_argument(
        "--map",
        type=creatable_path,
        metavar="PNG",
        help="draw the stability map (stands / falls over height x mass, friction as the "
        f"marker) here; the study must vary {' or '.join(BODY_KEYS)}",
    )
    args = p.parse_args(argv)
    body = parse_body(args)  # UsageError naming the bad value and its range
    if args.duration is None:  # the whole schedule, then 2 s of standing to judge it by
        args.duration = float(load_gait(cycles=args.cycles).duration) + 2.0
    for name in ("store", "record"):
        path = getattr(args, name)
        if path is not None and path.exists() and not path.is_dir():
            raise UsageError(f"--{name} {str(path)!r} is a file, not a directory")

    dims = [_dimension(t) for t in args.vary]
    if not dims and not args.sample:
        dims = [
            Dimension(k, tuple(v for kk, v in DEFAULT_VARIATIONS if kk == k))
            for k in dict.fromkeys(k for k, _ in DEFAULT_VARIATIONS)
        ]
    method = "grid" if args.grid else "random" if args.random else "lhs" if args.lhs else None
    try:  # a bad dimension is a usage error, found before the first walk
        for d in dims:
            if d.key == "gait":
                missing = [g for g in d.values if g != "normative" and not Path(g).is_file()]
                if missing:
                    raise ValueError(f"gait {missing[0]!r}: no such file (or give normative)")
        points = design(
            dims, method or "one-at-a-time", n=args.random or args.lhs or 0, seed=args.seed
        )
        if args.sample:  # the body sweep's points after the one-at-a-time ones
            points += [dict(c) for c in latin_hypercube(args.sample, args.seed)]
        params = load_params() if body is None else body
        check_study(params, points, args.duration, args.jobs)  # before the first line
        for i, point in enumerate(points):  # what only the built model says (contact time)
            model = SCENARIO_MODELS[str(point.get("scenario", args.scenario))]
            try:
                check_model(model, varied_point(params, point))
            except ValueError as exc:
                raise ValueError(f"run {i} ({label(point)}): {exc}") from None
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    keys = list(dict.fromkeys(k for pt in points for k in pt))
    if args.map is not None and not any(k in BODY_KEYS for k in keys):
        raise UsageError(
            f"--map: the study varies {', '.join(keys) or 'nothing'}, not "
            f"{' or '.join(BODY_KEYS)}: a stability map needs bodies of other sizes"
        )

    jobs = []
    for point in points:
        spec = {
            "params": varied_point(params, point),
            "scenario": str(point.get("scenario", args.scenario)),
            "gait": str(point.get("gait", args.gait)),
            "setup": args.setup,
            "duration_s": args.duration,
            "cycles": args.cycles,
        }
        jobs.append(
            StudyJob(
                run_id(spec), label(point), point, args.scenario, params, args.duration,
                args.setup, args.gait,
                None if args.record is None else str(args.record.resolve() / run_id(spec)),
                args.cycles,
            )
        )  # fmt: skip
    store = None
    if args.store is not None:
        try:
            store = StudyStore(args.store, keys, OUTCOME_FIELDS)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        store.write_definition(
            {
                "scenario": args.scenario,
                "design": method or "one-at-a-time",
                "seed": args.seed if method in ("random", "lhs") else None,
                "dimensions": args.vary,
                "duration_s": args.duration,
                "cycles": args.cycles,
                "sample": args.sample,
                "setup": args.setup,
                "gait": args.gait,
                "params": str(args.params) if args.params else "(shipped)",
                "prosthesis": getattr(args, "prosthesis", None),
                "runs": len(jobs),
            }
        )
    done = store.done_ids() if store is not None else set()
    todo = [j for j in jobs if j.run_id not in done]
    where = f"the Ray cluster at {args.address}" if args.address else f"{args.jobs} at a time"
    print(
        f"{args.scenario}: {len(jobs)} composed walks of {args.duration:g} s ({where})"
        + (f"; {len(jobs) - len(todo)} already in {args.store}" if done else ""),
        flush=True,
    )
    progress = Progress(len(todo), args.jobs)
    results = {}
    failed = 0
    try:
        for res in run_jobs(
            todo,
            args.address,
            args.jobs,
            on_start=lambda cpus: setattr(progress, "cpus", max(1, cpus)),
        ):
            results[res.job.run_id] = res
            failed += res.row is None
            what = res.row.outcome if res.row is not None else f"FAILED ({res.error})"
            wall = f" ({res.row.wall_s:.1f} s wall)" if res.row is not None else ""
            print(f"  {res.job.label}: {what}{wall} · {progress.update(res.row is not None)}",
                  flush=True)  # fmt: skip
            if store is not None:
                store.add(_store_row(res, keys))
    except RuntimeError as exc:
        raise UsageError(str(exc)) from None
    rows = _rows_in_order(jobs, results, store)
    ok = [(j, r) for j, r in rows if r is not None]
    print(format_table([r for _, r in ok], labels=[j.label for j, _ in ok]))
    if failed:
        print(f"{failed} run(s) failed after a retry; see their errors above", file=sys.stderr)
    if args.json is not None:
        doc = {
            "scenario": args.scenario,
            "setup": args.setup if args.scenario == "human" else None,
            "design": method or "one-at-a-time",
            "seed": args.seed if method in ("random", "lhs") else None,
            "duration_s": args.duration,
            "cycles": args.cycles,
            "sample": args.sample,
            "rows": [
                {"label": j.label, "point": j.point, "bag": j.bag if r else None}
                | (r.to_dict() if r else {"outcome": None})
                for j, r in rows
            ],
        }
        args.json.write_text(json.dumps(doc, indent=2) + "\n")
    if args.map is not None:
        print(f"stability map: {draw_stability_map([r for _, r in ok], args.map)}")
    return 1 if failed else 0


def _store_row(res, keys: list[str]) -> dict:
    row = {
        "run_id": res.job.run_id,
        "label": res.job.label,
        "status": "ok" if res.row is not None else "failed",
        "attempts": res.attempts,
        "error": res.error,
        "node": res.node,
        "bag": res.job.bag if res.row is not None else None,
    }
    row |= {f"dim:{k}": res.job.point.get(k) for k in keys}
    if res.row is not None:
        d = res.row.to_dict()
        row |= {f: d[f] for f in OUTCOME_FIELDS}
    return row


def _rows_in_order(jobs, results, store) -> list:
    """(job, StudyRow or None) in the design's order: this run's results, else the store's."""
    stored = {r["run_id"]: r for r in store.rows()} if store is not None else {}
    out = []
    for j in jobs:
        res = results.get(j.run_id)
        if res is not None:
            out.append((j, res.row))
        elif j.run_id in stored and stored[j.run_id]["status"] == "ok":
            out.append((j, StudyRow.from_record(stored[j.run_id])))
        else:
            out.append((j, None))
    return out


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], "robian study"))
