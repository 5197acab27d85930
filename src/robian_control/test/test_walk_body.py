"""Another body and another schedule from the command line: robian walk / robian study's
--params, --mass, --height, --cycles, their refusals, the graph declaration that carries
them, and the study's ZMP margin, slip and stability map (one short composed walk)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from robian_control import cli_study, cli_walk
from robian_control.composed import run_composed
from robian_control.evaluation import run_params, summarize, zmp_margins
from robian_control.pattern.footsteps import WalkParams, plan_footsteps
from robian_control.pattern.geometry import robian16_geometry
from robian_control.pattern.retarget import params_from_gait
from robian_control.study import StudyRow, format_table, latin_hypercube, varied_many
from robian_control.study_map import draw_stability_map, friction_bands, varies_body
from robian_control.study_trace import SoleTrace, fell_towards, walk_figures
from robian_control.walk_graph import (
    PLAN_S_PER_CYCLE,
    START_TIMEOUT_S,
    declare_walk,
    start_timeout_s,
)
from robian_control.walk_params import body_params, check_model, keep_with_bag, write_params
from robian_msgs_py.cli.common import UsageError
from robian_msgs_py.decoded import read_decoded
from robian_sim.gait import load_gait
from robian_sim.gait.schedule import STAGES, stage_table
from robian_sim.params import ParameterError, load_params
from robian_sim.sole_kinematics import SolePoses, sole_poses


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--mass", "300"], r"--mass: must be in \[5, 200\] kg \(got 300\)"),
        (["--mass", "4.9"], r"--mass: must be in \[5, 200\] kg"),
        (["--height", "2.6"], r"--height: must be in \[0.5, 2.5\] m \(got 2.6\)"),
        (["--height", "nan"], r"--height: must be a finite number"),
        (["--mass", "10", "--height", "1.78"], r"body-mass index of 3.2 .*\[10.0, 60.0\]"),
        (["--mass", "75"], r"body-mass index of 62.0"),  # at the file's 1.10 m
        (["--cycles", "0"], r"--cycles: must be in \[1, 1000\] \(got 0\)"),
        (["--cycles", "2.5"], r"--cycles: must be an integer"),
        (["--params", "/no/such/params.yaml"], r"--params '/no/such/params.yaml': no such"),
    ],
)
def test_walk_refuses_a_bad_body_or_schedule_before_anything_starts(tmp_path, argv, message):
    with pytest.raises(UsageError, match=message):
        cli_walk.parse_args(["--composed", "--out", str(tmp_path / "bag"), *argv])
    assert not (tmp_path / "bag").exists() and not (tmp_path / "bag.logs").exists()


def test_a_contact_the_model_cannot_carry_is_refused_before_the_walk(tmp_path):
    # 20 kg, 1.00 m: refused at the shipped 50 kN/m before the contact followed the body
    # mass (its light foot's time constant 1.83 ms); now its points take 40 kN/m and walk
    argv = ["--scenario", "human", "--mass", "20", "--height", "1.0"]
    args = cli_walk.parse_args([*argv, "--out", str(tmp_path / "light")])
    assert args.body["body"] == {"mass": 20.0, "height": 1.0}
    # 60 kN/m (at 25 kg; x0.8 here) is too stiff for MuJoCo at any body (2 physics steps),
    # which only the built model says
    data = load_params()
    data["contact"]["stiffness"] = 60000.0
    stiff = tmp_path / "stiff.yaml"
    stiff.write_text(yaml.safe_dump(data))
    argv += ["--params", str(stiff)]
    with pytest.raises(UsageError, match=r"60000 N/m \(x0.8 for this body's mass\) gives a "):
        cli_walk.parse_args([*argv, "--out", str(tmp_path / "bag")])
    with pytest.raises(UsageError, match=r"time constant of 1.8\d+ ms < 2 .*stiffness <= 5"):
        cli_walk.parse_args([*argv, "--out", str(tmp_path / "bag")])
    assert not (tmp_path / "bag").exists()
    study = ["--scenario", "human", "--params", str(stiff), "--vary", "body.mass=20"]
    with pytest.raises(UsageError, match=r"time constant"):
        cli_study.main([*study, "--height", "1.0"], "s")


def test_walk_refuses_a_parameter_file_with_a_value_out_of_range(tmp_path):
    data = load_params()
    data["contact"]["friction"] = 1.5
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(UsageError, match=r"contact.friction = 1.5 is outside .*\[0.05, 1.0\]"):
        cli_walk.parse_args(["--params", str(bad)])


def test_study_refuses_a_bad_body_and_a_map_without_bodies(capsys):
    with pytest.raises(UsageError, match=r"--height: must be in \[0.5, 2.5\] m"):
        cli_study.main(["--height", "3"], "robian study")
    with pytest.raises(UsageError, match="--map: the study varies contact.friction, not body"):
        cli_study.main(["--vary", "contact.friction=0.8", "--map", "x.png"], "robian study")
    with pytest.raises(UsageError, match=r"body.height = 1.78 .*body-mass index of 7.9"):
        # the base body is fine, the variation's pair is not: refused before the first walk
        cli_study.main(["--vary", "body.height=1.78"], "robian study")
    assert "composed walks" not in capsys.readouterr().out  # no walk started


def test_body_params_reach_the_file_every_node_reads(tmp_path):
    data = body_params(None, mass=75.0, height=1.78)
    assert data["body"] == {"mass": 75.0, "height": 1.78}
    assert load_params()["body"] == {"mass": 25.0, "height": 1.1}  # the shipped file untouched
    path = write_params(data, tmp_path / "bag.logs")
    assert path.is_absolute() and load_params(path) == data  # loads back to the same numbers
    # --params FILE with --mass on top: the file's other values stay
    data["contact"]["friction"] = 0.6
    other = tmp_path / "friction.yaml"
    other.write_text(yaml.safe_dump(data))
    both = body_params(other, mass=70.0)
    assert both["body"] == {"mass": 70.0, "height": 1.78} and both["contact"]["friction"] == 0.6
    with pytest.raises(ParameterError, match=r"body mass 250 kg is outside .*\[5, 200\] kg"):
        body_params(None, mass=250.0)


def test_the_declaration_gives_every_model_and_gait_reader_the_same_body_and_schedule():
    default = declare_walk("human", setup="balanced")
    for name in default.names():  # the default declares neither: the nodes' own defaults
        assert "params_file" not in default.node(name).params
        assert "cycles" not in default.node(name).params
    for scenario, setup in (("robian", None), ("human", "balanced")):
        g = declare_walk(scenario, setup=setup, params_file="/tmp/body.yaml", cycles=10)
        for name in g.names():
            p = g.parameters(name)
            # each node but the GSE (its laws integrate the measured wrench) loads the gait
            assert p.get("cycles") == (None if name == "gse_node" else 10), name
            # gait_player plans no model: the others build the model or the RPPP
            assert p.get("params_file") == (None if name == "gait_player" else "/tmp/body.yaml")
    ext = declare_walk(robot="replay", torso_wrench=True, params_file="/b.yaml", cycles=3)
    assert ext.parameters("torso_wrench")["params_file"] == "/b.yaml"
    assert ext.parameters("torso_wrench")["cycles"] == 3
    with pytest.raises(ValueError, match=r"cycles = 0 is outside the allowed range \[1, 1000\]"):
        declare_walk(cycles=0)


def test_a_longer_walk_gives_its_controllers_time_to_plan_before_tick_0():
    # gait_player and zmp_controller plan the whole walk before their first command: sim_node
    # waits the longer for it, and robian walk for sim_node's first state (the default graph
    # keeps sim_node's own 30 s: no parameter)
    assert "start_timeout" not in declare_walk().parameters("sim_node")
    long = declare_walk(cycles=100).parameters("sim_node")
    assert long["start_timeout"] == start_timeout_s(100) == START_TIMEOUT_S + 98 * PLAN_S_PER_CYCLE
    assert start_timeout_s(1) == START_TIMEOUT_S
    assert cli_walk.first_state_timeout_s() == cli_walk.ROBOT_FIRST_STATE_S
    first = cli_walk.first_state_timeout_s(100)
    assert first == cli_walk.ROBOT_FIRST_STATE_S + 98 * PLAN_S_PER_CYCLE
    p = cli_walk.Progress(0.0)  # not started: no state heard yet
    assert cli_walk.robot_hang(p, started=0.0, now=first - 1.0, first_state_s=first) == ""
    assert "no /joint_states" in cli_walk.robot_hang(p, 0.0, now=first + 1.0, first_state_s=first)
    with pytest.raises(ValueError, match=r"cycles = 0 is outside the allowed range"):
        start_timeout_s(0)


def test_cycles_lengthen_the_cycles_stage_only_and_the_pattern_steps_twice_per_cycle():
    assert stage_table() == STAGES  # the paper's schedule, the same numbers
    assert [(s.name, s.t0, s.t1) for s in STAGES] == [
        ("positioning", 0.0, 1.2),
        ("launching", 1.2, 2.4),
        ("cycles", 2.4, 4.8),
        ("stopping", 4.8, 6.0),
        ("standing", 6.0, 7.0),
    ]
    two, ten = load_gait(), load_gait(cycles=10)
    assert ten.duration == pytest.approx(two.duration + 8 * 1.2)
    st = {s.name: s for s in ten.stages}
    assert st["cycles"].t1 - st["cycles"].t0 == pytest.approx(12.0)
    t = np.arange(0.0, 4.8, 0.01)  # the same laws until the paper's schedule stops
    np.testing.assert_array_equal(two.evaluate(t)[0], ten.evaluate(t)[0])
    q_end, _, _ = ten.evaluate(ten.duration - 0.01)
    np.testing.assert_array_equal(q_end, two.q_init)  # it stops and stands as the paper's
    geom = robian16_geometry()
    three = load_gait(cycles=3)
    params = params_from_gait(three, geom)
    assert params.n_steps == 6 and params_from_gait(two, geom).n_steps == 4
    stages = tuple((s.name, s.t0, s.t1) for s in three.stages)
    steps, _ = plan_footsteps(params, geom, stages)
    assert len(steps) == 1 + 6 + 1  # the half step, two per cycle, the closing step
    assert steps[-2].t_land <= st["cycles"].t0 + 3 * 1.2  # the last in the cycles stage
    with pytest.raises(Exception, match="need"):  # 4 steps do not fit one cycle
        plan_footsteps(WalkParams(n_steps=4), geom, tuple(
            (s.name, s.t0, s.t1) for s in load_gait(cycles=1).stages))  # fmt: skip


def test_a_walk_of_another_body_and_its_study_figures_match_the_bag(tmp_path):
    """One short composed walk of a 30 kg, 1.20 m manikin from a written parameter file,
    recorded: the bag's model is that body, and the study's in-memory sole trace is the bag
    evaluation's, tick for tick (the plain human replay: no pattern to plan, a cheap walk)."""
    path = write_params(body_params(None, mass=30.0, height=1.2), tmp_path / "logs")
    trace = SoleTrace()
    run = run_composed(
        tmp_path / "bag", "human", "human", duration=0.4, params_file=str(path), on_tick=trace
    )
    assert run.status == 0, run.error
    msgs = read_decoded(tmp_path / "bag")
    bag = sole_poses(msgs)
    assert bag.mass == pytest.approx(30.0, abs=1e-5)  # the body reached the simulated model
    mine = trace.poses()
    assert mine.kind == bag.kind == "human25" and mine.mass == pytest.approx(bag.mass)
    np.testing.assert_array_equal(mine.stamps, bag.stamps)
    for side in ("left", "right"):
        # the bag's model is its /robot_description, which MuJoCo writes with 6 significant
        # digits: the soles agree to well under a micrometre, not to the bit
        np.testing.assert_allclose(mine.pos[side], bag.pos[side], rtol=0, atol=1e-6)
        np.testing.assert_allclose(mine.rot[side], bag.rot[side], rtol=0, atol=1e-5)
        np.testing.assert_array_equal(mine.wrench[side], bag.wrench[side])
    params = load_params(path)
    stages = stage_table()
    fig, from_bag = walk_figures(mine, stages, params), walk_figures(bag, stages, params)
    assert fig.stances == from_bag.stances
    assert fig.max_slip_mm == pytest.approx(from_bag.max_slip_mm, abs=1e-3)
    assert fig.zmp_walk == pytest.approx(from_bag.zmp_walk, abs=0.01)
    assert fig.stances == 2 and fig.max_slip_mm < 5.0  # both feet stand in the positioning
    assert fig.zmp_cycles is None  # 0.4 s: no tick in the cycles yet
    # the summary scores the ZMP against this body's sole once the bag holds its parameter
    # file (robian walk copies it in), not against the shipped body's
    shipped = summarize(tmp_path / "bag").series["zmp_margin_m"]
    assert run_params(tmp_path / "bag") is None
    keep_with_bag(str(path), tmp_path / "bag")
    assert run_params(tmp_path / "bag") == params
    own = summarize(tmp_path / "bag").series["zmp_margin_m"]
    np.testing.assert_array_equal(own, zmp_margins(bag, params))
    finite = np.isfinite(own) & np.isfinite(shipped)
    # 1.20 m against the shipped 1.10 m: a longer, wider foot, every margin larger
    assert finite.any() and np.all(own[finite] > shipped[finite])


def test_stability_map_is_drawn_with_friction_as_the_marker(tmp_path):
    def row(m, h, f, fell):
        return StudyRow("body.mass", m, fell, 9.0, 1.0, 0.0, 2.0, m, 1.0,
                        body_mass_kg=m, height_m=h, friction=f)  # fmt: skip

    rows = [row(25, 1.1, 0.9, None), row(75, 1.78, 0.9, 2.1), row(24, 1.1, 0.7, None)]
    out = draw_stability_map(rows, tmp_path / "map.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    assert friction_bands([0.9, 0.7, 0.9]) == [(0.7, 0.7), (0.9, 0.9)]
    bands = friction_bands(list(np.linspace(0.6, 1.0, 40)))
    assert len(bands) == 6 and bands[0][0] == 0.6 and bands[-1][1] == 1.0
    assert varies_body([("body.height", 1.2)]) and not varies_body([("contact.friction", 1)])
    with pytest.raises(ValueError, match="no run with a body"):
        draw_stability_map([StudyRow("", None, None, 1, 0, 0, 0, 25, 1)], tmp_path / "x.png")
    json.dumps(rows[1].to_dict())  # the JSON rows carry the new fields


def test_an_intact_body_s_fall_is_named_by_the_pelvis_at_the_fallen_tick():
    """fell_towards reads the pelvis orientation at the first tick at or after the fall (the
    run's last when the fall closed it), the side named plainly for an intact body; the
    study table prints it."""
    trace = SoleTrace()
    a = math.radians(35.0)
    upright, rolled_right = (1.0, 0.0, 0.0, 0.0), (math.cos(a / 2), math.sin(a / 2), 0.0, 0.0)
    pitched_fwd = (math.cos(a / 2), 0.0, math.sin(a / 2), 0.0)
    for i, q in enumerate([upright, upright, rolled_right, pitched_fwd]):
        trace.stamps.append(i * 2_000_000)  # 2 ms ticks
        trace.quat.append(np.array(q))
    assert fell_towards(trace, None) is None  # stood
    assert fell_towards(trace, 0.004).startswith("to the right and ")
    assert fell_towards(trace, 0.0035).startswith("to the right and ")  # the tick at or after
    assert fell_towards(trace, 0.006).startswith("forward and to the")
    assert fell_towards(trace, 0.1).startswith("forward")  # the last tick
    assert fell_towards(trace, 0.004, "right").startswith("to the prosthetic side (right) and")
    rows = [
        StudyRow("", None, None, 9.0, 1.0, 0.0, 2.0, 25.0, 1.0),
        StudyRow("body.mass", 75.0, 2.27, 2.27, 0.5, 0.2, 30.2, 75.0, 1.0,
                 fell_towards="to the left and forward"),
    ]  # fmt: skip
    table = format_table(rows).splitlines()
    assert table[0].endswith("fell towards") and table[3].endswith("to the left and forward")
    assert table[2].endswith("  -")  # the nominal stood


def test_the_sweep_is_a_latin_hypercube_over_the_box_with_the_reference_bodies():
    n = 40
    samples = latin_hypercube(n, seed=0)
    assert samples == latin_hypercube(n, seed=0) != latin_hypercube(n, seed=1)
    assert len(samples) == n + 2 and samples[-2:] == (
        [
            (("body.mass", 75.0), ("body.height", 1.78), ("contact.friction", 0.8)),
            (("body.mass", 25.0), ("body.height", 1.1), ("contact.friction", 0.8)),
        ]
    )
    h = np.array([dict(s)["body.height"] for s in samples[:n]])
    m = np.array([dict(s)["body.mass"] for s in samples[:n]])
    f = np.array([dict(s)["contact.friction"] for s in samples[:n]])
    # one sample in each n-th of each range (to the rounding of the values)
    for x, (lo, hi) in ((h, (1.0, 1.95)), (f, (0.6, 1.0))):
        assert lo <= x.min() and x.max() <= hi
        bins = np.clip(np.floor((x - lo) / (hi - lo) * n).astype(int), 0, n - 1)
        # the rounding (1 mm, 1e-4) moves a value across a stratum's edge rarely (seed 0: never)
        assert len(set(bins)) >= n - 1
    assert m.min() >= 20.0 and m.max() <= 110.0
    bmi = m / h**2
    assert 14.5 <= bmi.min() and bmi.max() <= 35.5
    params = load_params()
    body = varied_many(params, samples[-2])  # mass and height change together
    assert body["body"] == {"mass": 75.0, "height": 1.78} and body["contact"]["friction"] == 0.8
    with pytest.raises(ParameterError, match="body-mass index of 62.0"):
        varied_many(params, [("body.mass", 75.0)])  # alone at 1.10 m
    with pytest.raises(ValueError, match="n >= 1"):
        latin_hypercube(0)


def test_every_body_of_the_40_sample_sweep_builds_with_the_contact_mujoco_can_carry():
    # robian study --sample 40 checks each body's model before the first walk: at a fixed
    # 50 kN/m per point 4 bodies of 20-23 kg were refused (time constant under 2 steps)
    params = load_params()
    for point in latin_hypercube(40, seed=0):
        body = varied_many(params, point)
        for kind in ("human25", "robian16"):
            check_model(kind, body)


def test_a_run_that_ended_early_counts_its_missing_ticks_outside_the_sole():
    # two feet flat under a standing load, ZMP between them: inside, every tick
    n, dt = 200, 0.002
    t = 1.2 + dt * np.arange(n)  # 1.2-1.6 s: the launching stage
    pos = {"left": np.tile([0.0, 0.05, 0.0], (n, 1)), "right": np.tile([0.0, -0.05, 0.0], (n, 1))}
    rot = {s: np.tile(np.eye(3), (n, 1, 1)) for s in pos}
    wrench = {s: np.tile([0.0, 0.0, 120.0, 0.0, 0.0, 0.0], (n, 1)) for s in pos}
    poses = SolePoses(np.round(t * 1e9).astype(np.int64), t, pos, rot, wrench, 25.0, "human25")
    full = walk_figures(poses, STAGES)
    assert full.zmp_walk == 1.0 and full.zmp_cycles is None
    # a run meant to go to 2.0 s that stopped at 1.6 s: half of its walk ticks are missing
    cut = walk_figures(poses, STAGES, until_s=2.0)
    assert cut.zmp_walk == pytest.approx(0.5, abs=0.01)
