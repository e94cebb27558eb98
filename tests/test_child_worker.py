"""``ChildWorker``: one child process answers many calls; a stop ends it at once and the next
call starts another; the child's exceptions are raised in the caller."""

import math
import os
import time

import pytest

from resarm_drake.interrupts import ChildWorker


def test_one_child_answers_call_after_call():
    with ChildWorker() as worker:
        pids = {worker.call(os.getpid) for _ in range(3)}
        assert len(pids) == 1 and os.getpid() not in pids
        assert worker.call(math.hypot, (3.0, 4.0)) == 5.0
        assert worker.call(sorted, ([3, 1, 2],), {"reverse": True}) == [3, 2, 1]


def test_an_exception_in_the_child_is_raised_here_and_the_child_goes_on():
    with ChildWorker() as worker:
        pid = worker.call(os.getpid)
        with pytest.raises(ValueError, match="math domain error"):
            worker.call(math.sqrt, (-1.0,))
        assert worker.call(os.getpid) == pid


def test_a_stop_ends_the_child_at_once_and_the_next_call_starts_another():
    with ChildWorker() as worker:
        pid = worker.call(os.getpid)
        t0 = time.perf_counter()
        deadline = t0 + 0.5
        # (the child imports the function by name: a library one, not this module's)
        assert worker.call(time.sleep, (30.0,), stop=lambda: time.perf_counter() > deadline) is None
        assert time.perf_counter() - t0 < 10.0  # not the call's 30 s: the child was ended
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)  # gone
        assert worker.call(os.getpid) != pid


def test_a_length_that_is_no_frame_is_refused_before_reading():
    """Stray bytes read as a frame's length (e.g. 8 bytes of a bare pickle) announce
    petabytes: refused as no frame, not a MemoryError."""
    import io
    import pickle

    from resarm_drake.interrupts import MAX_FRAME, _read_exactly
    stray = int.from_bytes(pickle.dumps((math.sqrt, (2.0,), {}))[:8], "little")
    assert stray > MAX_FRAME
    with pytest.raises(EOFError, match="not a frame"):
        _read_exactly(io.BytesIO(b"x" * 16), stray)
    assert _read_exactly(io.BytesIO(b"abcdef"), 4) == b"abcd"


def test_a_child_imports_the_package_this_process_imported(tmp_path, monkeypatch):
    """A working folder with a ``resarm_drake`` of its own (a checkout beside an installed
    copy) does not change which package a child runs: the parent's, its kernels' cache."""
    import importlib.util

    import resarm_drake
    (tmp_path / "resarm_drake").mkdir()
    (tmp_path / "resarm_drake" / "__init__.py").write_text("raise SystemExit('the other copy')\n")
    monkeypatch.chdir(tmp_path)
    with ChildWorker() as worker:
        spec = worker.call(importlib.util.find_spec, ("resarm_drake",))
    assert spec.origin == resarm_drake.__file__


def test_a_seeds_process_that_dies_says_why():
    from resarm_drake.planning.seeds import BackgroundCollocation
    bg = BackgroundCollocation()
    bg._proc.kill()
    bg._proc.wait()
    bg.jobs = [{"label": "straight line"}]
    left = bg.close()
    assert len(left) == 1 and left[0]["status"].startswith("the seeds' process ended with code -9")
