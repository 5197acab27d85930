"""`robian bench --quick`: the harness runs and writes figures of the documented shape.

Smoke test only: it runs one tiny benchmark (the GSE, no DDS) plus the baseline and
checks the JSON's structure; it never asserts speed (wall time depends on the machine).
Skipped where the repository's bench/ folder is absent (an installed package).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from robian_control import cli_bench
from robian_msgs_py.cli.common import CliError

BENCH = Path(__file__).resolve().parents[3] / "bench"
pytestmark = pytest.mark.skipif(
    not (BENCH / "run.py").is_file(), reason=f"no bench/ folder at {BENCH}"
)

FIGURE_KEYS = {
    "name", "group", "unit", "median", "runs", "spread", "load", "cpu", "ratio",
    "ratio_of", "target", "meets", "notes", "extra",
}  # fmt: skip


def test_quick_gse_json(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ROBIAN_BENCH_DIR", str(BENCH))
    out = tmp_path / "bench.json"
    assert cli_bench.main(["--quick", "--only", "gse", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["quick"] is True
    assert isinstance(res["machine"]["nproc"], int) and res["machine"]["cpu_model"] != ""
    base = res["baseline"]
    assert base["rtf"] > 0 and base["tick_us"] > 0 and len(base["load1"]) == 2
    names = [f["name"] for f in res["figures"]]
    assert names[0] == "gse step" and names[1].startswith("gse equivalence_report")
    for f in res["figures"]:
        assert set(f) == FIGURE_KEYS, f
        assert f["group"] == "gse" and len(f["runs"]) == 1
        assert math.isfinite(f["median"]) and f["median"] > 0
        assert f["median"] == f["runs"][0]
        assert len(f["load"]) == 2 and set(f["cpu"]) == {"busy", "idle", "steal"}
        assert math.isfinite(f["ratio"]) and f["ratio_of"]
    step = res["figures"][0]
    # The ratio is the figure over the same run's baseline tick cost.
    assert step["ratio"] == pytest.approx(step["median"] / base["tick_us"])
    assert not any("composed" in n for n in res["not_done"])  # measured since --composed
    printed = capsys.readouterr().out
    assert "baseline: robian16 core" in printed and "gse step" in printed


def test_unknown_benchmark_is_a_usage_error(monkeypatch):
    monkeypatch.setenv("ROBIAN_BENCH_DIR", str(BENCH))
    with pytest.raises(SystemExit) as exc:
        cli_bench.main(["--only", "nonsense"])
    assert exc.value.code == 2


def test_bench_dir_must_hold_the_runner(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBIAN_BENCH_DIR", str(tmp_path))
    with pytest.raises(CliError, match="run.py"):
        cli_bench.main(["--quick"])
