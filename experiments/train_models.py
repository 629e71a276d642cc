"""Train the shipped models with the issue-14 recipe, one after another, resumably, on any machine.

    python experiments/train_models.py --data data/sim2k --list  # the plan, with measured CPU-hours; trains nothing
    python experiments/train_models.py [--data data/sim2k] [--only NAME,...] [--split object|image|both]
    python experiments/train_models.py --install      # copy finished runs' best.pt into models/, remove their state

Each model trains in ``RUNS/SPLIT/NAME`` (``--runs``, default ``training/v2``, a folder git tracks) with ``simgrasp train``'s
defaults (the recipe: a budget of 100 k presentations, balanced region losses, width in units of the
hand's 80 mm opening, best.pt chosen on validation width-aware accuracy; precision ``auto``: bf16 where
the CPU has it natively, fp32 channels-last elsewhere, recorded in the checkpoint).  A run folder is its
resumable state: ``last.pt`` (weights, optimiser, scheduler, RNG) is rewritten atomically every
``--save-every`` steps and at each epoch's end, so re-running the same command, on this machine or on
another one that has the run folder, continues each unfinished run and skips finished ones.
``--install`` copies each finished object-wise run's best.pt to ``models/NAME.pt`` and each image-wise
twin's to ``models/iw/NAME.pt`` with the whole run's compute and curve from last.pt added to its provenance
(``run``: best.pt's own stop at the chosen epoch), checks the weights, and removes the run folder; the queue then counts the model as installed.  The model cards are regenerated with
``python experiments/rectangle_accuracy.py --data DATA``.  Run from anywhere.

``--list`` (or ``--dry-run``) prints each run's state, its planned steps and its CPU-hours, from a short
timing of the network's training step on this machine (forward, the recipe's loss, backward, Adam on a
real batch of the dataset, at the precision ``auto`` picks here): data loading and validation are not
in it.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

#: (file stem in models/, ``simgrasp train`` model arguments), most needed first: EDINet-RGBD is
#: the benchmark's default policy; the baselines follow, then the input ablations.  GR-ConvNet at 16
#: channels: 8.1 CPU-h for 100 k samples on an AVX2 CPU against 30 for the published 32 (issue 32).
MODELS = [
    ("edinet_rgbd", ["--model", "edinet", "--input", "rgbd"]),
    ("ggcnn", ["--model", "ggcnn", "--input", "d"]),
    ("grconvnet", ["--model", "grconvnet", "--input", "rgbd", "--channels", "16"]),
    ("edinet_rgb", ["--model", "edinet", "--input", "rgb"]),
    ("edinet_d", ["--model", "edinet", "--input", "d"]),
]
#: The image-wise twins the paper's table 2 needs (models/iw/), trained after every object-wise model.
IW_MODELS = ["edinet_rgbd", "edinet_rgb", "edinet_d", "ggcnn", "grconvnet"]
SEED = 0
#: Unfinished runs' resumable state lives in a tracked folder, so that a stop commits it (a few MB a run:
#: ``last.pt``, ``best.pt``, config and curve) and another machine continues it from a clone; ``--install``
#: removes a run's folder once its model is in models/ (issue 32).
RUNS = ROOT / "training" / "v2"
MODELS_DIR = ROOT / "models"


def _recipe_default(name: str):
    from simgrasp.nets.train import TrainConfig

    return TrainConfig.__dataclass_fields__[name].default


#: The recipe's batch (simgrasp train's, TrainConfig's default).
BATCH = _recipe_default("batch_size")


class Planned(NamedTuple):
    """One run of the queue: its split, model, ``simgrasp train`` model arguments, run folder and installed file."""

    split: str
    name: str
    model_args: list[str]
    run: Path
    dest: Path


def _rel(path: Path) -> str:
    """``path`` as ``simgrasp train`` is given it (run with the checkout as its folder)."""
    try:
        return path.resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return str(path.resolve())


def command(data: str, item: Planned, extra: list[str]) -> list[str]:
    return [
        sys.executable,
        "-m",
        "simgrasp",
        "train",
        "--data",
        data,
        "--out",
        _rel(item.run),
        *item.model_args,
        "--split",
        item.split,
        "--seed",
        str(SEED),
        *extra,
        "--quiet",
    ]


def queue(split: str, only: set[str] | None, runs: Path, models: Path) -> list[Planned]:
    splits = ["object", "image"] if split == "both" else [split]
    out = []
    for s in splits:
        names = [n for n, _ in MODELS] if s == "object" else IW_MODELS
        for name in names:
            if only is None or name in only:
                dest = models / (f"{name}.pt" if s == "object" else f"iw/{name}.pt")
                out.append(Planned(s, name, dict(MODELS)[name], runs / s / name, dest))
    return out


def _arg(model_args: list[str], flag: str, default=None):
    return model_args[model_args.index(flag) + 1] if flag in model_args else default


def train_config(data: str, item: Planned, samples: int | None, size: int | None):
    """The TrainConfig ``simgrasp train`` makes of the run's command (for its plan and its checks)."""
    from simgrasp.nets.train import TrainConfig

    channels = _arg(item.model_args, "--channels")
    return TrainConfig(
        data=data,
        out=str(item.run),
        model=_arg(item.model_args, "--model"),
        input_mode=_arg(item.model_args, "--input"),
        split=item.split,
        seed=SEED,
        samples=samples,
        size=size or _recipe_default("size"),
        channels=int(channels) if channels else None,
    )


def status(item: Planned, data_manifest: dict, samples: int | None) -> tuple[str, int]:
    """(``installed`` | ``finished`` | ``partial`` | ``new``, epochs done) of a planned run."""
    from simgrasp.nets.checkpoint import load_checkpoint
    from simgrasp.nets.train import TrainConfig

    last = item.run / "last.pt"
    if last.exists():
        ck = load_checkpoint(last)
        cfg = TrainConfig.from_dict(ck.provenance["train_config"])
        planned = cfg.budget_epochs(int(ck.provenance["split"]["counts"]["train"]))
        done = int((ck.training or {}).get("epoch", 0))
        return ("finished" if done >= planned and not (ck.training or {}).get("step") else "partial"), done
    if item.dest.exists():  # installed from a run of this queue on this dataset
        prov = load_checkpoint(item.dest).provenance
        tc, man = prov.get("train_config", {}), prov.get("dataset_manifest") or {}
        mine = {"model": _arg(item.model_args, "--model"), "input_mode": _arg(item.model_args, "--input")}
        same = all(tc.get(k) == v for k, v in mine.items()) and tc.get("split") == item.split
        same = same and tc.get("seed") == SEED and tc.get("samples") == samples
        if same and man.get("config") == data_manifest.get("config"):
            return "installed", int((prov.get("run") or prov).get("epochs", 0))
    return "new", 0


def finished(item: Planned) -> bool:
    return status(item, {}, None)[0] == "finished"


def time_steps(data_dir: str, model_args: list[str], size: int, steps: int, precision: str = "auto") -> dict:
    """CPU seconds of one training step of the model on a real batch of the dataset, on this machine."""
    import torch

    from simgrasp.data import default_depth, open_dataset
    from simgrasp.data.dataset import GraspDataset
    from simgrasp.data.preprocess import PreprocessConfig
    from simgrasp.nets.registry import build_model
    from simgrasp.nets.train import native_bf16, train_step

    item = Planned("image", "timing", model_args, Path("."), Path("."))
    cfg = train_config(data_dir, item, None, size)
    reader = open_dataset(data_dir, default_depth(data_dir), None)
    ds = GraspDataset(
        reader, list(range(min(BATCH, len(reader)))), PreprocessConfig(mode=cfg.input_mode, output_size=size)
    )
    batch = torch.utils.data.default_collate([ds[i] for i in range(len(ds))])
    batch["x"] = batch["x"].contiguous(memory_format=torch.channels_last)
    torch.manual_seed(0)
    net = build_model(cfg.model_config()).to(memory_format=torch.channels_last)  # type: ignore[call-overload]
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    bf16 = precision == "bf16" or (precision == "auto" and native_bf16())
    train_step(net, opt, batch, "smooth_l1", "balanced", bf16)  # warm-up: allocations, kernel choice
    c0 = time.process_time()
    for _ in range(steps):
        train_step(net, opt, batch, "smooth_l1", "balanced", bf16)
    per = (time.process_time() - c0) / steps * BATCH / len(ds)  # per step of a full batch
    return {"cpu_s_per_step": per, "steps": steps, "batch_size": len(ds), "precision": "bf16" if bf16 else "fp32"}


def plan(
    data: str,
    items: list[Planned],
    data_manifest: dict,
    samples: int | None,
    size: int | None,
    steps: int,
    precision: str = "auto",
) -> int:
    """Print each run's state, planned steps and CPU-hours (measured here); trains nothing."""
    from simgrasp.data import default_depth, open_dataset
    from simgrasp.data.splits import dataset_split
    from simgrasp.runner.cpu import cpu_isa

    reader = open_dataset(data, default_depth(data), None)
    timed: dict[str, dict] = {}
    total = 0.0
    print(f"plan on {cpu_isa()} with {reader.__class__.__name__} of {len(reader)} samples in {data}:")
    for item in items:
        cfg = train_config(data, item, samples, size)
        n_train = len(dataset_split(reader, cfg.split, cfg.fractions, cfg.seed)["train"])
        epochs = cfg.budget_epochs(n_train)
        n_steps = epochs * math.ceil(n_train / BATCH)
        if item.name not in timed:
            timed[item.name] = time_steps(data, item.model_args, cfg.size, steps, precision)
        t = timed[item.name]
        state, done = status(item, data_manifest, samples)
        left = 0 if state in ("finished", "installed") else n_steps - done * math.ceil(n_train / BATCH)
        hours = t["cpu_s_per_step"] * n_steps / 3600
        total += t["cpu_s_per_step"] * left / 3600
        print(
            f"  {item.split}/{item.name}: {state} ({done}/{epochs} epochs), {n_steps} steps of {BATCH} at "
            f"{cfg.size} px, {t['cpu_s_per_step']:.3f} CPU s/step ({t['precision']}) = {hours:.2f} CPU-h"
        )
    print(f"left to train: {total:.2f} CPU-h (network steps only; measured {steps} steps a model)")
    return 0


#: What the installed checkpoint keeps of its whole run (last.pt's provenance) beside best.pt's own
#: (which stops at the chosen epoch): the compute a model card states, and the full curve.
RUN_TOTALS = (
    "epochs",
    "samples_seen",
    "wall_seconds",
    "cpu_seconds",
    "machine",
    "machines",
    "precision",
    "resumed_with",
    "curve",
)


def install(items: list[Planned]) -> int:
    import torch

    from simgrasp.nets.checkpoint import load_checkpoint, save_checkpoint

    n = 0
    for item in items:
        best = item.run / "best.pt"
        if not (best.exists() and finished(item)):
            print(f"skip {item.split}/{item.name}: not finished")
            continue
        ck = load_checkpoint(best)
        last = load_checkpoint(item.run / "last.pt").provenance
        ck.provenance["run"] = {k: last[k] for k in RUN_TOTALS if k in last}
        save_checkpoint(item.dest, ck)
        back = load_checkpoint(item.dest)
        if back.state_dict.keys() != ck.state_dict.keys() or not all(
            torch.equal(back.state_dict[k], ck.state_dict[k]) for k in ck.state_dict
        ):
            print(f"error: the weights in {item.dest} differ from {best}; its run is kept", file=sys.stderr)
            return 1
        shutil.rmtree(item.run)  # the resumable state of an installed run: its checkpoint holds the rest
        print(f"{_rel(best)} -> {_rel(item.dest)} (with the whole run's compute and curve; run folder removed)")
        n += 1
    return 0 if n else 1


def build_parser() -> argparse.ArgumentParser:
    """The queue's command line (model cards build their retrain commands against it)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default="data/sim2k", help="dataset folder (default data/sim2k)")
    ap.add_argument("--only", help="comma-separated model names (default: all)")
    ap.add_argument("--split", choices=["object", "image", "both"], default="both")
    ap.add_argument("--install", action="store_true", help="copy finished runs' best.pt into models/")
    ap.add_argument("--list", "--dry-run", dest="list", action="store_true", help="print the plan; train nothing")
    ap.add_argument("--runs", type=Path, default=RUNS, help="folder of the run folders (default training/v2)")
    ap.add_argument("--models", type=Path, default=MODELS_DIR, help="where --install puts checkpoints (models/)")
    ap.add_argument("--samples", type=int, default=None, help="sample budget of every run (default: the recipe's)")
    ap.add_argument("--size", type=int, default=None, help="network input, px (default: the recipe's)")
    ap.add_argument(
        "--precision",
        choices=["auto", "fp32", "bf16"],
        default="auto",
        help="simgrasp train's --precision for every run (default auto: bf16 where the CPU has it natively)",
    )
    ap.add_argument(
        "--threads",
        type=int,
        default=None,
        help="simgrasp train's --threads for every run (default: its own, 2); for two queues side by side over "
        "disjoint --only lists (docs/training.md)",
    )
    ap.add_argument("--time-steps", type=int, default=3, help="steps timed a model for --list (default 3)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    only = set(args.only.split(",")) if args.only else None
    items = queue("both" if args.install else args.split, only, args.runs, args.models)
    if args.install:
        return install(items)
    data_path = Path(args.data)
    if not data_path.is_absolute():  # relative to where it is run, else to the checkout
        data_path = (Path.cwd() / data_path) if (Path.cwd() / data_path).exists() else ROOT / data_path
    if not (data_path / "manifest.json").is_file():
        print(f"train_models: error: {data_path} is not a simgrasp dataset (no manifest.json)", file=sys.stderr)
        return 2
    manifest = json.loads((data_path / "manifest.json").read_text())
    if manifest.get("status") != "complete":  # a model card names its dataset: train on the finished one only
        print(
            f"train_models: error: {data_path} is not finished (status {manifest.get('status')!r}); finish it "
            f"with the dataset command in its manifest first (or unpack its pack: docs/training.md)",
            file=sys.stderr,
        )
        return 2
    data = _rel(data_path)
    if args.list:
        return plan(str(data_path.resolve()), items, manifest, args.samples, args.size, args.time_steps, args.precision)
    extra = [
        *(["--precision", args.precision] if args.precision != "auto" else []),
        *(["--samples", str(args.samples)] if args.samples else []),
        *(["--size", str(args.size)] if args.size else []),
        *(["--threads", str(args.threads)] if args.threads else []),
    ]
    for item in items:
        state, _ = status(item, manifest, args.samples)
        if state in ("finished", "installed"):
            print(f"{item.split}/{item.name}: {state}")
            continue
        cmd = command(data, item, extra)
        print("$ " + " ".join(cmd[1:]), flush=True)
        rc = subprocess.call(cmd, cwd=ROOT)
        if rc:
            print(f"{item.split}/{item.name}: exit code {rc}; re-run the same command to continue", file=sys.stderr)
            return rc
    return 0


def cli(argv: list[str] | None = None) -> int:
    """``main`` with simgrasp's one-line errors (a dataset too small to split, a damaged checkpoint)."""
    from simgrasp.errors import SimgraspError

    try:
        return main(argv)
    except SimgraspError as exc:
        print(f"train_models: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(cli())
