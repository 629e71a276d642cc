"""Rectangle-metric evaluation of a grasp network on a dataset fold (paper 5.2, table 3).

The network's top grasp per image (:func:`simgrasp.nets.detector.decode_maps`, the
detector's own decoding, with the checkpoint's settings: global maximum of smoothed Q) is
compared with the image's labelled rectangles, both in network pixels (the
same similarity map takes both there, and the Jaccard index and angles are
invariant under it).  Accuracy = share of images whose top grasp has an angle
within 30 deg and a Jaccard index above the threshold with some label.

:func:`evaluate_checkpoint` recomputes the train/val/test split from the
seed, mode and fractions stored in the checkpoint, checks that the test fold
holds the same samples as when training held it out, and scores that fold.

Jaw size.  The networks predict an opening width, not a jaw size, so the
scored rectangle's other side is a convention.  Hand-labelled Cornell
rectangles vary in jaw size and GG-CNN / GR-ConvNet score ``width / 2``;
simgrasp's generator labels every grasp with the one jaw of its gripper
(about 15 of 640 px), so a ``width / 2`` rectangle is twice as long as any
label and even a perfect grasp scores a Jaccard index of only 0.5.
:func:`label_jaw_length` takes the jaw size from the *training* fold's labels
when they share one (spread under :data:`JAW_CV_MAX`); training stores it in
the checkpoint's decoding settings, and ``jaw="ratio"`` scores the
``width / 2`` convention instead for comparison.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import cast

import numpy as np
import torch
from torch import nn
from torch.utils.data import DataLoader

from simgrasp.data import dataset_fingerprint, dataset_manifest, default_depth, open_dataset
from simgrasp.data.dataset import GraspDataset
from simgrasp.data.preprocess import PreprocessConfig
from simgrasp.data.splits import dataset_split
from simgrasp.errors import SimgraspError
from simgrasp.grasp.grasp import Grasp
from simgrasp.grasp.metric import THRESHOLDS, WIDTH_TOL, max_iou, max_iou_width, width_error
from simgrasp.grasp.rect import angle_diff, rects_to_params
from simgrasp.nets.checkpoint import load_checkpoint
from simgrasp.nets.detector import Detector, decode_maps
from simgrasp.nets.losses import grasp_loss
from simgrasp.runner import warn

SPLIT_LABEL = {"image": "IW", "object": "OW"}

#: Largest coefficient of variation of the labelled jaw sizes for them to count as one gripper's jaw.
JAW_CV_MAX = 0.15


def label_jaw_length(dataset: GraspDataset) -> float | None:
    """Median labelled jaw size (network px) over ``dataset``, or None when the labels do not share one."""

    lengths = [rects_to_params(r)[4] for r in (dataset.rects(i) for i in range(len(dataset))) if len(r)]
    if not lengths:
        return None
    ln = np.concatenate(lengths)
    med = float(np.median(ln))
    if med <= 0 or float(np.std(ln)) / med > JAW_CV_MAX:
        return None
    return round(med, 3)


@dataclass
class EvalResult:
    accuracy: dict[float, float]  # Jaccard threshold -> share of images correct
    n_images: int  # images scored: those with at least one labelled grasp
    loss: float | None = None
    best_iou: list[float] = field(default_factory=list)  # per image: best Jaccard index within 30 deg
    split: str | None = None
    fold: str = "test"
    model: dict | None = None
    dataset: str | None = None
    decode: dict | None = None  # the decoding settings scored with (jaw size included)
    n_unlabelled: int = 0  # images of the fold without a labelled grasp: no rectangle can match there, not scored
    nearest: list[tuple[float, float]] = field(default_factory=list)  # per image: (px to the nearest label
    # centre, deg between the top grasp and that label), to tell a wrong place from a wrong angle
    accuracy_width: dict[float, float] = field(default_factory=dict)  # width-aware accuracy per threshold
    best_iou_width: list[float] = field(default_factory=list)  # per image: best Jaccard among width-matched labels
    width_err: list[float] = field(default_factory=list)  # per image: |w_pred - w_label| / w_label (metric.width_error)
    width_tol: float = WIDTH_TOL

    @property
    def mean_width_err(self) -> float:
        """Mean relative width error of the top grasps (NaN entries, images without a label, skipped)."""
        v = np.asarray(self.width_err, float)
        v = v[np.isfinite(v)]
        return float(v.mean()) if len(v) else float("nan")

    def failure_modes(self, threshold: float = 0.25, near_px: float = 5.0, angle_deg: float = 30.0) -> dict:
        """How the images that miss at ``threshold`` miss: counts of wrong angle on a labelled spot
        (centre within ``near_px`` of a label's, angle off by more than ``angle_deg``), right spot and
        angle but too little overlap (width or offset), and a spot away from every label."""
        modes = {"wrong_angle": 0, "low_overlap": 0, "elsewhere": 0}
        for iou, (d, a) in zip(self.best_iou, self.nearest):
            if iou > threshold:
                continue
            if d > near_px:
                modes["elsewhere"] += 1
            elif a > angle_deg:
                modes["wrong_angle"] += 1
            else:
                modes["low_overlap"] += 1
        return modes

    def to_dict(self) -> dict:
        d = asdict(self)
        d["accuracy"] = {f"{k:.2f}": v for k, v in self.accuracy.items()}
        d["accuracy_width"] = {f"{k:.2f}": v for k, v in self.accuracy_width.items()}
        d["mean_width_err"] = self.mean_width_err
        return d


def evaluate_net(
    net: nn.Module,
    dataset: GraspDataset,
    decode_kw: dict | None = None,
    batch_size: int = 8,
    with_loss: bool = False,
    q_loss: str = "smooth_l1",
    loss_mask: str = "all",
    thresholds=THRESHOLDS,
    angle_deg: float = 30.0,
) -> EvalResult:
    """Accuracy (and mean loss) of ``net`` on ``dataset`` (which must not augment).

    Images without a labelled grasp (a generated scene whose every candidate
    failed in the physics) are not scored, as Jacquard holds no such image;
    they still count in the loss, and ``n_unlabelled`` says how many there were.
    """
    if dataset.augment:
        raise ValueError("evaluation data must not be augmented")
    cfg: PreprocessConfig = dataset.cfg
    was_training = net.training
    net.eval()
    loader = DataLoader(dataset, batch_size=batch_size, shuffle=False)
    best, best_w, werr, losses, weights, unlabelled, nearest = [], [], [], [], [], 0, []
    with torch.inference_mode():
        for batch in loader:
            out = net(batch["x"])
            if with_loss:
                loss, _ = grasp_loss(out, batch, q_loss, loss_mask)
                losses.append(float(loss))
                weights.append(len(batch["x"]))
            maps = {k: v.numpy() for k, v in out.items()}
            for b, i in enumerate(batch["index"].tolist()):
                rects = dataset.rects(i)
                if len(rects) == 0:
                    unlabelled += 1
                    continue
                g = decode_maps(maps, cast(float, cfg.width_scale), decode_kw, n=1, b=b)[0]
                best.append(max_iou(g, rects, angle_deg))
                best_w.append(max_iou_width(g, rects, angle_deg, WIDTH_TOL))
                werr.append(width_error(g, rects, angle_deg))
                nearest.append(_nearest_label(g, rects))
    net.train(was_training)
    iou = np.asarray(best)
    if len(iou) == 0:
        raise SimgraspError(f"no image of this fold has a labelled grasp: nothing to score; {_FOLD_ALL_HINT}")
    acc = {float(t): float(np.mean(iou > t)) for t in thresholds}
    iou_w = np.asarray(best_w)
    acc_w = {float(t): float(np.mean(iou_w > t)) for t in thresholds}
    mean_loss = float(np.average(losses, weights=weights)) if with_loss else None
    return EvalResult(
        accuracy=acc,
        n_images=len(iou),
        loss=mean_loss,
        best_iou=[float(v) for v in iou],
        n_unlabelled=unlabelled,
        nearest=nearest,
        accuracy_width=acc_w,
        best_iou_width=[float(v) for v in iou_w],
        width_err=[float(v) for v in werr],
    )


#: A fold of fewer images than this scores in steps of more than 10 %: the message says so.
MIN_FOLD_IMAGES = 10
_FOLD_ALL_HINT = (
    "score a dataset the checkpoint was not trained on with --fold all (every image, no split), "
    "or make a larger dataset"
)


def check_fold(fold: str, n_fold: int, mode: str | None, n_images: int) -> str | None:
    """A note when the fold to score is tiny, suggesting ``--fold all``; SimgraspError when it is empty."""
    if fold == "all":
        return None
    if n_fold == 0:
        raise SimgraspError(
            f"the {mode}-wise {fold} fold of this {n_images}-image dataset is empty: nothing to score; {_FOLD_ALL_HINT}"
        )
    if n_fold < MIN_FOLD_IMAGES:
        return (
            f"the {mode}-wise {fold} fold holds only {n_fold} of the dataset's {n_images} images: its accuracy "
            f"moves in steps of {100 / n_fold:.0f} %; {_FOLD_ALL_HINT}"
        )
    return None


def _nearest_label(g: Grasp, rects: np.ndarray) -> tuple[float, float]:

    x, y, a, _, _ = rects_to_params(rects)
    d = np.hypot(x - g.x, y - g.y)
    k = int(np.argmin(d))
    return float(d[k]), float(np.rad2deg(angle_diff(g.angle, a[k])))


def evaluate_checkpoint(
    data: str,
    checkpoint: str,
    split: str | None = None,
    fold: str = "test",
    batch_size: int = 8,
    threads: int | None = None,
    jaw: str = "model",
) -> EvalResult:
    """Score a checkpoint on the fold of ``data`` that its training held out (see module doc).

    ``jaw``: ``"model"`` scores with the checkpoint's decoding settings (a
    checkpoint from before jaw sizes were stored gets its training fold's,
    :func:`label_jaw_length`); ``"ratio"`` with ``width / 2`` rectangles.
    """
    if jaw not in ("model", "ratio"):
        raise SimgraspError(f"jaw must be 'model' or 'ratio', got {jaw!r}")

    if threads:
        torch.set_num_threads(int(threads))
    ck = load_checkpoint(checkpoint)
    cfg = ck.pre
    det = Detector.from_checkpoint(ck, channels_last=False)
    decode_kw = dict(ck.decode)
    if fold == "all":
        reader = foreign_reader(data, checkpoint, ck)
        ds = GraspDataset(reader, None, cfg, augment=False)
        decode_kw["jaw_length"] = None if jaw == "ratio" else label_jaw_length(ds)
        res = evaluate_net(det.net, ds, decode_kw, batch_size=batch_size)
        res.decode = decode_kw
        res.split, res.fold, res.model, res.dataset = "all", "all", ck.model.to_dict(), str(data)
        return res
    reader, folds = held_out_folds(data, checkpoint, ck, fold, split)
    sp = ck.provenance["split"]
    note = check_fold(fold, len(folds[fold]), sp["mode"], len(reader.sample_ids))
    if note:
        warn(note)
    ds = GraspDataset(reader, folds[fold], cfg, augment=False)
    if jaw == "ratio":
        decode_kw["jaw_length"] = None
    elif "jaw_length" not in decode_kw:
        decode_kw["jaw_length"] = label_jaw_length(GraspDataset(reader, folds["train"], cfg, augment=False))
    res = evaluate_net(det.net, ds, decode_kw, batch_size=batch_size)
    res.decode = decode_kw
    res.split, res.fold, res.model, res.dataset = sp["mode"], fold, ck.model.to_dict(), str(data)
    return res


def foreign_reader(data: str, checkpoint: str, ck):
    """The reader of a whole dataset folder for ``fold="all"``, refused when the checkpoint was trained on it.

    "Trained on it" is the same folder or files (a copy: :func:`simgrasp.data.dataset_fingerprint`), or a
    simgrasp dataset with the same
    generator seed, config and size as the one in the checkpoint's provenance
    (a copy or a regeneration of it).  The depth is the dataset's own default
    (:func:`simgrasp.data.default_depth`), not the checkpoint's, since a
    foreign format may not have that option.
    """

    prov = ck.provenance or {}
    root = Path(data)
    # a checkpoint from before portable paths names its dataset's absolute path; one after, its fingerprint
    where = prov.get("dataset")
    same_path = where is not None and Path(where).is_absolute() and root.resolve() == Path(where).resolve()
    fingerprint = prov.get("dataset_fingerprint")
    same_files = fingerprint is not None and fingerprint == dataset_fingerprint(root)
    mine, theirs = dataset_manifest(root), prov.get("dataset_manifest")
    same_data = bool(mine and theirs and all(mine.get(k) == theirs.get(k) for k in ("seed", "config", "n_scenes")))
    if same_path or same_files or same_data:
        raise SimgraspError(
            f"{checkpoint} was trained on {data}: --fold all scores a dataset it was not trained on "
            f"(score its held-out images with --fold test)"
        )
    return open_dataset(data, default_depth(data), None)


def held_out_folds(data: str, checkpoint: str, ck, fold: str = "test", split: str | None = None):
    """The reader of ``data`` and the folds of the checkpoint's training split, checked to be its own.

    Recomputed from the seed, mode and fractions in the checkpoint; refused when
    ``data`` is not the dataset it was trained on (the stored ids of the fold
    differ, or its manifest's seed, generator version or config differ from the
    checkpoint's record of it) or when ``split`` asks for another split mode than training used.
    """

    sp = ck.provenance.get("split")
    if not sp:
        raise SimgraspError(f"{checkpoint}: no split in its provenance; cannot tell which images training held out")
    if split is not None and split != sp["mode"]:
        raise SimgraspError(
            f"{checkpoint} was trained on an {sp['mode']}-wise split; its {split}-wise {fold} fold would overlap "
            f"its training data (train another model with --split {split})"
        )
    reader = open_dataset(data, sp.get("depth"), sp.get("object_map"))
    folds = dataset_split(reader, sp["mode"], sp["fractions"], sp["seed"])
    ids = [reader.sample_ids[i] for i in folds[fold]]
    stored = sp.get(f"{fold}_ids")
    if stored is not None and sorted(stored) != sorted(ids):
        raise SimgraspError(
            f"{data} is not the dataset {checkpoint} was trained on: its {fold} fold differs "
            f"({len(ids)} samples here, {len(stored)} at training time)"
        )
    # A regeneration under the same folder name has the same sample names (so the same folds) and other
    # images and labels: a model of generator 2's data/sim2k was scored as held out on generator 4's
    mine, theirs = dataset_manifest(Path(data)), ck.provenance.get("dataset_manifest")
    if mine and theirs:
        differ = [
            k for k in ("seed", "generator_version", "config") if k in mine and k in theirs and mine[k] != theirs[k]
        ]
        if differ:
            raise SimgraspError(
                f"{data} is not the dataset {checkpoint} was trained on: its sample names are the same, but its "
                f"{' and '.join(differ)} differ from those recorded at training time (another generation under "
                f"the same name; generator {theirs.get('generator_version', '?')} then, "
                f"{mine.get('generator_version', '?')} here)"
            )
    return reader, folds


def model_label(model: dict) -> str:
    """'EDINet-RGBD' style name (the paper's), with the ablation variant when not the full net."""
    names = {"edinet": "EDINet", "ggcnn": "GG-CNN", "grconvnet": "GR-ConvNet"}
    s = f"{names.get(model['name'], model['name'])}-{model['input_mode'].upper()}"
    if model.get("variant") not in (None, "full"):
        s += f" [{model['variant']}]"
    return s


def format_table3(res: EvalResult) -> str:
    """The layout of the paper's table 3: accuracy (%) per Jaccard threshold, one row per split."""
    ths = sorted(res.accuracy)
    label = model_label(res.model) if res.model else "model"
    split = SPLIT_LABEL.get(res.split or "", res.split or "?")
    if res.fold == "all":
        split = "all"
    lines = [
        f"{label} on {res.dataset}: "
        + (
            "every image (--fold all, a dataset it was not trained on)"
            if res.fold == "all"
            else f"{res.fold} fold, {split} split"
        )
        + f", {res.n_images} images"
        + (f" ({res.n_unlabelled} without a labelled grasp not scored)" if res.n_unlabelled else "")
        + (
            f", jaw {res.decode['jaw_length']:.1f} px"
            if res.decode and res.decode.get("jaw_length")
            else ", jaw = width / 2"
        ),
        f"{'Model':<24}{'Splitting':<11}" + "Jaccard index".center(8 * len(ths)),
        " " * 35 + "".join(f"{t:>8.2f}" for t in ths),
        f"{label:<24}{split + ' (%)':<11}" + "".join(f"{100 * res.accuracy[t]:>8.1f}" for t in ths),
    ]
    if res.accuracy_width:
        lines.append(
            f"{'  width within ' + f'{100 * res.width_tol:.0f}%':<24}{split + ' (%)':<11}"
            + "".join(f"{100 * res.accuracy_width[t]:>8.1f}" for t in ths)
        )
        lines.append(f"mean |w_pred - w_label| / w_label of the top grasp: {100 * res.mean_width_err:.1f}%")
    return "\n".join(lines)
