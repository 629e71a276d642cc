"""Side-by-side wall times: this tree against an older commit, on the same machine in one script.

Issue 13's targets against commit 77ee984, each measured on the same objects, trials and workers:

* the 500-trial default single-object run (EDINet, household50 x 10 poses, mu 0.4): at most half
  the wall time of commit 77ee984;
* the 20-episode default clutter run: at most 0.7x;
* dataset generation (``dataset generate``, defaults): at least 1.5x the scenes per minute, and at
  most 1 MB per scene on disk.

Issue 34's targets against commit e2206c6 (the second baseline, same method):

* ``default``: the default job (``bench single --workers 2``, its report films included on both
  sides): at most 0.6x the wall time;
* ``clutter_oracle``: the ceiling oracle's clutter episodes (``--episodes``, default 20): at most 0.6x
  the CPU seconds per attempt (user + system of the command and its workers, over the attempts
  of its trials.jsonl);
* ``floor``: a single trial within 1.5x of its floor, its own steps rolled out in C
  (``benchmarks/bench_floor.py``, ``--floor-trials`` trials).

The baseline is checked out with ``git worktree add`` into a temporary folder and run with
``PYTHONPATH`` pointing there, against the same installed packages.  The runs alternate (baseline,
this tree, protocol after protocol) so a change in the machine's load hits both; the load average
is recorded before and after every run.  **The physics differs between the two commits** (77ee984
predates the force-capped gripper, the flex objects and the discrete integrator), so the outcomes
differ too: this compares the cost of running each commit's default benchmark, not outcomes.

    python benchmarks/bench_speed.py                         # all three, writes benchmarks/bench_speed.{md,json}
    python benchmarks/bench_speed.py --only single --trials 100 --no-write
    python benchmarks/bench_speed.py --report                # regenerate the .md from the .json
    python benchmarks/bench_speed.py --only single --trials 100 --no-films --tag cpu   # -> bench_speed-cpu.*
    python benchmarks/bench_speed.py --only default clutter_oracle floor --trials 20 --episodes 1 --n-objects 5 \
        --floor-trials 3 --tag small
    python benchmarks/bench_speed.py --only default floor --merge   # some jobs now, the rest later:
    python benchmarks/bench_speed.py --only clutter_oracle --merge  # one report, each row dated

``--merge`` measures the ``--only`` jobs and puts their rows into the existing .json, keeping the others:
a full-size measurement split over sessions (the clutter part is the longest: 2,579 and 1,460 CPU s for 6
episodes of e2206c6 and of c5e2723, so about 3.7 CPU-h for all 20).  Each
row records its own date, commit, load and command line, and the report shows them.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINE = "77ee984"
#: Issue 34's baseline: the commit its speed figures were measured on.
BASELINE_34 = "e2206c6"
BENCH = ROOT / "benchmarks"
#: issues 13 and 34: (measure, target, direction)
TARGETS = {
    "single": ("wall time ratio new/old", 0.5, "<="),
    "clutter": ("wall time ratio new/old", 0.7, "<="),
    "dataset": ("scenes per minute ratio new/old", 1.5, ">="),
    "default": ("wall time ratio new/old, films included", 0.6, "<="),
    "clutter_oracle": ("CPU s per attempt ratio new/old", 0.6, "<="),
    "floor": ("single trial CPU s over its floor", 1.5, "<="),
}
#: The jobs measured against issue 34's baseline (the others: against --baseline).
ISSUE_34 = ("default", "clutter_oracle")


#: The baseline's default object set (77ee984 predates ycb50, today's default): the new side runs it
#: too, so both time the same objects, trials and workers.
SAME_OBJECTS = ["--set", "household50"]

PHYSICS_NOTE = (
    "**The physics differs** (the old commit predates the force-capped gripper, flex objects and the "
    "discrete integrator), so outcomes differ."
)


def checkout(commit: str) -> Path:
    d = Path(tempfile.gettempdir()) / f"simgrasp-base-{commit}"
    if not (d / "simgrasp").is_dir():
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", str(d), commit],
            check=True,
            capture_output=True,
        )
    return d


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def timed(tree: Path, argv: list[str], out: Path) -> dict:
    shutil.rmtree(out, ignore_errors=True)
    env = dict(os.environ, PYTHONPATH=str(tree), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    before = load()
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "simgrasp.cli", *argv, "--out", str(out), "--no-progress"],
        env=env,
        capture_output=True,
        text=True,
        cwd=str(tree),
    )
    wall = time.perf_counter() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU seconds of the command and its workers (reaped children): what other jobs on the machine
    # inflate far less than the wall time
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    if proc.returncode not in (0, 1):
        raise SystemExit(f"{tree}: {' '.join(argv)} failed:\n{proc.stderr[-3000:]}")
    lines = proc.stdout.strip().splitlines()
    return {
        "command": "simgrasp " + " ".join(argv),
        "wall_s": round(wall, 1),
        "cpu_s": round(cpu, 1),
        "load_before": before,
        "load_after": load(),
        "headline": lines[0] if lines else "",
    }


def dataset_stats(out: Path, r: dict, scenes: int) -> dict:
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    r.update(scenes=scenes, scenes_per_min=round(60.0 * scenes / r["wall_s"], 2), bytes_per_scene=int(size / scenes))
    try:  # physics-tried candidates: the work a scene costs (the issue-14 generator tries 128, 77ee984 32)
        tried = json.loads((out / "manifest.json").read_text())["totals"]["candidates_verified"]
        r.update(candidates_verified=int(tried), candidates_per_min=round(60.0 * tried / r["wall_s"], 1))
    except (OSError, KeyError, ValueError):
        pass
    return r


def measure(a: argparse.Namespace) -> dict:
    only = a.only or list(TARGETS)
    base = checkout(a.baseline) if set(only) & {"single", "clutter", "dataset"} else ROOT
    head = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    dirty = bool(
        subprocess.run(
            ["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True
        ).stdout.strip()
    )
    w = ["--workers", str(a.workers)]
    trials = ["--trials", str(a.trials)] if a.trials else []
    episodes = ["--episodes", str(a.episodes)] if a.episodes else []
    episodes += ["--n-objects", str(a.n_objects)] if a.n_objects else []
    jobs = {
        "single": ["bench", "single", *w] + trials,
        "clutter": ["bench", "clutter", *w] + episodes,
        "dataset": ["dataset", "generate", "--scenes", str(a.scenes), "--seed", "0", *w],
        "default": ["bench", "single", *w] + trials,
        "clutter_oracle": ["bench", "clutter", "--policy", "oracle", *w] + episodes,
    }
    res = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "machine": {
            "host": platform.node(),
            "cpus": os.cpu_count(),
            "processor": platform.processor(),
            "platform": platform.platform(),
        },
        "old": a.baseline,
        "new": head + ("-dirty" if dirty else ""),
        "argv": "python benchmarks/bench_speed.py " + " ".join(sys.argv[1:]),
        "runs": {},
        "physics_note": PHYSICS_NOTE
        if a.baseline == BASELINE
        else "The old commit has the same physics as the new one (only speed changes in between), so the "
        "outcomes should match too.",
        "baseline_films": a.baseline_films,
        "baseline_34": a.baseline_34,
        "sizes": {"trials": a.trials, "episodes": a.episodes, "n_objects": a.n_objects, "floor_trials": a.floor_trials},
    }
    out = Path(tempfile.mkdtemp(prefix="simgrasp-speed-"))
    only = a.only or list(TARGETS)
    # each row's own conditions, so rows measured by separate invocations (--merge) keep theirs
    stamp = {"measured": res["date"], "commit": res["new"], "argv": res["argv"], "cpu": _cpu()}
    for name, argv in jobs.items():
        if name not in only:
            continue
        row: dict = {}
        if name in ISSUE_34:
            # issue 34: against e2206c6, both sides as a user runs them (their default report films too)
            row["baseline"] = a.baseline_34
            for side, tree in (("old", checkout(a.baseline_34)), ("new", ROOT)):
                r = timed(tree, argv, out / f"{name}-{side}")
                if name == "clutter_oracle":
                    r["attempts"] = attempts(out / f"{name}-{side}")
                    r["cpu_per_attempt"] = round(r["cpu_s"] / max(r["attempts"], 1), 3)
                row[side] = r
                print(
                    f"{name:8s} {side}: {r['wall_s']:7.1f} s, {r['cpu_s']:.1f} CPU s  load {r['load_before']}",
                    flush=True,
                )
            res["runs"][name] = {**row, **stamp}
            continue
        for side, tree in (("old", base), ("new", ROOT)):
            films_flag = side == "new" or a.baseline_films
            extra = ["--report-videos", "0"] if (films_flag and name != "dataset") else []
            if side == "new" and name != "dataset":
                extra += SAME_OBJECTS
            r = timed(tree, argv + extra, out / f"{name}-{side}")
            if name == "dataset":
                dataset_stats(out / f"{name}-{side}", r, a.scenes)
            row[side] = r
            print(
                f"{name:8s} {side}: {r['wall_s']:7.1f} s  load {r['load_before']} -> {r['load_after']}  "
                f"{r['headline'][:90]}",
                flush=True,
            )
        if name == "single" and not a.no_films:
            # the new code also films example trials into its report by default (the old one had no films)
            r = timed(ROOT, argv + SAME_OBJECTS, out / f"{name}-new-films")
            row["new_with_films"] = r
            print(f"{name:8s} new, default report films: {r['wall_s']:7.1f} s", flush=True)
        res["runs"][name] = {**row, **stamp}
    if "floor" in only:
        res["runs"]["floor"] = {**floor(a.floor_trials), **stamp}
        print(f"floor: x{res['runs']['floor']['ratio']:.2f} over {a.floor_trials} trials", flush=True)
    shutil.rmtree(out, ignore_errors=True)
    return res


def attempts(run: Path) -> int:
    """Grasp attempts of a clutter run folder (its episodes' ``attempts``), read the same for both commits."""
    with open(run / "trials.jsonl") as f:
        return sum(int(json.loads(line).get("attempts") or 0) for line in f if line.strip())


def floor(trials: int) -> dict:
    """A single trial (the default policy and set) against its floor (benchmarks/bench_floor.py), in this tree."""
    sys.path.insert(0, str(ROOT))
    sys.path.insert(0, str(BENCH))
    import bench_floor

    with tempfile.TemporaryDirectory() as tmp:
        run = bench_floor.make_run(["bench", "single", "--trials", str(trials), "--workers", "1"], Path(tmp) / "f")
        m = bench_floor.measure(run)
    tot = sum(r["total"] for r in m["rows"])
    fl = sum(r["floor"] for r in m["rows"])
    return {
        "command": m["run"].split(" --out ")[0],  # the throwaway folder is no part of the command
        "trials": len(m["rows"]),
        "cpu_per_trial": round(tot / len(m["rows"]), 3),
        "floor_per_trial": round(fl / len(m["rows"]), 3),
        "ratio": round(tot / max(fl, 1e-9), 3),
        "load": load(),
    }


def merge(kept: dict, res: dict) -> dict:
    """``res`` (this invocation's measurement) with the rows of ``kept`` (the .json so far) it did not measure."""
    runs = dict(res["runs"])
    for name, row in kept.get("runs", {}).items():
        if name not in runs:
            # a row from an invocation before rows were stamped carries its file's date and command
            stamp = {"measured": kept.get("date"), "commit": kept.get("new"), "argv": kept.get("argv")}
            runs[name] = row if "measured" in row else {**row, **stamp}
    return {
        **res,
        "runs": {k: runs[k] for k in TARGETS if k in runs},
        "argv": "several invocations of benchmarks/bench_speed.py --merge (each row names its own)",
        "sizes": {},
    }


def _cpu() -> str:
    """This machine's cores and vector instruction set (rows merged from other sessions may be other machines)."""
    sys.path.insert(0, str(ROOT))
    from simgrasp.runner.cpu import cpu_isa

    return f"{os.cpu_count()} CPUs, {cpu_isa()}"


def _stamp(row: dict) -> str:
    """A row's own measurement (date, commit, command line), where it was merged from another invocation."""
    if "measured" not in row:
        return ""
    cpu = f" on {row['cpu']}" if row.get("cpu") else ""
    return f"; measured {row['measured']}{cpu} at `{row['commit']}` by `{row['argv']}`"


def report(res: dict) -> str:
    m = res["machine"]
    rows = []
    rows34 = []
    for name, row in res["runs"].items():
        what, target, op = TARGETS[name]
        if name == "floor":
            met = row["ratio"] <= target
            rows34.append(
                f"| floor | `{row['command']}`, {row['trials']} trials run again in one process | "
                f"floor {row['floor_per_trial']:.2f} CPU s | {row['cpu_per_trial']:.2f} CPU s | {row['ratio']:.2f} | "
                f"{op} {target} | {'yes' if met else 'NO'} | {row['load']} | x floor: CPU s of a trial over its "
                f"own steps rolled out in C (`benchmarks/bench_floor.py`){_stamp(row)} |"
            )
            continue
        old, new = row["old"], row["new"]
        if name in ISSUE_34:
            if name == "clutter_oracle":
                ratio = new["cpu_per_attempt"] / max(old["cpu_per_attempt"], 1e-9)
                cells = f"{old['cpu_per_attempt']:.2f} CPU s/attempt | {new['cpu_per_attempt']:.2f} CPU s/attempt"
                detail = (
                    f"{old['attempts']} vs {new['attempts']} attempts; CPU {old['cpu_s']:.0f} s vs {new['cpu_s']:.0f} s;"
                    f" wall {old['wall_s']:.0f} s vs {new['wall_s']:.0f} s"
                )
            else:
                ratio = new["wall_s"] / old["wall_s"]
                cells = f"{old['wall_s']:.0f} s | {new['wall_s']:.0f} s"
                detail = (
                    f"`{old['headline'][:50]}` vs `{new['headline'][:50]}`; CPU {old['cpu_s']:.0f} s vs "
                    f"{new['cpu_s']:.0f} s"
                )
            met = ratio <= target
            rows34.append(
                f"| {name} | `{new['command']}` | {cells} | {ratio:.2f} | {op} {target} | {'yes' if met else 'NO'} | "
                f"{old['load_before']} / {new['load_before']} | {detail}{_stamp(row)} |"
            )
            continue
        if name == "dataset":
            ratio = new["scenes_per_min"] / old["scenes_per_min"]
            detail = (
                f"{old['scenes_per_min']} vs {new['scenes_per_min']} scenes/min; "
                f"{old['bytes_per_scene'] / 1e6:.2f} vs {new['bytes_per_scene'] / 1e6:.2f} MB/scene "
                f"(target <= 1 MB: {'met' if new['bytes_per_scene'] <= 1e6 else 'NOT met'})"
            )
            if "candidates_per_min" in old and "candidates_per_min" in new:
                detail += (
                    f"; physics-tried candidates {old['candidates_verified']} vs {new['candidates_verified']}"
                    f" ({old['candidates_per_min']} vs {new['candidates_per_min']} per min, ratio "
                    f"{new['candidates_per_min'] / max(old['candidates_per_min'], 1e-9):.2f})"
                )
        else:
            ratio = new["wall_s"] / old["wall_s"]
            detail = f"`{old['headline'][:60]}` vs `{new['headline'][:60]}`"
            if "cpu_s" in old:
                detail += (
                    f"; CPU time {old['cpu_s']:.0f} s vs {new['cpu_s']:.0f} s "
                    f"(ratio {new['cpu_s'] / max(old['cpu_s'], 1e-9):.2f})"
                )
            if "new_with_films" in row:
                detail += f"; new with its default report films: {row['new_with_films']['wall_s']:.0f} s"
        detail += _stamp(row)
        met = ratio <= target if op == "<=" else ratio >= target
        rows.append(
            f"| {name} | `{new['command']}` | {old['wall_s']:.0f} s | {new['wall_s']:.0f} s | "
            f"{ratio:.2f} | {op} {target} | {'yes' if met else 'NO'} | {old['load_before']} / "
            f"{new['load_before']} | {detail} |"
        )
    issue34 = (
        [
            "",
            f"## Against commit `{res.get('baseline_34', BASELINE_34)}` (issue 34)",
            "",
            f"Old: commit `{res.get('baseline_34', BASELINE_34)}` (a git worktree, PYTHONPATH pointing at it), run "
            "alternately with this tree, each side as a user runs it (report films included: both commits make "
            "them by default). The physics of the commits since then may differ too (besides the speed-ups "
            "validated in benchmarks/speedups/), so outcomes may differ: this compares the cost of each "
            "commit's default job. On a loaded machine compare CPU seconds, not wall time. Sizes: "
            + (
                ", ".join(f"{k} {v}" for k, v in (res.get("sizes") or {}).items() if v is not None)
                + " (unset: the protocol's default)."
                if res.get("sizes")
                else "each row's command line (none given: the protocol's default)."
            ),
            "",
            "| job | command (new) | old | new | ratio | target | met | load old / new | notes |",
            "|---|---|---|---|---|---|---|---|---|",
            *rows34,
        ]
        if rows34
        else []
    )
    return "\n".join(
        [
            "# Speed: this tree against the code of commit "
            + res["old"]
            + (f" and of commit {res['baseline_34']}" if rows34 else ""),
            "",
            f"Generated by `{res['argv']}` on {res['date']}, machine `{m['host']}` ({m['cpus']} CPUs, "
            f"{m['processor'] or 'x86_64'}, {m['platform']}), no GPU; `python benchmarks/bench_speed.py --report` "
            "regenerates this file from its .json (with the same `--tag`). Do not edit by hand.",
            "",
            *(
                [
                    f"Old: commit `{res['old']}` (run from a git worktree with PYTHONPATH pointing at it); new: "
                    + (
                        "the commit each row's notes name"
                        if any("measured" in r for r in res["runs"].values())
                        else f"`{res['new']}`"
                    )
                    + ". Runs alternate old, new, protocol after protocol. The machine is shared with "
                    "other jobs: the load average (1 min) before each run is in the table; CPU time = user + system "
                    "seconds of the command and its worker processes. "
                    + res.get("physics_note", PHYSICS_NOTE)
                    + " The new runs are timed without report films (`--report-videos 0`"
                    + (", the old ones too" if res.get("baseline_films") else ": the old code had none")
                    + "); the default with films, where measured, is given beside.",
                    "",
                    "| protocol | command (new) | old | new | ratio | target | met | load old / new | notes |",
                    "|---|---|---|---|---|---|---|---|---|",
                    *rows,
                ]
                if rows
                else [f"New: `{res['new']}`."]
            ),
            *issue34,
            "",
        ]
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE)
    ap.add_argument("--baseline-34", default=BASELINE_34, help="issue 34's baseline (default %(default)s)")
    ap.add_argument("--floor-trials", type=int, default=10, help="floor: single trials (default %(default)s)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--only", nargs="*", choices=tuple(TARGETS))
    ap.add_argument("--trials", type=int, default=None, help="single: trials (default: the protocol's 500)")
    ap.add_argument("--episodes", type=int, default=None, help="clutter: episodes (default 20)")
    ap.add_argument("--n-objects", type=int, default=None, help="clutter: objects per pile (default 15)")
    ap.add_argument("--scenes", type=int, default=40, help="dataset: scenes (default 40)")
    ap.add_argument(
        "--baseline-films",
        action="store_true",
        help="the baseline has report films too (a commit after 326e083): run it with --report-videos 0",
    )
    ap.add_argument("--no-films", action="store_true", help="skip the extra new run with default report films")
    ap.add_argument("--no-write", action="store_true", help="print only, do not write bench_speed.{json,md}")
    ap.add_argument("--report", action="store_true", help="only regenerate bench_speed.md from bench_speed.json")
    ap.add_argument("--tag", default="", help="write bench_speed-TAG.{json,md} instead (a smaller extra measurement)")
    ap.add_argument(
        "--merge",
        action="store_true",
        help="put the --only jobs' rows into the existing .json (the others kept, each row with its own date)",
    )
    a = ap.parse_args()
    stem = "bench_speed" + (f"-{a.tag}" if a.tag else "")
    JSON, MD = BENCH / f"{stem}.json", BENCH / f"{stem}.md"
    if a.report:
        res = json.loads(JSON.read_text())
    else:
        res = measure(a)
        if a.merge and JSON.is_file():
            res = merge(json.loads(JSON.read_text()), res)
        if not a.no_write:
            JSON.write_text(json.dumps(res, indent=1) + "\n")
    md = report(res)
    if not a.no_write:
        MD.write_text(md)
    print(md)


if __name__ == "__main__":
    main()
