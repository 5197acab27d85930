"""The prosthesis as a study dimension: the keys, the values refused, the row's columns.

Plain Python (no walk): the points' parameter files (robian_control.study.varied_point) and a
row through the study store and back.
"""

from __future__ import annotations

import math

import pytest

from robian_control import cli_study
from robian_control.study import (
    OUTCOME_FIELDS,
    StudyRow,
    check_study,
    format_table,
    varied_point,
)
from robian_control.study_design import design, label, parse_dimension
from robian_control.study_ray import JobResult, StudyJob
from robian_control.study_store import StudyStore
from robian_control.study_trace import PROSTHESIS_FIELDS
from robian_sim.params import ParameterError, load_params


def test_the_prosthesis_dimension_builds_each_runs_section():
    params = load_params()
    dims = [
        parse_dimension("prosthesis=none,left:passive,right:ideal"),
        parse_dimension("prosthesis.stiffness=71,570"),
    ]
    assert dims[0].categorical and dims[0].values == ("none", "left:passive", "right:ideal")
    points = design(dims[:1], "one-at-a-time")
    assert [label(p) for p in points] == [
        "(nominal)",
        "prosthesis=none",
        "prosthesis=left:passive",
        "prosthesis=right:ideal",
    ]
    assert "prosthesis" not in varied_point(params, {"prosthesis": "none"})
    passive = varied_point(params, {"prosthesis": "left:passive"})["prosthesis"]
    # robian walk --prosthesis's section: the literature values for 25 kg, aligned
    assert (passive["side"], passive["kind"]) == ("left", "passive")
    assert passive["stiffness"] == pytest.approx(5.7 * 25.0)
    assert math.degrees(passive["neutral"]) == pytest.approx(-5.03, abs=0.05)
    ideal = varied_point(params, {"prosthesis": "right:ideal"})["prosthesis"]
    assert (ideal["side"], ideal["law"], ideal["keel"]) == ("right", "track", 0)
    # the section follows the point's body: scaled to its mass
    heavy = varied_point(params, {"body.mass": 30.0, "prosthesis": "left:passive"})
    assert heavy["prosthesis"]["stiffness"] == pytest.approx(5.7 * 30.0)
    # a grid crosses the choice with the section's own numbers, set on that section
    grid = design([parse_dimension("prosthesis=left:passive,left:powered"), dims[1]], "grid")
    assert len(grid) == 5
    stiff = varied_point(params, grid[-1])["prosthesis"]
    assert (stiff["kind"], stiff["stiffness"]) == ("powered", 570.0)
    assert params.get("prosthesis") is None  # the base is left alone


def test_bad_prosthesis_values_are_refused_with_what_is_allowed():
    params = load_params()
    with pytest.raises(ParameterError, match=r"prosthesis = 'left:carbon'; allowed: none, left:"):
        varied_point(params, {"prosthesis": "left:carbon"})
    with pytest.raises(ParameterError, match=r"prosthesis.stiffness = 200000.0 .*\[0.0, 100000"):
        varied_point(params, {"prosthesis": "left:passive", "prosthesis.stiffness": 2e5})
    with pytest.raises(ValueError, match="the run has no prosthesis .*--prosthesis SIDE:KIND"):
        varied_point(params, {"prosthesis.stiffness": 285.0})
    with pytest.raises(ValueError, match="the run has no prosthesis"):
        varied_point(params, {"prosthesis": "none", "prosthesis.stiffness": 285.0})
    # the study checks every point before a walk starts
    with pytest.raises(ParameterError, match="allowed: none"):
        check_study(params, [{"prosthesis": "both:passive"}], 1.0, 1)


def test_the_cli_refuses_a_bad_prosthesis_dimension_before_any_walk(capsys):
    for argv, message in (
        (["--vary", "prosthesis=left:carbon"], "prosthesis = 'left:carbon'; allowed: none"),
        (["--vary", "prosthesis.stiffness=71,285"], "the run has no prosthesis"),
        (
            ["--prosthesis", "left:passive", "--vary", "prosthesis.stiffness=-1"],
            r"prosthesis.stiffness = -1.0 is outside the allowed range \[0.0, 100000",
        ),
    ):
        with pytest.raises(cli_study.UsageError, match=message):
            cli_study.main(argv, "robian study")
    assert capsys.readouterr().out == ""  # nothing ran


def test_the_row_carries_the_prosthesis_figures_through_the_store(tmp_path):
    assert set(PROSTHESIS_FIELDS) <= set(OUTCOME_FIELDS)
    figures = {
        "stances_p": 1,
        "stances_s": 1,
        "si_stance_time_pct": -49.6,
        "si_grf_peak_pct": 13.6,
        "si_step_length_pct": 73.1,
        "si_ankle_range_pct": -11.2,
        "grf_peak_p_bw": 1.57,
        "grf_peak_s_bw": 1.37,
        "push_off_p_j": 4.75,
        "push_off_s_j": 1.10,
        "peak_power_p_w": 132.0,
        "peak_power_s_w": 34.0,
        "fell_towards": "to the sound side (right) and forward",
    }
    row = StudyRow("", None, 3.47, 3.47, 0.42, 0.01, 61.0, 25.0, 12.0, **figures)
    intact = StudyRow("", None, None, 9.0, 1.19, 0.03, 4.0, 25.0, 30.0)
    point = {"prosthesis": "left:passive"}
    job = StudyJob("abc", label(point), point, "robian", {}, 9.0, "balanced", "normative")
    keys = ["prosthesis"]
    store = StudyStore(tmp_path, keys, OUTCOME_FIELDS)
    for run_id, r in (("abc", row), ("def", intact)):
        res = JobResult(job, r, "", 1, "local")
        store.add(cli_study._store_row(res, keys) | {"run_id": run_id})
    stored = {r["run_id"]: r for r in store.rows()}
    assert stored["abc"]["dim:prosthesis"] == "left:passive"
    assert stored["abc"]["push_off_p_j"] == "4.75"
    assert stored["def"]["push_off_p_j"] == ""  # no prosthesis: the cells are empty
    back = StudyRow.from_record(stored["abc"])
    assert {k: getattr(back, k) for k in PROSTHESIS_FIELDS} == figures
    assert StudyRow.from_record(stored["def"]).stances_p is None
    table = format_table([intact, row], labels=["(nominal)", "prosthesis=left:passive"])
    assert "1/1" in table and "4.75/1.10" in table and "to the sound side (right)" in table
    assert "-/-" in table  # the intact run's figures are missing, not zero


def test_study_plot_draws_the_prosthesis_figures_where_the_runs_have_them(tmp_path):
    """The push-off figure against the stiffness, the nominal run at its prosthesis's
    stiffness (study.json's --prosthesis); a run without the figure is not drawn."""
    from robian_control.report.fig_study import plot_store

    keys = ["prosthesis.stiffness"]
    store = StudyStore(tmp_path, keys, OUTCOME_FIELDS)
    store.write_definition({"prosthesis": "left:passive"})
    seen = []
    for run_id, k, push in (("n", None, 1.6), ("a", 130.0, 4.4), ("b", 428.0, None)):
        row = StudyRow("", None, 3.0, 3.0, 0.4, 0.0, 31.0, 25.0, 9.0, stances_p=1,
                       push_off_p_j=push)  # fmt: skip
        point = {} if k is None else {"prosthesis.stiffness": k}
        job = StudyJob(run_id, label(point), point, "robian", {}, 9.0)
        store.add(cli_study._store_row(JobResult(job, row, "", 1, "local"), keys))
    import matplotlib.axes

    real = matplotlib.axes.Axes.scatter

    def scatter(ax, x, y, *a, **kw):  # every figure's points, the push-off's among them
        seen.append(sorted(zip(x, y, strict=True)))
        return real(ax, x, y, *a, **kw)

    matplotlib.axes.Axes.scatter = scatter
    try:
        files = plot_store(tmp_path, tmp_path / "plot")
    finally:
        matplotlib.axes.Axes.scatter = real
    assert tmp_path / "plot" / "push_off_p_j_vs_prosthesis_stiffness.png" in files
    # the nominal run at the shipped passive ankle's 142.5 N m/rad; the 428 run has no figure
    assert [(130.0, 4.4), (142.5, 1.6)] in seen


def test_the_choice_reaches_the_walked_model_and_the_intact_row_has_figures():
    """Two 0.1 s composed walks (real MuJoCo): the passive keel's mass (1.33 % of the body
    for de Leva's 1.37 %) is in the compiled model, and the intact point of a study with a
    prosthesis gets the prosthesis figures (read on that side: 0 complete stances so far,
    not None), the intact reference of the study's other rows."""
    from robian_control.study import run_point
    from robian_control.walk_params import body_params

    base = body_params(None, prosthesis="left:passive")
    passive = run_point("robian", base, {}, duration=0.1)
    intact = run_point("robian", base, {"prosthesis": "none"}, duration=0.1)
    assert intact.model_mass_kg == pytest.approx(25.0, abs=1e-9)
    # the keel (1/75 of body mass) in place of de Leva's foot (1.37 %)
    assert passive.model_mass_kg == pytest.approx(25.0 - (0.0137 - 1.0 / 75.0) * 25.0, abs=1e-6)
    assert (intact.stances_p, intact.stances_s) == (0, 0)
    assert (passive.stances_p, passive.stances_s) == (0, 0)
    assert run_point("robian", load_params(), {}, duration=0.1).stances_p is None
