"""Resumable, parallel execution of independent trials.

A protocol turns its configuration into a list of :class:`TrialSpec` (each
with its own seed, derived from the run seed and the trial's id, never from
the worker that runs it) and a picklable function that runs one spec.  The
runner appends each finished trial to ``trials.jsonl`` as soon as it is done,
so an interrupted run loses nothing: started again with the same command it
skips the ids already on disk.  Results are always read back sorted by id, so
the results file's content does not depend on the number of workers.
"""
from __future__ import annotations

import json
import multiprocessing as mp
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from simgrasp.errors import SimgraspError


@dataclass(frozen=True)
class TrialSpec:
    """One unit of work: ``id`` is unique and stable across reruns; ``params`` is JSON-serialisable."""

    id: str
    seed: int
    params: dict[str, Any] = field(default_factory=dict)


def derive_seed(run_seed: int, *keys: Any) -> int:
    """A 32-bit seed from the run seed and stable keys (no Python hash(): it is salted per process)."""
    ss = np.random.SeedSequence([int(run_seed)] + [int.from_bytes(str(k).encode(), "little") % (2**32) for k in keys])
    return int(ss.generate_state(1)[0])


def read_results(path: Path) -> dict[str, dict]:
    """Finished trials by id.  A truncated last line (a run killed mid-write) is ignored."""
    done: dict[str, dict] = {}
    if not path.exists():
        return done
    with path.open() as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue
            if "id" in rec:
                done[rec["id"]] = rec
    return done


def _run_one(args: tuple[Callable[[TrialSpec], dict], TrialSpec]) -> dict:
    fn, spec = args
    t0 = time.perf_counter()
    try:
        rec = dict(fn(spec))
    except SimgraspError:
        raise
    except Exception as exc:  # noqa: BLE001 - a crashing trial is recorded, not fatal
        rec = {"sim_error": True, "success": False, "error": f"{type(exc).__name__}: {exc}",
               "traceback": traceback.format_exc(limit=5)}
    rec["id"] = spec.id
    rec["seed"] = spec.seed
    rec.setdefault("wall_time", time.perf_counter() - t0)
    return rec


def _init_worker() -> None:
    # One BLAS/torch thread per worker: N workers on N cores, not N x N threads.
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass


def run_trials(
    specs: Iterable[TrialSpec],
    fn: Callable[[TrialSpec], dict],
    out_file: Path,
    workers: int = 1,
    desc: str = "trials",
    progress: bool = True,
    success_key: str = "success",
    score: Callable[[dict], tuple[int, int]] | None = None,
) -> list[dict]:
    """Run every spec not already in ``out_file``; return all results sorted by spec order.

    ``fn`` must be a module-level function (it is sent to worker processes).
    ``score``: optional ``rec -> (successes, attempts)`` for the progress bar's
    running success rate when a trial holds several grasps (a clutter episode);
    by default each trial counts once, by ``rec[success_key]``.
    """
    specs = list(specs)
    ids = [s.id for s in specs]
    if len(set(ids)) != len(ids):
        raise ValueError("trial ids must be unique")
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    done = read_results(out_file)
    todo = [s for s in specs if s.id not in done]

    from tqdm import tqdm

    if score is None:
        def score(rec: dict) -> tuple[int, int]:
            return int(bool(rec.get(success_key))), 1

    n_ok = sum(score(done[i])[0] for i in ids if i in done)
    n_att = sum(score(done[i])[1] for i in ids if i in done)
    bar = tqdm(total=len(specs), initial=sum(i in done for i in ids), desc=desc, disable=not progress, unit="trial", dynamic_ncols=True)

    def record(rec: dict) -> None:
        nonlocal n_ok, n_att
        with out_file.open("a") as fh:
            fh.write(json.dumps(rec, sort_keys=True) + "\n")
            fh.flush()
        done[rec["id"]] = rec
        ok, att = score(rec)
        n_ok += ok
        n_att += att
        bar.update(1)
        bar.set_postfix_str(f"success {100.0 * n_ok / max(n_att, 1):.1f}%")

    try:
        if workers <= 1 or len(todo) <= 1:
            _init_worker()
            for spec in todo:
                record(_run_one((fn, spec)))
        else:
            ctx = mp.get_context("spawn")  # fork + EGL/OpenGL contexts is not safe
            with ctx.Pool(workers, initializer=_init_worker) as pool:
                for rec in pool.imap_unordered(_run_one, [(fn, s) for s in todo], chunksize=1):
                    record(rec)
    finally:
        bar.close()
    results = [done[i] for i in ids]
    _rewrite_sorted(out_file, results, done)
    return results


def _rewrite_sorted(out_file: Path, results: list[dict], done: dict[str, dict]) -> None:
    """Put the finished file in spec order, so it is the same whatever the number of workers.

    Records of ids that are not in this run's specs are kept at the end: the
    file is the user's data, and a changed command must not silently drop it.
    """
    ids = {r["id"] for r in results}
    extra = [r for k, r in done.items() if k not in ids]
    tmp = out_file.with_suffix(out_file.suffix + ".tmp")
    with tmp.open("w") as fh:
        for rec in results + extra:
            fh.write(json.dumps(rec, sort_keys=True) + "\n")
    os.replace(tmp, out_file)
