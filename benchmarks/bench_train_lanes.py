"""One training queue with 2 threads against two queues side by side with 1 thread each (wall s a step).

    python benchmarks/bench_train_lanes.py --data data/sim2k [--model edinet_rgbd] [--steps 30]
                                           [--out benchmarks/bench_train_lanes.md]

A training step as ``simgrasp train`` takes it on a finished dataset: a batch of 8 samples loaded through
the training cache (decoded once), augmented and turned into label maps, then the recipe's step (forward
at the precision ``auto`` picks here, loss, backward, Adam).  The data loading runs in the training
process, single-threaded, so one process with 2 threads leaves a core idle through it; two processes with
1 thread each (``experiments/train_models.py --threads 1`` over disjoint ``--only`` lists) keep both busy.
The script times ``--steps`` steps of one process with 2 threads, then of two such processes with 1 thread
at once, each in a fresh interpreter, and reports steps per second.  Run it on a quiet machine: it
measures wall time.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "experiments"))

#: Samples the timed steps cycle through (loaded and cached before timing starts).
N_SAMPLES = 48


def one(data: str, name: str, threads: int, steps: int) -> dict:
    """Time ``steps`` training steps of ``name`` in this process with ``threads`` torch threads."""
    import torch
    import train_models as tm

    from simgrasp.data import default_depth, open_dataset
    from simgrasp.data.cache import CachedReader
    from simgrasp.data.dataset import GraspDataset
    from simgrasp.data.preprocess import PreprocessConfig
    from simgrasp.limits import DEFAULT_TRAIN_CACHE_MB
    from simgrasp.nets.registry import build_model
    from simgrasp.nets.train import native_bf16, train_step

    torch.set_num_threads(threads)
    cfg = tm.train_config(data, tm.Planned("object", name, dict(tm.MODELS)[name], Path("."), Path(".")), None, None)
    reader = CachedReader(open_dataset(data, default_depth(data), None), DEFAULT_TRAIN_CACHE_MB * 2**20)
    n = min(N_SAMPLES, len(reader))
    ds = GraspDataset(reader, list(range(n)), PreprocessConfig(mode=cfg.input_mode, output_size=cfg.size), augment=True)
    for i in range(n):
        ds[i]
    torch.manual_seed(0)
    net = build_model(cfg.model_config()).to(memory_format=torch.channels_last)  # type: ignore[call-overload]
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    bf16 = native_bf16()

    def batch(k: int) -> dict:
        b = torch.utils.data.default_collate([ds[(tm.BATCH * k + j) % n] for j in range(tm.BATCH)])
        b["x"] = b["x"].contiguous(memory_format=torch.channels_last)
        return b

    train_step(net, opt, batch(0), "smooth_l1", "balanced", bf16)  # warm-up
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(steps):
        train_step(net, opt, batch(k), "smooth_l1", "balanced", bf16)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"threads": threads, "wall_s_per_step": wall / steps, "cpu_s_per_step": cpu / steps, "bf16": bf16}


def _spawn(args: argparse.Namespace, threads: int) -> subprocess.Popen:
    cmd = [sys.executable, __file__, "--data", args.data, "--model", args.model, "--steps", str(args.steps)]
    return subprocess.Popen([*cmd, "--one", str(threads)], stdout=subprocess.PIPE, text=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(ROOT / "data" / "sim2k"))
    ap.add_argument("--model", default="edinet_rgbd", help="a name of experiments/train_models.py's MODELS")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "bench_train_lanes.md")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)  # a child: time one process, print JSON
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.data, args.model, args.one, args.steps)))
        return
    load0 = os.getloadavg()
    p = _spawn(args, 2)
    single = json.loads(p.communicate()[0])
    pair = [_spawn(args, 1), _spawn(args, 1)]
    side = [json.loads(q.communicate()[0]) for q in pair]
    rate1 = 1.0 / single["wall_s_per_step"]
    rate2 = sum(1.0 / s["wall_s_per_step"] for s in side)
    from simgrasp.runner.cpu import cpu_isa

    rows = [
        f"| one process, 2 threads | {single['wall_s_per_step']:.3f} | {single['cpu_s_per_step']:.3f} | {rate1:.2f} |",
        *(
            f"| two processes, 1 thread each: process {i + 1} | {s['wall_s_per_step']:.3f} | "
            f"{s['cpu_s_per_step']:.3f} | {1.0 / s['wall_s_per_step']:.2f} |"
            for i, s in enumerate(side)
        ),
        f"| two processes together | | | **{rate2:.2f}** ({rate2 / rate1:.2f}x) |",
    ]
    from simgrasp.nets.train import portable_path

    cmd = f"python benchmarks/bench_train_lanes.py --data {portable_path(args.data)} --model {args.model} "
    cmd += f"--steps {args.steps}"
    md = "\n".join(
        [
            "# Training: one queue with 2 threads against two queues with 1 thread each",
            "",
            f"Generated by `{cmd.strip()}` on {_dt.datetime.now(_dt.timezone.utc):%Y-%m-%d %H:%M} UTC, machine "
            f"`{platform.node()}` ({os.cpu_count()} CPUs, {cpu_isa()}), load average {[round(x, 2) for x in load0]} "
            f"at the start; {args.model}, {args.steps} steps of {single.get('bf16') and 'bf16 autocast' or 'fp32'} "
            "after one warm-up, each step loading its batch (cached, augmented, label maps) as training does. "
            "Do not edit by hand: the command regenerates it.",
            "",
            "| how | wall s a step | CPU s a step | steps a second |",
            "|---|---|---|---|",
            *rows,
            "",
        ]
    )
    args.out.write_text(md)
    print(md)


if __name__ == "__main__":
    main()
