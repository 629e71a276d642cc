"""Training of the grasp networks (paper 4.3-4.4).

Adam at ``lr`` (1e-3), the learning rate halved every ``lr_step`` epochs
(default: half the epochs, as the paper's 55 of 110), the smooth-L1 loss of
eqs. 5-9 plus one on Q (:mod:`simgrasp.nets.losses`).  A seeded split
(:func:`simgrasp.data.splits.split_indices`, image- or object-wise) gives
train / val / test folds: augmentation on train only, validation each epoch
without augmentation (loss and rectangle-metric accuracy, which picks
``best.pt``), the test fold never touched (``simgrasp eval`` scores it).

Reproducible: the weights are initialised from ``seed``, each epoch's
shuffling from ``(seed, epoch)`` and each sample's augmentation from
``(seed, epoch, sample)``, so the same seed gives the same weights (on the
same CPU and thread count), whatever the number of loader workers, and a
resumed run continues exactly as an uninterrupted one would.

Run folder: ``last.pt`` (weights + optimizer/scheduler state, written
atomically after every epoch), ``best.pt`` (best validation accuracy),
``log.csv`` (one row per epoch) and ``config.json``.
"""
from __future__ import annotations

import csv
import inspect
import json
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader

from simgrasp.data import open_dataset
from simgrasp.data.splits import dataset_split
from simgrasp.errors import SimgraspError
from simgrasp.nets.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from simgrasp.nets.evaluate import evaluate_net, label_jaw_length
from simgrasp.nets.losses import MASKS, Q_LOSSES, grasp_loss
from simgrasp.nets.registry import ModelConfig, build_model

LOG_FIELDS = ["epoch", "lr", "train_loss", "train_q", "train_cos", "train_sin", "train_width", "val_loss",
              "val_acc", "best", "seconds"]


@dataclass
class TrainConfig:
    """Everything that decides a training run (stored in ``config.json`` and every checkpoint)."""

    data: str
    out: str
    model: str = "edinet"
    input_mode: str = "rgbd"
    variant: str | None = None
    heads: str = "linear"  # linear (published GG-CNN / GR-ConvNet) | bounded (sigmoid/tanh)
    size: int = 224
    epochs: int = 20
    batch_size: int = 8
    lr: float = 1e-3
    lr_step: int | None = None  # None -> max(epochs // 2, 1)
    lr_gamma: float = 0.5
    seed: int = 0
    split: str = "image"
    fractions: tuple[float, float, float] = (0.8, 0.1, 0.1)
    augment: bool = True
    q_loss: str = "smooth_l1"
    loss_mask: str = "all"  # pixels of the angle/width losses: all | region (see simgrasp.nets.losses)
    depth: str | None = None  # reader's depth: Jacquard perfect|stereo, Cornell auto|tiff|pcd; None: its default
    object_map: str | None = None  # Cornell only: image -> object file for object-wise splits
    width_scale: float | None = None  # None -> size / 2 (PreprocessConfig's default)
    region_frac: float | None = None  # None -> the paper's 1/4
    workers: int = 0
    threads: int | None = None  # torch threads; None leaves torch's setting
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.fractions = tuple(float(f) for f in self.fractions)
        if self.epochs < 1 or self.batch_size < 1 or self.lr <= 0:
            raise SimgraspError("--epochs and --batch-size must be >= 1 and --lr > 0")
        if self.lr_step is None:
            self.lr_step = max(self.epochs // 2, 1)
        if self.q_loss not in Q_LOSSES:
            raise SimgraspError(f"q_loss must be one of {Q_LOSSES}, got {self.q_loss!r}")
        if self.loss_mask not in MASKS:
            raise SimgraspError(f"loss_mask must be one of {MASKS}, got {self.loss_mask!r}")
        if self.split not in ("image", "object"):
            raise SimgraspError(f"--split must be 'image' or 'object', got {self.split!r}")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["fractions"] = list(self.fractions)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> TrainConfig:
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in known})


def default_depth(data: str) -> str | None:
    """The depth to train on when none is named: the noisy one of a simgrasp dataset made with noise.

    ``simgrasp dataset generate`` writes perfect and noisy ("stereo") depth;
    networks train on the noisy one so that they do not learn from perfect
    depth and the invalid-depth handling of preprocessing is exercised
    (issue 6).  Other datasets keep their reader's default.
    """
    p = Path(data) / "manifest.json"
    try:
        man = json.loads(p.read_text()) if p.is_file() else None
    except (OSError, ValueError):
        return None
    cfg = man.get("config") if isinstance(man, dict) else None
    if isinstance(cfg, dict) and cfg.get("noise") and "generator_version" in man:
        return "stereo"
    return None


def _decode_defaults() -> dict:
    """The decoding settings in force now, frozen into the checkpoint so evaluation cannot drift."""
    from simgrasp.grasp.decode import decode

    sig = inspect.signature(decode)
    return {k: p.default for k, p in sig.parameters.items()
            if p.default is not inspect.Parameter.empty and k != "n_grasps"}


def _git_commit() -> str | None:
    import simgrasp

    try:
        r = subprocess.run(["git", "-C", str(simgrasp.ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                           text=True, timeout=5)
        return r.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def _dataset_manifest(root: Path) -> dict | None:
    p = root / "manifest.json"
    try:
        man = json.loads(p.read_text()) if p.is_file() else None
    except (OSError, ValueError):
        return None
    if isinstance(man, dict):
        # The per-scene list is in the dataset folder; a checkpoint needs the seed, config and totals.
        man = {k: v for k, v in man.items() if k != "scenes"}
    return man


def _epoch_generator(seed: int, epoch: int) -> torch.Generator:
    return torch.Generator().manual_seed(int(np.random.SeedSequence([seed, epoch]).generate_state(1)[0]))


@dataclass
class TrainResult:
    out: Path
    epochs_done: int
    best_val_acc: float
    log: list[dict]


def train(cfg: TrainConfig, resume: bool = False, progress: bool = True, command: str | None = None) -> TrainResult:
    """Train (or resume) a run into ``cfg.out``; returns the run folder and its log."""
    from simgrasp.data.dataset import GraspDataset
    from simgrasp.data.preprocess import PreprocessConfig
    if cfg.threads:
        torch.set_num_threads(int(cfg.threads))
    if cfg.depth is None:
        cfg.depth = default_depth(cfg.data)
    out = Path(cfg.out)
    last = out / "last.pt"
    if last.exists() and not resume:
        raise SimgraspError(f"{out} already holds a run (last.pt); pass --resume to continue it or choose another --out")
    if resume and not last.exists():
        raise SimgraspError(f"--resume: no {last} to resume from")

    model_cfg = ModelConfig(name=cfg.model, input_mode=cfg.input_mode, variant=cfg.variant, heads=cfg.heads)
    reader = open_dataset(cfg.data, cfg.depth, cfg.object_map)
    folds = dataset_split(reader, cfg.split, cfg.fractions, cfg.seed)
    pre_kw = {"mode": cfg.input_mode, "output_size": cfg.size, "width_scale": cfg.width_scale}
    if cfg.region_frac is not None:
        pre_kw["region_frac"] = cfg.region_frac
    pre = PreprocessConfig(**pre_kw)
    train_ds = GraspDataset(reader, folds["train"], pre, augment=cfg.augment, seed=cfg.seed)
    val_ds = GraspDataset(reader, folds["val"], pre, augment=False)

    torch.manual_seed(cfg.seed)
    net = build_model(model_cfg)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    sched = torch.optim.lr_scheduler.StepLR(opt, step_size=cfg.lr_step, gamma=cfg.lr_gamma)
    start, best_acc, best_loss, log, wall = 0, -1.0, float("inf"), [], 0.0
    command = command or " ".join(sys.argv)
    resumed_with: list[str] = []
    if resume:
        ck = load_checkpoint(last)
        prev = TrainConfig.from_dict(ck.provenance.get("train_config", {}))
        mine, theirs = cfg.to_dict(), prev.to_dict()
        # epochs may grow; the lr schedule stays the one fixed when the run started
        free = ("epochs", "lr_step", "out", "workers", "threads", "data")
        diff = [k for k in mine if k not in free and mine[k] != theirs.get(k)]
        if diff:
            raise SimgraspError(f"--resume: settings differ from the run in {out}: {', '.join(diff)}")
        cfg.lr_step = prev.lr_step
        net.load_state_dict(ck.state_dict)
        tr = ck.training or {}
        opt.load_state_dict(tr["optimizer"])
        sched.load_state_dict(tr["scheduler"])
        start, best_acc, best_loss = int(tr["epoch"]), float(tr["best_acc"]), float(tr["best_loss"])
        wall = float(ck.provenance.get("wall_seconds", 0.0))
        resumed_with = list(ck.provenance.get("resumed_with", [])) + [command]
        command = ck.provenance.get("command", command)  # the command that started the run
        log = _read_log(out / "log.csv")[:start]
        if start >= cfg.epochs:
            raise SimgraspError(f"--resume: {out} has already trained {start} of {cfg.epochs} epochs "
                                f"(raise --epochs to train longer)")
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(json.dumps(cfg.to_dict(), indent=2))

    provenance = {
        "train_config": cfg.to_dict(),
        "command": command,
        "resumed_with": resumed_with,
        "dataset": str(Path(cfg.data).resolve()),
        "dataset_manifest": _dataset_manifest(Path(cfg.data)),
        "n_samples": len(reader),
        "split": {"mode": cfg.split, "fractions": list(cfg.fractions), "seed": cfg.seed, "depth": cfg.depth,
                  "object_map": cfg.object_map,
                  "counts": {k: len(v) for k, v in folds.items()},
                  "test_ids": [reader.sample_ids[i] for i in folds["test"]]},
        "seed": cfg.seed,
        "git_commit": _git_commit(),
        "torch": str(torch.__version__),
    }
    base = dict(model=model_cfg, input_size=cfg.size, preprocess=pre.to_dict(),
                target={"region_frac": pre.region_frac, "width_scale": pre.width_scale, "q_loss": cfg.q_loss,
                        "loss_mask": cfg.loss_mask},
                decode={**_decode_defaults(), "jaw_length": label_jaw_length(train_ds)})

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=cfg.epochs * len(range(0, len(train_ds), cfg.batch_size)), initial=start *
                   len(range(0, len(train_ds), cfg.batch_size)), unit="batch", desc=f"train {cfg.model}", dynamic_ncols=True)
    try:
        for epoch in range(start, cfg.epochs):
            t0 = time.perf_counter()
            train_ds.set_epoch(epoch)
            loader = DataLoader(train_ds, batch_size=cfg.batch_size, shuffle=True, num_workers=cfg.workers,
                                generator=_epoch_generator(cfg.seed, epoch))
            net.train()
            sums, n = {"loss": 0.0, "q": 0.0, "cos": 0.0, "sin": 0.0, "width": 0.0}, 0
            for batch in loader:
                pred = net(batch["x"])
                loss, parts = grasp_loss(pred, batch, cfg.q_loss, cfg.loss_mask)
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                k = len(batch["x"])
                n += k
                sums["loss"] += float(loss.detach()) * k
                for name, v in parts.items():
                    sums[name] += v * k
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(epoch=epoch + 1, loss=f"{sums['loss'] / n:.4f}")
            lr = opt.param_groups[0]["lr"]
            sched.step()
            val = evaluate_net(net, val_ds, base["decode"], batch_size=cfg.batch_size, with_loss=True,
                               q_loss=cfg.q_loss, loss_mask=cfg.loss_mask)
            acc = val.accuracy[0.25]
            improved = acc > best_acc or (acc == best_acc and val.loss < best_loss)
            if improved:
                best_acc, best_loss = acc, val.loss
            wall += time.perf_counter() - t0
            row = {"epoch": epoch + 1, "lr": lr, "train_loss": sums["loss"] / n, "train_q": sums["q"] / n,
                   "train_cos": sums["cos"] / n, "train_sin": sums["sin"] / n, "train_width": sums["width"] / n,
                   "val_loss": val.loss, "val_acc": acc, "best": int(improved),
                   "seconds": time.perf_counter() - t0}
            log.append(row)
            provenance.update(epochs=epoch + 1, wall_seconds=wall,
                              metrics={"val_acc_0.25": acc, "val_loss": val.loss, "best_val_acc_0.25": best_acc,
                                       "train_loss": row["train_loss"]})
            if improved:
                save_checkpoint(out / "best.pt", Checkpoint(state_dict=net.state_dict(), provenance=dict(provenance),
                                                            **base))
            training = {"optimizer": opt.state_dict(), "scheduler": sched.state_dict(), "epoch": epoch + 1,
                        "best_acc": best_acc, "best_loss": best_loss}
            _write_log(out / "log.csv", log)
            save_checkpoint(last, Checkpoint(state_dict=net.state_dict(), provenance=dict(provenance),
                                             training=training, **base))
            if bar is not None:
                bar.write(f"epoch {epoch + 1}/{cfg.epochs}: train loss {row['train_loss']:.4f}, "
                          f"val loss {val.loss:.4f}, val acc@0.25 {100 * acc:.1f}%" + (" *" if improved else ""))
    finally:
        if bar is not None:
            bar.close()
    return TrainResult(out=out, epochs_done=len(log), best_val_acc=best_acc, log=log)


def _write_log(path: Path, rows: list[dict]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=LOG_FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    tmp.replace(path)


def _read_log(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: (float(v) if k not in ("epoch", "best") else int(v)) for k, v in r.items()} for r in rows]
