"""Regenerate experiments/rectangle_accuracy.md and models/README.md from the shipped checkpoints.

    python experiments/rectangle_accuracy.py [--data data/sim2k] [--extra RUN/best.pt ...]

Every checkpoint in models/ (and any --extra one, e.g. an image-wise twin that is
not shipped) is scored on the fold of --data that its training held out, with
``simgrasp eval``'s own function, and timed with ``simgrasp latency``'s.  The
paper's numbers are printed beside ours, marked as Cornell / Jacquard results:
they are not on our data.  Run from anywhere; paths resolve from the checkout.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import platform
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "experiments"))

from portable_paths import portable  # noqa: E402

from simgrasp.data import dataset_manifest  # noqa: E402
from simgrasp.datagen.sgt import sgt_checkpoint  # noqa: E402
from simgrasp.errors import SimgraspError  # noqa: E402
from simgrasp.grasp.metric import THRESHOLDS  # noqa: E402
from simgrasp.grasp.world import GRASP_DEPTH  # noqa: E402
from simgrasp.nets.checkpoint import load_checkpoint  # noqa: E402
from simgrasp.nets.evaluate import SPLIT_LABEL, evaluate_checkpoint, held_out_folds, model_label  # noqa: E402
from simgrasp.nets.latency import run_latency  # noqa: E402

#: The shipped models, in the order of the paper's tables, with the policy name that uses each.  Their
#: ``simgrasp train`` recipes live in one place, experiments/train_models.py's MODELS: a card says how to
#: (re)make a model with :func:`retrain_commands`, never with flags of its own.
SHIPPED = [
    ("edinet_rgbd.pt", "EDINet-RGBD", "edinet"),
    ("edinet_rgb.pt", "EDINet-RGB", "edinet-rgb"),
    ("edinet_d.pt", "EDINet-D", "edinet-d"),
    ("ggcnn.pt", "GG-CNN-D (as published)", "ggcnn"),
    ("grconvnet.pt", "GR-ConvNet-RGBD", "grconvnet"),
]

#: The paper's Cornell results: table 2 (IW, OW at Jaccard 0.25) and table 3 (EDINet-RGBD per threshold).
PAPER_CORNELL = {
    "EDINet-RGBD": {"IW": [99.1, 98.9, 98.2, 97.2, 96.7], "OW": [98.9, 97.7, 97.6, 97.1, 96.5]},
    "EDINet-RGB": {"IW": [None, 97.8, None, None, None], "OW": [None, 96.6, None, None, None]},
    "EDINet-D": {"IW": [None, 95.5, None, None, None], "OW": [None, 93.2, None, None, None]},
    "GG-CNN": {"IW": [None, 73.0, None, None, None], "OW": [None, 69.0, None, None, None]},
    "GR-ConvNet": {"IW": [None, 97.7, None, None, None], "OW": [None, 96.6, None, None, None]},
}
#: Table 4: Jacquard, image-wise 80/20, Jaccard 0.25 (GG-CNN2 for GG-CNN).
PAPER_JACQUARD = {"EDINet-RGBD": 96.1, "EDINet-RGB": 95.5, "EDINet-D": 94.9, "GG-CNN": 84.0, "GR-ConvNet": 94.6}


def _pct(v) -> str:
    return "-" if v is None else f"{v:.1f}"


def dataset_command(manifest: dict | None, folder: str) -> str:
    """The ``simgrasp dataset generate`` command that writes the dataset of ``manifest`` (from its stored config)."""
    if not manifest:
        return "(unknown: the dataset had no manifest.json)"
    c = manifest["config"]
    cmd = (
        f"simgrasp dataset generate --out {folder} --scenes {manifest['n_scenes']} --seed {manifest['seed']} "
        f"--candidates {c['candidates_per_scene']}"
    )
    if c.get("objects"):
        cmd += f" --objects {c['objects']}"
    if c.get("depth_noise_preset"):
        cmd += f" --depth-noise {c['depth_noise_preset']}"
    if "sleep" in c:
        cmd += " --sleep" if c["sleep"] else " --no-sleep"
    if c.get("verify", {}).get("grasp_force") is not None:
        cmd += f" --grasp-force {c['verify']['grasp_force']:g}"
    return cmd + " --workers 2"


def _training_objects(data: str) -> str:
    """The dataset's object source, from its manifest."""
    man = dataset_manifest(Path(data))
    if not man or not isinstance(man.get("config"), dict):
        return "objects not recorded"
    src = man["config"].get("objects", "procedural")
    return {
        "procedural": "procedural objects",
        "random_urdfs": "pybullet_data's random_urdfs meshes",
        "both": "procedural objects and pybullet_data's random_urdfs meshes",
    }.get(src, f"objects: {src}")


def _row(label: str, res, note: str = "", width: bool = False) -> str:
    acc = res.accuracy_width if width else res.accuracy
    cells = "".join(f" {100 * acc[t]:.1f} |" for t in THRESHOLDS)
    return f"| {label}{note} | {SPLIT_LABEL[res.split]} | {res.n_images} |{cells}"


#: Issue 14's target for EDINet-RGBD, object-wise at Jaccard 0.25 (%).
GOAL_OW = 92.0


def candidates_per_scene(data: str) -> str:
    """Physics-tried candidates per scene of the dataset (its manifest's config), or '?'."""
    cfg = (dataset_manifest(Path(data)) or {}).get("config")
    return str(cfg.get("candidates_per_scene", "?")) if isinstance(cfg, dict) else "?"


def _stale(prov: dict) -> str:
    """The dataset a checkpoint not scored here was trained on, with its generator version where recorded
    (the same folder name can hold another generation: simgrasp.nets.evaluate.held_out_folds)."""
    version = (prov.get("dataset_manifest") or {}).get("generator_version")
    return f"`{_rel(prov.get('dataset'))}`" + (f" (generator {version})" if version else "")


def _epochs(prov: dict):
    """The epochs a run was to train: stored since the sample budget (issue 14), else its --epochs."""
    return prov.get("planned_epochs") or prov.get("train_config", {}).get("epochs")


def training_cost(prov: dict) -> str:
    """CPU hours and wall time of a checkpoint's training up to it, the whole run's, where it trained (each
    kind of machine, with its epochs and CPU hours, when the run was resumed on more than one) and its
    forward-pass precision (from its provenance; issue 32: compute stated per model)."""
    run = prov.get("run") or {}  # the whole run (experiments/train_models.py --install keeps it)
    whole = (
        f"; the whole run, {run['epochs']} epochs: {run['cpu_seconds'] / 3600:.2f} CPU h, "
        f"{run.get('wall_seconds', 0) / 3600:.2f} h wall"
        if run.get("cpu_seconds") is not None and run.get("epochs") is not None
        else ""
    )
    cpu, seen = prov.get("cpu_seconds"), prov.get("samples_seen")
    return (
        (f"{cpu / 3600:.2f} CPU h, " if cpu is not None else "")
        + f"{prov.get('wall_seconds', 0) / 3600:.2f} h wall up to the selected epoch"
        + (f", {seen:,} presentations" if seen else "")
        + whole
        + f", on {_where(run or prov)}"
        + _precision(run.get("precision") or prov.get("precision"))
    )


def _machine_words(m: dict) -> str:
    isa = f" ({m['isa']})" if m.get("isa") else ""
    return f"{m.get('cpu') or m.get('machine', '?')}{isa}, {m.get('cpus', '?')} CPUs, {m.get('torch_threads', '?')} torch threads"


def _where(prov: dict) -> str:
    """The machine(s) of a run: each kind with its epochs and CPU hours when there were several."""
    machines = prov.get("machines") or []
    if len(machines) > 1:
        return "; ".join(
            f"{_machine_words(m)} for {m['epochs']} epochs, {m['cpu_seconds'] / 3600:.2f} CPU h"
            + (" (recorded as the last machine to write the run)" if m.get("last_writer_only") else "")
            for m in machines
        )
    m = prov.get("machine") or {}
    return _machine_words(m) if m else "this CPU (not recorded)"


def _precision(p: dict | None) -> str:
    if not p:
        return ", fp32 (precision not recorded: a run from before the choice was)"
    chosen = {"bf16": "bf16 autocast", "fp32": "fp32 channels-last"}.get(p.get("chosen"), str(p.get("chosen")))
    why = (
        f" (--precision {p.get('asked')}: the CPU computes bf16 natively)"
        if p.get("asked") == "auto" and p.get("chosen") == "bf16"
        else f" (--precision {p.get('asked')})"
    )
    return f", {chosen}{why}"


def write_curve(path: Path, ck) -> Path | None:
    """The training curve of a checkpoint beside the model card (models/curves/NAME.png and .json), or None
    for a checkpoint from before curves were stored in the provenance."""
    from simgrasp.nets.curve import plot_curve, write_curve_json

    prov = ck.provenance or {}
    curve = (prov.get("run") or {}).get("curve") or prov.get("curve")  # the whole run's, where install kept it
    if not curve:
        return None
    out = ROOT / "models" / "curves"
    out.mkdir(exist_ok=True)
    # the checkpoint keeps the training command as typed (its bytes are committed runs' identity); the card
    # shows its paths relative to the checkouts they were in (portable_paths.py)
    command = portable(ck.provenance.get("command") or "")
    write_curve_json(out / f"{path.stem}.json", curve, {"checkpoint": path.name, "command": command or None})
    return plot_curve(out / f"{path.stem}.png", curve, title=f"{path.name}: {command[:90]}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(ROOT / "data" / "sim2k"))
    ap.add_argument("--extra", nargs="*", default=[], help="more checkpoints to score (not shipped)")
    ap.add_argument("--repeats", type=int, default=30, help="latency calls per model")
    args = ap.parse_args(argv)

    # (path, label, policy, shipped); image-wise twins live in models/iw/ under the same names
    entries = []
    for fname, label, policy in SHIPPED:
        entries.append((ROOT / "models" / fname, label, policy, True))
        entries.append((ROOT / "models" / "iw" / fname, label, None, True))
    entries += [(Path(e), None, None, False) for e in args.extra]

    scored, cards = [], {}
    for path, label, policy, shipped in entries:
        if not path.is_file():
            if policy is not None:
                cards[label] = dict(path=path, policy=policy, ck=None)
            continue
        ck = load_checkpoint(path)
        label = label or model_label(ck.model.to_dict())
        try:  # a checkpoint of another dataset has no held-out fold here: its card says so, nothing is scored
            held_out_folds(args.data, str(path), ck)
        except SimgraspError as exc:
            print(f"rectangle_accuracy: not scored: {exc}", file=sys.stderr)
            if policy is not None:
                cards[label] = dict(path=path, policy=policy, ck=None, stale=_stale(ck.provenance or {}))
            continue
        res = evaluate_checkpoint(args.data, str(path), threads=2)
        ratio = evaluate_checkpoint(args.data, str(path), threads=2, jaw="ratio")
        sgt = sgt_checkpoint(args.data, str(path), threads=2)
        scored.append(dict(label=label, res=res, ratio=ratio, sgt=sgt, shipped=shipped, path=path))
        if policy is not None:
            lat = run_latency([ck.model.name], checkpoints={ck.model.name: str(path)}, repeats=args.repeats, threads=2)[
                0
            ]
            cards[label] = dict(path=path, policy=policy, ck=ck, res=res, lat=lat, sgt=sgt)
        elif label in cards:
            cards[label]["iw"] = res

    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    machine = f"{platform.node()}, {platform.machine()}, Python {platform.python_version()}, 2 CPU cores, no GPU"
    cmd = "python experiments/rectangle_accuracy.py " + " ".join(argv if argv is not None else sys.argv[1:])
    th = "".join(f" {t:.2f} |" for t in THRESHOLDS)
    sep = "|---|---|---|" + "---|" * len(THRESHOLDS)
    order = {lab: k for k, (_, lab, _) in enumerate(SHIPPED)}
    scored.sort(key=lambda e: (order.get(e["label"], 99), SPLIT_LABEL[e["res"].split] != "OW"))
    jaw = next((e["res"].decode.get("jaw_length") for e in scored if e["res"].decode.get("jaw_length")), None)
    unl = {e["res"].n_unlabelled for e in scored}

    out = [
        "# Rectangle accuracy of the grasp networks",
        "",
        f"Generated by `{cmd.strip()}` on {now} ({machine}); do not edit by hand.",
        "",
        "Accuracy = share of held-out images whose top grasp is within 30 deg of a labelled rectangle "
        "and has a Jaccard index above the threshold with it (paper 5.2). Ours are on the simulated "
        f"dataset `{_rel(args.data)}` ({_training_objects(args.data)}; no ycb50 or household50 object is in it: "
        "`require_trainable` refuses them), each model on the "
        "fold its own training held out (IW: image-wise, OW: object-wise: no object of the test fold "
        "is in training). Test images without any labelled grasp (scenes where every sampled grasp "
        f"failed in the physics; {', '.join(str(u) for u in sorted(unl))} per fold) are not scored: "
        "no rectangle can match there, and Jacquard holds no such image. The paper's numbers are on "
        "Cornell and Jacquard, real and CAD images: they are a reference for the shape of the tables, "
        "not a comparison on the same data.",
        "",
        "## Ours (simulated data), tables 2 and 3 in shape",
        "",
        "The networks predict an opening width, not a jaw size. Our labels all carry the one jaw of the "
        f"simulated gripper ({jaw if jaw else '?'} network px), so the predicted rectangle is scored with "
        "that jaw size, taken from the training fold's labels and stored in the checkpoint.",
        "",
        f"| model | split | test images |{th}",
        sep,
    ]
    for e in scored:
        out.append(_row(e["label"], e["res"], "" if e["shipped"] else " (not shipped)"))
    width_rows = [e for e in scored if e["res"].accuracy_width]
    for label, c in cards.items():
        if c["ck"] is None and c.get("stale"):
            out.append(
                f"| {label} | - | - | trained on {c['stale']}, not this dataset: not scored here "
                f"(retrain: `{retrain_commands(_rel(args.data), c['path'].stem, 'object')[0]}`) |"
                + " |"
                * (len(THRESHOLDS) - 1)
            )
        elif c["ck"] is None:
            out.append(f"| {label} | - | - |" + " not trained yet |" + " |" * (len(THRESHOLDS) - 1))
        elif "iw" not in c:
            out.append(
                f"| {label} | IW | - | not trained yet: "
                f"`{retrain_commands(_rel(args.data), c['path'].stem, 'image')[0]}` |" + " |" * (len(THRESHOLDS) - 1)
            )
    out += [
        "",
        "### Width-aware accuracy: the same test with the opening within 25% of the matched label's",
        "",
        "With one jaw size the Jaccard index hardly sees the opening (a grasp from about 1/4x to 4x the "
        "label's opening can pass 0.25), so this table also asks |w_pred - w_label| <= 0.25 w_label "
        "for the label that passes angle and Jaccard; the last column is the mean relative width error "
        "of the top grasp against its best-matching label.",
        "",
        f"| model | split | test images |{th} mean width error (%) |",
        sep + "---|",
    ]
    for e in width_rows:
        out.append(
            _row(e["label"], e["res"], "" if e["shipped"] else " (not shipped)", width=True)
            + f" {100 * e['res'].mean_width_err:.1f} |"
        )
    out += [
        "",
        "### The same, scored with jaw = width / 2 (the GG-CNN / GR-ConvNet convention)",
        "",
        "Twice as long as any of our labels, so even a perfect grasp has a Jaccard index of 0.5 and the "
        "higher thresholds fall off:",
        "",
        f"| model | split | test images |{th}",
        sep,
    ]
    for e in scored:
        out.append(_row(e["label"], e["ratio"], "" if e["shipped"] else " (not shipped)"))
    out += [
        "",
        "### Judged by the physics instead: simulated grasp trials (Jacquard's SGT)",
        "",
        "Each test scene is rebuilt (objects from the generator's seed, their settled poses from "
        "`_scene.json`) and the top grasp the rectangle metric scored is executed by the free hand that made "
        "the labels, opened to the predicted w_o, closing towards 0.4 w_o, with the same success rule "
        "(`simgrasp eval --sgt`). The last row replays each scene's first label the same way: labels were "
        "verified in this physics, so it checks the replay. Rect hit / SGT success cross-tabulates the two "
        "verdicts per image.",
        "",
        "| model | split | scenes | SGT success (%) | rect hit, lifts | rect hit, fails | rect miss, lifts | "
        "rect miss, fails | failures by status |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for e in scored:
        res, sg = e["res"], e["sgt"]
        hits = [v > 0.25 for v in res.best_iou]
        lifts = [r["success"] for r in sg.per_scene]
        xt = [
            sum(1 for h, l in zip(hits, lifts) if h == a and l == b)
            for a, b in ((True, True), (True, False), (False, True), (False, False))
        ]
        out.append(
            f"| {e['label']} | {SPLIT_LABEL[res.split]} | {sg.n_scenes} | {100 * sg.success_rate:.1f} | "
            + " | ".join(str(v) for v in xt)
            + f" | {_fails(sg)} |"
        )
    ref = next((e for e in scored if e["label"] == "EDINet-RGBD" and e["shipped"]), None)
    if ref is not None:
        lab = sgt_checkpoint(args.data, str(ref["path"]), threads=2, labels=True)
        out.append(
            f"| first labelled grasp of each scene (the replay's check) | {SPLIT_LABEL[ref['res'].split]} | "
            f"{lab.n_scenes} | {100 * lab.success_rate:.1f} | - | - | - | - | {_fails(lab)} |"
        )
    out += [
        "",
        "### How the top grasps miss (Jaccard 0.25)",
        "",
        "A miss is at a labelled spot with the wrong angle (its centre within 5 network px of a label "
        "centre, more than 30 deg off it), at a labelled spot and angle with too little overlap, or "
        "away from every label (possibly a good grasp the sparse labels do not cover).",
        "",
        "| model | split | scored | misses | wrong angle | low overlap | elsewhere |",
        "|---|---|---|---|---|---|---|",
    ]
    for e in scored:
        m = e["res"].failure_modes()
        out.append(
            f"| {e['label']} | {SPLIT_LABEL[e['res'].split]} | {e['res'].n_images} | {sum(m.values())} | "
            f"{m['wrong_angle']} | {m['low_overlap']} | {m['elsewhere']} |"
        )
    out += [
        "",
        f"## Against the goal (issue 14: EDINet-RGBD >= {GOAL_OW:g}% object-wise at 0.25, width-aware "
        "accuracy beside it, above both baselines)",
        "",
    ]
    ow = {e["label"]: e["res"] for e in scored if SPLIT_LABEL[e["res"].split] == "OW" and e["shipped"]}
    if "EDINet-RGBD" in ow:
        ed = 100 * ow["EDINet-RGBD"].accuracy[0.25]
        wa = 100 * ow["EDINet-RGBD"].accuracy_width[0.25]
        out.append(
            f"- EDINet-RGBD: {ed:.1f}%, {'meets' if ed >= GOAL_OW else 'short of'} the {GOAL_OW:g}% goal"
            + ("" if ed >= GOAL_OW else f" by {GOAL_OW - ed:.1f} points")
            + f"; width-aware {wa:.1f}%."
        )
        for base in ("GG-CNN-D (as published)", "GR-ConvNet-RGBD"):
            if base in ow:
                b = 100 * ow[base].accuracy[0.25]
                d, band = ed - b, noise_band(ow["EDINet-RGBD"], ow[base])
                out.append(
                    f"- against {base}: {b:.1f}%, EDINet-RGBD {'ahead' if d > 0 else 'behind'} by "
                    f"{abs(d):.1f} points ({'within' if abs(d) < band else 'beyond'} the +-{band:.1f} points "
                    "of binomial noise (95%) for two folds this size)."
                )
    out += [
        "",
        "What was tried to close the gap (each measured on this data; the closing notes of the issue give "
        "the before/after figures):",
        "",
        "- training on the noisy (stereo) depth instead of the perfect one: now the default, better on both "
        "the rectangle metric and SGT;",
        "- scoring with the labels' jaw size instead of width / 2 (both tables above);",
        "- leaving images without labels out of the score (they can never match);",
        "- ranking peaks by Q times the length of the (cos, sin) vector, to prefer spots whose labels agree on "
        "an angle: worse on the validation fold, not adopted.",
        "",
        "Not tried for want of CPU time: more scenes (the generator resumes: `--scenes 3000` extends the "
        "set, but changes the object-wise split and needs retraining), denser yaw sampling per grasp point "
        "(the 'wrong angle' misses), longer training than the sample budget (epochs in the weak points below).",
        "",
        "## The paper's, on Cornell (tables 2 and 3)",
        "",
        f"| model | split | |{th}",
        sep,
    ]
    for label, d in PAPER_CORNELL.items():
        for split, vals in d.items():
            out.append(f"| {label} (paper, Cornell) | {split} | |" + "".join(f" {_pct(v)} |" for v in vals))
    out += ["", "## The paper's, on Jacquard (table 4, Jaccard 0.25)", "", "| model | accuracy (%) |", "|---|---|"]
    out += [f"| {k} (paper, Jacquard) | {v:.1f} |" for k, v in PAPER_JACQUARD.items()]
    n_samples = next((c["ck"].provenance.get("n_samples") for c in cards.values() if c["ck"] is not None), "?")
    out += [
        "",
        "## Weak points",
        "",
        f"- The test folds are small (about {scored[0]['res'].n_images if scored else '?'} images), the dataset "
        f"is {n_samples} scenes "
        "and the models were trained on a 2-core CPU for "
        + ", ".join(
            f"{_epochs(c['ck'].provenance)} epochs ({label})" for label, c in cards.items() if c["ck"] is not None
        )
        + " (the paper: Cornell/Jacquard, 110 epochs on a GPU).",
        f"- Labels are sparse: each scene has {candidates_per_scene(args.data)} sampled candidates, of which "
        "the physics keeps the ones that "
        "lift. A spot graspable at every yaw is labelled at a few yaws only, so a sound grasp at another "
        "yaw is scored as a miss (the 'wrong angle' column), and GG-CNN-style targets average the "
        "labelled angles of overlapping rectangles. The simulated benchmark (`simgrasp bench`) judges "
        "the same networks by physics instead.",
        "- Missing rows are models not trained yet; their commands are in `models/README.md`.",
        "",
    ]
    (ROOT / "experiments" / "rectangle_accuracy.md").write_text("\n".join(out))
    # The same figures for other generated documents (the results table of docs/results.md).
    summary = {
        "generated": now,
        "command": cmd.strip(),
        "machine": machine,
        "grasp_depth": GRASP_DEPTH,
        "rows": [
            {
                "model": e["label"],
                "split": SPLIT_LABEL[e["res"].split],
                "shipped": e["shipped"],
                "file": str(e["path"].relative_to(ROOT)) if e["shipped"] else str(e["path"]),
                "images": e["res"].n_images,
                "accuracy": {f"{t:.2f}": e["res"].accuracy[t] for t in THRESHOLDS},
                "accuracy_jaw_ratio": {f"{t:.2f}": e["ratio"].accuracy[t] for t in THRESHOLDS},
                "accuracy_width": {f"{t:.2f}": e["res"].accuracy_width[t] for t in THRESHOLDS},
                "mean_width_err": e["res"].mean_width_err,
                "sgt_success_rate": e["sgt"].success_rate,
                "sgt_scenes": e["sgt"].n_scenes,
            }
            for e in scored
        ],
    }
    (ROOT / "experiments" / "rectangle_accuracy.json").write_text(json.dumps(summary, indent=1) + "\n")

    mc = [
        "# Shipped checkpoints",
        "",
        f"Generated by `{cmd.strip()}` on {now} ({machine}); do not edit by hand.",
        "",
        "Each file is a `state_dict` plus its configuration (architecture, input channels, input size, "
        "preprocessing and width normalisation, decoding), loaded with "
        "`simgrasp.nets.detector.Detector.from_checkpoint` or used by `simgrasp bench --policy NAME`. "
        "`models/iw/` holds image-wise twins (same command with `--split image`), shipped only so that "
        "the image-wise rows of `experiments/rectangle_accuracy.md` can be regenerated.",
        "",
    ]
    for label, c in cards.items():
        path, policy, ck = c["path"], c["policy"], c["ck"]
        mc.append(f"## {label}: `models/{path.name}` (`--policy {policy}`)")
        mc.append("")
        if ck is None and c.get("stale"):
            mc += [
                f"Trained on {c['stale']} (not this dataset, or an earlier generation under its name), so it has no held-out fold "
                f"in `{_rel(args.data)}` and is not scored here. Retrain it with "
                + " and then ".join(f"`{x}`" for x in retrain_commands(_rel(args.data), path.stem, "object"))
                + ".",
                "",
            ]
            continue
        if ck is None:
            mc += [
                "Not trained yet. To make it, on the dataset of the first model above:",
                "",
                *(f"    {x}" for x in retrain_commands(_rel(args.data), path.stem, "object")),
                "",
            ]
            continue
        res, lat = c["res"], c["lat"]
        prov = ck.provenance
        iw = c.get("iw")
        mc += [
            f"- dataset: `{_rel(prov.get('dataset'))}`, {prov.get('n_samples')} images; made with "
            f"`{dataset_command(prov.get('dataset_manifest'), _rel(prov.get('dataset')))}`; trained on its "
            f"{prov['split'].get('depth') or 'perfect'} depth"
            + (
                " (the noisy one, simgrasp's default for its own data)"
                if prov["split"].get("depth") == "stereo"
                else ""
            ),
            f"- training: `{prov.get('command')}`"
            + (f" (resumed with `{prov['resumed_with'][-1]}`)" if prov.get("resumed_with") else ""),
            f"- seed {prov.get('seed')}, split {prov['split']['mode']}-wise {prov['split']['fractions']}, "
            f"best validation epoch {prov.get('epochs')} of {_epochs(prov)} (chosen on "
            f"{prov['train_config'].get('select', 'acc')}), commit `{str(prov.get('git_commit'))[:12]}`",
            f"- training cost: {training_cost(prov)}",
            f"- then: `cp {prov.get('train_config', {}).get('out', 'RUN')}/best.pt models/{path.name}` "
            "(the best validation epoch)",
            f"- architecture: {ck.model.to_dict()}, input {ck.input_size} px, {lat.params:,} parameters, "
            f"file {path.stat().st_size / 1e6:.1f} MB",
            f"- held-out test accuracy, object-wise ({res.n_images} images): "
            + ", ".join(f"{100 * res.accuracy[t]:.1f}% at {t:.2f}" for t in THRESHOLDS),
            (
                f"- image-wise twin `models/iw/{path.name}` ({iw.n_images} images): "
                + ", ".join(f"{100 * iw.accuracy[t]:.1f}% at {t:.2f}" for t in THRESHOLDS)
            )
            if iw is not None
            else "- image-wise: not trained yet ("
            + ", then ".join(f"`{x}`" for x in retrain_commands(_rel(args.data), path.stem, "image"))
            + ")",
            "- width-aware accuracy (opening within 25% of the label's): "
            + ", ".join(f"{100 * res.accuracy_width[t]:.1f}% at {t:.2f}" for t in THRESHOLDS)
            + f"; mean relative width error of the top grasp {100 * res.mean_width_err:.1f}%",
            f"- simulated grasp trials of the top grasp on the same test scenes: {100 * c['sgt'].success_rate:.1f}% "
            f"of {c['sgt'].n_scenes} lift their object",
            f"- latency of the whole pipeline (640x480 frame -> grasp), 2 threads: median {lat.median_ms:.1f} ms, "
            f"p90 {lat.p90_ms:.1f} ms",
        ]
        curve = write_curve(path, ck)
        mc += [
            f"- training curve: ![{label}](curves/{curve.name}) (`models/curves/{curve.stem}.json`)"
            if curve is not None
            else "- training curve: not recorded (trained before curves were stored)",
            "",
        ]
    (ROOT / "models" / "README.md").write_text(portable("\n".join(mc)))
    print((ROOT / "experiments" / "rectangle_accuracy.md").read_text())
    return 0


def retrain_commands(data: str, stem: str, split: str) -> tuple[str, str]:
    """The training queue's two commands that make ``models/STEM.pt`` (``split`` object) or its image-wise twin
    ``models/iw/STEM.pt`` (image) on ``data``: train (resumably), then install best.pt with its provenance."""
    queue = f"python experiments/train_models.py --data {data} --only {stem}"
    return f"{queue} --split {split}", f"{queue} --install"


def _rel(path) -> str:
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except (TypeError, ValueError):
        return str(path)


def _fails(sg) -> str:
    return ", ".join(f"{k} {v}" for k, v in sorted(sg.statuses.items()) if k != "success") or "none"


def noise_band(a, b, t: float = 0.25) -> float:
    """1.96 standard errors (points) of the difference of two accuracies measured on independent folds."""
    pa, pb = a.accuracy[t], b.accuracy[t]
    return 196 * (pa * (1 - pa) / a.n_images + pb * (1 - pb) / b.n_images) ** 0.5


def shipped_file(path: Path) -> bool:
    return path.parent.resolve() == (ROOT / "models").resolve()


if __name__ == "__main__":
    sys.exit(main())
