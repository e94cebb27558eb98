"""The child process of ``resarm_drake.interrupts.ChildWorker`` (and so of
``run_interruptible``): ``python -m resarm_drake.child_worker``, calls on stdin and their
answers on stdout, each framed by its length."""

from __future__ import annotations

if __name__ == "__main__":
    from resarm_drake.interrupts import child_main
    raise SystemExit(child_main())
