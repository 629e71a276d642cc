"""``simgrasp train``: train a grasp network on a Jacquard- or Cornell-format dataset."""
from __future__ import annotations

import argparse
import shlex

# Imports inside the functions below are deliberate: `simgrasp --help` imports every command module,
# so the simulator, torch and the protocols load only when the command runs.


def register(sub) -> None:
    p = sub.add_parser(
        "train",
        help="train EDINet / GG-CNN / GR-ConvNet on a grasp dataset",
        description="Adam with step decay (x0.5 at half the epochs, as the paper's 55 of 110), smooth-L1 losses "
                    "(paper eqs. 5-9) plus one on Q; seeded train/val/test split (image- or object-wise), "
                    "augmentation on train only. Writes RUN/last.pt, RUN/best.pt, RUN/log.csv; "
                    "--resume continues from RUN/last.pt.",
    )
    p.add_argument("--data", required=True, help="dataset folder (Jacquard or Cornell format)")
    p.add_argument("--out", required=True, metavar="RUN", help="run folder to write")
    p.add_argument("--model", default="edinet", choices=["edinet", "ggcnn", "grconvnet"])
    p.add_argument("--input", default="rgbd", choices=["rgb", "d", "rgbd"], help="input mode (default rgbd)")
    p.add_argument("--variant", default=None, choices=["baseline", "residual", "inception", "full"],
                   help="EDINet ablation variant (paper table 1; default full)")
    p.add_argument("--heads", default="linear", choices=["linear", "bounded"],
                   help="output heads: linear (as published, default) or bounded (sigmoid Q/width, tanh cos/sin)")
    p.add_argument("--size", type=int, default=224, help="network input size, px (default 224)")
    p.add_argument("--epochs", type=int, default=20, help="epochs (default 20; the paper trains 110 on a GPU)")
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate (default 1e-3, the paper's)")
    p.add_argument("--lr-step", type=int, default=None, help="halve the lr every N epochs (default epochs/2)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--split", default="image", choices=["image", "object"], help="image- or object-wise split")
    p.add_argument("--fractions", default="0.8,0.1,0.1", help="train,val,test shares (default 0.8,0.1,0.1)")
    p.add_argument("--depth", default=None, help="which depth: Jacquard format perfect|stereo (default "
                   "stereo, the noisy one, for a dataset simgrasp generated with depth noise, else perfect), "
                   "Cornell auto|tiff|pcd (default auto)")
    p.add_argument("--object-map", default=None, help="Cornell only: file of '<image number> <object id>' "
                   "lines, for object-wise splits")
    p.add_argument("--width-scale", type=float, default=None, help="opening width (network px) mapped to 1.0 "
                   "in the width map (default size/2)")
    p.add_argument("--q-loss", default="smooth_l1", choices=["smooth_l1", "bce"])
    p.add_argument("--loss-mask", default="all", choices=["all", "region"],
                   help="pixels of the angle/width losses: all (default, as GG-CNN/GR-ConvNet) or grasp regions")
    p.add_argument("--no-augment", action="store_true", help="no augmentation of the training fold")
    p.add_argument("--workers", type=int, default=0, help="DataLoader workers (default 0)")
    p.add_argument("--threads", type=int, default=2, help="torch threads (default 2)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its last.pt")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _command_line(args: argparse.Namespace) -> str:
    """The full command with every option spelled out (defaults included), for the checkpoint's provenance."""
    parts = ["simgrasp", "train"]
    for k, v in vars(args).items():
        if k in ("func", "command") or v is None or v is False:
            continue
        parts.append(f"--{k.replace('_', '-')}")
        if v is not True:
            parts.append(shlex.quote(str(v)))
    return " ".join(parts)


def run(args: argparse.Namespace) -> int:
    from simgrasp.errors import SimgraspError
    from simgrasp.nets.train import TrainConfig, train

    try:
        fractions = tuple(float(v) for v in args.fractions.split(","))
    except ValueError:
        raise SimgraspError(f"--fractions must be three numbers like 0.8,0.1,0.1, got {args.fractions!r}") from None
    cfg = TrainConfig(data=args.data, out=args.out, model=args.model, input_mode=args.input, variant=args.variant,
                      heads=args.heads, size=args.size, epochs=args.epochs, batch_size=args.batch_size, lr=args.lr,
                      lr_step=args.lr_step, seed=args.seed, split=args.split, fractions=fractions,
                      augment=not args.no_augment, q_loss=args.q_loss, loss_mask=args.loss_mask, depth=args.depth,
                      object_map=args.object_map, width_scale=args.width_scale, workers=args.workers,
                      threads=args.threads)
    command = _command_line(args)
    res = train(cfg, resume=args.resume, progress=not args.quiet, command=command)
    print(f"{res.out}: {res.epochs_done} epochs, best val accuracy@0.25 {100 * res.best_val_acc:.1f}% "
          f"(best.pt); score the held-out test fold with: simgrasp eval --data {args.data} "
          f"--checkpoint {res.out / 'best.pt'}")
    return 0
