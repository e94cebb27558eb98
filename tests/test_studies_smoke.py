"""Every study / benchmark script runs in --quick mode (Agg backend, temporary output)."""

import csv
import math
import subprocess
import sys
from pathlib import Path

import pytest

STUDIES = Path(__file__).resolve().parent.parent / "studies"
SCRIPTS = sorted(p.name for p in STUDIES.glob("*.py"))
#: The settings columns every CSV row of a thesis study carries (issue 15), so that a row
#: can be read beside the thesis's without the script: the planner studies' six, the
#: steering study's seed and budget (it runs no planner).
PLANNER_COLUMNS = ("seed", "k", "metric", "region", "variant", "budget")
SETTINGS_COLUMNS = {"study_ch4_linear.py": PLANNER_COLUMNS,
                    "study_5_4_ra1_approx.py": PLANNER_COLUMNS,
                    "study_5_5_ra1.py": PLANNER_COLUMNS,
                    "study_6_8_metrics.py": PLANNER_COLUMNS,
                    "study_6_9_planner.py": PLANNER_COLUMNS,
                    "study_6_7_steering.py": ("seed", "budget"),
                    # one row per arm and spring (its k and f0 beside them; none: no spring)
                    "study_spring_design.py": ("arm", "spring"),
                    # one row per optimum or collocation, each naming its arm and kind
                    "study_optima.py": ("arm", "kind")}

pytestmark = pytest.mark.slow  # every study script runs in a fresh interpreter


def test_there_are_studies():
    assert "bench_steering.py" in SCRIPTS


@pytest.mark.parametrize("script", SCRIPTS)
def test_quick_mode_runs(script, tmp_path):
    p = subprocess.run([sys.executable, str(STUDIES / script), "--quick", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=900,
                       env={**__import__("os").environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert any(tmp_path.iterdir()), "a study writes its results"
    if script in SETTINGS_COLUMNS:
        tables = sorted(tmp_path.rglob("*.csv"))
        assert tables, f"{script} writes a CSV"
        for table in tables:
            rows = list(csv.DictReader(table.open()))
            assert rows, f"{table.name} has rows"
            for i, row in enumerate(rows):
                for col in SETTINGS_COLUMNS[script]:
                    assert str(row.get(col, "")).strip() not in ("", "None", "nan"), \
                        f"{table.name} row {i}: settings column {col!r} is empty"


def test_every_thesis_study_has_its_settings_columns_listed():
    """A new study_*.py script must say which settings columns its rows carry."""
    assert sorted(s for s in SCRIPTS if s.startswith("study_")) == sorted(SETTINGS_COLUMNS)


def test_study_6_9_reports_every_seed(tmp_path):
    """``--seeds`` runs a row once per seed: one CSV row per seed, each with its own seed
    column, and the per-row summary over the seeds (the guide asks for per-seed figures)."""
    p = subprocess.run([sys.executable, str(STUDIES / "study_6_9_planner.py"), "--quick",
                        "--only", "6.6", "--seeds", "0", "1", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=900,
                       env={**__import__("os").environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    rows = list(csv.DictReader((tmp_path / "study_6_9.csv").open()))
    assert [(r["run"], r["seed"]) for r in rows] == [("6.6 greedy", "0"), ("6.6 greedy", "1")]
    assert "per row over seeds [0, 1]" in p.stdout


def test_study_6_9_resume_keeps_the_saved_runs(tmp_path):
    """``--resume`` (after a Ctrl-C) keeps the runs saved in the study's JSONL for the same
    row, seed and settings, and runs only the others; a truncated last line (a killed study)
    is skipped.  Here every run is saved, so nothing runs and the table is the same."""
    env = {**__import__("os").environ, "MPLBACKEND": "Agg"}
    args = [sys.executable, str(STUDIES / "study_6_9_planner.py"), "--quick", "--only", "6.6",
            "--out", str(tmp_path)]
    first = subprocess.run(args, capture_output=True, text=True, timeout=900, env=env)
    assert first.returncode == 0, first.stdout[-2000:] + first.stderr[-2000:]
    rows = list(csv.DictReader((tmp_path / "study_6_9.csv").open()))
    log = tmp_path / "study_6_9.jsonl"
    with log.open("a") as f:
        f.write('{"best_s": 0.5, "label": "6.6 gre')  # what a killed study leaves
    lines = log.read_text().count("\n")
    again = subprocess.run(args + ["--resume"], capture_output=True, text=True, timeout=900,
                           env=env)
    assert again.returncode == 0, again.stdout[-2000:] + again.stderr[-2000:]
    assert "1 runs of 8 s" in again.stdout and "1 kept from" in again.stdout
    assert log.read_text().count("\n") == lines  # nothing ran, nothing was appended
    assert list(csv.DictReader((tmp_path / "study_6_9.csv").open())) == rows


def test_bench_steering_kinds_counts_the_calls_within_the_arms_target(monkeypatch):
    """Each row of bench_steering_kinds.py counts the calls that end within its arm's
    target (2 ms for ra1, 10 ms for ra2), whether they answered or not.  The benchmark's
    clock is a stand-in that a stand-in steering (answering nothing) advances by a fixed
    time per call, so the count does not depend on this machine's load: calls of 3 ms are
    beyond ra1's target and within ra2's."""
    from types import SimpleNamespace

    monkeypatch.syspath_prepend(str(STUDIES))
    import bench_steering_kinds as bench

    now = [0.0]
    monkeypatch.setattr(bench, "time", SimpleNamespace(perf_counter=lambda: now[0]))

    class Steer:
        def __init__(self, seconds):
            self.seconds = seconds

        def __call__(self, x0, xg):
            now[0] += self.seconds
            return SimpleNamespace(success=False, info={})

    pairs = [(None, None, 0.0)] * 4
    assert bench.TARGET_MS == {1: 2.0, 2: 10.0}
    ra1, ra2 = SimpleNamespace(ndof=1), SimpleNamespace(ndof=2)
    assert bench.run_kind(ra1, Steer(0.003), pairs)["within_target"] == 0
    row = bench.run_kind(ra2, Steer(0.003), pairs)
    assert row["within_target"] == 4 and row["median_ms"] == pytest.approx(3.0)
    assert bench.run_kind(ra2, Steer(0.011), pairs)["within_target"] == 0


def test_bench_steering_kinds_reports_the_hosts_share_of_the_cpus(tmp_path, monkeypatch):
    """The steal column: the stolen share of all CPU time between two readings of
    /proc/stat's first line (user nice system idle iowait irq softirq steal ...), and nan
    where a reading is missing or no time passed."""
    monkeypatch.syspath_prepend(str(STUDIES))
    import bench_steering_kinds as bench

    a, b = tmp_path / "a", tmp_path / "b"
    a.write_text("cpu  100 0 50 800 10 0 0 40 7 0\ncpu0 1 2 3 4 5 6 7 8\n")
    b.write_text("cpu  400 0 100 1200 10 0 0 140 9 0\n")
    before, after = bench.cpu_times(str(a)), bench.cpu_times(str(b))
    assert before == (1000, 40) and after == (1850, 140)  # guest (7, 9) is within user
    assert bench.steal_pct(before, after) == pytest.approx(100.0 * 100 / 850)
    assert math.isnan(bench.steal_pct(None, after))
    assert math.isnan(bench.steal_pct(after, after))
    assert bench.cpu_times(str(tmp_path / "missing")) is None
    (tmp_path / "odd").write_text("intr 1 2 3\n")
    assert bench.cpu_times(str(tmp_path / "odd")) is None


def test_spring_bounds_keep_every_spring_on_its_bound(tmp_path):
    """``study_spring_design.py --bounds``: each spring's pre-stress is the one at which its
    peak torque meets the bound (brentq's xtol 1e-9 N on f0 moves the peak by < 1e-9 Nm),
    and each row's optimum is verified or says why not."""
    p = subprocess.run([sys.executable, str(STUDIES / "study_spring_design.py"), "--bounds",
                        "--quick", "--out", str(tmp_path)], capture_output=True, text=True,
                       timeout=900, env={**__import__("os").environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    rows = list(csv.DictReader((tmp_path / "spring_bounds.csv").open()))
    assert [r["search"] for r in rows] == ["scan"] * 3 + ["refined"]
    for r in rows:
        if r["f0_N"]:
            assert abs(float(r["peak_spring_torque_Nm"]) - float(r["bound_Nm"])) < 1e-8
            assert r["verified"] == "True" or r["reason"]
        else:
            assert r["reason"]
