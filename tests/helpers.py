"""Helpers the test modules share (``tests/`` is on ``sys.path`` under pytest, as conftest.py's folder).

Fixtures live in conftest.py; plain names and functions here, imported by the modules that use them.
"""

from __future__ import annotations

from collections.abc import Collection
from pathlib import Path

import cv2
import numpy as np

from simgrasp.data.sample import Sample
from simgrasp.data.writer import write_sample
from simgrasp.grasp.rect import params_to_rects
from simgrasp.runner import read_results

#: Issue 36's S1 less its policy: ``bench single`` on the three primitives, 3 trials, one worker, no videos.
S1 = [
    "bench",
    "single",
    "--set",
    "primitives",
    "--trials",
    "3",
    "--workers",
    "1",
    "--report-videos",
    "0",
    "--no-progress",
]
#: S1 on the geometric oracle (no checkpoint to load: a few seconds); conftest's ``s1_run`` is its run folder.
S1_GEOMETRIC = S1[:2] + ["--policy", "geometric"] + S1[2:]


#: Record fields that measure time, not outcome: identical runs differ in them, so comparisons drop them.
VOLATILE = frozenset({"wall_time", "plan_time", "execute_time", "dump_wall_time", "cpu_time", "timing"})


def records(run: str | Path, drop: Collection[str] = ()) -> list[dict]:
    """The records of ``run`` in file order, less the fields ``drop`` (in each record and in each entry of a
    clutter record's ``attempt_log``).  ``run`` is a run folder (its ``trials.jsonl``) or a results file."""
    path = Path(run) if Path(run).suffix == ".jsonl" else Path(run) / "trials.jsonl"
    out = []
    for r in read_results(path).values():
        r = {k: v for k, v in r.items() if k not in drop}
        if "attempt_log" in r:
            r["attempt_log"] = [{k: v for k, v in a.items() if k not in drop} for a in r["attempt_log"]]
        out.append(r)
    return out


def clutter_episode(
    i: int, outcomes: list[bool], vgn: list[bool | None] | None = None, declined: bool = False, n: int = 15
) -> dict:
    """A synthetic clutter episode record: attempts with ``outcomes`` (our success), VGN's success rule where
    ``vgn`` gives one (None: not recorded), an attempt the ceiling ``declined`` at the end, ``n`` objects drawn."""
    vgn = vgn or [None] * len(outcomes)
    log = []
    for k, (s, v) in enumerate(zip(outcomes, vgn)):
        a = {"attempt": k, "success": s, "status": "success" if s else "not_held", "target": f"o{k}"}
        if v is not None:
            a["extra"] = {"vgn_success": v}
        log.append(a)
    ep = {
        "id": f"ep{i:03d}",
        "n_objects": n,
        "attempts": len(log),
        "successes": sum(outcomes),
        "removed": sum(outcomes),
        "left_workspace": 0,
        "attempt_log": log,
        "end_reason": "nothing_graspable" if declined else "max_attempts",
    }
    if declined:
        ep["declined"] = {"attempt": len(log), "plan_info": {"declined": True, "declined_best": {"outcome": "drop"}}}
    return ep


#: Frame size of :func:`write_fixture`'s images.
H, W = 80, 96


def write_fixture(root, n=40, n_objects=10, seed=0):
    """Top-down RGB-D images of one box or ellipse on a table, labelled with grasps across its short axis."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        depth = np.full((H, W), 0.70, np.float32)
        rgb = np.full((H, W, 3), 90, np.uint8)
        length, width = rng.uniform(0.35, 0.55) * H, rng.uniform(0.12, 0.2) * H
        cx, cy = W / 2 + rng.uniform(-0.15, 0.15) * H, H / 2 + rng.uniform(-0.15, 0.15) * H
        phi = rng.uniform(-np.pi / 2, np.pi / 2)  # the short axis: the jaws open along (cos phi, -sin phi)
        box = ((cx, cy), (width, length), -np.degrees(phi))
        mask = np.zeros((H, W), np.uint8)
        if i % 2:
            cv2.ellipse(mask, box, 1, -1)
        else:
            cv2.fillPoly(mask, [np.round(cv2.boxPoints(box)).astype(np.int32)], 1)
        m = mask > 0
        depth[m] = 0.70 - rng.uniform(0.03, 0.06)
        rgb[m] = rng.integers(140, 255, size=3)
        t = np.linspace(-0.3, 0.3, 5) * length  # grasp centres along the long axis (sin phi, cos phi)
        rects = params_to_rects(
            cx + t * np.sin(phi), cy + t * np.cos(phi), np.full(5, phi), np.full(5, 1.4 * width), np.full(5, 0.12 * H)
        )
        write_sample(
            root, Sample(rgb=rgb, depth=depth, rects=rects, object_id=f"obj{i % n_objects:02d}", sample_id=f"s{i:03d}")
        )
