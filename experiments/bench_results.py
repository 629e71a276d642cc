"""Run benchmark experiments and export their results to experiments/results/NAME.

    python experiments/bench_results.py single-oracle clutter-oracle --workers 2
    python experiments/bench_results.py --list
    python experiments/bench_results.py --stale          # which committed runs today's code would not reproduce
    python experiments/bench_results.py --rerun-stale --workers 2   # re-run those whose models are current
    python experiments/bench_results.py --report-only NAME ...      # today's report of a run made here, exported

Each experiment (experiments/configs/bench.json) runs into runs/experiments/NAME
(resumable: start the same command again after an interruption), then the
small files are copied to experiments/results/NAME: report.md, summary.json,
config.json, timing.json, plots/, the pictures report.md shows, and
trials.jsonl when it is under 1 MB.  The trial-by-trial analyses made from the
committed runs (:data:`ANALYSES`) are regenerated after each export, so none
goes stale behind a re-made run.

``--stale`` compares each committed run with what its command would run today (:func:`staleness`): its
settings and identity (checkpoint, policy code, objects, grasp physics version, engine versions; not the
commit), and, for a network, whether the shipped checkpoint was trained on today's data generator.
``--rerun-stale`` re-runs the stale and the missing runs whose checkpoints are current, in the order of
experiments/configs/bench.json (a run folder of other conditions is started again; one this command left
unfinished, with the same code and commit, is resumed), and leaves those that wait for a retrained model.
``--report-only NAME ...`` runs nothing: it counts each run's trials again and writes its report with
today's summary and report code (``simgrasp bench report --resummarize``) from its folder in
runs/experiments/ on this machine, where the film states are (so no trial is re-simulated), and exports
it again: for a summary or report defect fixed after the run.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
CONFIGS = ROOT / "experiments" / "configs" / "bench.json"
RUNS = ROOT / "runs" / "experiments"
MAX_TRIALS_BYTES = 1 << 20
#: Runs whose self-contained report.html (tables, plots, pictures, example films) is committed: the
#: default run only, so that the results stay a few MB in git.
HTML_RUNS = {"single-edinet", "single-edinet-ycb50"}


#: Reports computed from the committed trials.jsonl files (each script's ``main(argv)``, default arguments).
ANALYSES = ("width_anatomy", "width_vs_fixed", "ceiling_gap", "hand_contacts", "deformable_cost")


def write_analyses() -> list[str]:
    """Regenerate :data:`ANALYSES`; one that lacks its runs is left as it is and named in the result."""
    import contextlib
    import importlib
    import io

    if str(ROOT / "experiments") not in sys.path:
        sys.path.insert(0, str(ROOT / "experiments"))
    skipped = []
    for name in ANALYSES:
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # they print what they wrote; the export says enough
                rc = importlib.import_module(name).main([])
        except SystemExit as exc:  # a run it reads is not committed yet
            rc = exc.code
        if rc:
            skipped.append(name)
    return skipped


def export(run: Path, dest: Path) -> None:
    if str(ROOT / "experiments") not in sys.path:
        sys.path.insert(0, str(ROOT / "experiments"))
    if dest.exists():
        shutil.rmtree(dest)
    (dest / "plots").mkdir(parents=True)
    for f in ("report.md", "summary.json", "config.json", "timing.json"):
        shutil.copy2(run / f, dest / f)
    for p in (run / "plots").glob("*.png"):
        shutil.copy2(p, dest / "plots" / p.name)
    report = (run / "report.md").read_text()
    for rel in sorted(set(re.findall(r"(pictures/[^)\"]+\.png)", report))):
        (dest / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(run / rel, dest / rel)
    trials = run / "trials.jsonl"
    if trials.stat().st_size <= MAX_TRIALS_BYTES:
        shutil.copy2(trials, dest / "trials.jsonl")
    if dest.name in HTML_RUNS and (run / "report.html").is_file():
        shutil.copy2(run / "report.html", dest / "report.html")
        if (run / "videos").is_dir():
            shutil.copytree(run / "videos", dest / "videos")
    # the committed copy names paths relative to the checkout it ran in, not this machine's (portable_paths.py)
    from portable_paths import portable_run_folder

    portable_run_folder(dest)


def write_index(results: Path) -> Path:
    """experiments/results/bench.md: one line per exported benchmark run, from its own files."""
    out = results / "bench.md"
    out.write_text(index_text(results))
    return out


def index_text(results: Path) -> str:
    """The text of :func:`write_index`'s bench.md for the runs exported under ``results``."""
    from simgrasp.bench.report import headline

    lines = [
        "# Benchmark results (simulation)",
        "",
        "Regenerate with `python experiments/bench_results.py NAME ...` (names: experiments/configs/bench.json). "
        "Each folder holds report.md (tables shaped like the paper's, with its real-robot figures beside ours), "
        "summary.json, config.json (the command and commit that made it), plots and sample grasp pictures. "
        "The network policies need the trained checkpoints of issue 6 in models/.",
        "",
        "| experiment | result | commit | command |",
        "|---|---|---|---|",
    ]
    exps = json.loads(CONFIGS.read_text())["experiments"]
    for name in exps:
        d = results / name
        cmd = f"`simgrasp bench {' '.join(exps[name])}`"
        if not (d / "summary.json").exists():
            lines.append(f"| {name} | not run yet | | {cmd} |")
            continue
        s = json.loads((d / "summary.json").read_text())
        commit = json.loads((d / "config.json").read_text())["provenance"].get("git_commit") or "?"
        commit = commit[:12] + ("-dirty" if commit.endswith("-dirty") else "")
        lines.append(f"| [{name}]({name}/report.md) | {headline(s)} | `{commit}` | {cmd} |")
    return "\n".join(lines) + "\n"


#: :func:`staleness`'s states: the committed run is today's; it is stale or missing and can be re-run
#: now; or it waits for its network to be retrained on today's data (re-running it now would be wasted).
CURRENT, RERUN, WAITS = "current", "re-run", "waits for its model"
#: :func:`stale_table`'s state of an experiment whose command ``bench`` refuses today (with its message).
CANNOT = "cannot be built"


def _build(name: str, args: list[str]):
    """The experiment's command built as ``bench`` builds it, into its run folder runs/experiments/NAME."""
    from simgrasp.cli import build_parser
    from simgrasp.commands.bench import build

    return build(build_parser().parse_args(["bench", *args, "--workers", "1", "--out", str(RUNS / name)]))


def resumable(name: str, args: list[str]) -> bool:
    """Whether runs/experiments/NAME holds an unfinished or finished run of this very command, code and commit
    (``bench`` would resume it, not refuse it): a re-run of a stale result continues an interrupted re-run
    instead of starting it again."""
    from simgrasp.bench.runfolder import stale_reasons

    local = RUNS / name / "config.json"
    if not local.is_file():
        return False
    b = _build(name, args)
    return not stale_reasons(json.loads(local.read_text()), b.config.to_dict(), b.identity, ignore=())


def staleness(name: str, args: list[str], results: Path) -> tuple[str, list[str]]:
    """(state, reasons) of experiment ``name`` (``simgrasp bench ARGS``) against its committed run under
    ``results``: one of :data:`CURRENT`, :data:`RERUN`, :data:`WAITS`, and why, in words.

    The command is built as ``bench`` builds it (objects loaded, checkpoint read and checked), nothing run."""
    if str(ROOT / "experiments") not in sys.path:
        sys.path.insert(0, str(ROOT / "experiments"))
    import readme_results
    from portable_paths import portable

    from simgrasp.bench.runfolder import stale_reasons
    from simgrasp.nets.checkpoint import load_checkpoint

    b = _build(name, args)
    ckpt = b.config.policy.checkpoint
    note = readme_results.retrain_note(load_checkpoint(ckpt).provenance or {}) if ckpt else None
    cfg = results / name / "config.json"
    # as the committed copy names them (portable_paths): checkpoint and plug-in paths relative to the checkout
    run, identity = (json.loads(portable(json.dumps(x), (str(ROOT),))) for x in (b.config.to_dict(), b.identity))
    reasons = stale_reasons(json.loads(cfg.read_text()), run, identity) if cfg.is_file() else ["not run yet"]
    if note:
        return WAITS, [f"{b.config.policy.name}: {note}", *reasons]
    return (RERUN if reasons else CURRENT), reasons


def stale_table(exps: dict[str, list[str]], results: Path) -> tuple[str, list[str]]:
    """The ``--stale`` table (markdown) of experiments ``exps``, and the names it says to re-run now."""
    lines = ["| experiment | state | why |", "|---|---|---|"]
    rerun = []
    from simgrasp.errors import SimgraspError

    for name, args in exps.items():
        try:
            state, why = staleness(name, args, results)
        except SimgraspError as exc:  # one experiment that cannot be built (a missing plug-in) hides no other
            state, why = CANNOT, [str(exc)]
        if state == RERUN:
            rerun.append(name)
        shown = "; ".join(why[:3]) + (f"; and {len(why) - 3} more" if len(why) > 3 else "")
        lines.append(f"| {name} | {state} | {shown.replace('|', '/')} |")
    return "\n".join(lines) + "\n", rerun


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--list", action="store_true")
    ap.add_argument(
        "--stale", action="store_true", help="which committed runs today's code would not reproduce, and why"
    )
    ap.add_argument(
        "--rerun-stale",
        action="store_true",
        help="re-run the stale and missing runs whose models are current, resuming one it left unfinished "
        "(with NAMES: only those)",
    )
    ap.add_argument(
        "--videos",
        type=int,
        default=None,
        help="films of replayed example trials in each report (default: the report's own bound; 0: "
        "none, e.g. for clutter runs whose replays take long)",
    )
    ap.add_argument(
        "--report-only",
        action="store_true",
        help="run nothing: write the named runs' reports again from their folders in runs/experiments/ and export them",
    )
    a = ap.parse_args(argv)
    exps = json.loads(CONFIGS.read_text())["experiments"]
    unknown = [n for n in a.names if n not in exps]
    if unknown:
        print(f"unknown experiment {unknown[0]!r} (see --list)", file=sys.stderr)
        return 2
    if a.list or not (a.names or a.stale or a.rerun_stale or a.report_only):
        print("\n".join(f"{k}: simgrasp bench {' '.join(v)}" for k, v in exps.items()))
        return 0
    import os

    from simgrasp.cli import main as cli

    os.chdir(ROOT)  # relative paths in the configs (examples/...) are relative to the checkout
    if a.report_only:
        missing = [n for n in a.names if not (RUNS / n / "config.json").is_file()]
        if missing or not a.names:
            print(
                f"--report-only: no run folder {RUNS / missing[0]} on this machine (the committed copy has no "
                "film states): re-run it instead"
                if missing
                else "--report-only needs the names of the runs",
                file=sys.stderr,
            )
            return 2
        for name in a.names:
            rc = cli(["bench", "report", "--resummarize", str(RUNS / name)])
            if rc:
                return rc
            publish(name)
        return 0
    names = a.names
    if a.stale or a.rerun_stale:
        table, names = stale_table({n: exps[n] for n in (a.names or exps)}, ROOT / "experiments" / "results")
        print(table, end="")
        if a.stale:
            return 0

    for name in names:
        run = RUNS / name
        videos = [] if a.videos is None else ["--report-videos", str(a.videos)]
        # a re-run continues its own interrupted folder; a folder of other conditions is started again
        restart = ["--restart"] if a.rerun_stale and not resumable(name, exps[name]) else []
        rc = cli(["bench", *exps[name], "--workers", str(a.workers), "--out", str(run), *videos, *restart])
        if rc:
            return rc
        publish(name)
    return 0


def publish(name: str) -> None:
    """Export a run made in runs/experiments/NAME, then the index and the analyses that read it."""
    export(RUNS / name, ROOT / "experiments" / "results" / name)
    print(f"exported {name} -> experiments/results/{name}")
    write_index(ROOT / "experiments" / "results")
    for skipped in write_analyses():
        print(f"{skipped}.py: not regenerated (a run it reads is missing)", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
