"""The child process of ``resarm_drake.interrupts.run_interruptible``:
``python -m resarm_drake.child_worker`` (one pickled call on stdin, its answer on stdout)."""

from __future__ import annotations

if __name__ == "__main__":
    from resarm_drake.interrupts import child_main
    raise SystemExit(child_main())
