"""Dataset-generation throughput: scenes and verified grasps per minute (a script, not a timed test).

Goal (issue 6): 3,000 scenes in at most 60 minutes with 2 workers, i.e. about
2.4 s per scene per worker.  Runs ``simgrasp dataset generate`` on a fresh
folder with the real defaults (noise on, procedural objects, piles and single
objects) and reports the rate, the time split per phase and the label
statistics.  ``--check-physics K`` replays K verified candidates with every
object simulated (the generator leaves out-of-reach objects out of a trial,
optionally lets resting ones sleep) and reports how many outcomes agree;
``--check-cell K`` executes labels and rejected candidates with the
benchmark's arm cell and reports the agreement.

    python benchmarks/bench_datagen.py                      # 40 scenes, 2 workers
    python benchmarks/bench_datagen.py --scenes 20 --workers 1 --check-physics 40 --check-cell 40
    python benchmarks/bench_datagen.py --json out.json
    nice python benchmarks/bench_datagen.py --scenes 10 --workers 1 --objects both --project 2000   # issue 14

``--before REF`` (issue 32) measures the trial loop instead: scenes ``--indices`` of the real dataset's
config (``--objects``, seed ``--seed``) are generated one per fresh process, alternately with the code of
git ``REF`` and with this checkout (and with ``--drop-stop S`` on, if given); it reports CPU seconds per
scene and per verified candidate of each, and whether every written byte (timings aside) is the same:

    nice -n 10 python benchmarks/bench_datagen.py --before 404a4ed --objects both2 --seed 0 \
        --indices 0,6,9,12 --drop-stop 0.1 --md benchmarks/bench_datagen.md
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def run_generate(out: Path, scenes: int, workers: int, seed: int, extra: list[str]) -> tuple[float, dict, list[dict]]:
    shutil.rmtree(out, ignore_errors=True)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    argv = [
        sys.executable,
        "-m",
        "simgrasp.cli",
        "dataset",
        "generate",
        "--out",
        str(out),
        "--scenes",
        str(scenes),
        "--seed",
        str(seed),
        "--workers",
        str(workers),
        "--no-progress",
        *extra,
    ]
    t0 = time.perf_counter()
    proc = subprocess.run(argv, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"generate failed:\n{proc.stderr[-3000:]}")
    manifest = json.loads((out / "manifest.json").read_text())
    log = [json.loads(x) for x in (out / "scenes.jsonl").read_text().splitlines() if x.strip()]
    return wall, manifest, log


def _config(out: Path):
    from simgrasp.datagen.generate import GenerateConfig

    return GenerateConfig.from_dict(json.loads((out / "manifest.json").read_text())["config"])


def check_physics(out: Path, k: int) -> dict:
    """Replay up to k verified candidates as the generator ran them (its ``sleep`` and
    ``isolate_margin``) and with every object simulated, awake; count agreeing outcomes."""
    from dataclasses import replace

    import numpy as np

    from simgrasp.datagen.generate import group_objects
    from simgrasp.datagen.rig import PlacedObject, Rig
    from simgrasp.datagen.verify import verify_grasp
    from simgrasp.grasp.grasp import WorldGrasp
    from simgrasp.policies.base import apply_width

    cfg = _config(out)
    modes = {"generator": (cfg.sleep, cfg.verify), "full": (False, replace(cfg.verify, isolate_margin=None))}
    agree = total = 0
    secs = {m: 0.0 for m in modes}
    disagreements = []
    for scene_file in sorted(out.rglob("*_scene.json")):
        if total >= k:
            break
        sc = json.loads(scene_file.read_text())
        rec = sc["record"]
        specs = {o.name: o for o in group_objects(cfg, rec["group"])}
        trials = [t for t in sc["trials"] if "success" in t and "position" in t][: max(0, k - total)]
        if not trials:
            continue
        rigs = {}
        for mode, (sleep, vcfg) in modes.items():
            rig = Rig(
                [PlacedObject(n, specs[n], np.array(p), np.array(q)) for n, (p, q) in sc["poses"].items()], sleep=sleep
            )
            rig.settle(max_time=cfg.rig_settle_time)
            rigs[mode] = (rig, rig.get_state(), vcfg)
        for t in trials:
            res = {}
            for mode, (rig, st, vcfg) in rigs.items():
                t0 = time.perf_counter()
                wg = WorldGrasp(np.asarray(t["position"], float), t["yaw"], t["width_open"], t["width_open"])
                res[mode] = verify_grasp(rig, st, t["target"], apply_width(wg, "adaptive", vcfg.mu), vcfg)
                secs[mode] += time.perf_counter() - t0
            total += 1
            same = res["generator"].success == res["full"].success
            agree += same
            if not same:
                disagreements.append(
                    {
                        "scene": rec["scene"],
                        "n_objects": len(sc["poses"]),
                        "generator": res["generator"].status,
                        "full": res["full"].status,
                    }
                )
    return {
        "trials": total,
        "agree": agree,
        "agreement": round(agree / total, 4) if total else None,
        "generator_settings": {"sleep": cfg.sleep, "isolate_margin": cfg.verify.isolate_margin},
        "ms_per_trial": {m: round(1000 * v / max(total, 1), 1) for m, v in secs.items()},
        "disagreements": disagreements[:10],
    }


def check_cell(out: Path, k: int) -> dict:
    """Execute up to k candidates (labelled ones and rejected ones) with the benchmark's arm cell.

    Each one starts from the scene's poses, goes through the benchmark's own
    image -> world conversion of its pixel grasp and :meth:`Cell.execute`
    with the arm: how often does the arm agree with the free-floating hand?
    """
    import numpy as np

    from simgrasp.data.jacquard import JacquardReader
    from simgrasp.datagen.generate import group_objects
    from simgrasp.grasp.grasp import Grasp
    from simgrasp.grasp.rect import rect_to_grasp
    from simgrasp.grasp.world import executable
    from simgrasp.policies.base import apply_width
    from simgrasp.simulation import Cell

    cfg = _config(out)
    reader = JacquardReader(out)
    pos = {"n": 0, "arm_ok": 0}
    neg = {"n": 0, "arm_ok": 0}
    statuses: dict[str, int] = {}
    cells: dict[int, Cell] = {}
    for i in range(len(reader)):
        if pos["n"] + neg["n"] >= k:
            break
        sample = reader.load(i)
        sc = json.loads((reader.prefixes[i].parent / f"{sample.sample_id}_scene.json").read_text())
        group = sc["record"]["group"]
        cell = cells.get(group) or cells.setdefault(group, Cell(group_objects(cfg, group)))
        poses = {n: (np.array(p), np.array(q)) for n, (p, q) in sc["poses"].items()}
        won = [t for t in sc["trials"] if t.get("success")]
        lost = [t for t in sc["trials"] if "success" in t and not t["success"] and "pixel" in t]
        jobs = [(True, t, r) for t, r in zip(won, sample.rects)][:3] + [(False, t, None) for t in lost][:2]
        for label, t, rect in jobs:
            cell.reset(poses)
            cell.settle(max_time=0.5)
            obs = cell.observe()
            if rect is not None:  # a label, exactly as a detector would return it
                g = rect_to_grasp(rect)
                wg = executable(g, obs.depth, obs.camera, cell.workspace.table_z)
            else:  # a rejected candidate: its pixel through the same conversion, its yaw and opening
                g = Grasp(x=t["pixel"][0], y=t["pixel"][1], angle=0.0, width_open=1.0, width_close=1.0)
                wg = executable(g, obs.depth, obs.camera, cell.workspace.table_z)
                wg.yaw, wg.width_open = t["yaw"], t["width_open"]
            if wg is None:
                raise SystemExit(f"{sample.sample_id}: a recorded grasp has no valid depth under it")
            wg = apply_width(wg, "adaptive", cfg.verify.mu)
            o = cell.execute(wg, target=t["target"])
            bucket = pos if label else neg
            bucket["n"] += 1
            bucket["arm_ok"] += bool(o.success)
            key = ("label" if label else "rejected") + ":" + o.status
            statuses[key] = statuses.get(key, 0) + 1
    for c in cells.values():
        c.close()
    return {
        "labelled": pos,
        "rejected": neg,
        "statuses": statuses,
        "label_agreement": round(pos["arm_ok"] / pos["n"], 3) if pos["n"] else None,
        "rejected_agreement": round(1 - neg["arm_ok"] / neg["n"], 3) if neg["n"] else None,
    }


_SCENE = """
import json, sys
from dataclasses import replace
from pathlib import Path
from simgrasp.datagen.generate import GenerateConfig, run_scene
cfg = GenerateConfig(seed=int(sys.argv[2]), objects=sys.argv[3])
if sys.argv[5] != "off":
    cfg = replace(cfg, verify=replace(cfg.verify, drop_stop_time=float(sys.argv[5])))
print(json.dumps(run_scene(cfg, int(sys.argv[4]), Path(sys.argv[1]))))
"""


def _scene_files(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def compare_loops(ref: str, indices: list[int], seed: int, objects: str, drop_stop: float | None) -> dict:
    """Scenes ``indices`` with git ``ref``'s code and with this checkout's (and with the drop stop):
    CPU s per scene (the scene record's ``cpu_time``, the generator's own clock) and byte equality."""
    load0 = [round(x, 2) for x in os.getloadavg()]
    tmp = Path(tempfile.mkdtemp(prefix="bench_loop_"))
    code = tmp / "before"
    code.mkdir()
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref], capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(code)], input=archive, check=True)
    variants = {"before": (code, "off"), "after": (ROOT, "off")}
    if drop_stop is not None:
        variants["after+drop_stop"] = (ROOT, str(drop_stop))
    rows = []
    for i in indices:
        row: dict = {"index": i}
        for name, (root, ds) in variants.items():  # one fresh process each, alternately: the same load
            out = tmp / "out" / name  # not under tmp / "before": that holds the old code
            env = dict(os.environ, PYTHONPATH=str(root), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
            proc = subprocess.run(
                [sys.executable, "-c", _SCENE, str(out), str(seed), objects, str(i), ds],
                env=env,
                cwd=str(root),
                capture_output=True,
                text=True,
            )
            if proc.returncode != 0:
                raise SystemExit(f"scene {i} with {name} failed:\n{proc.stderr[-3000:]}")
            rec = json.loads(proc.stdout.strip().splitlines()[-1])
            row[name] = {"cpu_s": rec["cpu_time"], "verify_wall_s": rec["timing"]["verify"]}
            row.update(n_objects=rec["n_objects"], group=rec["object_id"], verified=rec["verified"])
        rows.append(row)
    files = {name: _scene_files(tmp / "out" / name) for name in variants}
    before = files["before"]
    same = {name: sum(1 for k, v in before.items() if f.get(k) == v) for name, f in files.items() if name != "before"}
    labels = {
        name: sum(1 for k, v in before.items() if k.endswith("_grasps.txt") and f.get(k) == v)
        for name, f in files.items()
        if name != "before"
    }
    statuses = {}
    for name, f in files.items():
        if name == "before":
            continue
        agree = total = 0
        for k, v in before.items():
            if k.endswith("_scene.json"):
                ta, tb = json.loads(v)["trials"], json.loads(f[k])["trials"]
                total += len(ta)
                agree += sum(x.get("success") == y.get("success") for x, y in zip(ta, tb))
        statuses[name] = {"trials": total, "same_success": agree}
    shutil.rmtree(tmp, ignore_errors=True)
    cand = sum(r["verified"] for r in rows)
    tot = {name: sum(r[name]["cpu_s"] for r in rows) for name in variants}
    return {
        "ref": ref,
        "indices": indices,
        "seed": seed,
        "objects": objects,
        "drop_stop": drop_stop,
        "scenes": rows,
        "cpu_s_per_scene": {k: round(v / len(rows), 3) for k, v in tot.items()},
        "cpu_ms_per_candidate": {k: round(1000 * v / max(cand, 1), 2) for k, v in tot.items()},
        "cpu_ratio_before_over": {k: round(tot["before"] / v, 3) for k, v in tot.items() if k != "before"},
        "files": len(before),
        "files_identical": same,
        "grasp_files": sum(1 for k in before if k.endswith("_grasps.txt")),
        "grasp_files_identical": labels,
        "trial_success_agreement": statuses,
        "load_average": {"start": load0, "end": [round(x, 2) for x in os.getloadavg()]},
    }


def loop_markdown(r: dict, machine: str, command: str) -> str:
    names = list(r["cpu_s_per_scene"])
    lines = [
        "# Dataset labels: CPU cost of the trial loop before and after (issue 32)",
        "",
        f"Command: `{command}`  ",
        f"Machine: {machine}, {time.strftime('%Y-%m-%d')}; CPU seconds of each scene (its record's `cpu_time`), "
        "every scene in a fresh process, the variants alternately; load average (1, 5, 15 min) "
        f"{r['load_average']['start']} at the start and {r['load_average']['end']} at the end (on a shared "
        "machine single scenes vary by 10 to 20 % between runs).",
        "",
        f"`before` is git `{r['ref']}`; `after` this checkout; scenes of `--objects {r['objects']} --seed {r['seed']}`"
        " at the default config (128 candidates).",
        "",
        "| scene | group | objects | verified | " + " | ".join(f"{n} CPU s" for n in names) + " |",
        "|---|---|---|---|" + "---|" * len(names),
    ]
    for s in r["scenes"]:
        lines.append(
            f"| {s['index']} | {s['group']} | {s['n_objects']} | {s['verified']} | "
            + " | ".join(f"{s[n]['cpu_s']:.2f}" for n in names)
            + " |"
        )
    lines += [
        "| **per scene** | | | | " + " | ".join(f"**{r['cpu_s_per_scene'][n]:.2f}**" for n in names) + " |",
        "| per verified candidate (ms) | | | | "
        + " | ".join(f"{r['cpu_ms_per_candidate'][n]:.1f}" for n in names)
        + " |",
        "",
        "| variant | CPU ratio (before / it) | files identical | label files identical | trials with the same success |",
        "|---|---|---|---|---|",
    ]
    for n in names[1:]:
        t = r["trial_success_agreement"][n]
        lines.append(
            f"| {n} | {r['cpu_ratio_before_over'][n]:.3f} | {r['files_identical'][n]} / {r['files']} | "
            f"{r['grasp_files_identical'][n]} / {r['grasp_files']} | {t['same_success']} / {t['trials']} |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=12345, help="a seed no real dataset uses")
    ap.add_argument("--out", default=None, help="keep the generated data here (default: a temp folder)")
    ap.add_argument(
        "--check-physics",
        type=int,
        default=0,
        metavar="K",
        help="replay K verified candidates as generated and with every object simulated; compare",
    )
    ap.add_argument(
        "--no-sleep", action="store_true", help="generate without island sleeping (dataset generate --no-sleep)"
    )
    ap.add_argument("--candidates", type=int, default=None, help="candidates per scene (default: the generator's)")
    ap.add_argument(
        "--objects", default=None, help="object source (dataset generate --objects; default: the generator's)"
    )
    ap.add_argument(
        "--project", type=int, default=3000, metavar="N", help="project the wall time of N scenes (default 3000)"
    )
    ap.add_argument(
        "--check-cell",
        type=int,
        default=0,
        metavar="K",
        help="execute K candidates with the benchmark's arm cell and compare outcomes",
    )
    ap.add_argument("--checks-only", action="store_true", help="run only the checks on an existing --out dataset")
    ap.add_argument("--json", default=None, help="also write the report as JSON")
    ap.add_argument("--before", default=None, metavar="REF", help="compare the trial loop with git REF's (issue 32)")
    ap.add_argument("--indices", default="0,6,9,12", help="--before: scene indices (default 0,6,9,12)")
    ap.add_argument("--drop-stop", type=float, default=None, metavar="S", help="--before: also with the drop stop")
    ap.add_argument("--md", default=None, help="--before: write the report as Markdown here")
    args = ap.parse_args()
    if args.before:
        indices = [int(x) for x in args.indices.split(",")]
        r = compare_loops(args.before, indices, args.seed, args.objects or "both2", args.drop_stop)
        machine = f"{platform.node()}, {os.cpu_count()} CPUs ({platform.processor() or platform.machine()})"
        command = "python benchmarks/bench_datagen.py " + " ".join(sys.argv[1:])
        print(json.dumps(r, indent=1))
        if args.md:
            Path(args.md).write_text(loop_markdown(r, machine, command))
        if args.json:
            Path(args.json).write_text(json.dumps(r, indent=1))
        return

    tmp = None
    if args.out:
        out = Path(args.out)
    else:
        tmp = tempfile.TemporaryDirectory(prefix="bench_datagen_")
        out = Path(tmp.name) / "ds"
    if args.checks_only:
        if not args.out:
            raise SystemExit("--checks-only needs --out DIR of an existing dataset")
        man = json.loads((out / "manifest.json").read_text())
        report = {"dataset": str(out)}
        if args.check_physics:
            report["physics_check"] = check_physics(out, args.check_physics)
        if args.check_cell:
            report["cell_check"] = check_cell(out, args.check_cell)
        print(json.dumps(report, indent=1))
        return
    extra = (
        (["--no-sleep"] if args.no_sleep else [])
        + (["--candidates", str(args.candidates)] if args.candidates else [])
        + (["--objects", args.objects] if args.objects else [])
    )
    wall, man, log = run_generate(out, args.scenes, args.workers, args.seed, extra)
    tot = man["totals"]
    phases: dict[str, float] = {}
    for r in log:
        for k, v in r.get("timing", {}).items():
            phases[k] = phases.get(k, 0.0) + v
    scene_wall = sum(r.get("wall_time", 0.0) for r in log)
    singles = [r for r in log if r.get("n_objects") == 1]
    piles = [r for r in log if r.get("n_objects", 0) > 1]

    def mean(rs, key):
        return round(sum(r[key] for r in rs) / len(rs), 3) if rs else None

    report = {
        "machine": f"{platform.node()} {os.cpu_count()} cpus, load average {os.getloadavg()[0]:.2f} at the end",
        "command": f"simgrasp dataset generate --scenes {args.scenes} --workers {args.workers} --seed {args.seed} "
        + " ".join(extra),
        "wall_s": round(wall, 1),
        "scenes_per_min": round(60 * args.scenes / wall, 1),
        "verified_candidates_per_min": round(60 * tot["candidates_verified"] / wall, 1),
        "physics_trials_per_min": round(
            60 * (tot["candidates_verified"] + sum(r.get("reverified", 0) for r in log)) / wall, 1
        ),
        "grasps_per_min": round(60 * tot["grasps"] / wall, 1),
        f"projected_h_for_{args.project}_scenes": round(args.project * wall / args.scenes / 3600, 2),
        f"projected_cpu_h_for_{args.project}_scenes": round(
            args.project * sum(r.get("cpu_time", 0.0) for r in log) / max(len(log), 1) / 3600, 2
        ),
        "mb_per_scene": round(sum(p.stat().st_size for p in out.rglob("*") if p.is_file()) / 1e6 / args.scenes, 3),
        "s_per_scene_per_worker": round(scene_wall / max(len(log), 1), 3),
        # CPU time of the scene function (the main thread; the renderer's own threads are not in it)
        "cpu_s_per_scene": round(sum(r.get("cpu_time", 0.0) for r in log) / max(len(log), 1), 3),
        "phase_s_per_scene": {k: round(v / max(len(log), 1), 3) for k, v in sorted(phases.items())},
        "candidate_success_rate": tot["candidate_success_rate"],
        "grasps_per_scene": round(tot["grasps"] / max(tot["scenes_done"], 1), 2),
        "scenes_without_grasp": tot["scenes_without_grasp"],
        "single": {
            "scenes": len(singles),
            "s_per_scene": mean(singles, "wall_time"),
            "grasps": mean(singles, "grasps"),
            "verified": mean(singles, "verified"),
        },
        "pile": {
            "scenes": len(piles),
            "s_per_scene": mean(piles, "wall_time"),
            "grasps": mean(piles, "grasps"),
            "verified": mean(piles, "verified"),
            "objects": mean(piles, "n_objects"),
        },
        "note": "includes worker start-up (imports) once per worker; the machine may be shared",
    }
    if args.check_physics:
        report["physics_check"] = check_physics(out, args.check_physics)
    if args.check_cell:
        report["cell_check"] = check_cell(out, args.check_cell)
    print(json.dumps(report, indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1))
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()
