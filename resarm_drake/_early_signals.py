"""Signals that arrive while the ``resarm`` command is still importing (Drake's import takes
a second or two): recorded here instead of killing the interpreter or raising inside an
import, so that the command exits 130 with its one line.  Only for the command: imported as
a library, the package leaves the handlers as they were and hands on what it recorded.
"""

from __future__ import annotations

import os
import sys

from .interrupts import install_handlers

#: the signals recorded while importing
seen: list = []
_old: dict = {}


def _is_command() -> bool:
    # a child process (multiprocessing's spawn, a worker of ours, a Dask worker) inherits the command's
    # sys.argv, not its interpreter's command line: it must keep the default handlers, so
    # that its parent can end it
    if any(w in a for a in getattr(sys, "orig_argv", [])
           for w in ("multiprocessing", "seed_worker", "child_worker")):
        return False
    arg0 = sys.argv[0] if sys.argv else ""
    return (os.path.basename(arg0) == "resarm" or arg0 == "-m"
            or arg0.replace("\\", "/").endswith(("resarm_drake/cli.py",
                                                 "resarm_drake/__main__.py")))


def _record(signum, frame):
    seen.append(signum)


def install():
    if _is_command():
        _old.update(install_handlers(_record))


install()
