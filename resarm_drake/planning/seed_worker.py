"""The seeds' second process: ``python -m resarm_drake.planning.seed_worker``.

It reads one JSON job description on stdin (the arm's source, start, goal, obstacles
and the jobs of ``BackgroundCollocation``) and
writes one JSON line per finished job on stdout.  A process of its own, not
multiprocessing's spawn: spawn imports the caller's main module again, which a
script without an ``if __name__ == "__main__":`` guard (or a notebook) does not allow.
"""

from __future__ import annotations

import json
import signal
import sys


def main() -> int:
    # the parent ends this process (and its end ends this one); the terminal's Ctrl-C is
    # the parent's to act on
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from ..interrupts import end_with_parent
    end_with_parent()
    from ..arms import load_arm
    from ..scene import Scene
    from .seeds import LINEAR_LABEL, SeedJobs

    spec = json.loads(sys.stdin.readline())
    runner = SeedJobs(Scene(load_arm(spec["arm"]), spec["start"], spec["goal"],
                            spec["obstacles"]))
    for job in spec["jobs"]:
        try:
            entry = runner.run(job)
        except Exception as exc:  # reported to the parent, which carries on without the seed
            entry = {"success": False, "status": f"failed: {exc}", "segments": [],
                     "label": job.get("label", LINEAR_LABEL)}
        sys.stdout.write(json.dumps(entry) + "\n")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
