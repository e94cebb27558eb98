"""The optima of the three arms and the collocation reference of the two-dof arm (docs/cli.md).

Runs the documented commands (``resarm optimal`` on linear1 and ra1, ``resarm optimal --arm
ra2 --all``, and ``resarm collocate --arm ra2`` over knots and friction widths) on the
default problem, prints one line per result and writes them to ``OUT/optima.csv`` (``--out``,
default ``studies/results``, the published file); ``studies/docs_tables.py`` writes
docs/cli.md's tables and the README's from that file.  ``--quick`` runs only the one-dof
optima and one collocation (into ``results/optima_quick`` unless ``--out`` says).  Ctrl-C
(or SIGTERM) stops it after the command that is running: the results finished by then go
to ``OUT/optima_interrupted.csv`` (``optima.csv`` stays as it was) and it exits 130.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path

from docs_tables import RESULTS, markdown, read_csv

ROOT = Path(__file__).resolve().parent.parent
#: (knots, friction width [rad/s]) of the collocation sweep: the default first
COLLOCATIONS = ((61, 0.05), (61, 0.2), (81, 0.05), (81, 0.01), (81, 0.002))
FIELDS = ("kind", "arm", "motion", "duration_s", "signs", "switches", "segments_s",
          "switch_angle_rad", "peak_speeds", "knots", "friction_width", "vs_bang_bang_pct",
          "off_limit_share_pct", "verified", "wall_s")


def resarm_json(*args: str) -> dict:
    p = subprocess.run([sys.executable, "-m", "resarm_drake", *args, "--json"],
                       capture_output=True, text=True, timeout=900)
    if p.returncode != 0:
        raise RuntimeError(f"resarm {' '.join(args)} exited {p.returncode}: {p.stderr[-500:]}")
    return json.loads(p.stdout)


def one_dof_row(arm: str) -> dict:
    d = resarm_json("optimal", "--arm", arm)
    return {"kind": "optimum", "arm": arm, "duration_s": d["duration"],
            "segments_s": " / ".join(f"{s['duration']:.6f}" for s in d["segments"]),
            "switch_angle_rad": d["switch_states"][0][0], "verified": d["verified"],
            "wall_s": d["wall_s"]}


def ra2_rows() -> list:
    d = resarm_json("optimal", "--arm", "ra2", "--all")
    rows = []
    for k, o in enumerate(d["local_optima"]):
        row = {"kind": "local optimum", "arm": "ra2", "motion": o["motion"],
               "duration_s": o["duration"], "signs": o["signs"], "switches": o["switches"],
               "peak_speeds": " / ".join(f"{v:.2f}" for v in o["peak_speeds"]),
               "verified": o["verified"], "wall_s": d["wall_s"] if k == 0 else ""}
        if k == 0:
            row["kind"] = "optimum"
            row["segments_s"] = " / ".join(f"{s['duration']:.5f}" for s in o["segments"])
        rows.append(row)
    return rows


def plan_row(arm: str) -> dict:
    """``resarm plan`` with the default settings and no obstacle: when its answer came."""
    d = resarm_json("plan", "--arm", arm)
    first = d["timeline"][0] if d.get("timeline") else [None]
    return {"kind": "plan", "arm": arm, "duration_s": d["duration"], "verified": d["verified"],
            "wall_s": first[0]}


def collocation_row(knots: int, width: float) -> dict:
    d = resarm_json("collocate", "--arm", "ra2", "--knots", str(knots),
                    "--friction-width", str(width))
    return {"kind": "collocation", "arm": "ra2", "duration_s": d["duration"], "knots": knots,
            "friction_width": width, "vs_bang_bang_pct": d["difference_pct"],
            "off_limit_share_pct": 100 * d["off_limit_share_any"], "verified": d["verified"],
            "wall_s": d["wall_s"]}


THESIS_ONE_DOF = {"linear1": "0.3353 s, switch at 0 rad",
                  "ra1": "0.3290 s, switch after 0.1832 s near 0.1 rad"}


def markdown_one_dof(rows: list) -> str:
    out = []
    for r in rows:
        if r["kind"] != "optimum" or r["arm"] not in THESIS_ONE_DOF:
            continue
        first = r["segments_s"].split(" / ")[0]
        out.append([f"`{r['arm']}` [-0.88,0] -> [0.88,0]", THESIS_ONE_DOF[r["arm"]],
                    f"{float(r['duration_s']):.6f} s, switch after {first} s at "
                    f"{round(float(r['switch_angle_rad']), 4) + 0.0:.4f} rad"])
    return markdown(["problem", "thesis", "resarm_drake"], out)


def markdown_ra2(rows: list) -> str:
    ra2 = [r for r in rows if r["arm"] == "ra2" and r["kind"] != "collocation"]
    push = next(r for r in ra2 if r["motion"] == "push")
    pulls = [r for r in ra2 if r["motion"] == "pull"]
    best = float(push["duration_s"])
    out = [["push motion (bang-bang)", "0.5553 s",
            f"**{best:.6f} s**, signs {push['signs']}, switches {push['switches']}, segments "
            f"{push['segments_s']} s, peak speeds {push['peak_speeds']} rad/s"]]
    if pulls:
        p = pulls[0]
        others = "; ".join(f"{float(q['duration_s']):.6f} s" for q in pulls[1:3])
        out.append(["pull motion (bang-bang)", "0.5726 s (+3.1 %)",
                    f"{float(p['duration_s']):.6f} s ({100 * (float(p['duration_s']) / best - 1):+.2f}"
                    f" %), signs {p['signs']}, switches {p['switches']}" +
                    (f"; other pull optima {others}" if others else "")])
    col = [r for r in rows if r["kind"] == "collocation"]
    if col:
        c = col[0]
        out.append(["collocation reference", "0.5729 s (GPOPS, not converged, 19 min)",
                    f"{float(c['duration_s']):.6f} s ({c['knots']} knots, W {c['friction_width']}, "
                    f"{float(c['wall_s']):.1f} s)"])
    return markdown(["", "thesis", "resarm_drake"], out)


def markdown_collocation(rows: list) -> str:
    out = [[r["knots"], r["friction_width"], f"{float(r['duration_s']):.6f} s",
            f"{float(r['vs_bang_bang_pct']):+.2f} %", f"{float(r['off_limit_share_pct']):.1f} %",
            "yes" if r["verified"] == "True" else "no", f"{float(r['wall_s']):.1f}"]
           for r in rows if r["kind"] == "collocation"]
    return markdown(["knots", "friction width W [rad/s]", "collocation", "vs the bang-bang optimum",
                   "torque off its limits", "verified (snapped, polished)", "wall [s]"], out)


def markdown_headline(rows: list, defaults: list) -> str:
    """The README's table: the optima, and the planner's default settings without and
    around the thesis's obstacles (``defaults``: bench_defaults' runs at 10 s)."""
    opt = {r["arm"]: r for r in rows if r["kind"] == "optimum"}
    plan = next(r for r in rows if r["kind"] == "plan" and r["arm"] == "ra2")
    first = opt["ra1"]["segments_s"].split(" / ")[0]
    out = [["`linear1` optimum", "0.3353 s", f"{float(opt['linear1']['duration_s']):.6f} s "
            "(closed form)"],
           ["`ra1` optimum", "0.3290 s, switch after 0.1832 s",
            f"{float(opt['ra1']['duration_s']):.6f} s, switch after {first} s"],
           ["`ra2` optimum (push)", "0.5553 s",
            f"{float(opt['ra2']['duration_s']):.6f} s (32 three-switch candidates)"],
           ["`ra2`, no obstacle: the thesis's RRT*, our `plan`",
            "0.5682 s (+2.32 %), RRT* after 43 h",
            f"{float(plan['duration_s']):.6f} s, the steering's direct answer (no tree "
            f"search), verified after {float(plan['wall_s']):.1f} s"]]
    # the thesis gives the obstacle runs' best paths, not their run times
    thesis = {"ra2 (0.8, 0)": "0.9209 s (RRT*)", "ra2 (0.9, 0)": "0.6416 s (RRT*)",
              "ra2 (0.8, 0.2)": "0.7513 s (RRT*)"}
    for name, text in thesis.items():
        runs = [r for r in defaults if r["name"] == name and r["verified"]]
        if not runs:
            continue
        ds = sorted(r["duration"] for r in runs)
        spread = f"{ds[0]:.6f} s" if f"{ds[0]:.6f}" == f"{ds[-1]:.6f}" else \
            f"{ds[0]:.6f}-{ds[-1]:.6f} s"
        budget = max(r["budget"] for r in runs)
        out.append([f"`ra2` around {name[4:-1]}, 0.2)", text,
                    f"{spread}, each of {len(runs)} seeds in a {budget:g} s budget" +
                    (" (the free optimum clears it)"
                     if abs(ds[0] - float(opt["ra2"]["duration_s"])) < 1e-6 else "")])
    return markdown(["problem", "thesis", "resarm_drake"], out)


def _optima() -> list:
    return read_csv(RESULTS / "optima.csv")


def _headline() -> str:
    from bench_defaults import load_runs
    return markdown_headline(_optima(), load_runs(RESULTS / "bench_defaults_10s.jsonl"))


#: docs_tables' entries: table name -> (page, function of no argument giving the table)
TABLES = {"optima_one_dof": ("docs/cli.md", lambda: markdown_one_dof(_optima())),
          "optima_ra2": ("docs/cli.md", lambda: markdown_ra2(_optima())),
          "optima_collocation": ("docs/cli.md", lambda: markdown_collocation(_optima())),
          "headline": ("README.md", _headline)}


def write_rows(path, rows) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, restval="", lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, metavar="DIR",
                    help="where optima.csv goes (default: studies/results)")
    ap.add_argument("--quick", action="store_true", help="the one-dof optima, one collocation")
    args = ap.parse_args(argv)
    out = Path(args.out or ("results/optima_quick" if args.quick else ROOT / "studies" / "results"))
    results = out / "optima.csv"
    jobs = [lambda: [one_dof_row("linear1")], lambda: [one_dof_row("ra1")]]
    if not args.quick:
        jobs += [ra2_rows, lambda: [plan_row("ra2")]]
    jobs += [lambda k=k, w=w: [collocation_row(k, w)]
             for k, w in (COLLOCATIONS[:1] if args.quick else COLLOCATIONS)]
    from resarm_drake.interrupts import InterruptFlag
    rows = []
    with InterruptFlag() as interrupted:
        for job in jobs:
            try:
                new = job()
            except RuntimeError:  # the command itself was interrupted (exit 130)
                if not interrupted():
                    raise
                new = []
            for r in new:
                print(", ".join(f"{k} {r[k]}" for k in FIELDS if r.get(k) not in (None, "")),
                      flush=True)
            rows += new
            if interrupted():
                break
    out.mkdir(parents=True, exist_ok=True)
    if interrupted():
        partial = out / "optima_interrupted.csv"
        write_rows(partial, rows)
        print(f"interrupted: {len(rows)} results finished, saved in {partial} ({results} is "
              "unchanged)", file=sys.stderr)
        return 130
    write_rows(results, rows)
    print(f"wrote {results}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
