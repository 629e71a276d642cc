"""``simgrasp bench single|clutter|mu-sweep|report``: the paper's experiments in simulation.

Every protocol writes a run folder (``--out``, default ``runs/<protocol>-<policy>-...``)
with config.json, trials.jsonl, summary.json, timing.json, report.md, plots/ and
pictures/.  Running the same command again resumes an interrupted run; the
results do not depend on ``--workers``.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, cast

from simgrasp import embodiments
from simgrasp.bench import protocols, runfolder
from simgrasp.bench.common import load_objects, safe_name
from simgrasp.bench.config import RunConfig, TrialContext
from simgrasp.bench.identity import folder_digest, run_identity
from simgrasp.bench.runfolder import FILM_STATES, TRIALS
from simgrasp.bench.summary import by_status, n_trials, trial_error
from simgrasp.commands.backendargs import add_backend_arguments, backend_of
from simgrasp.commands.closeargs import add_close_arguments, close_arg, close_command
from simgrasp.commands.sensorargs import add_sensor_arguments, sensor_command, sensor_from_args
from simgrasp.errors import SimgraspError
from simgrasp.grasp.clearance import ClearanceConfig
from simgrasp.grasp.world import GRASP_DEPTH
from simgrasp.limits import DEFAULT_EPISODE_TIMEOUT_S, DEFAULT_TRIAL_TIMEOUT_S, check_seed, check_timeout, check_workers
from simgrasp.policies import registry
from simgrasp.policies.base import check_width_mode
from simgrasp.policies.wrappers import FingerCheck
from simgrasp.runner import read_results
from simgrasp.selection import DEFAULT_MAX_CANDIDATES, check_max_candidates

# Imports inside the functions below are deliberate: `simgrasp --help` imports every command module,
# so the simulator, torch and the protocols load only when the command runs.

DEFAULT_SET = "ycb50"  # real YCB scans; household50 stays available with --set household50
_HAND = embodiments.default_hand()
#: The grasp force range in --help (the default embodiment's hand's numbers).
GRASP_FORCE_HELP = "{:g}-{:g}".format(*_HAND.force_range)


@dataclass(frozen=True)
class BenchRun:
    """A validated ``bench`` command: what to run (``config``, written once to config.json ``run``), the
    workers' ``context``, where (``out``), the canonical ``command`` that reruns it, and its ``identity``."""

    config: RunConfig
    context: TrialContext
    out: Path
    command: list[str]
    identity: dict[str, Any]


def _common(p: argparse.ArgumentParser, trials_help: str | None) -> None:
    p.add_argument(
        "--policy",
        default="edinet",
        help="edinet (default; needs models/edinet_rgbd.pt), edinet-rgb, edinet-d, ggcnn, grconvnet, "
        "oracle, or file.py:NAME / module:NAME for your own detector: a function "
        "detect(rgb, depth, camera) -> list[Grasp] or a class built from --policy-arg settings "
        "(see examples/my_policy.py, examples/my_detector.py)",
    )
    add_plugin_arguments(p)
    p.add_argument(
        "--checkpoint",
        default=None,
        help="checkpoint for a network policy (default models/edinet_rgbd.pt, edinet_rgb.pt, edinet_d.pt, "
        "ggcnn.pt or grconvnet.pt)",
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--set",
        dest="object_set",
        default=None,
        help="named object set: ycb50 (default: 50 YCB scans), household50, primitives, procedural:SEED[:N], "
        "procedural2:SEED[:N]",
    )
    g.add_argument(
        "--objects",
        dest="objects_dir",
        default=None,
        help="folder of imported objects (simgrasp objects import ... --out DIR)",
    )
    p.add_argument(
        "--width",
        default="adaptive",
        help="adaptive (default: w_o from the policy, w_c = mu * w_o) "
        f"or fixed (open fully: {_HAND.max_width:g} m for "
        f"{embodiments.DEFAULT}, the hand's stroke; close fully)",
    )
    p.add_argument("--seed", type=int, default=0, help="run seed, 0 to 2^32-1 (default 0)")
    p.add_argument(
        "--grasp-force",
        type=float,
        default=None,
        help=f"gripper grasp force F_max in N, within the hand's force range ({GRASP_FORCE_HELP} for "
        f"{embodiments.DEFAULT}; default: the hand's, {_HAND.default_force:g} N for {embodiments.DEFAULT})",
    )
    p.add_argument(
        "--embodiment",
        default=embodiments.DEFAULT,
        help=f"the robot, an arm carrying a hand: {', '.join(embodiments.names())} (default "
        f"{embodiments.DEFAULT}; simgrasp/embodiments/, docs/embodiments.md)",
    )
    add_close_arguments(p)
    p.add_argument(
        "--check-fingers",
        action="store_true",
        help="image policies try last the grasps whose open fingers or hand housing would land on the "
        "surface the depth image shows (the object itself or a neighbour), as a cell's pre-grasp "
        "collision check would (simgrasp.grasp.clearance; recorded in config.json; off by default)",
    )
    p.add_argument(
        "--contact-exclusions",
        action=argparse.BooleanOptionalAction,
        default=False,
        help="leave out of collision checking the robot's body pairs that can never touch at any joint "
        "configuration (simgrasp/reach.py): the same results bit for bit, and no measurable CPU saved, since "
        "MuJoCo's broad phase already drops those pairs (benchmarks/speedups/step_profile_exclusions.md; "
        "recorded in config.json when on; off by default)",
    )
    add_sensor_arguments(p)
    if trials_help:
        p.add_argument("--trials", type=int, default=None, help=trials_help)
    p.add_argument("--workers", type=int, default=1, help="worker processes (results are the same for any number)")
    add_backend_arguments(p)
    p.add_argument(
        "--out",
        default=None,
        help="run folder (default runs/<protocol>-<policy>-... under the current "
        "directory); rerun the command to resume it, with a larger --trials "
        "or --episodes to extend it",
    )
    p.add_argument(
        "--trial-timeout",
        type=float,
        default=None,
        metavar="S",
        help=f"seconds one trial (a clutter episode) may run before it is recorded as a timeout and its "
        f"worker replaced (default {DEFAULT_TRIAL_TIMEOUT_S:g} a trial, {DEFAULT_EPISODE_TIMEOUT_S:g} a "
        f"clutter episode; 0: no limit)",
    )
    p.add_argument(
        "--restart",
        action="store_true",
        help="discard the results in --out and start again (needed when the settings, the detector's "
        "code, the checkpoint, the objects or the versions changed)",
    )
    p.add_argument("--no-pictures", action="store_true", help="keep no observations for grasp pictures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--report-videos",
        type=int,
        default=None,
        help="films of replayed example trials in the report (default: a few per outcome, at most 12; "
        "0 for none). Not a run setting: it does not affect the results",
    )


def add_plugin_arguments(p: argparse.ArgumentParser) -> None:
    """``--policy-arg`` and ``--max-candidates`` (bench protocols and ``simgrasp trial``)."""
    p.add_argument(
        "--policy-arg",
        action="append",
        default=None,
        metavar="KEY=VALUE",
        help="a setting for a plug-in class's constructor, repeatable (e.g. model=net.pt); values "
        "that look like numbers are passed as numbers; recorded in config.json",
    )
    p.add_argument(
        "--max-candidates",
        type=int,
        default=DEFAULT_MAX_CANDIDATES,
        help=f"execute the first of the policy's best N grasps the robot can reach inside the "
        f"workspace (default {DEFAULT_MAX_CANDIDATES}; 1: always the top grasp)",
    )


def register(subparsers) -> None:
    bench = subparsers.add_parser(
        "bench",
        help="benchmark protocols (single objects, clutter, mu sweep) and reports",
        description=__doc__.splitlines()[0],
    )
    sub = bench.add_subparsers(dest="protocol", metavar="PROTOCOL", required=True)
    for proto in protocols.PROTOCOLS.values():  # the registry's: a new protocol needs no line here
        p = sub.add_parser(proto.name, help=proto.help)
        _common(p, proto.trials_help)
        proto.add_arguments(p)
    p = sub.add_parser("report", help="regenerate report.md, report.html, plots, pictures and videos of a run folder")
    p.add_argument("run_dir", help="a run folder written by simgrasp bench")
    p.add_argument(
        "--videos",
        type=int,
        default=None,
        help="at most this many replayed example videos in the report (default %(default)s: "
        "the report's own bound; 0 for none)",
    )
    p.add_argument(
        "--resummarize",
        action="store_true",
        help="first re-derive summary.json from trials.jsonl with this version's rules (for a run made "
        "before a summary figure existed; the trials are counted again, not re-run)",
    )
    p = sub.add_parser(
        "replay",
        help="re-simulate one recorded trial exactly; film it, view it",
        description="Re-simulate a trial of a run folder from its config and record (the recorded "
        "grasp is executed; the policy is not called) and check that the outcome is the "
        "recorded one; exit status 3 if it is not.",
    )
    p.add_argument("run_dir", help="a run folder written by simgrasp bench")
    p.add_argument(
        "--trial", required=True, help="trial id (the 'id' of a line of trials.jsonl, e.g. apple-p00, ep000)"
    )
    p.add_argument("--json", action="store_true", help="print the replayed record as JSON")
    p.add_argument("--video", default=None, help="write a 30 fps film of the trial (.mp4, .avi or animated .webp)")
    p.add_argument("--gif", default=None, help="write an animated GIF of the trial (15 fps)")
    p.add_argument("--view", action="store_true", help="watch the replay in MuJoCo's viewer (needs a desktop display)")
    bench.set_defaults(func=run)


def grasp_force_arg(value: float | None, embodiment: str | None = None) -> float:
    """The run's grasp force (N): the hand's default, or a value the hand can hold (its force range; one-line
    error otherwise).  ``embodiment``: the --embodiment (None: the default)."""
    hand = embodiments.get(embodiment).hand
    if value is None:
        return hand.default_force
    try:
        return hand.check_force(value)
    except ValueError as exc:
        raise SimgraspError(f"--grasp-force: {exc}") from None


def build(args: argparse.Namespace) -> BenchRun:
    """Validate the arguments; the run config, its worker context, run folder, canonical command and identity.

    Everything here raises a one-line SimgraspError on bad input, before any
    process is started or any file written.
    """
    proto = args.protocol
    protocol = protocols.get(proto)
    # Cheap checks first, in the order of the command line; the checkpoint (seconds to load) last.
    check_seed(args.seed)
    check_workers(args.workers)
    protocol.check_arguments(args)
    if args.trial_timeout is not None:
        check_timeout(args.trial_timeout)
    width = check_width_mode(args.width)
    embodiment = getattr(args, "embodiment", None) or embodiments.DEFAULT
    embodiments.get(embodiment)  # one-line error for an unknown name
    force = grasp_force_arg(args.grasp_force, embodiment)
    close = close_arg(args)
    sensor = sensor_from_args(args)
    if args.objects_dir:
        d = Path(args.objects_dir)
        if not d.is_dir():
            raise SimgraspError(f"--objects: no such folder: {d}")
        objects = str(d.resolve())
        set_slug = safe_name(d.resolve().name)
        digest = folder_digest(d)
    else:
        objects = args.object_set or DEFAULT_SET
        set_slug = safe_name(objects)
        digest = None  # built-in sets are identified by their full specification (run identity)
    objs = load_objects(objects)
    names = sorted(o.name for o in objs)
    params, proto_cmd, tag = protocol.params(args, objects, names)
    max_candidates = check_max_candidates(args.max_candidates)
    settings = registry.parse_policy_args(args.policy_arg)
    policy = registry.resolve_policy(args.policy, args.checkpoint, settings)  # loads and checks a checkpoint's weights
    source = registry.policy_snapshot(policy)  # read once: the identity hashes it, every worker runs it
    identity = run_identity(policy, objs, source, embodiment)
    protocol.check_policy(params, policy)

    run = RunConfig(
        protocol=proto,
        policy=policy,
        objects=objects,
        object_names=tuple(names),
        params=params,
        objects_sha256=digest,
        width=width,
        seed=int(args.seed),
        grasp_force=force,
        sensor=sensor.to_dict(),
        max_candidates=max_candidates,
        grasp_depth=GRASP_DEPTH,
        embodiment=None if embodiment == embodiments.DEFAULT else embodiment,
        close=close,
    )
    cmd = ["simgrasp", "bench", proto, "--policy", policy.name]
    for k, v in (policy.settings or {}).items():
        cmd += ["--policy-arg", f"{k}={v}"]
    cmd += ["--max-candidates", str(max_candidates)]
    if args.checkpoint:
        cmd += ["--checkpoint", str(Path(args.checkpoint).resolve())]
    if args.trial_timeout is not None:
        cmd += ["--trial-timeout", f"{args.trial_timeout:g}"]
    cmd += ["--objects", objects] if args.objects_dir else ["--set", objects]
    cmd += ["--width", width, "--seed", str(args.seed), "--grasp-force", f"{force:g}"] + sensor_command(sensor)
    if run.embodiment is not None:  # only another robot's: the commands of the default's runs stay as they were
        cmd += ["--embodiment", run.embodiment]
    cmd += close_command(close)  # only another close mode's: the commands of position runs stay as they were
    cmd += proto_cmd
    if args.check_fingers:  # only when on: the configs of runs without it stay as they were
        FingerCheck.check(registry.capabilities(policy), policy.name)
        run = replace(run, check_fingers=True, clearance=ClearanceConfig().to_dict())
        cmd += ["--check-fingers"]
        tag += "-fingers"
    if args.contact_exclusions:  # only when on: the configs of runs without it stay as they were
        run = replace(run, contact_exclusions=True)
        cmd += ["--contact-exclusions"]
    if sensor.slug:
        tag += f"-{sensor.slug}"
    if run.embodiment is not None:
        tag += f"-{run.embodiment}"
    if close is not None:
        tag += f"-{close['mode']}"
    # Under the current directory, as any command's output: not inside the installed package's checkout.
    out = Path(args.out) if args.out else Path.cwd() / "runs" / f"{proto}-{policy.slug}-{set_slug}-{width}-{tag}"
    out = out.resolve()
    cmd += ["--workers", str(args.workers), "--out", str(out)]
    ctx = run.context(pictures_dir=None if args.no_pictures else str(out / "pictures"), policy_source=source)
    return BenchRun(run, ctx, out, cmd, identity)


def replay(args: argparse.Namespace) -> int:
    """``bench replay``: re-simulate, compare, optionally film / view; 3 when the outcome differs."""
    run_dir = Path(args.run_dir)
    outputs = [Path(p) for p in (args.video, args.gif) if p]
    if args.gif and Path(args.gif).suffix.lower() != ".gif":
        raise SimgraspError(f"--gif {args.gif}: the file name must end in .gif")
    if args.video and Path(args.video).suffix.lower() == ".gif":
        raise SimgraspError("--video makes .mp4, .avi or .webp; use --gif for a GIF")
    if args.view:
        from simgrasp.bench.viewer import check_display

        check_display()
    if outputs and args.view:
        raise SimgraspError("--view cannot be combined with --video / --gif (film first, then view)")
    if args.view:
        from simgrasp.bench.viewer import view

        r = view(run_dir, args.trial)
    elif outputs:
        from simgrasp.bench.video import film, frame_count

        r, paths, _ = film(run_dir, args.trial, outputs, sink_stride={".gif": 2})
        for p in paths:
            print(f"video: {p} ({frame_count(p)} frames)", file=sys.stderr)
    else:
        from simgrasp.bench.replay import replay as do_replay

        r = do_replay(run_dir, args.trial)
    if args.json:
        print(json.dumps(r.record, sort_keys=True))
    print(r.message(), file=sys.stderr if args.json else sys.stdout)
    if not r.matches:
        print("*" * 78 + "\n" + r.message() + "\n" + "*" * 78, file=sys.stderr)
        return 3
    return 0


def run(args: argparse.Namespace) -> int:
    if args.protocol == "report":
        from simgrasp.bench.report import resummarize, write_report

        run_dir = Path(args.run_dir)
        if not run_dir.is_dir():  # before the lock, which would create it
            raise SimgraspError(f"{run_dir} is not a simgrasp run folder (no such folder)")
        with runfolder.locked(run_dir):  # it rewrites the report files, as a run's last step does
            if args.resummarize:
                print(resummarize(run_dir))
            print(write_report(run_dir, videos=args.videos, progress=True))
        return 0
    if args.protocol == "replay":
        return replay(args)
    from simgrasp.bench.protocol import RunOptions, execute
    from simgrasp.bench.report import headline, headline_tables, write_report

    if args.report_videos is not None and args.report_videos < 0:
        raise SimgraspError(f"--report-videos must be 0 or more, got {args.report_videos}")
    backend, address = backend_of(args)
    b = build(args)
    if backend == "local":  # a Ray cluster's nodes render with their own MUJOCO_GL
        from simgrasp.bench.render_check import check_rendering

        check_rendering()
    out = b.out
    if args.report_videos != 0:  # each trial keeps what its film needs: the report films without re-simulating
        b = replace(b, context=replace(b.context, film_states_dir=str(out / FILM_STATES)))
    protocol = protocols.get(args.protocol)
    timeout = protocol.timeout_s if args.trial_timeout is None else args.trial_timeout
    opts = RunOptions(
        workers=args.workers,
        command=b.command,
        progress=not args.no_progress,
        trial_timeout=timeout or None,
        restart=args.restart,
        identity=b.identity,
        backend=backend,
        ray_address=address,
    )
    opts.videos = args.report_videos
    with runfolder.locked(out):  # from the config to the report: a second command on --out stops here
        summary = execute(
            b.config, protocol.specs(b.config, b.context), protocol.trial, out, opts, score=protocol.score
        )
        write_report(out, videos=opts.videos, progress=opts.progress)
    print(headline(summary))
    report = out / "report.md"
    if report.is_file():
        print(headline_tables(report.read_text()))
    print(f"report: {report}")
    return report_errors(summary, out)


def report_errors(summary: dict, out: Path) -> int:
    """Print the failed trials' counts and the first error with its traceback; the exit code.

    1 when every trial failed with an error (nothing was measured), else 0.
    """
    e = summary.get("errors") or {}
    if not e.get("trials"):
        return 0
    total = n_trials(summary)
    print(
        f"errors: {e['trials']} of {total} trials failed ({by_status(e)}); by message in {out / 'report.md'}",
        file=sys.stderr,
    )
    first = next((r for r in read_results(out / TRIALS).values() if trial_error(r)), None)
    if first is not None:
        status, msg = cast("tuple[str, str]", trial_error(first))  # first was picked for having one
        print(f"first error ({first['id']}, {status}): {msg}", file=sys.stderr)
        tb = first.get("traceback")
        if tb:
            print(tb.rstrip(), file=sys.stderr)
    return 1 if e["trials"] == total else 0
