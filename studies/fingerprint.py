"""Fingerprints of plans and trees: a refactor that keeps behaviour prints the same lines.

Each case is ``resarm_drake.plan`` on an iteration budget (no time budget) on cases whose
every step is deterministic: the free problems, a scene whose obstacle the unobstructed
optimum clears (no collocation process is left running) and obstacle scenes with the
polish off (the tree alone).  One clock is left: with the polish on, an improved tree path
is polished while the polish has taken under a quarter of the wall time, so a loaded
machine can change the two-dof free case; run it before and after on a quiet one.  The fingerprint is
a hash of the answer's JSON without its clocks (wall times, the timeline's times,
versions).  Run it before and after a change and compare the printed lines.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os

#: (name, arm, obstacles, settings)
CASES = [
    ("linear1 free", "linear1", [], {"iterations": 300}),
    ("ra1 free", "ra1", [], {"iterations": 100}),
    ("ra2 free", "ra2", [], {"iterations": 40}),
    ("ra2 cleared obstacle", "ra2", [(0.2, 0.8, 0.1)], {"iterations": 40}),
    ("ra2 tree only, obstacle", "ra2", [(0.8, 0.0, 0.2)], {"iterations": 60, "polish": False}),
    ("ra2 tree only, clutter", "ra2", [(0.55, 0.35, 0.07), (0.75, 0.0, 0.07),
                                       (0.55, -0.35, 0.07)], {"iterations": 60,
                                                              "polish": False}),
]
QUICK = ["linear1 free", "ra2 tree only, obstacle"]

#: Keys whose values are clocks or the environment, not behaviour.
CLOCK_KEYS = {"wall_s", "planner_wall_s", "seed_wall_s", "polish_wall_s", "versions", "out",
              "figures", "timeline", "polish_log", "wall"}


def without_clocks(value):
    """``value`` (JSON) with the clock keys removed at every depth; floats rounded to 12
    significant digits (a summation order is not behaviour, a different path is)."""
    if isinstance(value, dict):
        out = {k: without_clocks(v) for k, v in value.items()
               if k not in CLOCK_KEYS and not k.endswith("_wall_s")}
        if "history" in out:  # [wall_s, iteration, cost]: the iteration and cost only
            out["history"] = [h[1:] for h in out["history"]]
        return out
    if isinstance(value, list):
        return [without_clocks(v) for v in value]
    if isinstance(value, float):
        return float(f"{value:.12g}")
    return value


def fingerprint(result) -> str:
    text = json.dumps(without_clocks(dict(result)), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two cases")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="also write the lines to OUT/fingerprints.txt")
    args = ap.parse_args(argv)
    import resarm_drake as rd
    lines = []
    for name, arm, obstacles, settings in CASES:
        if args.quick and name not in QUICK:
            continue
        res = rd.plan(arm, None, None, obstacles, seed=args.seed, **settings)
        lines.append(f"{name:28s} {fingerprint(res)}  {res['status']} {res.get('duration')}")
        print(lines[-1], flush=True)
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "fingerprints.txt"), "w") as f:
            f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
