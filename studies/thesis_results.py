"""The result files behind docs/thesis.md, read from the thesis studies' printed logs.

The thesis studies (``study_ch4_linear.py``, ``study_5_5_ra1.py``, ``study_5_4_ra1_approx.py``,
``study_6_7_steering.py``, ``study_6_8_metrics.py``, ``study_6_9_planner.py``) run for
minutes to hours and print their results; their printed output is kept in
``studies/results_logs/``.  This script reads those logs and writes one CSV per published
table in ``studies/results/`` (``thesis_*.csv``); ``studies/docs_tables.py`` writes the
tables of docs/thesis.md from the CSVs with the ``markdown_*`` functions below, each beside
the thesis's own figures.  After a study is rerun, put its printed output in
``studies/results_logs/`` under the name in ``LOGS`` and run this script, then
``docs_tables.py``.  ``--check`` only says whether the CSVs match the logs (a test runs it).
"""

from __future__ import annotations

import csv
import re
import sys
from pathlib import Path

from docs_tables import check_arguments, markdown, read_csv, report

ROOT = Path(__file__).resolve().parent.parent
LOGS_DIR = ROOT / "studies" / "results_logs"
RESULTS = ROOT / "studies" / "results"

#: the thesis's optima (its chapters 4-6), the thesis's gaps are taken to; ours are in
#: studies/results/optima.csv (study_optima.py)
THESIS_OPTIMUM = {"linear1": 0.3353, "ra1": 0.3290, "ra2": 0.5553}

#: result file -> the logs it is read from
LOGS = {
    "thesis_ch4.csv": ["study_ch4_linear_2026-12-17.txt"],
    "thesis_ch4_spread.csv": ["study_ch4_linear_2026-12-17.txt"],
    "thesis_ch5.csv": ["study_5_5_ra1_2026-12-16.txt", "study_5_4_ra1_approx_2026-12-16.txt",
                       "study_5_4_ra1_approx_100k_2026-12-16.txt"],
    "thesis_6_9.csv": ["study_6_9_120s_2026-12-16.txt", "study_6_9_6.5_5000it_2026-12-16.txt",
                       "study_6_6_1000it_full_steering_2026-12-17.txt",
                       "study_6_9_5000it_2026-12-17.txt"],
    "thesis_6_7_methods.csv": ["study_6_7_2026-12-16.txt",
                               "study_6_7_100pairs_1start_rerun_2026-12-17.txt"],
    "thesis_6_7_multistart.csv": ["study_6_7_100pairs_1start_2026-12-17.txt"],
    "thesis_6_7_limits.csv": ["study_6_7_100pairs_1start_rerun_2026-12-17.txt"],
    "thesis_6_8.csv": ["study_6_8_rrtstar_2026-12-16.txt", "study_6_8_2026-12-16.txt"],
}

NUM = r"[-+]?\d+(?:\.\d+)?"


class LogFormatError(ValueError):
    """A log does not hold the lines its parser expects."""


def _lines(log: str) -> list:
    return (LOGS_DIR / log).read_text().splitlines()


def _need(rows: list, log: str, what: str) -> list:
    if not rows:
        raise LogFormatError(f"{log}: no {what} found")
    return rows


# --- chapter 4 ----------------------------------------------------------------------------

def parse_ch4(log: str) -> list:
    pat = re.compile(rf"^(4\.5\.\d [a-z ]+?)\s{{2,}}(.+?)\s{{2,}}({NUM})\s+({NUM})\s+({NUM})\s+"
                     rf"({NUM})\s+({NUM})\s+({NUM}) \(({NUM})\)$")
    rows = []
    for line in _lines(log):
        m = pat.match(line)
        if m:
            rows.append({"study": m[1], "setting": m[2], "mean_best_s": m[3], "min_s": m[4],
                         "max_s": m[5], "gap_pct": m[6], "wall_s": m[7],
                         "equal_wall_mean_best_s": m[8], "equal_wall_s": m[9], "log": log})
    return _need(rows, log, "setting rows")


def parse_ch4_spread(log: str) -> list:
    pat = re.compile(rf"^\s+at\s+({NUM}) s \(({NUM}) of the run\): (\d+) of (\d+) runs with a "
                     rf"path, mean ({NUM}) s \(({NUM}) %\), largest deviation from the mean "
                     rf"({NUM}) %$")
    rows = [{"at_s": m[1], "fraction": m[2], "runs_with_path": m[3], "runs": m[4],
             "mean_s": m[5], "gap_pct": m[6], "largest_deviation_pct": m[7], "log": log}
            for m in map(pat.match, _lines(log)) if m]
    return _need(rows, log, "spread rows")


# --- chapter 5 ----------------------------------------------------------------------------

def parse_ch5(log: str) -> list:
    text = "\n".join(_lines(log))
    m = re.search(rf"ra1 numerical steering, (\d+) iterations \(seed (\d+).*?\): best ({NUM}) s, "
                  rf"({NUM}) % above .*?, wall ({NUM}) s\n\s+time to 5 % ({NUM}) s, 2 % ({NUM}) s, "
                  rf"1 % ({NUM}) s", text)
    if m:
        return [{"study": "5.5", "iterations": m[1], "seed": m[2], "best_s": m[3],
                 "gap_pct": m[4], "wall_s": m[5], "to_5pct_s": m[6], "to_2pct_s": m[7],
                 "to_1pct_s": m[8], "log": log}]
    m = re.search(rf"ra1 approx-analytic steering, (\d+) iterations, cutoff ({NUM}), k (\d+): "
                  rf"planned ({NUM}) s in ({NUM}) s \((\d+) vertices\)", text)
    if not m:
        raise LogFormatError(f"{log}: neither a 5.5 nor a 5.4 run")
    row = {"study": "5.4", "iterations": m[1], "cutoff": m[2], "k": m[3], "best_s": m[4],
           "wall_s": m[5], "vertices": m[6], "log": log}
    angle = re.search(rf"within ({NUM}) rad of the goal angle after ({NUM}) s", text)
    rest = re.search(rf"at rest at the goal \(.*?\) ({NUM}) s", text)
    short = re.search(rf"never came within .*?; ends at \[({NUM}), ({NUM})\]", text)
    closest = re.search(rf"closest ({NUM}) at", text)
    row.update({"tracked_goal_angle_s": angle[2] if angle else "",
                "tracked_at_rest_s": rest[1] if rest else "",
                "tracked_end_angle": short[1] if short else "",
                "tracked_closest": closest[1] if closest else ""})
    return [row]


# --- chapter 6 ----------------------------------------------------------------------------

def parse_6_9(log: str) -> list:
    lines = _lines(log)
    head = re.match(r"# (\d+) runs? of (\d+ iterations|[\d.]+ s)", lines[0])
    if not head:
        raise LogFormatError(f"{log}: no '# N runs of ...' header")
    budget = head[2].replace(" iterations", " it")
    counting = "full" if "full_steering" in log else "budgeted"
    vertices = {}
    for line in lines:
        m = re.match(r"^\s+(6\.\d .+?)(?: seed (\d+))?: best (\S+), (\d+) vertices", line)
        if m:
            vertices[(m[1], m[2] or "0")] = m[4]
    pat = re.compile(rf"^(6\.\d .+?)\s{{2,}}(?:(\d+)\s+)?({NUM}|-)\s+({NUM}|-)\s+({NUM}|-)\s+"
                     rf"(\d+)\s+({NUM})\s+(\w+)\s+(\d+ / \d+|-)\s\s")
    arc = re.compile(rf"singular-arc check: collocation with the obstacle from this path "
                     rf"({NUM}) s, torque off its limits ({NUM}) %")
    rows = []
    for line in lines:
        m = pat.match(line)
        if m:
            seed = m[2] or "0"
            v = vertices[(m[1], seed)]
            rows.append({"run": m[1], "budget": budget, "counting": counting, "seed": seed,
                         "best_s": m[3], "gap_pct": m[4], "vertices": v,
                         "vertices_per_hour": m[6],
                         "wall_s": f"{3600 * int(v) / float(m[6]):.0f}",
                         "steer_success_pct": m[7], "motion": m[8], "switches": m[9],
                         "collocation_s": "", "singular_arc_pct": "", "log": log})
            continue
        a = arc.search(line)
        if a and rows:
            rows[-1]["collocation_s"], rows[-1]["singular_arc_pct"] = a[1], a[2]
    return _need(rows, log, "run rows")


def parse_6_7_methods(log: str) -> list:
    lines = _lines(log)
    head = next((re.search(r"BB on (\d+) pairs, PWC/PWL on (\d+)", x) for x in lines
                 if x.startswith("# part A")), None)
    if not head:
        raise LogFormatError(f"{log}: no part A header")
    starts = re.search(r"_(\d+)start", log)
    pat = re.compile(rf"^(BB-MS|BB \(PW subset\)|BB|PWC-\d|PWL-\d)\s+({NUM})\s+(\S+)\s+({NUM})"
                     rf"\s+({NUM})\s+({NUM})$")
    rows = []
    for m in map(pat.match, lines):
        if m:
            pairs = head[1] if m[1] in ("BB", "BB-MS") else head[2]
            rows.append({"method": m[1], "pairs": pairs,
                         "starts": starts[1] if starts and m[1][:2] == "PW" else "",
                         "success_pct": m[2], "thesis_success_pct": m[3], "mean_T_s": m[4],
                         "s_per_pair": m[5], "thesis_s_per_pair": m[6], "log": log})
    return _need(rows, log, "method rows")


def parse_6_7_multistart(log: str) -> list:
    lines = _lines(log)
    head = next((re.search(r"PWC with (\d+) starts", x) for x in lines
                 if x.startswith("# part B")), None)
    pat = re.compile(rf"^\s+pair (\d+): BB ({NUM}) s \(({NUM}) ms\), PWC-MS ({NUM}) s "
                     rf"\(({NUM}) s\)$")
    rows = [{"pair": m[1], "starts": head[1] if head else "", "bb_s": m[2], "bb_ms": m[3],
             "pwc_ms_s": m[4], "pwc_ms_wall_s": m[5], "log": log}
            for m in map(pat.match, lines) if m]
    return _need(rows, log, "pair rows")


def parse_6_7_limits(log: str) -> list:
    pat = re.compile(rf"^\s+<= ({NUM}) s: limits checked ({NUM}) %, in program ({NUM}) %, "
                     rf"fastest candidate only\s+({NUM}) %, without limits ({NUM}) %\s+"
                     rf"\(thesis ({NUM}) %\)$")
    rows = [{"pairs_up_to_s": m[1], "limits_checked_pct": m[2], "in_program_pct": m[3],
             "fastest_only_pct": m[4], "without_limits_pct": m[5], "thesis_pct": m[6],
             "log": log} for m in map(pat.match, _lines(log)) if m]
    return _need(rows, log, "joint-limit rows")


def parse_6_8(log: str) -> list:
    lines = _lines(log)
    head = re.match(r"# (\d+) tree vertices, (\d+) targets, (\d+) neighbours", lines[0])
    if not head:
        raise LogFormatError(f"{log}: no tree header")
    tree = "rrtstar" if "rrtstar" in log else "random"
    pat = re.compile(rf"^(euclidean w=\S+|simple-penalty|complex-penalty \S+)\s+(\d+)\s+({NUM})"
                     rf"\s+({NUM})\s+({NUM})$")
    rows = [{"tree": tree, "vertices": head[1], "metric": m[1], "attempts": m[2],
             "success_pct": m[3], "mean_cost_s": m[4], "thesis_pct": m[5], "log": log}
            for m in map(pat.match, lines) if m]
    return _need(rows, log, "metric rows")


PARSERS = {"thesis_ch4.csv": parse_ch4, "thesis_ch4_spread.csv": parse_ch4_spread,
           "thesis_ch5.csv": parse_ch5, "thesis_6_9.csv": parse_6_9,
           "thesis_6_7_methods.csv": parse_6_7_methods,
           "thesis_6_7_multistart.csv": parse_6_7_multistart,
           "thesis_6_7_limits.csv": parse_6_7_limits, "thesis_6_8.csv": parse_6_8}


def rows_of(result: str) -> list:
    return [row for log in LOGS[result] for row in PARSERS[result](log)]


def csv_text(rows: list) -> str:
    import io
    fields = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n", restval="")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


# --- the tables of docs/thesis.md ---------------------------------------------------------

def our_optima() -> dict:
    """arm -> our optimum [s], from studies/results/optima.csv."""
    return {r["arm"]: float(r["duration_s"]) for r in read_csv(RESULTS / "optima.csv")
            if r["kind"] == "optimum"}


def _gap(value: float, arm: str, optimum: dict = None) -> str:
    optimum = optimum or our_optima()
    return f"{100 * (value / optimum[arm] - 1):+.2f} %"


CH4_THESIS = {
    "4.5.2 long run": ("0.3379 s (+0.78 %), 10 000 it", "reproduced"),
    "4.5.2 spread": ("see the spread table below", "reproduced"),
    "4.5.3 cutoff": ("a larger cutoff converges faster (Fig. 4.8)", None),
    "4.5.4 neighbors": ("k hardly matters (at most 0.5 %), k 200 best (Fig. 4.9)", None),
}


def markdown_ch4(rows: list) -> str:
    out = []
    for r in rows:
        thesis, status = CH4_THESIS[r["study"]]
        same = [x for x in rows if x["study"] == r["study"]]
        at_equal = [float(x["equal_wall_mean_best_s"]) for x in same]
        if r["study"] == "4.5.3 cutoff":
            status = ("reproduced" if at_equal == sorted(at_equal, reverse=True) else
                      "differs: a larger cutoff is not better at equal wall time")
        elif r["study"] == "4.5.4 neighbors":
            spread = 100 * (max(at_equal) - min(at_equal)) / our_optima()["linear1"]
            best = same[at_equal.index(min(at_equal))]["setting"].split(",")[0]
            status = ("reproduced" if spread <= 0.5 else
                      f"differs: here k matters ({spread:.1f} points between the settings at "
                      f"equal wall time) and {best} is best")
        out.append([r["study"], r["setting"], thesis,
                    f"{float(r['mean_best_s']):.5f} s ({r['min_s']}-{r['max_s']})",
                    f"{float(r['gap_pct']):+.2f} %", r["wall_s"],
                    f"{r['equal_wall_mean_best_s']} s at {r['equal_wall_s']} s", status])
    return markdown(["thesis", "setting", "thesis result", "ours: mean best (min-max) [s]",
                   "our gap", "wall per run [s]", "ours at equal wall time", "status"], out)


def markdown_ch4_spread(rows: list) -> str:
    out = [[f"{r['fraction']} of the run ({r['at_s']} s)", f"{r['runs_with_path']} of {r['runs']}",
            f"{r['mean_s']} s", f"{float(r['gap_pct']):+.2f} %",
            f"{r['largest_deviation_pct']} %"] for r in rows]
    return markdown(["when", "runs with a path", "ours: mean best", "our gap",
                   "ours: largest deviation from the mean"], out)


def _count(n: str) -> str:
    return f"{int(n):,}".replace(",", " ")


def markdown_ch5(rows: list) -> str:
    out = []
    for r in rows:
        best = float(r["best_s"])
        if r["study"] == "5.5":
            out.append(["5.5 numerical steering",
                        f"{_count(r['iterations'])} iterations, seed {r['seed']}",
                        "0.3316 s (+0.78 %) after ~100 h; within 5 % after 80 min, 2 % after 21 h",
                        f"{best:.5f} s ({_gap(best, 'ra1')}) in {r['wall_s']} s; within 5 % after "
                        f"{r['to_5pct_s']} s, 2 % after {r['to_2pct_s']} s, 1 % after "
                        f"{r['to_1pct_s']} s", "reproduced"])
            continue
        tracked = (f"goal angle reached (within 1e-3 rad) after {r['tracked_goal_angle_s']} s "
                   f"({_gap(float(r['tracked_goal_angle_s']), 'ra1')})"
                   if r["tracked_goal_angle_s"] else
                   f"never reaches the goal angle: ends at {r['tracked_end_angle']} rad")
        if r["tracked_at_rest_s"]:
            tracked += (f"; at rest at the goal after {r['tracked_at_rest_s']} s "
                        f"({_gap(float(r['tracked_at_rest_s']), 'ra1')})")
        tracked += f"; closest to the goal state {r['tracked_closest']} (planner tolerance 1e-4)"
        out.append([f"5.4 approximate steering, cutoff {r['cutoff']}, k {r['k']}",
                    f"{_count(r['iterations'])} iterations",
                    "planned: not reported; after the PD tracker (Kp 5, Kd 50): 0.3420 s "
                    "(+3.95 %) after 100 000 iterations, ~12 h",
                    f"planned {best:.5f} s ({_gap(best, 'ra1')}, {r['vertices']} vertices) in "
                    f"{r['wall_s']} s; tracked: {tracked}",
                    "reproduced in kind (tracking costs a few %)" if r["tracked_goal_angle_s"]
                    else "the tracked arm does not arrive"])
    return markdown(["thesis", "run", "thesis result", "ours", "status"], out)


#: run label -> (thesis result, thesis best [s] or None, thesis budget)
THESIS_6 = {
    "6.5 nearest first": ("no path; 119 vertices/h", None, "1 h"),
    "6.5 k-nearest": ("0.9019 s; 135 vertices/h", 0.9019, "1 h"),
    "6.6 greedy": ("0.606 s; steering success 4.08 %", 0.606, "1000 it, 22 h"),
    "6.9 run a (no cutoff, 6.6 region)": ("0.6196 s; success 6.00 %", 0.6196, "5000 it, 17 h"),
    "6.9 run b (no cutoff)": ("comparable to run a; success 18.5 %", None, "5000 it, 16 h"),
    "6.9 k 50 (run c)": ("0.5934 s; success 27.3 %", 0.5934, "5000 it, 2.5 h"),
    "6.9 k 100 (run d)": ("0.5682 s; success 22.1 %", 0.5682, "5000 it, 43 h"),
    "6.9 obstacle (0.8, 0)": ("0.9209 s, 11 switches", 0.9209, "5000 it, hours"),
    "6.9 obstacle (0.9, 0)": ("0.6416 s, 7 switches", 0.6416, "5000 it, hours"),
    "6.9 obstacle (0.8, 0.2)": ("0.7513 s", 0.7513, "5000 it, hours"),
    "6.9 obstacle (0.8, -0.2)": ("not reported", None, ""),
}


def markdown_6_9(rows: list) -> str:
    out = []
    for label, (thesis, tbest, tbudget) in THESIS_6.items():
        tgap = "" if tbest is None else _gap(tbest, "ra2", THESIS_OPTIMUM)
        mine = [r for r in rows if r["run"] == label]
        for r in mine:
            best = "no path" if r["best_s"] == "-" else f"{float(r['best_s']):.4f} s"
            gap = "" if r["gap_pct"] == "-" else f"{float(r['gap_pct']):+.2f} %"
            run = r["budget"] + (", counted in full" if r["counting"] == "full" else "")
            arc = ("" if not r["collocation_s"] else
                   f"{r['collocation_s']} s, torque off its limits {r['singular_arc_pct']} %")
            out.append([label, thesis, tgap, tbudget, f"{run}, seed {r['seed']}", best, gap,
                        f"{r['vertices']} ({r['vertices_per_hour']}/h), {r['wall_s']} s",
                        f"{r['steer_success_pct']} %", f"{r['motion']}, {r['switches']}", arc])
    return markdown(["run", "thesis", "thesis gap", "thesis budget", "ours: budget", "ours",
                   "our gap", "vertices (per hour), wall", "steering success",
                   "motion, switches per motor", "collocation from it, singular-arc check"],
                  out)


def markdown_6_7_methods(rows: list) -> str:
    out = [[r["method"], r["pairs"], r["starts"] or "-", f"{r['success_pct']} %",
            f"{r['thesis_success_pct']} %", f"{r['mean_T_s']} s", f"{r['s_per_pair']} s",
            f"{r['thesis_s_per_pair']} s"] for r in rows]
    return markdown(["method", "pairs", "starts per pair", "success", "thesis success",
                   "ours: mean duration", "ours per pair", "thesis per pair"], out)


def markdown_6_7_multistart(rows: list) -> str:
    out = []
    for r in rows:
        bb, pwc = float(r["bb_s"]), float(r["pwc_ms_s"])
        out.append([r["pair"], r["starts"], f"{r['bb_s']} s ({r['bb_ms']} ms)",
                    f"{r['pwc_ms_s']} s ({r['pwc_ms_wall_s']} s)",
                    f"BB {'better' if bb < pwc else 'worse'} by {100 * abs(pwc / bb - 1):.1f} %"])
    return markdown(["pair", "PWC starts (h = 0.001)", "BB (time)", "PWC-MS (time)",
                   "BB against PWC-MS"], out)


def markdown_6_7_limits(rows: list) -> str:
    out = [[f"<= {r['pairs_up_to_s']} s", f"{r['thesis_pct']} %", f"{r['limits_checked_pct']} %",
            f"{r['in_program_pct']} %", f"{r['fastest_only_pct']} %",
            f"{r['without_limits_pct']} %"] for r in rows]
    return markdown(["pairs", "thesis success", "ours: every candidate checked",
                   "ours: limits in the program", "ours: only the fastest candidate checked",
                   "ours: without limits"], out)


def markdown_6_8(rows: list) -> str:
    out = [[("RRT* tree" if r["tree"] == "rrtstar" else "random-extension tree") +
            f", {r['vertices']} vertices", r["metric"], r["attempts"], f"{r['success_pct']} %",
            f"{r['mean_cost_s']} s", f"{r['thesis_pct']} %"] for r in rows]
    return markdown(["tree", "metric", "attempts", "ours: success", "ours: mean connection",
                   "thesis: best setting of the kind"], out)


#: docs_tables' entries: table name -> (page, function of no argument giving the table)
TABLES = {name[:-4]: ("docs/thesis.md",
                      lambda name=name: globals()["markdown_" + name[len("thesis_"):-4]](
                          read_csv(RESULTS / name)))
          for name in LOGS}


def main(argv=None):
    args = check_arguments(__doc__, "thesis_results", "a CSV (against its logs)", argv)
    stale = []
    for name in LOGS:
        text = csv_text(rows_of(name))
        path = RESULTS / name
        if not path.exists() or path.read_text() != text:
            stale.append(name)
            if not args.check:
                path.write_text(text)
    return report(stale, args.check, "result files", "thesis_results", args.out)


if __name__ == "__main__":
    sys.exit(main())
