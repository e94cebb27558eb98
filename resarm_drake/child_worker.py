"""The child process of ``resarm_drake.interrupts.run_interruptible``:
``python -m resarm_drake.child_worker`` (one pickled call on stdin, its answer on stdout);
with ``--serve``, a ``ChildWorker``'s (calls and answers framed by their lengths)."""

from __future__ import annotations

if __name__ == "__main__":
    import sys

    from resarm_drake.interrupts import child_main
    raise SystemExit(child_main(serve="--serve" in sys.argv[1:]))
