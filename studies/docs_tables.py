"""Write the published tables of docs/ from the committed result files in studies/results/.

Each table sits in its page between ``<!-- table: NAME -->`` and ``<!-- end table -->``;
this script replaces what lies between from its result file in ``studies/results/`` with the
benchmark's own ``markdown_table``.  ``--check`` only says whether the pages are up to date
(a test runs it).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "studies" / "results"
#: table name -> (page, module with markdown_table and load_runs, result file); the tables
#: of docs/thesis.md, docs/cli.md and the README come from the TABLES of the modules in
#: MODULE_TABLES
TABLES = {"bench_narrow": ("docs/benchmarks.md", "bench_narrow", "bench_narrow.jsonl"),
          "bench_defaults_10s": ("docs/benchmarks.md", "bench_defaults", "bench_defaults_10s.jsonl"),
          "bench_vs_ompl": ("docs/benchmarks.md", "bench_vs_ompl", "bench_vs_ompl.csv"),
          "bench_envelope": ("docs/benchmarks.md", "bench_envelope", "bench_envelope.csv"),
          "spring_design": ("docs/arms.md", "study_spring_design", "spring_design.csv"),
          "robustness": ("docs/benchmarks.md", "robustness", "robustness.csv"),
          "bench_dynobench": ("docs/benchmarks.md", "bench_dynobench", "bench_dynobench.jsonl"),
          "bench_dynobench_sst": ("docs/benchmarks.md", "bench_dynobench_sst",
                                  "bench_dynobench_sst.jsonl")}
#: modules whose ``TABLES`` maps table name -> (page, function of no argument giving it)
MODULE_TABLES = ("study_optima", "thesis_results", "study_spring_design")


def markdown(header: list, rows: list) -> str:
    """A markdown table: the header, then one line per row of cells."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def read_csv(path) -> list:
    """The rows of a CSV result file, as dicts of strings."""
    import csv
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_result_rows(path) -> list:
    """The rows of a CSV result file, numbers as numbers, True/False as booleans, empty or
    "None" as None: what the studies' ``load_runs`` give their ``markdown_table``."""
    def value(v):
        if v in ("", "None"):
            return None
        if v in ("True", "False"):
            return v == "True"
        try:
            return float(v)
        except ValueError:
            return v
    return [{k: value(v) for k, v in r.items()} for r in read_csv(path)]


def _renderers() -> dict:
    """table name -> (page, function of no argument giving the table's markdown)"""
    sys.path.insert(0, str(ROOT / "studies"))
    out = {}
    for name, (page, module, result) in TABLES.items():
        mod = __import__(module)
        out[name] = (page, lambda mod=mod, result=result:
                     mod.markdown_table(mod.load_runs(RESULTS / result)))
    for module in MODULE_TABLES:
        out.update(__import__(module).TABLES)
    return out


def rendered(page_text: str, renderers: dict) -> str:
    """The page with each of ``renderers``' tables written between its markers."""
    for name, (_page, render) in renderers.items():
        table = render()
        page_text = re.sub(rf"(<!-- table: {name} -->\n).*?(<!-- end table -->)",
                           lambda m: m.group(1) + table + "\n" + m.group(2), page_text,
                           flags=re.S)
    return page_text


def main(argv=None):
    args = check_arguments(__doc__, "docs_tables", "a page", argv)
    stale = []
    renderers = _renderers()
    for page in sorted({p for p, _r in renderers.values()}):
        path = ROOT / page
        text = path.read_text()
        mine = {n: r for n, r in renderers.items() if r[0] == page}
        missing = [n for n in mine if f"<!-- table: {n} -->" not in text]
        if missing:
            raise SystemExit(f"{page} has no place for the tables {', '.join(missing)}")
        new = rendered(text, mine)
        if new != text:
            stale.append(page)
            if not args.check:
                path.write_text(new)
    return report(stale, args.check, "tables", "docs_tables", args.out)


def check_arguments(doc: str, script: str, what: str, argv=None):
    """The options of a writer of generated files: --check (--quick) and --out."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--check", action="store_true", help=f"fail when {what} is out of date")
    ap.add_argument("--quick", action="store_true", help="the same as --check")
    ap.add_argument("--out", default=None, help=f"also write the verdict to OUT/{script}.txt")
    args = ap.parse_args(argv)
    args.check = args.check or args.quick
    return args


def report(stale: list, check: bool, what: str, script: str, out=None) -> int:
    """Print (and with ``out`` write to OUT/SCRIPT.txt) what a writer of generated files
    found; the exit code: 1 when ``check`` found files out of date."""
    if check and stale:
        verdict, code = f"out of date: {', '.join(stale)} (run python studies/{script}.py)", 1
    else:
        verdict, code = (f"{what} up to date" if not stale else f"written: {', '.join(stale)}"), 0
    print(verdict)
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / f"{script}.txt").write_text(verdict + "\n")
    return code


if __name__ == "__main__":
    raise SystemExit(main())
