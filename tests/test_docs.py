"""The README's and the docs' Python blocks run as written, each page's blocks in order in
one namespace (in a temporary folder, where they write their files)."""

from __future__ import annotations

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


def test_the_readme_is_for_users():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    # no dates, commit hashes or machine-speed notes in the README or docs
    for page in PAGES:
        body = page.read_text()
        assert not re.search(r"\b20\d\d-\d\d-\d\d\b", body), page.name
        assert "steal" not in body, page.name


def test_the_published_tables_are_written_from_the_result_files():
    import subprocess
    import sys
    p = subprocess.run([sys.executable, str(ROOT / "studies" / "docs_tables.py"), "--check"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
