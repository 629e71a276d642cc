"""Training of the grasp networks (paper 4.3-4.4).

The recipe (issue 14): a sample budget (``samples`` presentations, default
:data:`DEFAULT_SAMPLES`, from which the epochs follow) unless ``epochs`` is
given; the angle and width losses weighted so that the grasp regions carry
half of them (``loss_mask="balanced"``, :mod:`simgrasp.nets.losses`); the
width map in units of the hand's 80 mm maximum opening
(:mod:`simgrasp.nets.width_unit`); ``best.pt`` chosen on the validation
width-aware accuracy (``select``), not the Jaccard accuracy alone.  The old
recipe is ``--epochs N --loss-mask all --width-unit half_size --select acc``,
and a config read back without these keys (a run begun before them) takes
those old values (:data:`LEGACY`).

Adam at ``lr`` (1e-3), the learning rate halved every ``lr_step`` epochs
(default: half the epochs, as the paper's 55 of 110), the smooth-L1 loss of
eqs. 5-9 plus one on Q (:mod:`simgrasp.nets.losses`).  A seeded split
(:func:`simgrasp.data.splits.split_indices`, image- or object-wise) gives
train / val / test folds: augmentation on train only, validation each epoch
without augmentation (loss, rectangle-metric and width-aware accuracy,
width error; ``select`` says which picks ``best.pt``), the test fold never
touched (``simgrasp eval`` scores it).

Reproducible: the weights are initialised from ``seed``, each epoch's
shuffling from ``(seed, epoch)`` and each sample's augmentation from
``(seed, epoch, sample)``, so the same seed gives the same weights (on the
same CPU and thread count), whatever the number of loader workers, and a
resumed run continues exactly as an uninterrupted one would.

Run folder: ``last.pt`` (weights + optimizer/scheduler state, written
atomically after every epoch), ``best.pt`` (best validation score),
``log.csv`` (one row per epoch), ``curve.json`` and ``curve.png`` (the
training curve, :mod:`simgrasp.nets.curve`) and ``config.json``.  Running the
same command again resumes from ``last.pt`` (an interruption loses at most
the epoch in progress).
"""

from __future__ import annotations

import csv
import json
import math
import os
import platform
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch
from torch import nn
from torch.utils.data import DataLoader, RandomSampler, Sampler
from tqdm import tqdm

import simgrasp
from simgrasp.data import dataset_fingerprint, dataset_manifest, default_depth, open_dataset
from simgrasp.data.cache import CachedReader
from simgrasp.data.dataset import GraspDataset
from simgrasp.data.preprocess import PreprocessConfig
from simgrasp.data.splits import dataset_split
from simgrasp.errors import SimgraspError
from simgrasp.grasp.decode import DecodeSettings
from simgrasp.limits import DEFAULT_TRAIN_CACHE_MB
from simgrasp.nets.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from simgrasp.nets.curve import plot_curve, write_curve_json
from simgrasp.nets.evaluate import evaluate_net, label_jaw_length
from simgrasp.nets.losses import MASKS, Q_LOSSES, grasp_loss
from simgrasp.nets.registry import ModelConfig, build_model
from simgrasp.nets.width_unit import WIDTH_UNITS, resolve_width_scale
from simgrasp.policy_catalog import architectures
from simgrasp.runner import warn
from simgrasp.runner.cpu import cpu_isa, cpu_model

LOG_FIELDS = [
    "epoch",
    "samples_seen",
    "lr",
    "train_loss",
    "train_q",
    "train_cos",
    "train_sin",
    "train_width",
    "val_loss",
    "val_acc",
    "val_acc_width",
    "val_width_err",
    "best",
    "seconds",
    "cpu_seconds",
]
_INT_FIELDS = ("epoch", "best", "samples_seen")

#: Presentations (training samples seen, augmented) of a run when neither --samples nor --epochs is given.
#: 100 k is issue 14's minimum (GR-ConvNet's published recipe sees about 400 k): for EDINet-RGBD at 224 px on
#: data/sim2k, 1.22 h wall on this project's 2-core CPU with --precision bf16 (63 epochs of 1,598 samples; fp32
#: NCHW about 2.5x longer per step, benchmarks/bench_train_step.md).
DEFAULT_SAMPLES = {"edinet": 100_000, "ggcnn": 100_000, "grconvnet": 100_000}
#: How best.pt is chosen: width-aware accuracy at 0.25 (ties: lower width error), mean relative width
#: error (ties: higher width-aware accuracy), or the paper's Jaccard accuracy (ties: lower val loss).
SELECT = ("width_acc", "width_err", "acc")
#: Forward-pass precision of training (TrainConfig.precision): ``auto`` is bf16 where the CPU computes it
#: natively (:func:`native_bf16`) and fp32 elsewhere, both channels-last; the run records what it chose.
PRECISIONS = ("auto", "fp32", "bf16")
#: Training steps between two writes of the resumable state (``last.pt``) within an epoch: about a minute
#: of EDINet at 224 px on a 2-core CPU; every epoch's end writes it too.
DEFAULT_SAVE_EVERY = 200
#: Values of keys a config written before they existed had in effect (the old recipe).
LEGACY = {"width_unit": "half_size", "select": "acc", "samples": None, "precision": "fp32", "channels": None}
#: Settings a resumed run may change: the budget, where things are, how the machine runs it.
FREE = ("epochs", "samples", "lr_step", "out", "workers", "threads", "data", "cache_mb", "save_every")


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
    epochs: int | None = None  # None -> from the sample budget
    samples: int | None = None  # presentations; None -> DEFAULT_SAMPLES[model] (when epochs is None too)
    batch_size: int = 8
    lr: float = 1e-3
    lr_step: int | None = None  # None -> max(epochs // 2, 1)
    lr_gamma: float = 0.5
    seed: int = 0
    split: str = "image"
    fractions: tuple[float, ...] = (0.8, 0.1, 0.1)  # train/val/test: three, checked by the split
    augment: bool = True
    q_loss: str = "smooth_l1"
    loss_mask: str = "balanced"  # pixels of the angle/width losses: balanced | region | all (simgrasp.nets.losses)
    depth: str | None = None  # reader's depth: Jacquard perfect|stereo, Cornell auto|tiff|pcd; None: its default
    object_map: str | None = None  # Cornell only: image -> object file for object-wise splits
    width_scale: float | None = None  # px mapped to 1.0; None -> from width_unit
    width_unit: str = "auto"  # auto | max_opening | half_size (simgrasp.nets.width_unit)
    select: str = "width_acc"  # how best.pt is chosen (SELECT)
    region_frac: float | None = None  # None -> the paper's 1/4
    workers: int = 0
    threads: int | None = None  # torch threads; None leaves torch's setting
    cache_mb: int = DEFAULT_TRAIN_CACHE_MB  # decoded images kept in memory (simgrasp.data.cache); 0: none
    # auto, fp32, or bf16 autocast of the forward pass (weights, optimizer and losses stay fp32): on a CPU with
    # AMX / AVX512-BF16 an EDINet step is about 2x faster again than fp32 (both channels-last); auto picks it there
    precision: str = "auto"
    channels: int | None = None  # base channels of an architecture that offers a choice (GR-ConvNet: 16 or 32)
    save_every: int = DEFAULT_SAVE_EVERY  # steps between writes of the resumable state within an epoch; 0: none
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.fractions = tuple(float(f) for f in self.fractions)
        if (self.epochs is not None and self.epochs < 1) or self.batch_size < 1 or self.lr <= 0:
            raise SimgraspError("--epochs and --batch-size must be >= 1 and --lr > 0")
        if self.samples is not None and self.samples < 1:
            raise SimgraspError(f"--samples must be >= 1, got {self.samples}")
        if self.epochs is not None and self.lr_step is None:
            self.lr_step = max(self.epochs // 2, 1)
        if self.select not in SELECT:
            raise SimgraspError(f"select must be one of {SELECT}, got {self.select!r}")
        if self.width_unit not in WIDTH_UNITS:
            raise SimgraspError(f"width_unit must be one of {WIDTH_UNITS}, got {self.width_unit!r}")
        if self.q_loss not in Q_LOSSES:
            raise SimgraspError(f"q_loss must be one of {Q_LOSSES}, got {self.q_loss!r}")
        if self.loss_mask not in MASKS:
            raise SimgraspError(f"loss_mask must be one of {MASKS}, got {self.loss_mask!r}")
        if self.precision not in PRECISIONS:
            raise SimgraspError(f"precision must be one of {PRECISIONS}, got {self.precision!r}")
        if self.split not in ("image", "object"):
            raise SimgraspError(f"--split must be 'image' or 'object', got {self.split!r}")
        if self.save_every < 0:
            raise SimgraspError(f"--save-every must be >= 0 steps, got {self.save_every}")
        if self.channels is not None:
            arch = architectures().get(self.model)
            options = arch.channel_options if arch is not None else ()
            if not options:
                with_options = ", ".join(a.name for a in architectures().values() if a.channel_options)
                raise SimgraspError(f"--channels applies to {with_options} only, not {self.model}")

    def model_config(self) -> ModelConfig:
        """The architecture this run trains (``channels`` is its ``base``)."""
        return ModelConfig(
            name=self.model, input_mode=self.input_mode, variant=self.variant, heads=self.heads, base=self.channels
        )

    def to_dict(self) -> dict:
        d = asdict(self)
        d["fractions"] = list(self.fractions)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> TrainConfig:
        known = {f.name for f in fields(cls)}
        return cls(**{**LEGACY, **{k: v for k, v in d.items() if k in known}})

    def budget_epochs(self, n_train: int) -> int:
        """The epochs of this run: ``epochs`` when given, else the sample budget over ``n_train`` images."""
        if self.epochs is not None:
            return int(self.epochs)
        budget = self.samples if self.samples is not None else DEFAULT_SAMPLES.get(self.model, 100_000)
        return max(1, math.ceil(budget / max(n_train, 1)))


def _git_commit() -> str | None:
    try:
        r = subprocess.run(
            ["git", "-C", str(simgrasp.ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5
        )
        return r.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def train_step(
    net: nn.Module,
    opt: torch.optim.Optimizer,
    batch: dict[str, torch.Tensor],
    q_loss: str,
    loss_mask: str,
    bf16: bool = False,
) -> tuple[torch.Tensor, dict[str, float]]:
    """One optimisation step: the forward pass (bf16 autocast if asked), the recipe's loss in fp32, backward,
    the optimizer's step.  Training and benchmarks/bench_train_step.py time the same code."""
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
        pred = net(batch["x"])
    loss, parts = grasp_loss({k: v.float() for k, v in pred.items()}, batch, q_loss, loss_mask)
    opt.zero_grad(set_to_none=True)
    loss.backward()
    opt.step()
    return loss, parts


def native_bf16() -> bool:
    """Whether this CPU computes bf16 in hardware (AMX tiles or AVX512-BF16).  Elsewhere torch emulates
    it: on an AVX2-only CPU a bf16 training step was 5-12x slower than fp32 (benchmarks/bench_train_step-avx2.md)."""
    cpu = torch.cpu  # torch's own CPU-feature probes; private, hence the guard
    probes = [getattr(cpu, name, None) for name in ("_is_amx_tile_supported", "_is_avx512_bf16_supported")]
    return any(bool(p()) for p in probes if callable(p))


def _plain_state(net: nn.Module) -> dict[str, torch.Tensor]:
    """The state_dict with contiguous (NCHW) tensors: training runs channels-last, checkpoints do not show it."""
    return {k: v.contiguous() for k, v in net.state_dict().items()}


def _epoch_generator(seed: int, epoch: int) -> torch.Generator:
    return torch.Generator().manual_seed(int(np.random.SeedSequence([seed, epoch]).generate_state(1)[0]))


def _machine() -> dict:
    """Where the run trained, for the model card's training cost."""
    return {
        "node": platform.node(),
        "machine": platform.machine(),
        "processor": platform.processor() or None,
        "cpus": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "device": "cpu",
        "cpu": cpu_model(),
        "isa": cpu_isa(),
        "python": platform.python_version(),
    }


#: What tells one kind of machine from another in a run's cost (provenance ``machines``): the CPU and
#: its instruction set decide the speed (and, with ``--precision``, whether bf16 is native), the cores
#: and torch threads how much of it the run had.
MACHINE_KIND = ("cpu", "isa", "cpus", "torch_threads")


def _tally(machines: list[dict], machine: dict, epoch_cpu: float) -> list[dict]:
    """``machines`` (provenance ``machines``: each kind of machine that trained the run, its epochs and CPU
    seconds) with one epoch of ``epoch_cpu`` CPU s on ``machine`` added.  An epoch counts whole to the
    machine that finished it (the part of it done before a resume, elsewhere, included)."""
    kind = {k: machine.get(k) for k in MACHINE_KIND}
    out = [dict(m) for m in machines]
    for m in out:
        if {k: m.get(k) for k in MACHINE_KIND} == kind:
            m["epochs"] += 1
            m["cpu_seconds"] += epoch_cpu
            return out
    return out + [{**kind, "epochs": 1, "cpu_seconds": epoch_cpu}]


def _score(select: str, val) -> tuple[float, float]:
    """(primary, secondary) validation score of ``select``, both larger-is-better."""
    werr = val.mean_width_err
    werr = -werr if math.isfinite(werr) else -math.inf
    if select == "width_acc":
        return val.accuracy_width[0.25], werr
    if select == "width_err":
        return werr, val.accuracy_width[0.25]
    return val.accuracy[0.25], -val.loss


@dataclass
class TrainResult:
    out: Path
    epochs_done: int
    best_val_acc: float  # the paper's accuracy at 0.25 of the selected epoch
    log: list[dict]
    best_score: tuple[float, float] | None = None  # the selection score of best.pt (see ``select``)


def train(
    cfg: TrainConfig, resume: bool | None = None, progress: bool = True, command: str | None = None
) -> TrainResult:
    """Train (or resume) a run into ``cfg.out``; returns the run folder and its log.

    ``resume``: None (the default) continues the run in ``cfg.out`` when it
    holds one and starts one otherwise, so re-running an interrupted command
    picks up where it stopped; True requires a run to continue; False refuses
    a folder that holds one.
    """
    if cfg.threads:
        torch.set_num_threads(int(cfg.threads))
    if cfg.depth is None:
        cfg.depth = default_depth(cfg.data)
    out = Path(cfg.out)
    last = out / "last.pt"
    auto = resume is None
    if auto:
        resume = last.exists()
    if last.exists() and not resume:
        raise SimgraspError(
            f"{out} already holds a run (last.pt); re-run without --fresh to continue it or choose another --out"
        )
    if resume and not last.exists():
        raise SimgraspError(f"--resume: no {last} to resume from")

    ck = load_checkpoint(last) if resume else None
    prev = TrainConfig.from_dict(ck.provenance.get("train_config", {})) if ck is not None else None
    asked = cfg.precision
    if cfg.precision == "auto":  # a resumed run keeps the precision it began with, on any machine
        cfg.precision = prev.precision if prev is not None else ("bf16" if native_bf16() else "fp32")
    if cfg.precision == "bf16" and not native_bf16():
        # not switched to fp32 behind the user's back: precision is part of the run (its weights differ)
        warn(
            "precision bf16 on a CPU without AMX or AVX512-BF16: torch emulates bf16, 5-12x slower than "
            "fp32 on the AVX2 CPU of benchmarks/bench_train_step-avx2.md; --precision fp32 trains faster, to other weights"
        )
    model_cfg = cfg.model_config()
    reader = open_dataset(cfg.data, cfg.depth, cfg.object_map)
    if cfg.cache_mb > 0 and cfg.workers == 0:  # (a loader worker process would fill its own copy)
        reader = CachedReader(reader, cfg.cache_mb * 2**20)
    folds = dataset_split(reader, cfg.split, cfg.fractions, cfg.seed)
    pre_kw: dict[str, Any] = {"mode": cfg.input_mode, "output_size": cfg.size}
    if cfg.region_frac is not None:
        pre_kw["region_frac"] = cfg.region_frac
    width_scale: float | None  # None: PreprocessConfig's default
    if ck is not None:  # the unit the run began with, whatever the code's default is now
        width_scale, width_rec = float(cast(float, ck.pre.width_scale)), dict(ck.target.get("width_unit_record", {}))
    else:
        width_scale, width_rec = resolve_width_scale(cfg.width_unit, cfg.width_scale, reader, pre_kw)
    pre = PreprocessConfig(**pre_kw, width_scale=width_scale)
    train_ds = GraspDataset(reader, folds["train"], pre, augment=cfg.augment, seed=cfg.seed)
    val_ds = GraspDataset(reader, folds["val"], pre, augment=False)

    torch.manual_seed(cfg.seed)
    # layout only: ~1.8x on this CPU.  Module.to takes memory_format (torch parses it at run time); the stubs omit it
    net = build_model(model_cfg).to(memory_format=torch.channels_last)  # type: ignore[call-overload]
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    epochs = cfg.budget_epochs(len(train_ds))
    if prev is not None:  # the lr schedule stays the one fixed when the run started
        cfg.lr_step = prev.lr_step
    if cfg.lr_step is None:  # a sample budget: halve at half the epochs, as with --epochs
        cfg.lr_step = max(epochs // 2, 1)
    sched = torch.optim.lr_scheduler.StepLR(opt, step_size=cfg.lr_step, gamma=cfg.lr_gamma)
    start, best_acc, log, wall, cpu = 0, -1.0, [], 0.0, 0.0
    best_score: tuple[float, float] = (-math.inf, -math.inf)
    command = command or " ".join(sys.argv)
    resumed_with: list[str] = []
    machines: list[dict] = []  # each kind of machine that trained this run: its epochs and CPU seconds
    precision = {"chosen": cfg.precision, "asked": asked, "native_bf16": native_bf16()}
    step0, part = 0, {}  # batches of epoch ``start`` done, and that epoch's sums and times so far
    if ck is not None and prev is not None:
        mine, theirs = cfg.to_dict(), prev.to_dict()
        # the budget may grow; the lr schedule stays the one fixed when the run started
        diff = [k for k in mine if k not in FREE and mine[k] != theirs.get(k)]
        if diff:
            raise SimgraspError(
                f"resuming {out}: settings differ from the run there: {', '.join(diff)} "
                f"(choose another --out for a new run)"
            )
        net.load_state_dict(ck.state_dict)
        net.to(memory_format=torch.channels_last)
        tr = ck.training or {}
        opt.load_state_dict(tr["optimizer"])
        sched.load_state_dict(tr["scheduler"])
        start, best_acc = int(tr["epoch"]), float(tr["best_acc"])
        step0 = int(tr.get("step", 0))
        if step0:
            part = {k: tr[k] for k in ("sums", "n", "epoch_wall", "epoch_cpu")}
        if "rng" in tr:  # (a state written before RNG states were kept: nothing in training draws from it)
            torch.set_rng_state(tr["rng"])
        precision = dict(ck.provenance.get("precision", precision))
        # a run begun before selection scores were stored selected on accuracy, then lower val loss
        best_score = tuple(tr["best_score"]) if "best_score" in tr else (best_acc, -float(tr["best_loss"]))
        wall = float(ck.provenance.get("wall_seconds", 0.0))
        cpu = float(ck.provenance.get("cpu_seconds", 0.0))
        machines = [dict(m) for m in ck.provenance.get("machines", [])]
        if not machines and start:
            # a run begun before machines were kept: only the last machine to write it is known, so its
            # epochs so far are counted to that machine and marked as such
            seen = {k: (ck.provenance.get("machine") or {}).get(k) for k in MACHINE_KIND}
            machines = [{**seen, "epochs": start, "cpu_seconds": cpu, "last_writer_only": True}]
        resumed_with = list(ck.provenance.get("resumed_with", [])) + [command]
        command = ck.provenance.get("command", command)  # the command that started the run
        # the checkpoint's curve at full precision (log.csv rounds to 6 digits); a run from before it: the csv
        log = [dict(r) for r in ck.provenance.get("curve", [])][:start] or _read_log(out / "log.csv")[:start]
        if start >= epochs and auto and not step0:  # re-running a finished command: nothing left to do
            return TrainResult(out=out, epochs_done=start, best_val_acc=best_acc, log=log, best_score=best_score)
        if start >= epochs:
            raise SimgraspError(
                f"--resume: {out} has already trained {start} of {epochs} epochs "
                f"(raise --epochs or --samples to train longer)"
            )

    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(json.dumps(portable_config(cfg), indent=2))

    here = _machine()
    provenance = {
        "train_config": portable_config(cfg),
        "command": command,
        "resumed_with": resumed_with,
        "precision": precision,
        "dataset": portable_path(cfg.data),
        "dataset_manifest": dataset_manifest(Path(cfg.data)),
        "dataset_fingerprint": dataset_fingerprint(Path(cfg.data)),
        "n_samples": len(reader),
        "split": {
            "mode": cfg.split,
            "fractions": list(cfg.fractions),
            "seed": cfg.seed,
            "depth": cfg.depth,
            "object_map": cfg.object_map,
            "counts": {k: len(v) for k, v in folds.items()},
            "test_ids": [reader.sample_ids[i] for i in folds["test"]],
        },
        "seed": cfg.seed,
        "git_commit": _git_commit(),
        "torch": str(torch.__version__),
        "machine": here,
        "planned_epochs": epochs,
    }
    base: dict[str, Any] = dict(
        model=model_cfg,
        input_size=cfg.size,
        preprocess=pre,
        target={"q_loss": cfg.q_loss, "loss_mask": cfg.loss_mask, "width_unit_record": width_rec},
        decode={**DecodeSettings().to_dict(), "jaw_length": label_jaw_length(train_ds)},
    )

    n_batches = len(range(0, len(train_ds), cfg.batch_size))
    training: dict[str, Any] = {}

    def save_state(epoch_done: int, step: int, extra: dict) -> None:
        """``last.pt``: the weights, optimiser, scheduler, RNG and where the run is (atomic)."""
        training.update(
            optimizer=opt.state_dict(),
            scheduler=sched.state_dict(),
            epoch=epoch_done,
            step=step,
            rng=torch.get_rng_state(),
            best_acc=best_acc,
            best_loss=0.0,
            best_score=list(best_score),
            **extra,
        )
        state = Checkpoint(state_dict=_plain_state(net), provenance=dict(provenance), training=dict(training), **base)
        save_checkpoint(last, state)

    bar = None
    if progress:
        bar = tqdm(
            total=epochs * n_batches,
            initial=start * n_batches + step0,
            unit="batch",
            desc=f"train {cfg.model}",
            dynamic_ncols=True,
        )
    try:
        for epoch in range(start, epochs):
            skip = step0 if epoch == start else 0
            t0, c0 = time.perf_counter(), time.process_time()
            wall0, cpu0 = (float(part["epoch_wall"]), float(part["epoch_cpu"])) if skip else (0.0, 0.0)
            train_ds.set_epoch(epoch)
            gen = _epoch_generator(cfg.seed, epoch)
            # DataLoader(shuffle=True, generator=gen) spelled out, so that a resumed epoch skips the batches done
            sampler = _Skipping(RandomSampler(train_ds, generator=gen), skip * cfg.batch_size)
            loader = DataLoader(
                train_ds, batch_size=cfg.batch_size, sampler=sampler, num_workers=cfg.workers, generator=gen
            )
            net.train()
            sums, n = {"loss": 0.0, "q": 0.0, "cos": 0.0, "sin": 0.0, "width": 0.0}, 0
            if skip:
                sums, n = {k: float(v) for k, v in part["sums"].items()}, int(part["n"])
            for done, batch in enumerate(loader, start=skip + 1):
                batch["x"] = batch["x"].contiguous(memory_format=torch.channels_last)
                loss, parts = train_step(net, opt, batch, cfg.q_loss, cfg.loss_mask, cfg.precision == "bf16")
                k = len(batch["x"])
                n += k
                sums["loss"] += float(loss.detach()) * k
                for name, v in parts.items():
                    sums[name] += v * k
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(epoch=epoch + 1, loss=f"{sums['loss'] / n:.4f}")
                if cfg.save_every and done < n_batches and (epoch * n_batches + done) % cfg.save_every == 0:
                    times = {
                        "epoch_wall": wall0 + time.perf_counter() - t0,
                        "epoch_cpu": cpu0 + time.process_time() - c0,
                    }
                    save_state(epoch, done, {"sums": dict(sums), "n": n, **times})
            lr = opt.param_groups[0]["lr"]
            sched.step()
            val = evaluate_net(
                net,
                val_ds,
                base["decode"],
                batch_size=cfg.batch_size,
                with_loss=True,
                q_loss=cfg.q_loss,
                loss_mask=cfg.loss_mask,
            )
            acc = val.accuracy[0.25]
            score = _score(cfg.select, val)
            improved = score > best_score
            if improved:
                best_score, best_acc = score, acc
            epoch_wall, epoch_cpu = wall0 + time.perf_counter() - t0, cpu0 + time.process_time() - c0
            wall += epoch_wall
            cpu += epoch_cpu
            row = {
                "epoch": epoch + 1,
                "samples_seen": (epoch + 1) * len(train_ds),
                "lr": lr,
                "train_loss": sums["loss"] / n,
                "train_q": sums["q"] / n,
                "train_cos": sums["cos"] / n,
                "train_sin": sums["sin"] / n,
                "train_width": sums["width"] / n,
                "val_loss": val.loss,
                "val_acc": acc,
                "val_acc_width": val.accuracy_width[0.25],
                "val_width_err": val.mean_width_err,
                "best": int(improved),
                "seconds": epoch_wall,
                "cpu_seconds": epoch_cpu,
            }
            log.append(row)
            machines = _tally(machines, here, epoch_cpu)
            provenance.update(
                machines=machines,
                epochs=epoch + 1,
                wall_seconds=wall,
                cpu_seconds=cpu,
                samples_seen=row["samples_seen"],
                curve=[dict(r) for r in log],
                metrics={
                    "val_acc_0.25": acc,
                    "val_acc_width_0.25": row["val_acc_width"],
                    "val_width_err": row["val_width_err"],
                    "val_loss": val.loss,
                    "best_val_acc_0.25": best_acc,
                    "select": cfg.select,
                    "best_score": list(best_score),
                    "train_loss": row["train_loss"],
                },
            )
            if improved:
                save_checkpoint(
                    out / "best.pt", Checkpoint(state_dict=_plain_state(net), provenance=dict(provenance), **base)
                )
            _write_log(out / "log.csv", log)
            _write_curve(out, log, cfg, command)
            for key in ("sums", "n", "epoch_wall", "epoch_cpu"):  # an epoch's end: no partial epoch
                training.pop(key, None)
            save_state(epoch + 1, 0, {})
            if bar is not None:
                bar.write(
                    f"epoch {epoch + 1}/{epochs}: train loss {row['train_loss']:.4f}, "
                    f"val loss {val.loss:.4f}, val acc@0.25 {100 * acc:.1f}%, width-aware "
                    f"{100 * row['val_acc_width']:.1f}%, width error {100 * row['val_width_err']:.1f}%"
                    + (" *" if improved else "")
                )
    finally:
        if bar is not None:
            bar.close()
    return TrainResult(out=out, epochs_done=len(log), best_val_acc=best_acc, log=log, best_score=best_score)


class _Skipping(Sampler[int]):
    """``inner``'s indices less the first ``skip``: the rest of an epoch whose first batches are done."""

    def __init__(self, inner: Sampler[int], skip: int) -> None:
        self.inner, self.skip = inner, int(skip)

    def __iter__(self) -> Iterator[int]:
        it = iter(self.inner)
        for _ in range(self.skip):  # the shuffle is drawn whole; its first indices are the batches done
            next(it, None)
        yield from it

    def __len__(self) -> int:
        return max(len(self.inner) - self.skip, 0)  # type: ignore[arg-type]


def portable_path(path: str | None) -> str | None:
    """A path as a checkpoint records it: relative to the working folder (else the checkout) when inside it,
    else its last name: the folders of the machine that trained are not part of a model (docs/training.md)."""
    if path is None:
        return None
    p = Path(path)
    if not p.is_absolute():
        return p.as_posix()
    p = Path(os.path.abspath(p))
    for root in (Path.cwd(), Path(simgrasp.ROOT)):
        try:
            return p.relative_to(root).as_posix() or "."
        except ValueError:
            continue
    return p.name


def portable_config(cfg: TrainConfig) -> dict:
    """``cfg.to_dict()`` with its paths made portable (:func:`portable_path`)."""
    d = cfg.to_dict()
    for k in ("data", "out", "object_map"):
        d[k] = portable_path(d[k])
    return d


def _write_curve(out: Path, log: list[dict], cfg: TrainConfig, command: str) -> None:
    write_curve_json(
        out / "curve.json",
        log,
        {"command": command, "select": cfg.select, "model": cfg.model, "input_mode": cfg.input_mode},
    )
    plot_curve(out / "curve.png", log, title=f"{cfg.model} {cfg.input_mode}: {Path(cfg.out).name}")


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
    # a log written before a column existed reads it as empty: None
    return [
        {k: (None if v in ("", None) else int(v) if k in _INT_FIELDS else float(v)) for k, v in r.items()} for r in rows
    ]
