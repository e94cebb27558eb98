"""Every study / benchmark script runs in --quick mode (Agg backend, temporary output)."""

import subprocess
import sys
from pathlib import Path

import pytest

STUDIES = Path(__file__).resolve().parent.parent / "studies"
SCRIPTS = sorted(p.name for p in STUDIES.glob("*.py"))


def test_there_are_studies():
    assert "bench_steering.py" in SCRIPTS


@pytest.mark.parametrize("script", SCRIPTS)
def test_quick_mode_runs(script, tmp_path):
    p = subprocess.run([sys.executable, str(STUDIES / script), "--quick", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=900,
                       env={**__import__("os").environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert any(tmp_path.iterdir()), "a study writes its results"
