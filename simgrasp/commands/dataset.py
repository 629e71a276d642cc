"""``simgrasp dataset generate``: a simulated grasp dataset in the Jacquard format.

    simgrasp dataset generate --out data/sim_v1 --scenes 3000 --seed 0 --workers 2
    simgrasp dataset generate --out data/tiny --scenes 3 --no-noise     # quick look

Scenes of training objects (procedural and/or pybullet's random_urdfs; never
household50, ycb50 or YCB-derived objects) alone or in small piles, rendered
by the benchmark camera; antipodal and random candidate grasps, each tried in
the physics; the successful ones written as rectangles (with the object's
width at the contact), the failed ones beside them.
Resumable: run the same command again after an interruption.  The same seed
gives the same dataset whatever the number of workers.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from simgrasp.commands.backendargs import add_backend_arguments, backend_of
from simgrasp.commands.bench import GRASP_FORCE_HELP, grasp_force_arg
from simgrasp.commands.closeargs import add_close_arguments, close_arg
from simgrasp.embodiments import default_hand
from simgrasp.errors import SimgraspError
from simgrasp.limits import MAX_WORKERS, check_count, check_seed

# Imports inside the functions below are deliberate: `simgrasp --help` imports every command module,
# so the simulator, torch and the protocols load only when the command runs.


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "dataset",
        help="generate simulated grasp datasets",
        description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("\n", 1)[1],
    )
    sub = p.add_subparsers(dest="dataset_command", metavar="ACTION")
    g = sub.add_parser(
        "generate",
        help="generate (or resume) a dataset",
        description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("\n", 1)[1],
    )
    g.add_argument("--out", required=True, help="output folder (created; an existing one is resumed)")
    g.add_argument("--scenes", type=int, required=True, help="number of scenes")
    g.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    g.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    add_backend_arguments(g)
    g.add_argument(
        "--noise", dest="noise", action="store_true", default=True, help="also write noisy stereo depth (default)"
    )
    g.add_argument("--no-noise", dest="noise", action="store_false", help="perfect depth only (= --depth-noise none)")
    g.add_argument(
        "--depth-noise",
        default=None,
        metavar="none|stereo|d435",
        help="the sensor model of the noisy depth, the benchmark's presets (default stereo, what the "
        "shipped models were trained on; recorded in manifest.json)",
    )
    g.add_argument(
        "--candidates",
        type=int,
        default=None,
        help="candidate grasps per scene (default: GenerateConfig.candidates_per_scene, recorded in manifest.json)",
    )
    g.add_argument(
        "--objects",
        default="procedural",
        help="object source: 'procedural' (the seed's stream, version 1, default), 'procedural2' (version 2: "
        "with tools, blades, ring handles and mugs), 'random_urdfs' (pybullet's "
        "meshes, rescaled; needs simgrasp[train-objects]), 'both' / 'both2' (procedural version 1 / 2 and "
        "random_urdfs in alternating object groups) "
        "or a trainable set / folder (never household50, ycb50 or YCB-derived objects)",
    )
    g.add_argument(
        "--sleep",
        dest="sleep",
        action="store_true",
        default=True,
        help="let resting objects sleep in the verification rig (default): 2-2.5x faster in piles, "
        "outcomes checked to agree with every object simulated",
    )
    g.add_argument(
        "--no-sleep", dest="sleep", action="store_false", help="simulate every resting object at every step (slower)"
    )
    g.add_argument(
        "--grasp-force",
        type=float,
        default=None,
        help=f"gripper grasp force F_max in N for the verification trials, {GRASP_FORCE_HELP} "
        f"(default {default_hand().default_force:g})",
    )
    add_close_arguments(g)
    g.add_argument(
        "--drop-stop",
        type=float,
        default=None,
        metavar="SECONDS",
        help="end a verification trial's lift or hold once the hand has not touched the target for this "
        "long (off by default; about 1.1x faster, the same labels, but a dropped trial records an earlier "
        "final state; recorded in manifest.json)",
    )
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    g.set_defaults(func=run)
    pk = sub.add_parser(
        "pack",
        help="pack a dataset into its exact training-only form (resumable shards; docs/training.md)",
        description="Shards of scenes with the RGB as lossless WebP and the noisy depth left out (unpack "
        "remakes it from the perfect depth and the scene's seed), each written atomically with its SHA-256 "
        "in PACK/pack.json. Run again to continue; a dataset still being generated packs its finished shards.",
    )
    pk.add_argument("data", help="dataset folder (simgrasp dataset generate's --out)")
    pk.add_argument("out", metavar="PACK", help="pack folder to write (an existing one is continued)")
    pk.add_argument(
        "--shard-scenes", type=int, default=None, help="scenes per shard (default: simgrasp.datagen.pack's)"
    )
    pk.set_defaults(func=run_pack)
    up = sub.add_parser(
        "unpack",
        help="unpack a dataset pack into a dataset folder, byte for byte (resumable)",
        description="Checks every shard's SHA-256, writes the scenes (PNG from the WebP, the noisy depth "
        "from its seed) and the manifest last. Run again to continue an interrupted unpack.",
    )
    up.add_argument("pack", metavar="PACK", help="pack folder (with pack.json)")
    up.add_argument("out", help="dataset folder to write (new, or one this pack was being unpacked into)")
    up.add_argument(
        "--accept-remade",
        action="store_true",
        help="write scenes that this machine's OpenCV/numpy remake other than they were packed (listed); "
        "without it such a scene is an error and nothing of its shard is written",
    )
    up.set_defaults(func=run_unpack)
    p.set_defaults(func=lambda args: p.print_help() or 2)


def run(args: argparse.Namespace) -> int:
    from simgrasp.datagen.generate import GenerateConfig, generate, group_objects

    check_seed(args.seed)  # before generate() writes its manifest
    check_count(args.scenes, "--scenes")
    check_count(args.workers, "--workers", MAX_WORKERS)
    backend, address = backend_of(args)
    cfg = GenerateConfig(seed=args.seed, noise=args.noise, objects=args.objects, sleep=args.sleep)
    if args.depth_noise is not None:
        from simgrasp.sensors.model import check_noise
        from simgrasp.sensors.presets import NOISE_PRESETS

        noise = NOISE_PRESETS[check_noise(args.depth_noise)]
        if noise is None:
            cfg = replace(cfg, noise=False)
        elif not args.noise:
            raise SimgraspError(f"--no-noise contradicts --depth-noise {args.depth_noise}")
        else:
            cfg = replace(cfg, depth_noise=noise)
    if args.candidates is not None:
        if args.candidates < 1:
            raise SimgraspError(f"--candidates must be at least 1, got {args.candidates}")
        cfg = replace(cfg, candidates_per_scene=args.candidates)
    if args.grasp_force is not None:
        cfg = replace(cfg, verify=replace(cfg.verify, grasp_force=grasp_force_arg(args.grasp_force)))
    if args.drop_stop is not None:
        if not args.drop_stop > 0:  # (NaN too)
            raise SimgraspError(f"--drop-stop must be a positive number of seconds, got {args.drop_stop}")
        cfg = replace(cfg, verify=replace(cfg.verify, drop_stop_time=float(args.drop_stop)))
    close = close_arg(args)
    if close is not None:
        cfg = replace(cfg, verify=replace(cfg.verify, close=close["mode"], epsilon=tuple(close["epsilon"])))
    if cfg.objects != "procedural":
        for group in (0, 1) if cfg.objects in ("both", "both2") else (0,):
            group_objects(cfg, group)  # refuse household50 / a bad set / a missing pybullet before any work
    man = generate(
        args.out,
        args.scenes,
        cfg,
        workers=args.workers,
        progress=not args.no_progress,
        backend=backend,
        ray_address=address,
    )
    t = man["totals"]
    print(
        f"{t['scenes_done']} scenes ({t['scenes_failed']} failed), {t['grasps']} grasps, "
        f"candidate success {t['candidate_success_rate']}, {t['scenes_without_grasp']} scenes without a grasp "
        f"-> {args.out}"
    )
    return 0 if t["scenes_failed"] == 0 else 1


def run_pack(args: argparse.Namespace) -> int:
    from simgrasp.datagen.pack import DEFAULT_SHARD_SCENES, pack

    res = pack(
        args.data,
        args.out,
        args.shard_scenes if args.shard_scenes is not None else DEFAULT_SHARD_SCENES,
        progress=print,
    )
    state = "complete" if res.complete else "partial: run again once the dataset is finished"
    print(
        f"{res.out}: {res.scenes} scenes in {res.shards_total} shards ({res.shards_written} written now), "
        f"{res.bytes_total / 2**20:.2f} MiB, {res.stored_raw} files stored raw; {state}"
    )
    return 0


def run_unpack(args: argparse.Namespace) -> int:
    from simgrasp.datagen.pack import unpack

    res = unpack(args.pack, args.out, progress=print, accept_remade=args.accept_remade)
    print(
        f"{res.out}: {res.scenes} scenes ({res.shards_unpacked} of {res.shards_total} shards unpacked now, "
        f"{res.checked} scenes checked byte for byte against the pack)"
    )
    if res.remade:
        shown = ", ".join(f"{i:06d}" for i in res.remade[:10]) + (" ..." if len(res.remade) > 10 else "")
        print(f"warning: {len(res.remade)} scenes written other than packed (--accept-remade): {shown}")
    return 0
