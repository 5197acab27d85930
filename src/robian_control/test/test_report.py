"""`robian bag report`: figures from a real recorded run, summary.json, index.html.

One short robian16 run (recorder, gait_player, gse_node, zmp_controller, sim_node over
DDS in lockstep) is recorded once per module and shared. A second bag is written from it
with only some topics (raw MCAP copy of the chosen channels), to check that the report
draws exactly what the topics allow.
"""

from __future__ import annotations

import json
import math
import re
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from report_bags import record_robian16  # noqa: E402

from robian_control import cli_analyze, report  # noqa: E402
from robian_control.cli_report import default_out, main  # noqa: E402
from robian_msgs_py import contract  # noqa: E402
from robian_msgs_py.cli.common import CliError  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: Simulated time of the shared run [s]: most of the positioning stage, in which the
#: wrench, the GSE laws and the ZMP already move.
DURATION_S = 1.0


@pytest.fixture(scope="module")
def robian_bag(tmp_path_factory) -> Path:
    return record_robian16(tmp_path_factory.mktemp("report") / "robian16", DURATION_S)


@pytest.fixture(scope="module")
def full_report(robian_bag, tmp_path_factory) -> report.Report:
    return report.build_report(robian_bag, tmp_path_factory.mktemp("out") / "rep", log=None)


def _png_ok(path: Path) -> bool:
    data = path.read_bytes()
    return len(data) > 10_000 and data[:8] == PNG_MAGIC


def test_report_and_summary_print_the_same_zmp_margin(robian_bag, full_report):
    from robian_control.evaluation import summarize

    walk = summarize(robian_bag)
    zmp = full_report.summary["figures"]["zmp"]["numbers"]
    m = walk.series["zmp_margin_m"]
    ok = np.isfinite(m)
    assert ok.sum() > 400  # standing on both feet: (nearly) every tick is supported
    # one definition: the same ticks, the same share, the same worst margin
    assert zmp["samples_supported"] == int(ok.sum())
    assert zmp["fraction_margin_ge_10mm"] == round(float(np.mean(m[ok] >= 0.010)), 4)
    assert zmp["min_margin_m"] == round(float(np.nanmin(m)), 4)
    for key in ("zmp_margin_share_cycles", "zmp_margin_share_walk"):
        v = getattr(walk, key)  # None here: the run ends before the cycles and the walk
        assert zmp[key] == (None if v is None else round(v, 4))
    page = full_report.index_path.read_text()
    assert f"{100 * np.mean(m[ok] >= 0.010):.1f} % of the supported ticks" in page


def test_full_bag_draws_every_figure_its_topics_allow(full_report):
    expected = {
        "wrench_embedded",
        "equivalence_forces",
        "equivalence_moments",
        "rppp_motions",
        "moving_masses",
        "zmp",
        "ground_reaction",
        "joint_kinetics",
        "tracking",
        "base",
    }
    assert set(full_report.figures) == expected, full_report.skipped
    for name, path in full_report.figures.items():
        assert path.name == f"{name}.png"
        assert _png_ok(path), name
    # robian16 has no walking manikin: the in-walk wrench is skipped, with the reason; a
    # run of the positioning stage has no complete gait cycle, and none to pair with the
    # human laws.
    assert set(full_report.skipped) == {"wrench_inwalk", "gait_cycles", "human_likeness"}
    assert contract.TORSO_WRENCH_IN_WALK.name in full_report.skipped["wrench_inwalk"]
    assert "no complete gait cycle" in full_report.skipped["gait_cycles"]
    assert "no whole gait cycle" in full_report.skipped["human_likeness"]


def _png_size(path: Path) -> tuple[int, int]:
    """(width, height) [px] from the PNG's IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and data[12:16] == b"IHDR", path
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_analyze_draws_the_papers_figures_as_the_report_does(robian_bag, full_report, tmp_path):
    """`robian analyze` and `robian bag report` draw Figs. 3, 6, 7, 8 with one function each.

    Each drawing has its own figure size and resolution: a second drawing of a figure
    (analyze drew Figs. 6-8 at 1100 x 880 / 1540 x 1100 px, the report at 1000 x 800 /
    1400 x 1000) shows as a different size.
    """
    out = tmp_path / "eq"
    assert cli_analyze.main(["equivalence", str(robian_bag), "--out", str(out)]) == 0
    assert cli_analyze.main(["coupling", str(robian_bag), "--plot", str(tmp_path / "c.png")]) == 0
    pairs = {
        "fig6_forces.png": "equivalence_forces",
        "fig7_moments.png": "equivalence_moments",
        "fig8_motions.png": "rppp_motions",
    }
    for analyze_name, report_name in pairs.items():
        assert _png_ok(out / analyze_name), analyze_name
        assert _png_size(out / analyze_name) == _png_size(full_report.figures[report_name])
    assert (out / "equivalence.json").is_file()
    assert _png_size(tmp_path / "c.png") == _png_size(full_report.figures["wrench_embedded"])


def test_summary_agrees_with_the_walk_evaluation(robian_bag, full_report):
    from robian_control.evaluation import summarize

    on_disk = json.loads(full_report.summary_path.read_text())
    expected = json.loads(json.dumps(summarize(robian_bag).to_dict()))
    assert on_disk["walk"] == expected
    assert on_disk["model"] == "robian16"
    # The report's own tracking (its code path) gives the evaluation's leg RMS.
    leg = on_disk["figures"]["tracking"]["numbers"][contract.LEG_COMMAND.name]
    assert leg["rms_deg"] == pytest.approx(expected["leg_tracking_rms_deg"], rel=1e-3)
    # The RPPP ranges of the measured motions are the evaluation's.
    meas = on_disk["figures"]["rppp_motions"]["numbers"]["measured"]
    for j, (lo, hi) in expected["rppp_range_m"].items():
        assert meas[j]["min"] == pytest.approx(lo, abs=1e-4)
        assert meas[j]["max"] == pytest.approx(hi, abs=1e-4)
    # Topic counts: one /joint_states message per tick plus the initial state.
    assert on_disk["topics"][contract.JOINT_STATES.name] == expected["ticks"] + 1


def test_summary_coupling_and_equivalence_numbers(robian_bag, full_report):
    from robian_gse.coupling import coupling
    from robian_msgs_py import convert as cv
    from robian_msgs_py.decoded import read_decoded

    s = json.loads(full_report.summary_path.read_text())
    msgs = read_decoded(robian_bag, {contract.TORSO_WRENCH.name})[contract.TORSO_WRENCH.name]
    w = np.array([cv.wrench_array(m) for m in msgs])
    fit = coupling(w)
    assert s["coupling"]["embedded"]["all"]["k1"]["k"] == pytest.approx(fit.k1_fit.k)
    assert s["coupling"]["embedded"]["all"]["k2"]["r2"] == pytest.approx(fit.k2_fit.r2)
    eq = s["figures"]["equivalence_forces"]["numbers"]
    assert eq["laws_topic"] == contract.GSE_COMMAND.name
    # The GSE's vertical input (paper Fy) is reproduced by the MuJoCo RPPP along its laws.
    assert eq["paper_Fy"]["nrms"] < 0.02
    zmp = s["figures"]["zmp"]["numbers"]
    # the headline is the walk summary's figure (robian_control.support), whatever the run
    # recorded; the controller's /zmp/filtered is scored beside it against the same outline
    assert zmp["main"] == "ground_truth_filtered"
    assert zmp[contract.ZMP_FILTERED.name]["samples_supported"] > 0
    assert zmp["samples_supported"] > 0
    assert 0.0 <= zmp["fraction_margin_ge_10mm"] <= 1.0
    # Standing on both feet in the positioning stage, the ground-truth ZMP (recorded foot
    # wrenches placed by forward kinematics) lies well inside the outline of both soles.
    truth = zmp["ground_truth"]
    assert truth["samples_in_air"] == 0
    assert truth["fraction_margin_ge_10mm_by_stage"]["positioning"] == 1.0
    grf = s["figures"]["ground_reaction"]["numbers"]
    # Standing still at the start on both feet: each carries a share of the body weight.
    assert grf["per_foot"]["left"]["peak_bw"] > 0.3
    assert grf["per_foot"]["right"]["peak_bw"] > 0.3


def test_index_html_shows_every_figure_and_the_skipped_list(full_report):
    page = full_report.index_path.read_text()
    for name, path in full_report.figures.items():
        assert f'<a href="{path.name}"><img src="{path.name}"' in page, name  # full size
        assert html_escape(report.FIGURES[name][:40]) in page
    assert "Skipped" in page and html_escape(report.TITLES["wrench_inwalk"]) in page
    assert "summary.json" in page


def html_escape(text: str) -> str:
    import html

    return html.escape(text)


def _copy_topics(src_bag: Path, dst: Path, topics: set[str]) -> Path:
    """A bag (.mcap) with only the given topics: raw copy of schemas, channels, messages."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    src = next(src_bag.glob("*.mcap"))
    with open(src, "rb") as f_in, open(dst, "wb") as f_out:
        reader = make_reader(f_in)
        w = Writer(f_out)
        w.start(profile="ros2", library="test_report")
        schema_ids: dict[int, int] = {}
        chan_ids: dict[int, int] = {}
        for schema, channel, msg in reader.iter_messages(topics=sorted(topics)):
            if schema.id not in schema_ids:
                sid = w.register_schema(schema.name, schema.encoding, schema.data)
                schema_ids[schema.id] = sid
            if channel.id not in chan_ids:
                chan_ids[channel.id] = w.register_channel(
                    channel.topic,
                    channel.message_encoding,
                    schema_ids[schema.id],
                    dict(channel.metadata),
                )
            w.add_message(
                chan_ids[channel.id], msg.log_time, msg.data, msg.publish_time, msg.sequence
            )
        w.finish()
    return dst


PARTIAL_TOPICS = {
    contract.TORSO_WRENCH.name,
    contract.FOOT_CONTACT_LEFT.name,
    contract.FOOT_CONTACT_RIGHT.name,
    contract.ROBOT_DESCRIPTION.name,
}


@pytest.fixture(scope="module")
def partial_bag(robian_bag, tmp_path_factory) -> Path:
    return _copy_topics(robian_bag, tmp_path_factory.mktemp("partial") / "p.mcap", PARTIAL_TOPICS)


def test_partial_bag_draws_only_what_its_topics_allow(partial_bag, tmp_path):
    topics = PARTIAL_TOPICS
    rep = report.build_report(partial_bag, tmp_path / "rep", log=None)
    assert set(rep.figures) == {"wrench_embedded", "ground_reaction"}, rep.skipped
    assert all(_png_ok(p) for p in rep.figures.values())
    assert set(rep.skipped) == (set(report.FIGURES) - set(rep.figures)) | {"walk_summary"}
    assert contract.JOINT_STATES.name in rep.skipped["joint_kinetics"]
    assert contract.GSE_COMMAND.name in rep.skipped["equivalence_forces"]
    assert contract.ODOM.name in rep.skipped["base"]
    s = json.loads(rep.summary_path.read_text())
    assert s["walk"] is None and set(s["topics"]) == topics
    page = rep.index_path.read_text()
    assert all(f"<b>{html_escape(report.TITLES[n])}</b>" in page for n in rep.skipped)
    assert 'src="zmp.png"' not in page


def test_cli_writes_the_report_and_bad_input_is_one_line(partial_bag, tmp_path, capsys):
    out = tmp_path / "cli"
    assert main([str(partial_bag), "--out", str(out), "--only", "wrench_embedded,zmp", "-q"]) == 0
    assert (out / "wrench_embedded.png").exists() and (out / "index.html").exists()
    assert not (out / "zmp.png").exists()
    assert "1 figures, 2 skipped" in capsys.readouterr().out  # zmp and the walk summary
    assert default_out(partial_bag) == partial_bag.parent / "p-report"

    bad = tmp_path / "not_a_bag"
    bad.mkdir()
    (bad / "x.mcap").write_bytes(b"this is not an MCAP file at all" * 10)
    cases = [
        ([str(tmp_path / "missing")], "no bag at"),
        ([str(bad)], "not a readable MCAP bag"),
        ([str(tmp_path)], "without an .mcap file"),
        ([str(partial_bag), "--only", "nonsense"], "unknown figure"),
    ]
    for argv, text in cases:
        with pytest.raises(CliError) as exc:
            main(argv)
        msg = str(exc.value)
        assert text in msg and "\n" not in msg, msg


def test_geometry_helpers():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [1, 0.5]], dtype=float)
    hull = report.convex_hull(square)
    assert len(hull) == 4
    # Counter-clockwise: positive signed area.
    x, y = hull[:, 0], hull[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(1.0)
    assert report.polygon_margin(np.array([0.5, 0.5]), hull) == pytest.approx(0.5)
    assert report.polygon_margin(np.array([0.9, 0.5]), hull) == pytest.approx(0.1)
    assert report.polygon_margin(np.array([2.0, 0.5]), hull) == pytest.approx(-1.0)
    assert report.polygon_margin(np.array([2.0, 2.0]), hull) == pytest.approx(-math.sqrt(2))
    load = np.array([0, 5, 5, 5, 5, 5, 0, 5, 5, 0, 5, 5, 5, 5, 5, 5], dtype=float)
    assert report.stance_spans(load, 1.0) == [(1, 6), (10, 16)]
    assert report.symmetry_index(1.1, 0.9) == pytest.approx(20.0)
    assert report.symmetry_index(0.0, 0.0) is None


def test_compare_draws_and_tabulates_the_baselines(robian_bag, partial_bag, tmp_path):
    """--compare: the run and a baseline (here the same 1 s walk without ZMP control,
    composed) in comparison.png, summary.json's comparison and index.html's table."""
    from robian_control.composed import run_composed

    base = tmp_path / "no-zmp"
    assert run_composed(base, zmp_enabled=False, duration=DURATION_S).status == 0
    rep = report.build_report(robian_bag, tmp_path / "rep", log=None, compare=[base])
    assert _png_ok(rep.figures["comparison"])
    runs = rep.summary["comparison"]
    assert list(runs) == ["robian16", "no-zmp"]
    assert runs["robian16"] == rep.summary["walk"]
    # ZMP control moves the masses: the runs differ, each as its own summary says
    assert runs["no-zmp"]["rppp_range_m"] != runs["robian16"]["rppp_range_m"]
    page = rep.index_path.read_text()
    assert "<h2>Runs compared</h2>" in page and "<th>no-zmp</th>" in page
    assert 'src="comparison.png"' in page
    with pytest.raises(report.ReportError, match=r"p\.mcap: cannot compare"):
        report.build_report(robian_bag, tmp_path / "bad", log=None, compare=[partial_bag])


#: What no reader should see: code identifiers (snake_case not inside a topic name or a
#: command-line flag), Python list reprs, issue numbers, module paths, design-doc names.
LEAKS = (
    re.compile(r"(?<![/\w.-])[a-z][a-z0-9]*_[a-z0-9_]+"),
    re.compile(r"\['|'\]"),
    re.compile(r"\bissue\s*#?\d", re.I),
    re.compile(r"robian_|\.py\b|" + "DES" + "IGN"),  # split: the doc-reference test reads this
)


def _leaks(text: str) -> list[str]:
    return [m.group(0) for rx in LEAKS for m in rx.finditer(text)]


class _VisibleText(HTMLParser):
    """The text of a page a reader sees, without <code> (the bag's path, the model) and
    the <title>."""

    def __init__(self) -> None:
        super().__init__()
        self.skip = 0
        self.chunks: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.skip += tag in ("code", "title", "style")
        alt = dict(attrs).get("alt")
        if alt:
            self.chunks.append(alt)

    def handle_endtag(self, tag):
        self.skip -= tag in ("code", "title", "style")

    def handle_data(self, data):
        if not self.skip:
            self.chunks.append(data)


def test_leak_patterns_catch_what_the_report_used_to_show():
    for bad in (
        "wrench_embedded",
        "controller's ZMP in ['odom']",
        "issue" + " 9's baselines",  # split: the doc-reference test reads this file
        "left_hip_pitch",
        "robian_control.support",
        "left (left_sole)",
    ):
        assert _leaks(bad), bad
    for good in ("Topic /torso/wrench/in_walk.", "`--no-zmp`", "Fig. 3: torso wrench"):
        assert not _leaks(good), good


def test_no_internal_identifiers_in_any_text_a_reader_sees(robian_bag, tmp_path, monkeypatch):
    """Every matplotlib Text of every figure (titles, axes, ticks, legends, annotations),
    the comparison figure's included, and index.html's visible text."""
    import shutil

    import matplotlib.figure
    import matplotlib.text

    from robian_control.report.common import PAPER_DIRECTIONS

    texts: dict[str, list[str]] = {}
    save = matplotlib.figure.Figure.savefig

    def collect(fig, fname, *args, **kw):
        texts[Path(fname).name] = [t.get_text() for t in fig.findobj(matplotlib.text.Text)]
        return save(fig, fname, *args, **kw)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", collect)
    other = tmp_path / "other-run"
    shutil.copytree(robian_bag, other)
    rep = report.build_report(robian_bag, tmp_path / "rep", log=None, compare=[other])
    assert set(texts) == {p.name for p in rep.figures.values()}
    found = {name: sorted({leak for t in ts for leak in _leaks(t)}) for name, ts in texts.items()}
    assert not any(found.values()), {k: v for k, v in found.items() if v}
    parser = _VisibleText()
    parser.feed(rep.index_path.read_text())
    page = "\n".join(parser.chunks)
    assert not _leaks(page), _leaks(page)
    for name in rep.figures:  # the headings are the titles for readers
        assert f"<h2>{html_escape(report.TITLES[name])}</h2>" in rep.index_path.read_text()
    # every force and moment axis says its direction (Figs. 6 and 7 said only "Fx [N]")
    for name, comps in (("equivalence_forces", "Fx Fy Fz"), ("equivalence_moments", "Mx My Mz")):
        for c in comps.split():
            want = f"{c} [{'N' if c[0] == 'F' else 'N m'}]\n({PAPER_DIRECTIONS[c]})"
            assert want in texts[f"{name}.png"], (name, c)
    assert report.TITLES["zmp"].startswith("Fig. 9")
    assert report.TITLES["rppp_motions"].startswith("Fig. 8")


def test_rppp_helpers_find_the_held_command_and_low_pass():
    from robian_control.report.fig_rppp import held_at_stroke, lowpass

    t = np.arange(400) * 0.001
    q = np.minimum(0.2 * np.sin(2 * np.pi * t), 0.11)  # clipped at 0.11 m from ~0.09 s
    qd = np.gradient(q, t)
    qd[q >= 0.11] = 0.0  # the controller zeroes a clipped command's velocity
    held = held_at_stroke(q, qd)
    assert held.sum() == int(np.sum(q >= 0.11)) > 50
    free = 0.2 * np.sin(2 * np.pi * t)  # an ordinary peak is not a held command
    assert not held_at_stroke(free, np.gradient(free, t)).any()
    rng = np.random.default_rng(0)
    slow = np.sin(2 * np.pi * 2.0 * t)[:, None]
    noisy = slow + 0.5 * rng.standard_normal(slow.shape)
    f = lowpass(t, noisy, 20.0)
    assert np.std(f - slow) < 0.25 * np.std(noisy - slow)


def test_gait_cycle_figure_averages_only_the_established_walking():
    """The human walk's events (measured on its report): the left foot's second cycle
    runs from 4.056 s to the stop's last heel strike at 5.862 s (1.8 s long); it was
    averaged with the steady cycle. The right cycles start 56 ms early and end 102 ms
    early (the strikes lead the schedule's phases) and are kept."""
    from robian_control.evaluation import CYCLES_S
    from robian_control.report.fig_joints import CYCLE_STAGE_TOL_S, in_walking_stage

    left = [(2.856, 4.056), (4.056, 5.862)]
    right = [(2.344, 3.502), (3.502, 4.698)]
    assert in_walking_stage(left) == [True, False]
    assert in_walking_stage(right) == [True, True]
    # the launch's cycle is not the steady walk either, nor one just past the stage's end
    assert in_walking_stage([(1.2, 2.4), (3.6, CYCLES_S[1] + CYCLE_STAGE_TOL_S + 0.01)]) == [
        False,
        False,
    ]


def test_ankle_angle_reads_dorsiflexion_positive_as_the_gait_law_defines_it():
    """The report's ankle +35-40 deg is dorsiflexion, not a sign error: the same mapping
    reads the human gait law's documented 19.6 deg dorsiflexion in terminal stance and 12.3
    deg plantarflexion after toe-off (robian_sim.gait.normative) with those signs."""
    from robian_control.report.fig_joints import SAGITTAL, beyond_range
    from robian_sim.gait import load_gait

    law = load_gait("normative", "human25")
    q = law.evaluate(np.arange(0.0, law.duration, 0.002))[0]
    signs = {suffix: sign for suffix, _, sign, _ in SAGITTAL}
    ankle = np.degrees(signs["ankle_pitch"] * q[:, law.joint_names.index("left_ankle_pitch")])
    assert round(float(ankle.max()), 1) == 19.6  # dorsiflexion, positive
    assert round(float(ankle.min()), 1) == -12.3  # plantarflexion, negative
    knee = np.degrees(signs["knee_pitch"] * q[:, law.joint_names.index("left_knee_pitch")])
    assert 55.0 < knee.max() < 65.0  # the swing's knee flexion, positive
    # the model's ankle range in the figure's angle: dorsiflexion 20, plantarflexion 50
    assert beyond_range(np.array([-55.0, 0.0, 21.0, 35.0]), (-50.0, 20.0)) == (1, 2)
    assert beyond_range(np.array([35.0]), None) == (0, 0)


def test_rppp_actuator_loads_match_mujocos_dynamics():
    """The figure's loads: F = m a (+ m g vertical), tau = (Iy + m3 q2^2 + m5 q4^2) alpha;
    the rotation's inertia with the sliders away from the axis is MuJoCo's, not assumed."""
    import mujoco

    from robian_control.report.fig_rppp import RpppInertia, actuator_loads
    from robian_sim import models
    from robian_sim.params import rppp_params

    inertia = RpppInertia.from_params(rppp_params())
    model = models.build_model("robian16")
    d = mujoco.MjData(model)
    adr = {j: model.joint(j).qposadr[0] for j in contract.RPPP_JOINTS}
    dof = model.joint(contract.RPPP_JOINTS[0]).dofadr[0]
    for q2, q4 in ((0.0, 0.0), (0.11, -0.06), (-0.05, 0.09)):
        torque = []
        for acc in (0.0, 2.0):
            d.qpos[:] = model.qpos0
            d.qpos[adr["rppp_slide_x"]], d.qpos[adr["rppp_slide_y"]] = q2, q4
            d.qvel[:] = 0.0
            d.qacc[:] = 0.0
            d.qacc[dof] = acc
            mujoco.mj_inverse(model, d)
            torque.append(float(d.qfrc_inverse[dof]))
        q = np.array([[0.0, q2, 0.01, q4]])
        qdd = np.array([[2.0, 3.0, -1.5, 4.0]])
        tau, fx, fz, fy = actuator_loads(q, qdd, inertia)[0]
        assert tau == pytest.approx(torque[1] - torque[0], rel=1e-6)
        assert (fx, fy) == pytest.approx((3.0 * inertia.m_x, 4.0 * inertia.m_y))
        assert fz == pytest.approx(inertia.m_z * (9.81 - 1.5))  # holds its weight too


def test_rppp_figure_loads_are_the_model_that_ran(robian_bag, full_report):
    """The masses and inertia come from the recorded model (Table I's); the simulator's
    vertical actuator carries the vertical mass's weight while the masses rest."""
    from robian_control.report.bag import BagData
    from robian_control.report.fig_rppp import RpppInertia, _inertia
    from robian_sim.params import rppp_params

    data = BagData(robian_bag)
    got, table = _inertia(data), RpppInertia.from_params(rppp_params())
    for k in ("m_x", "m_z", "m_y", "i0"):
        assert getattr(got, k) == pytest.approx(getattr(table, k), rel=1e-6), k
    js = data.joint_states()
    fz = js.data["effort"][:, js.names.index("rppp_slide_z")]
    assert np.median(fz) == pytest.approx(table.m_z * 9.81, rel=0.1)
    numbers = full_report.summary["figures"]["rppp_motions"]["numbers"]
    applied = numbers["applied_by_the_simulator"]["rppp_slide_z"]["peak_actuator_load"]
    assert applied >= table.m_z * 9.81 * 0.9
    assert numbers["executed_command"]["rppp_slide_z"]["peak_actuator_load"] > 0


def test_human_likeness_pairing_is_the_summarys_and_the_figures(tmp_path):
    """evaluation.human_pairing: the human laws themselves pair at r = 1 and 0 deg RMS, a
    constant offset keeps r and costs its size in RMS, and a law from another time drops
    r; the walk summary's figures and the report's legend are this one pairing's."""
    from robian_control.evaluation import (
        CYCLES_S,
        HUMAN_JOINTS,
        WalkSummary,
        _human_likeness,
        human_pairing,
    )
    from robian_control.report.fig_human import draw_human_likeness
    from robian_sim.gait import load_gait

    gait = load_gait("normative")
    names = list(gait.joint_names)
    t = np.arange(round(5.0 * contract.CONTROL_RATE_HZ)) / contract.CONTROL_RATE_HZ
    laws = gait.with_cycles(max(1, round((CYCLES_S[1] - CYCLES_S[0]) / float(gait.period))))
    q = np.array([np.asarray(laws.evaluate(float(x))[0]) for x in t])
    same = human_pairing(t, q, names)
    assert same is not None and int(same.cycle.max()) + 1 == 2  # the paper's two cycles
    assert same.t[0] >= CYCLES_S[0] and same.t[-1] < CYCLES_S[1]
    for j in HUMAN_JOINTS:
        assert same.summary()[j]["corr"] == pytest.approx(1.0, abs=1e-12)
        assert same.summary()[j]["rms_deg"] == pytest.approx(0.0, abs=1e-9)
    knee = [names.index(f"{s}_knee_pitch") for s in contract.SIDES]
    shifted = q.copy()
    shifted[:, knee] += math.radians(5.0)
    off = human_pairing(t, shifted, names).summary()["knee_pitch"]
    assert off["corr"] == pytest.approx(1.0, abs=1e-9)
    assert off["rms_deg"] == pytest.approx(5.0, abs=1e-6)
    late = q.copy()  # a quarter period late: the same curve, out of phase
    lag = round(0.25 * float(gait.period) * contract.CONTROL_RATE_HZ)
    late[lag:, knee] = q[:-lag, knee]
    lagged = human_pairing(t, late, names).summary()["knee_pitch"]
    assert lagged["corr"] < 0.5 and lagged["rms_deg"] > 10.0
    # a run that ends before the cycles has nothing to pair
    early = t < CYCLES_S[0]
    assert human_pairing(t[early], q[early], names) is None
    # the summary's human-likeness is the pairing's, number for number
    s = WalkSummary()
    _human_likeness(s, t, late, names)
    pairing = human_pairing(t, late, names)
    assert s.human_likeness == pairing.summary()
    numbers = draw_human_likeness(t, late, names, pairing, tmp_path / "h.png")
    assert _png_ok(tmp_path / "h.png")
    assert numbers["summary"]["knee_pitch"]["corr"] == round(lagged["corr"], 4)
    for side in contract.SIDES:
        fit = pairing.joint(f"{side}_knee_pitch")
        assert numbers[f"{side}_knee_pitch"]["rms_deg"] == round(fit["rms_deg"], 3)


def test_moving_masses_figure_reads_the_sliders_strokes_and_forces(robian_bag, full_report):
    """The moving-masses figure's numbers are the bag's: each slider's range, its least
    margin to the model's stroke and its peak servo force (/joint_states effort)."""
    from robian_control.report.bag import BagData
    from robian_control.report.fig_human import SLIDERS

    nums = full_report.summary["figures"]["moving_masses"]["numbers"]
    js = BagData(robian_bag).joint_states()
    for name, _ in SLIDERS:
        c = js.names.index(name)
        pos, force = js.data["q"][:, c], js.data["effort"][:, c]
        lo, hi = nums[name]["stroke_m"]
        assert lo < 0 < hi
        assert nums[name]["range_m"] == [round(float(pos.min()), 4), round(float(pos.max()), 4)]
        margin = 1e3 * float(np.min(np.minimum(pos - lo, hi - pos)))
        assert nums[name]["least_margin_to_stroke_mm"] == pytest.approx(margin, abs=0.06)
        assert nums[name]["peak_force_n"] == round(float(np.abs(force).max()), 3)
        assert nums[name]["command_ticks_at_limit"] >= 0
    # the vertical slider holds its mass against gravity: its force is never near zero
    c = js.names.index("rppp_slide_z")
    assert np.median(js.data["effort"][:, c]) > 5.0


def test_compare_sets_a_prosthesis_walk_beside_the_intact_walk(robian_bag, tmp_path):
    """--compare INTACT for a run with a prosthesis in its parameter file: the prosthesis
    figures of both walks with the check's verdicts, the torso wrench and the sliders of both
    in prosthesis_compare.png, their RMS differences in summary.json. The 'prosthesis' run is
    the shared bag's copy with a left ideal ankle declared (its messages the intact run's), so
    every difference must be exactly zero and every figure the two walks have within."""
    import shutil

    import yaml

    from robian_control.walk_params import body_params

    pros = tmp_path / "with-ideal"
    shutil.copytree(robian_bag, pros)
    data = body_params(None, prosthesis="left:ideal")
    (pros / contract.RUN_PARAMS_FILE).write_text(yaml.safe_dump(data, sort_keys=False))
    rep = report.build_report(pros, tmp_path / "rep", log=None, compare=[robian_bag],
                              only=["base"])  # fmt: skip
    assert _png_ok(rep.figures["prosthesis_compare"])
    pc = rep.summary["prosthesis_comparison"]
    assert (pc["side"], pc["kind"], pc["intact"]) == ("left", "powered", str(robian_bag))
    assert pc["torso_wrench_topic"] == contract.TORSO_WRENCH.name  # robian16: the embedded one
    assert pc["torso_wrench_rms"] == {"Fx": 0.0, "Fy": 0.0, "Fz": 0.0, "Mx": 0.0, "My": 0.0}
    assert pc["slider_rms_mm"] == {"rppp_slide_x": 0.0, "rppp_slide_z": 0.0, "rppp_slide_y": 0.0}
    assert pc["pelvis_off_mm"] == 0.0 and pc["within_tolerance"] is True
    verdicts = {(v["figure"], v["side"]): v for v in pc["verdicts"]}
    assert verdicts[("outcome", "")]["within"] is True
    assert verdicts[("distance_m", "")]["difference"] == 0.0
    # 1 s has no complete stance: the per-side figures are missing on both, not "within"
    assert verdicts[("push_off_work_j", "prosthetic")]["within"] is None
    page = rep.index_path.read_text()
    assert "<h2>The prosthesis against the intact walk</h2>" in page
    assert 'src="prosthesis_compare.png"' in page and "push-off work [J]" in page
    # the balance it walked with: the intact controllers unless the user asked otherwise
    assert pc["balance"] == "the intact controllers (prosthesis.balance 0)"
    assert "Balance: the intact controllers (prosthesis.balance 0)." in page
    parser = _VisibleText()
    parser.feed(page)
    assert not _leaks("\n".join(parser.chunks))
    # the intact walk is the first compared bag without a prosthesis; without one, none
    from robian_control.report.fig_prosthesis import intact_of

    assert intact_of([pros, robian_bag]) == robian_bag and intact_of([pros]) is None
