"""Bad and unlucky inputs to the real ``resarm`` command, as a new user types them: the table of
cases tried, what is expected and what came.

Each case runs ``python -m resarm_drake.cli ...`` in a fresh process.  A case
passes when the exit code is the expected one, stderr has no Python
traceback, a usage error is one line, and where JSON was asked for, stdout is
one strict JSON object (no NaN / Infinity).  Groups:

* ``flags``: NaN, +-inf, huge, negative, wrong-count and wrong-type values of
  every flag of the three commands (exit 2);
* ``files``: scene, ``--init-from``, checkpoint and settings files that are
  missing, corrupt, truncated, of another version or of another run (exit 2);
* ``signals``: SIGINT / SIGTERM at moments drawn from ``--seed`` (exit 130 with a
  verified result.json), SIGKILL then ``--resume`` (exit 0);
* ``output``: ``--json`` of every command is strict JSON although SNOPT
  writes to file descriptor 1; unwritable ``--plot`` / ``--out`` (exit 2 before
  any work);
* ``contract``: start == goal on every command, arm files with a bad field, a folder of
  foreign files, a separated scene (``infeasible``, exit 1), ``collocate`` verified
  (exit 0 only then);
* ``commands``: SIGINT / SIGTERM / SIGHUP at random moments of ``optimal`` and
  ``collocate`` (exit 130 with strict JSON, or 0 with the answer), a second signal 10 ms
  after the first;
* ``budgets``: ``--time-budget`` 2, 5 and 20 s with 1, 5 and 100 obstacles, and 5 s with
  300 and 1000, each ending within the budget plus 3 s;
* ``armfiles``: arm files and URDFs whose fields pass but whose model is not the arm's or
  not well posed, files that are not UTF-8, a device, a key given twice (exit 2, one line);
* ``groups``: SIGTERM / SIGHUP / SIGINT to the process group of ``collocate`` (what
  ``timeout``, a closed terminal or a job manager send), exit 130 with strict JSON;
* ``stdout``: stdout closed and on a full disk (exit 1, one line, the run folder written);
* ``resume``: a run of an arm file resumed from its folder alone (the file removed); kill -9
  after the first polished path, resumed for one iteration, keeping that path.

``tests/test_bad_input.py`` and ``tests/test_interrupts.py`` hold the same
checks as tests (in-process where they can be); this script is the record.
Writes ``robustness.csv`` and prints the table.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CLI = [sys.executable, "-m", "resarm_drake.cli"]


def _strict_json(text):
    def refuse(name):
        raise ValueError(f"non-strict JSON constant {name}")
    try:
        json.loads(text, parse_constant=refuse)
        return True
    except ValueError:
        return False


def _judge(rc, out, err, expect, want_json):
    problems = []
    if rc != expect:
        problems.append(f"exit {rc}")
    if "Traceback" in err:
        problems.append("traceback")
    if expect == 2:
        lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("usage:")]
        if len(lines) != 1:
            problems.append(f"{len(lines)} error lines")
    if want_json and not _strict_json(out):
        problems.append("stdout not strict JSON")
    return problems


def flag_cases(tmp):
    nan_inf = ["nan", "inf", "-inf"]
    c = []
    for v in nan_inf + ["1e308", "abc"]:
        c += [("flags", ["optimal", "--arm", "ra1", "--start", v, "0"], 2),
              ("flags", ["plan", "--arm", "ra2", "--goal", "0.88", "0", v, "0"], 2),
              ("flags", ["collocate", "--friction-width", v], 2),
              ("flags", ["plan", "--time-budget", v], 2),
              ("flags", ["plan", "--velocity-weight", v], 2),
              ("flags", ["plan", "--arm", "ra2", "--obstacle", "0.8", v, "0.2"], 2),
              ("flags", ["plan", "--arm", "ra1", "--region", v, "1", "-10", "10"], 2)]
    for v in ["-1", "0", "2.5", "abc", "10000000000000"]:
        c += [("flags", ["plan", "--iterations", v], 2), ("flags", ["plan", "--neighbors", v], 2),
              ("flags", ["collocate", "--knots", v], 2)]
    c += [("flags", ["plan", "--seed", "-1"], 2), ("flags", ["plan", "--seed", str(2 ** 64)], 2),
          ("flags", ["plan", "--goal-bias", "1.5"], 2), ("flags", ["plan", "--path-bias", "1"], 2),
          ("flags", ["plan", "--estimate-margin", "-1"], 2),
          ("flags", ["plan", "--cutoff", "-1"], 2),
          ("flags", ["plan", "--arm", "ra2", "--obstacle", "0.8", "0", "-0.1"], 2),
          ("flags", ["plan", "--arm", "ra2", "--obstacle", "0.8", "0"], 2),
          ("flags", ["plan", "--arm", "ra1", "--start", "0", "0", "0"], 2),
          ("flags", ["plan", "--arm", "ra2", "--steering", "approx-analytic"], 2),
          ("flags", ["plan", "--arm", "ra1", "--start", "0.88", "0"], 2),  # start == goal
          ("flags", ["plan", "--checkpoint-every", "0", "--out", str(tmp / "never")], 2),
          ("flags", ["plan", "--overwrite"], 2),
          ("flags", ["plan", "--preset", "thesis-6.9c", "--arm", "ra1"], 2),
          ("flags", ["collocate", "--arm", "ra1", "--obstacle", "0.8", "0", "0.1"], 2)]
    return c


def file_cases(tmp):
    c = []
    scene = tmp / "scene_nan.yaml"
    scene.write_text("arm: ra2\nsettings: {time_budget: .nan}\n")
    broken = tmp / "scene_broken.yaml"
    broken.write_text("arm: [ra2\n")
    init_inf = tmp / "init_inf.json"
    init_inf.write_text(json.dumps({"segments": [{"torque": [1.0], "duration": float("inf")}]}))
    init_nan = tmp / "init_nan.json"
    init_nan.write_text(json.dumps({"segments": [{"torque": [float("nan")], "duration": 0.1}]}))
    c += [("files", ["plan", "--scene", str(scene)], 2),
          ("files", ["plan", "--scene", str(broken)], 2),
          ("files", ["plan", "--scene", str(tmp / "missing.yaml")], 2),
          ("files", ["collocate", "--arm", "ra1", "--init-from", str(init_inf)], 2),
          ("files", ["collocate", "--arm", "ra1", "--init-from", str(init_nan)], 2)]
    base = tmp / "base"
    subprocess.run(CLI + ["plan", "--arm", "ra1", "--iterations", "15", "--out", str(base)],
                   capture_output=True, check=True)
    other = tmp / "other"
    subprocess.run(CLI + ["plan", "--arm", "ra1", "--goal", "0.5", "0", "--iterations", "15",
                          "--out", str(other)], capture_output=True, check=True)
    for name in ("truncated", "garbage", "foreign", "old format", "settings truncated",
                 "settings version 1", "no settings"):
        d = tmp / f"corrupt-{name.replace(' ', '-')}"
        shutil.copytree(base, d)
        ck, st = d / "checkpoint.npz", d / "settings.json"
        if name == "truncated":
            ck.write_bytes(ck.read_bytes()[:1000])
        elif name == "garbage":
            ck.write_bytes(os.urandom(2000))
        elif name == "foreign":
            shutil.copy(other / "checkpoint.npz", ck)
        elif name == "old format":
            ck.unlink()
            np.savez(ck, states=np.zeros((2, 2)))
        elif name == "settings truncated":
            st.write_text(st.read_text()[:50])
        elif name == "settings version 1":
            data = json.loads(st.read_text())
            data["version"] = 1
            st.write_text(json.dumps(data))
        else:
            st.unlink()
        c.append(("files", ["plan", "--resume", str(d), "--iterations", "2"], 2))
    c.append(("files", ["plan", "--arm", "ra1", "--iterations", "2", "--out", str(base)], 2))
    return c


def output_cases(tmp):
    return [("output", ["optimal", "--arm", "ra2", "--json"], 0),
            ("output", ["optimal", "--arm", "ra2", "--all", "--json"], 0),
            ("output", ["optimal", "--arm", "ra1", "--json"], 0),
            ("output", ["collocate", "--arm", "ra1", "--json"], 0),
            ("output", ["plan", "--arm", "ra1", "--iterations", "20", "--json"], 0),
            ("output", ["optimal", "--plot", "/nonexistent/x.png"], 2),
            ("output", ["optimal", "--plot", "x.pdf"], 2),
            ("output", ["plan", "--out", "/dev/null/run"], 2),
            ("output", ["plan", "--out", "/proc/version"], 2)]


def contract_cases(tmp):
    same = ["--start", "0.3", "0.1", "0", "0", "--goal", "0.3", "0.1", "0", "0"]
    bad_arm = tmp / "bad_arm.yaml"
    bad_arm.write_text("name: x\nlinks: [{mass: -1, inertia_com: 0.03, length: 0.4, "
                       "com_ratio: 0.5}]\n")
    unknown = tmp / "unknown_arm.yaml"
    unknown.write_text("name: x\ncolour: red\n")
    foreign = tmp / "foreign"
    foreign.mkdir(exist_ok=True)
    (foreign / "notes.txt").write_text("mine")
    wall = ["--obstacle", "0.3", "0.1", "0.1", "--obstacle", "0.3", "-0.1", "0.1"]
    return [("contract", ["optimal", "--arm", "ra2", *same], 2),
            ("contract", ["collocate", "--arm", "ra2", *same], 2),
            ("contract", ["plan", "--arm", "ra2", *same], 2),
            ("contract", ["optimal", "--arm", str(bad_arm)], 2),
            ("contract", ["optimal", "--arm", str(unknown)], 2),
            ("contract", ["optimal", "--arm", str(tmp / "missing.yaml")], 2),
            ("contract", ["plan", "--arm", "ra1", "--iterations", "5", "--out", str(foreign)], 2),
            ("contract", ["plan", "--arm", "ra2", *wall, "--json"], 1),
            ("contract", ["collocate", "--arm", "ra2", "--json"], 0)]


def command_signal_cases(seed, n):
    """SIGINT / SIGTERM / SIGHUP at random moments of optimal and collocate on every arm: the
    first moment of each within the first second, every other one a single signal or two
    10 ms apart in turn."""
    rng = np.random.default_rng(seed + 1)
    rows = []
    for argv, spread in ((["optimal", "--arm", "ra2", "--all", "--json"], 5.0),
                         (["optimal", "--arm", "ra1", "--json"], 3.0),
                         (["optimal", "--arm", "linear1", "--json"], 3.0),
                         (["collocate", "--arm", "ra2", "--json"], 8.0),
                         (["collocate", "--arm", "ra1", "--json"], 6.0),
                         (["collocate", "--arm", "linear1", "--json"], 6.0)):
        for sig in ("SIGINT", "SIGTERM", "SIGHUP"):
            delays = np.r_[rng.uniform(0.05, 1.0), rng.uniform(0.05, spread, max(0, n - 1))]
            for i, delay in enumerate(delays):
                double = i % 2 == 0
                p = subprocess.Popen(CLI + argv, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
                time.sleep(float(delay))
                if p.poll() is None:
                    p.send_signal(getattr(signal, sig))
                    time.sleep(0.01)
                    if double and p.poll() is None:
                        p.send_signal(getattr(signal, sig))  # a second one 10 ms later
                out, err = p.communicate(timeout=300)
                problems = _judge(p.returncode if p.returncode != 0 else 130, out, err, 130,
                                  True)
                if p.returncode not in (0, 130):
                    problems.append(f"exit {p.returncode}")
                rows.append({"group": "commands",
                             "case": f"{' '.join(argv)}: {sig} {'x2 ' if double else ''}at "
                                     f"{delay:.2f} s",
                             "expected": "130 or 0", "got": p.returncode, "ok": not problems,
                             "problems": "; ".join(problems), "message": "", "wall_s": ""})
    return rows


def budget_cases():
    """--time-budget 2 / 5 / 20 s with 1 / 5 / 100 obstacles, 5 s with 300 and 1000: each
    within the budget + 3 s."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from test_budgets import SLACK_S, _obstacles
    rows = []
    for count, budget in [(c, b) for c in (1, 5, 100) for b in (2, 5, 20)] + [(300, 5),
                                                                               (1000, 5)]:
        argv = ["plan", "--arm", "ra2", "--json", "--time-budget", str(budget)]
        for o in _obstacles(count):
            argv += ["--obstacle", *map(str, o)]
        t0 = time.monotonic()
        p = subprocess.run(CLI + argv, capture_output=True, text=True, timeout=budget + 300)
        wall = time.monotonic() - t0
        problems = _judge(p.returncode if p.returncode == 1 else p.returncode, p.stdout,
                          p.stderr, p.returncode if p.returncode in (0, 1) else 0, True)
        if wall > budget + SLACK_S:
            problems.append(f"{wall:.1f} s")
        rows.append({"group": "budgets", "case": f"plan, {count} obstacles, budget {budget} s",
                     "expected": f"<= {budget + SLACK_S:g} s", "got": f"{wall:.1f} s",
                     "ok": not problems, "problems": "; ".join(problems), "message": "",
                     "wall_s": round(wall, 1)})
    return rows


def armfile_cases(tmp):
    """The model checks at load (tests/test_armfile.py's BAD_MODELS and bounded reads)."""
    import yaml
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from test_armfile import BAD_MODELS, PROTO
    cases = []
    for k, (name, (change, urdf, _needle)) in enumerate(sorted(BAD_MODELS.items())):
        folder = tmp / f"arm{k}"
        folder.mkdir()
        data = json.loads(json.dumps(PROTO))
        data["name"] = f"bad{k}"
        change(data)
        if urdf is not None:
            (folder / "own.urdf").write_text(urdf)
            data["urdf"] = "own.urdf"
        (folder / "arm.yaml").write_text(yaml.safe_dump(data))
        cases.append(("armfiles", ["optimal", "--arm", str(folder / "arm.yaml")], 2))
    base = yaml.safe_dump(PROTO)
    (tmp / "latin1.yaml").write_bytes(base.encode() + b"# caf\xe9\n")
    (tmp / "zero.yaml").symlink_to("/dev/zero")
    (tmp / "twice.yaml").write_text(base + "name: other\n")
    big = json.loads(json.dumps(PROTO))
    big["links"][0]["mass"] = 10 ** 400
    (tmp / "digits.yaml").write_text(yaml.safe_dump(big))
    for name in ("latin1.yaml", "zero.yaml", "twice.yaml", "digits.yaml"):
        cases.append(("armfiles", ["optimal", "--arm", str(tmp / name)], 2))
    return cases


def group_signal_cases(seed, n):
    """A signal to the whole process group of collocate (ra2, an obstacle, 81 knots)."""
    rng = np.random.default_rng(seed + 2)
    argv = ["collocate", "--arm", "ra2", "--obstacle", "0.8", "0", "0.2", "--knots", "81",
            "--json"]
    rows = []
    for sig in ("SIGTERM", "SIGHUP", "SIGINT"):
        for delay in np.r_[rng.uniform(0.05, 1.0), rng.uniform(1.0, 8.0, max(0, n - 1))]:
            p = subprocess.Popen(CLI + argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True, start_new_session=True)
            time.sleep(float(delay))
            try:
                os.killpg(p.pid, getattr(signal, sig))
            except ProcessLookupError:
                pass
            out, err = p.communicate(timeout=300)
            problems = _judge(p.returncode, out, err, 130, True)
            rows.append({"group": "groups", "case": f"{' '.join(argv)}: {sig} to the group at "
                                                    f"{delay:.2f} s",
                         "expected": 130, "got": p.returncode, "ok": not problems,
                         "problems": "; ".join(problems), "message": "", "wall_s": ""})
    return rows


def stdout_cases(tmp):
    """stdout closed (>&-) and on a full disk (/dev/full): exit 1, one line, folder written."""
    rows = []
    for where in ("closed", "full disk"):
        folder = tmp / f"stdout-{where.replace(' ', '-')}"
        argv = ["plan", "--arm", "ra1", "--iterations", "20", "--out", str(folder), "--json"]
        if where == "closed":
            p = subprocess.run(CLI + argv, stderr=subprocess.PIPE, text=True, timeout=300,
                               preexec_fn=lambda: os.close(1))
        else:
            with open("/dev/full", "w") as full:
                p = subprocess.run(CLI + argv, stdout=full, stderr=subprocess.PIPE, text=True,
                                   timeout=300)
        lines = [ln for ln in p.stderr.splitlines() if ln.strip() and not ln.startswith("[")]
        problems = [] if p.returncode == 1 else [f"exit {p.returncode}"]
        if "Traceback" in p.stderr or len(lines) != 1:
            problems.append(f"{len(lines)} error lines")
        if not (folder / "result.json").is_file():
            problems.append("no result.json")
        rows.append({"group": "stdout", "case": f"plan --out, stdout {where}", "expected": 1,
                     "got": p.returncode, "ok": not problems, "problems": "; ".join(problems),
                     "message": lines[-1][:110] if lines else "", "wall_s": ""})
    return rows


def resume_cases(tmp):
    """An arm file's run resumed from its folder alone; kill -9 after the first polished
    path, then a resume of one iteration that keeps it."""
    import yaml
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from test_armfile import PROTO
    rows = []
    arm_file = tmp / "proto2.yaml"
    arm_file.write_text(yaml.safe_dump(PROTO))
    folder = tmp / "resume-arm"
    p = subprocess.run(CLI + ["plan", "--arm", str(arm_file), "--iterations", "20", "--out",
                              str(folder), "--json"], capture_output=True, text=True,
                       timeout=600)
    arm_file.unlink()
    r = subprocess.run(CLI + ["plan", "--resume", str(folder), "--iterations", "5", "--json"],
                       capture_output=True, text=True, timeout=600)
    problems = _judge(r.returncode, r.stdout, r.stderr, 0, True) if p.returncode == 0 else \
        [f"first run exit {p.returncode}"]
    rows.append({"group": "resume", "case": "arm file removed, --resume DIR", "expected": 0,
                 "got": r.returncode, "ok": not problems, "problems": "; ".join(problems),
                 "message": "", "wall_s": ""})
    folder = tmp / "resume-kill"
    run = subprocess.Popen(CLI + ["plan", "--arm", "ra2", "--obstacle", "0.8", "0", "0.2",
                                  "--time-budget", "300", "--out", str(folder)],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 280
    while not (folder / "best.json").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    run.send_signal(signal.SIGKILL)
    run.wait()
    problems = []
    try:
        saved = json.loads((folder / "best.json").read_text())["duration"]
        r = subprocess.run(CLI + ["plan", "--resume", str(folder), "--iterations", "1",
                                  "--json"], capture_output=True, text=True, timeout=600)
        problems = _judge(r.returncode, r.stdout, r.stderr, 0, True)
        got = json.loads(r.stdout)["duration"] if r.returncode == 0 else None
        if got is None or got > saved + 1e-12:
            problems.append(f"resumed {got} s, saved {saved:.6f} s")
    except (OSError, ValueError, KeyError) as exc:
        problems.append(str(exc))
        got, saved = None, None
    rows.append({"group": "resume", "case": "kill -9 after the first polish, --resume "
                                            "--iterations 1", "expected": "0, kept",
                 "got": f"{got} s (saved {saved} s)", "ok": not problems,
                 "problems": "; ".join(problems), "message": "", "wall_s": ""})
    return rows


def run_case(group, argv, expect):
    t0 = time.perf_counter()
    p = subprocess.run(CLI + argv, capture_output=True, text=True, timeout=600)
    want_json = "--json" in argv
    problems = _judge(p.returncode, p.stdout, p.stderr, expect, want_json)
    last = (p.stderr.strip().splitlines() or [""])[-1][:110]
    return {"group": group, "case": " ".join(argv)[:120], "expected": expect,
            "got": p.returncode, "ok": not problems, "problems": "; ".join(problems),
            "message": last if expect == 2 else "", "wall_s": round(time.perf_counter() - t0, 2)}


def signal_cases(tmp, seed, n):
    """SIGINT / SIGTERM at random moments (exit 130 + verified result) and SIGKILL + resume."""
    rng = np.random.default_rng(seed)
    rows = []
    cases = [(arm, sig, float(d))
             for arm, spread in (("linear1", 3.0), ("ra1", 4.0), ("ra2", 8.0))
             for sig in ("SIGINT", "SIGTERM", "SIGKILL") for d in rng.uniform(0, spread, n)]
    for arm, sig, delay in cases:
        folder = tmp / f"sig-{arm}-{sig}-{delay:.2f}"
        errf = tmp / f"{folder.name}.err"
        with open(errf, "w") as ferr:
            p = subprocess.Popen(CLI + ["plan", "--arm", arm, "--time-budget", "300", "--out",
                                        str(folder), "--json", "--checkpoint-every", "1"],
                                 stdout=subprocess.PIPE, stderr=ferr, text=True)
            t0 = time.monotonic()
            while "starting" not in errf.read_text() and time.monotonic() - t0 < 120:
                time.sleep(0.02)
            time.sleep(delay)
            p.send_signal(getattr(signal, sig))
            out, _ = p.communicate(timeout=300)
        err = errf.read_text()
        case = f"plan --arm {arm}: {sig} {delay:.2f} s after 'starting'"
        if sig == "SIGKILL":
            r = subprocess.run(CLI + ["plan", "--resume", str(folder), "--iterations", "3",
                                      "--json"], capture_output=True, text=True, timeout=300)
            problems = _judge(r.returncode, r.stdout, r.stderr, 0, True)
            if not problems and not json.loads(r.stdout)["verified"]:
                problems.append("resumed answer not verified")
            rows.append({"group": "signals", "case": case + ", then --resume", "expected": 0,
                         "got": r.returncode, "ok": not problems,
                         "problems": "; ".join(problems), "message": "", "wall_s": ""})
            continue
        problems = _judge(p.returncode, out, err, 130, True)
        if not problems:
            res = json.loads(out)
            saved = json.loads((folder / "result.json").read_text())
            if not (res["verified"] and saved["verified"] and saved["interrupted"]
                    and saved["duration"] == res["duration"]):
                problems.append("result.json incomplete or not verified")
        rows.append({"group": "signals", "case": case, "expected": 130, "got": p.returncode,
                     "ok": not problems, "problems": "; ".join(problems), "message": "",
                     "wall_s": ""})
    return rows


GROUPS = ("flags", "files", "output", "contract", "armfiles", "signals", "commands", "groups",
          "stdout", "resume", "budgets")


def load_runs(path) -> list:
    """The rows of a robustness.csv."""
    from docs_tables import read_result_rows
    return read_result_rows(path)


def _integral(v):
    """An exit code read back as a float (130.0) written as one (130); other values as
    they are."""
    return int(v) if isinstance(v, float) and v.is_integer() else v


def markdown_table(rows) -> str:
    """The published table (docs/benchmarks.md is written from it): per group the cases and
    how many came as expected, then each case that did not, with what came instead."""
    from docs_tables import markdown
    groups = list(dict.fromkeys(r["group"] for r in rows))
    summary = [[g, sum(r["group"] == g for r in rows),
                sum(r["group"] == g and r["ok"] for r in rows)] for g in groups]
    summary.append(["all", len(rows), sum(bool(r["ok"]) for r in rows)])
    text = markdown(["group", "cases", "as expected"], summary)
    bad = [r for r in rows if not r["ok"]]
    if bad:
        def cell(v):
            return str(v).replace("|", "/")
        text += "\n\nNot as expected:\n\n" + markdown(
            ["group", "case", "expected", "got", "what came"],
            [[r["group"], f"`{cell(r['case'])}`", cell(_integral(r["expected"])),
              cell(_integral(r["got"])), cell(r["problems"])] for r in bad])
    return text


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="folder of robustness.csv")
    ap.add_argument("--seed", type=int, default=0, help="seed of the signal moments")
    ap.add_argument("--signals", type=int, default=3, help="moments per arm and signal")
    ap.add_argument("--quick", action="store_true", help="a few cases of each group")
    ap.add_argument("--groups", nargs="+", default=None, choices=GROUPS,
                    help="only these groups (default: all)")
    args = ap.parse_args(argv)
    wanted = set(args.groups or GROUPS)
    os.makedirs(args.out, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="resarm-robustness-"))
    try:
        cases = [c for c in flag_cases(tmp) + file_cases(tmp) + output_cases(tmp)
                 + contract_cases(tmp) + armfile_cases(tmp) if c[0] in wanted]
        if args.quick:
            cases = cases[::12]
        rows = []
        for group, argv_, expect in cases:
            rows.append(run_case(group, argv_, expect))
            r = rows[-1]
            print(f"{'ok ' if r['ok'] else 'BAD'} [{r['group']}] {r['case']} -> {r['got']} "
                  f"{r['problems']}", flush=True)
        if not args.quick:
            later = ((signal_cases, (tmp, args.seed, args.signals), "signals"),
                     (command_signal_cases, (args.seed, args.signals), "commands"),
                     (group_signal_cases, (args.seed, args.signals), "groups"),
                     (stdout_cases, (tmp,), "stdout"), (resume_cases, (tmp,), "resume"),
                     (budget_cases, (), "budgets"))
            for r in (r for fn, fn_args, group in later if group in wanted
                      for r in fn(*fn_args)):
                rows.append(r)
                print(f"{'ok ' if r['ok'] else 'BAD'} [{r['group']}] {r['case']} -> {r['got']} "
                      f"{r['problems']}", flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    path = os.path.join(args.out, "robustness.csv")
    kept = []
    if args.groups and not args.quick and os.path.exists(path):
        # a rerun of some groups keeps the other groups' rows of the table
        with open(path, newline="") as f:
            kept = [r for r in csv.DictReader(f) if r["group"] not in wanted]
        for r in kept:
            r["ok"] = r["ok"] == "True"
    if kept:  # the table in group order (a stable sort keeps each group's own order)
        rows = sorted(kept + rows, key=lambda r: GROUPS.index(r["group"]))
    with open(path + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    os.replace(path + ".tmp", path)
    print(f"\n{'group':8s} {'cases':>5s} {'as expected':>11s}")
    for g in dict.fromkeys(r["group"] for r in rows):
        rs = [r for r in rows if r["group"] == g]
        print(f"{g:8s} {len(rs):5d} {sum(r['ok'] for r in rs):11d}")
    bad = [r for r in rows if not r["ok"]]
    print(f"all {len(rows)} cases: {len(rows) - len(bad)} as expected")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
