"""What a deformable object's executed grasp costs against a rigid one's, step by step (a script, not a test).

    python benchmarks/flex_cost.py                       # every deformable of ycb50 and household50
    python benchmarks/flex_cost.py --objects 065-a_cups --decimate 0.5 0.7 --md benchmarks/flex_cost.md

Issue 31 budgets a deformable trial at 3x a rigid one; ``experiments/results/deformable_cost.md`` measures
the committed runs' trials against that.  This script says where the difference comes from.  For each
object it takes the executed grasp of pose 0 of the committed ceiling-oracle run of its set
(``experiments/results/single-oracle`` or ``single-oracle-household50``: the object's pose and the grasp
as executed), puts the object alone in the benchmark's cell at that pose, and measures in this process,
with ``time.process_time``:

* **rest**: CPU per ``mj_step`` of the object standing on the table, the hand away (``--rest-steps``);
* **grasp**: the executed grasp again (``Cell.execute``: approach, close, squeeze, lift, hold), its CPU,
  its steps, and the CPU per step; the outcome it gave (so a change of model that changes it shows).

Two rigid objects of ycb50 are measured the same way as the reference.  With ``--decimate R ...`` each
deformable is measured again with its flex skin (the scan's visual mesh) reduced by the fraction R
(quadric decimation, ``fast_simplification``) before the flex is built: what a coarser skin would save.
Those models are **not calibrated** (their stiffness was not measured against the card): they answer a
cost question only.  CPU seconds of one process; run it on a quiet machine, and compare only rows of
one run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

RESULTS = ROOT / "experiments" / "results"
RUNS = {"ycb50": "single-oracle", "household50": "single-oracle-household50"}
RIGID = ("025_mug", "005_tomato_soup_can")


def pose0(set_name: str, obj: str) -> dict:
    """The record of ``obj``'s pose 0 in the committed ceiling-oracle run of ``set_name``."""
    path = RESULTS / RUNS[set_name] / "trials.jsonl"
    for line in path.read_text().splitlines():
        r = json.loads(line)
        if r.get("object") == obj and r.get("pose") == 0:
            return r
    raise SystemExit(f"flex_cost: no pose-0 record of {obj} in {path}")


def measure(spec, record: dict, rest_steps: int) -> dict:
    """Rest and grasp CPU of ``spec`` alone in the cell at ``record``'s pose, executing its grasp."""
    import mujoco

    from simgrasp.grasp.grasp import WorldGrasp
    from simgrasp.simulation import Cell

    cell = Cell([spec])
    pose = record["object_pose"]
    cell.reset({spec.name: (pose["pos"], pose["quat"])})
    m, d = cell.model, cell.data
    snap = mujoco.MjData(m)
    mujoco.mj_copyData(snap, m, d)
    t0 = time.process_time()
    mujoco.mj_step(m, d, nstep=rest_steps)
    rest = (time.process_time() - t0) / rest_steps
    mujoco.mj_copyData(d, m, snap)
    g = record["grasp_exact"]
    grasp = WorldGrasp(np.asarray(g["position"]), g["yaw"], g["width_open"], g["width_close"], g.get("quality", 1.0))
    s0, t0 = float(d.time), time.process_time()
    out = cell.execute(grasp, target=spec.name)
    cpu = time.process_time() - t0
    steps = int(round((float(d.time) - s0) / cell.dt))
    return {
        "object": spec.name,
        "flex_vertices": int(m.nflexvert),
        "nv": int(m.nv),
        "rest_us_per_step": 1e6 * rest,
        "grasp_cpu_s": cpu,
        "grasp_steps": steps,
        "grasp_us_per_step": 1e6 * cpu / max(steps, 1),
        "status": out.status,
    }


def decimated(spec, reduction: float):
    """``spec`` with its visual mesh (the flex skin's source) reduced by ``reduction`` (0-1)."""
    import fast_simplification

    v, f = fast_simplification.simplify(
        np.asarray(spec.visual_vertices, float), np.asarray(spec.visual_faces, int), target_reduction=reduction
    )
    return dataclasses.replace(spec, visual_vertices=v, visual_faces=f)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--objects", nargs="*", help="deformables to measure (default: every one of both sets)")
    ap.add_argument("--decimate", nargs="*", type=float, default=[], help="skin reductions to try (0-1)")
    ap.add_argument("--rest-steps", type=int, default=500)
    ap.add_argument("--md", type=Path, help="write the table here")
    a = ap.parse_args(argv)

    from simgrasp.objects.library import load_object_set

    sets = {s: {o.name: o for o in load_object_set(s)} for s in RUNS}
    rows = []
    for name in RIGID:
        rows.append(
            {
                "set": "ycb50",
                "variant": "rigid reference",
                **measure(sets["ycb50"][name], pose0("ycb50", name), a.rest_steps),
            }
        )
    ref_rest = float(np.mean([r["rest_us_per_step"] for r in rows]))
    ref_grasp = float(np.mean([r["grasp_cpu_s"] for r in rows]))
    for set_name, objs in sets.items():
        for name, spec in objs.items():
            if not spec.material.deformable or (a.objects and name not in a.objects):
                continue
            rec = pose0(set_name, name)
            rows.append({"set": set_name, "variant": "as calibrated", **measure(spec, rec, a.rest_steps)})
            for red in a.decimate:
                if spec.visual_vertices is None:
                    continue  # a hull-built flex has no scan to decimate
                row = measure(decimated(spec, red), rec, a.rest_steps)
                rows.append({"set": set_name, "variant": f"skin reduced {red:g} (not calibrated)", **row})
            print(f"{name}: done", file=sys.stderr)

    lines = [
        "# What a deformable's executed grasp costs, step by step",
        "",
        f"_Generated by `python benchmarks/flex_cost.py {' '.join(argv if argv is not None else sys.argv[1:])}` "
        f"on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.node()} "
        f"({platform.machine()}); CPU seconds of one process. Regenerate, never edit._",
        "",
        "Each object alone in the benchmark's cell at pose 0 of its set's committed ceiling-oracle run, executing "
        "that run's grasp (module doc). *x rigid*: against the mean of the rigid references "
        f"({', '.join(RIGID)}).",
        "",
        "| object | set | variant | flex vertices | dofs | rest us/step | x rigid | grasp steps | grasp CPU s "
        "| x rigid | us/step in the grasp | outcome |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['object']} | {r['set']} | {r['variant']} | {r['flex_vertices']} | {r['nv']} "
            f"| {r['rest_us_per_step']:.0f} | {r['rest_us_per_step'] / ref_rest:.1f} | {r['grasp_steps']} "
            f"| {r['grasp_cpu_s']:.2f} | {r['grasp_cpu_s'] / ref_grasp:.1f} | {r['grasp_us_per_step']:.0f} "
            f"| {r['status']} |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    if a.md:
        a.md.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
