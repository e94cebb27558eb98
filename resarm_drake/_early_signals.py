"""Signals that arrive while the ``resarm`` command is still importing (Drake's import takes
a second or two): recorded here instead of killing the interpreter or raising inside an
import, so that the command exits 130 with its one line.

Only the command records them (``resarm_drake._command``, its entry point, calls
``install`` before any import of weight); imported as a library, nothing here runs and the
handlers stay as they were.
"""

from __future__ import annotations

import time

from .interrupts import install_handlers

#: the signals recorded while importing
seen: list = []
#: when the command started (``time.perf_counter()``): its entry point's first act; None
#: where no command installed the recorder
started: float | None = None


def _record(signum, frame):
    seen.append(signum)


def install() -> None:
    """Record the interrupting signals from now until the command installs its own flag,
    and the command's start (once)."""
    global started
    if started is None:
        started = time.perf_counter()
    install_handlers(_record)
