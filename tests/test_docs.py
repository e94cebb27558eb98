"""The README's and the docs' Python blocks run as written, each page's blocks in order in
one namespace (in a temporary folder, where they write their files)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def python_blocks(page: Path) -> list:
    return BLOCK.findall(page.read_text())


def test_the_pages_have_python_blocks():
    assert python_blocks(ROOT / "README.md") and python_blocks(ROOT / "docs" / "api.md")


@pytest.mark.slow
@pytest.mark.parametrize("page", [p for p in PAGES if python_blocks(p)],
                         ids=lambda p: p.name)
def test_python_blocks_run_as_written(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace = {"__name__": "__docs__"}
    for k, block in enumerate(python_blocks(page)):
        try:
            exec(compile(block, f"{page.name} block {k + 1}", "exec"), namespace)
        except Exception as exc:  # name the block that failed
            raise AssertionError(f"{page.name} block {k + 1} failed: {exc!r}") from exc
    if page.name == "README.md":  # its example shows a verified path, and must find one
        best = namespace["best"].to_json()  # on failure: what the run did with its time
        why = {k: best.get(k) for k in ("status", "route_seeds", "polish_log", "timeline",
                                        "step_wall_s", "budget_cut", "iterations")}
        if not namespace["best"].verified:  # in full: pytest shortens an assertion's dict
            print(json.dumps(why, indent=1, default=str))
        assert namespace["best"].verified, why


def test_the_api_reference_shows_every_public_name():
    """docs/api.md renders each name of resarm_drake.__all__ from the module defining it
    (mkdocstrings reads the source, and the package's names load lazily)."""
    import resarm_drake as rd
    text = (ROOT / "docs" / "api.md").read_text()
    shown = set(re.findall(r"^::: (\S+)$", text, re.M))
    missing = [n for n in rd.__all__ if f"{getattr(rd, n).__module__}.{n}" not in shown]
    assert not missing, missing


def test_the_readme_is_for_users():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    # no dates, commit hashes or machine-speed notes in the README or docs
    for page in PAGES:
        body = page.read_text()
        assert not re.search(r"\b20\d\d-\d\d-\d\d\b", body), page.name
        assert "steal" not in body, page.name


def _study(name):
    import importlib
    import sys
    sys.path.insert(0, str(ROOT / "studies"))
    return importlib.import_module(name)


def test_the_published_tables_are_written_from_the_result_files(capsys):
    assert _study("docs_tables").main(["--check"]) == 0, capsys.readouterr().out


def test_the_thesis_tables_result_files_are_read_from_the_studies_logs(capsys):
    assert _study("thesis_results").main(["--check"]) == 0, capsys.readouterr().out


def test_a_changed_log_makes_the_thesis_results_stale(tmp_path, monkeypatch, capsys):
    """The check above can fail: a log whose number changed no longer matches its CSV."""
    thesis_results = _study("thesis_results")
    logs = tmp_path / "logs"
    logs.mkdir()
    for log in {x for files in thesis_results.LOGS.values() for x in files}:
        (logs / log).write_text((thesis_results.LOGS_DIR / log).read_text())
    log = thesis_results.LOGS["thesis_ch5.csv"][0]
    text = (logs / log).read_text()
    assert "best 0.33202 s" in text
    (logs / log).write_text(text.replace("best 0.33202 s", "best 0.33203 s"))
    monkeypatch.setattr(thesis_results, "LOGS_DIR", logs)
    assert thesis_results.main(["--check"]) == 1
    assert "thesis_ch5.csv" in capsys.readouterr().out


def _our_numbers(page: Path) -> list:
    """The numbers (three or more decimals) in the "ours" column of the page's tables."""
    numbers, column = [], None
    for line in page.read_text().splitlines():
        if not line.startswith("|"):
            column = None
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if column is None:
            column = next((i for i, c in enumerate(cells)
                           if c == "ours" or c.startswith("resarm_drake")), -1)
        elif column >= 0 and len(cells) > column and not set(cells[column]) <= set("-: "):
            numbers += re.findall(r"(?<![\d.])\d+\.\d{3,}", cells[column])
    return numbers


def test_every_number_of_ours_in_the_pages_tables_is_in_a_committed_log():
    """The README's table beside the thesis is written by hand from the studies' logs and
    result files: each of our numbers there must stand in one of them, to its printed
    decimals (a number from memory fails).  The tables of docs/thesis.md and
    docs/benchmarks.md are written from the result files (the tests above)."""
    logs = "\n".join(p.read_text(errors="replace") for p in
                     sorted((ROOT / "studies" / "results_logs").iterdir()) +
                     sorted((ROOT / "studies" / "results").iterdir()))
    logged = re.findall(r"\d+\.\d{3,}", logs)
    rounded = {f"{float(x):.{d}f}" for x in logged for d in range(3, len(x.split(".")[1]) + 1)}
    import resarm_drake as rd
    for name in ("linear1", "ra1"):  # the one-dof optima (and ra1's switch) come from here
        arm = rd.load_arm(name)
        res = rd.make_steering(arm)(arm.default_start, arm.default_goal)
        rounded |= {f"{res.duration:.6f}", f"{float(res.segments[0][1]):.6f}"}
    numbers = _our_numbers(ROOT / "README.md")
    missing = sorted({n for n in numbers if n not in rounded})
    assert not missing, f"numbers of README.md in no committed log: {missing}"
    assert len(numbers) >= 5
