"""Training and evaluation on a tiny synthetic Jacquard-format set: the loss falls, the trained
net beats an untrained one on the rectangle metric, runs are seeded and resumable."""

import json

import numpy as np
import pytest
import torch
from helpers import H, write_fixture

from simgrasp.cli import main
from simgrasp.data import open_reader
from simgrasp.data.dataset import GraspDataset
from simgrasp.data.splits import dataset_split
from simgrasp.errors import SimgraspError
from simgrasp.grasp.metric import max_iou
from simgrasp.nets import train as train_mod
from simgrasp.nets.checkpoint import load_checkpoint, save_checkpoint
from simgrasp.nets.detector import Detector
from simgrasp.nets.evaluate import evaluate_checkpoint, evaluate_net
from simgrasp.nets.registry import build_model
from simgrasp.nets.train import TrainConfig, train
from simgrasp.runner.cpu import cpu_flags

torch.set_num_threads(1)
SIZE = 64  # network input; the fixture frames are 80 x 96 (helpers.write_fixture), so preprocessing crops and scales


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("nets_data")
    write_fixture(root)
    return root


ARGS = ["--size", str(SIZE), "--batch-size", "4", "--threads", "1", "--fractions", "0.6,0.2,0.2", "--quiet"]


@pytest.fixture(scope="module")
def run(data, tmp_path_factory):
    out = tmp_path_factory.mktemp("nets_run") / "run"
    assert main(["train", "--data", str(data), "--out", str(out), "--epochs", "20", "--lr", "3e-3", *ARGS]) == 0
    return out


@pytest.mark.slow
def test_loss_falls_and_trained_beats_untrained(data, run, capsys):
    log = [dict(r) for r in __import__("csv").DictReader(open(run / "log.csv"))]
    assert len(log) == 20
    assert float(log[-1]["train_loss"]) < 0.5 * float(log[0]["train_loss"])
    assert float(log[-1]["val_loss"]) < 0.5 * float(log[0]["val_loss"])
    trained = evaluate_checkpoint(str(data), str(run / "best.pt"))
    ck = load_checkpoint(run / "best.pt")
    sp = ck.provenance["split"]
    reader = open_reader(data)
    test = dataset_split(reader, sp["mode"], sp["fractions"], sp["seed"])["test"]
    ds = GraspDataset(reader, test, ck.pre)
    torch.manual_seed(123)
    untrained = evaluate_net(build_model(ck.model), ds, ck.decode)
    assert trained.n_images == untrained.n_images == 8
    assert trained.accuracy[0.25] > untrained.accuracy[0.25]
    assert np.mean(trained.best_iou) > np.mean(untrained.best_iou) + 0.1
    # the Detector (the benchmark's call) finds the same grasps, in source pixels
    det = Detector.from_checkpoint(run / "best.pt")
    src_iou = []
    for j in test:
        s = reader.load(int(j))
        (g,) = det(s.rgb, s.depth, n=1)
        src_iou.append(max_iou(g, s.rects))
    assert np.allclose(src_iou, trained.best_iou, atol=1e-3)
    # the CLI prints the same numbers (JSON) and a table-3 layout
    assert main(["eval", "--data", str(data), "--checkpoint", str(run / "best.pt"), "--json", "--threads", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["accuracy"]["0.25"] == trained.accuracy[0.25] and out["split"] == "image"
    assert main(["eval", "--data", str(data), "--checkpoint", str(run / "best.pt"), "--threads", "1"]) == 0
    table = capsys.readouterr().out
    assert "0.20" in table and "0.40" in table and "IW (%)" in table and "EDINet-RGBD" in table
    # provenance: what is needed to reproduce the run
    assert ck.provenance["seed"] == 0 and ck.provenance["command"].startswith("simgrasp train")
    assert ck.pre.output_size == SIZE and ck.decode["sigma"] > 0
    # each fact once in the file: the input mode and size are the model's, the width scale preprocessing's
    raw = torch.load(run / "best.pt", weights_only=True)
    assert raw["version"] == 2 and raw["input_size"] == SIZE and raw["model"]["input_mode"] == "rgbd"
    assert not {"mode", "output_size"} & set(raw["preprocess"])
    assert not {"region_frac", "width_scale"} & set(raw["target"])
    assert set(raw["decode"]) == {"sigma", "min_distance", "threshold", "jaw_ratio", "jaw_length"}


@pytest.mark.slow
def test_same_seed_same_weights_and_resume_continues_exactly(data, tmp_path):
    def cfg(out, epochs, workers=0, cache_mb=64):
        return TrainConfig(
            data=str(data),
            out=str(tmp_path / out),
            size=SIZE,
            epochs=epochs,
            batch_size=8,
            fractions=(0.6, 0.2, 0.2),
            threads=1,
            lr_step=1,
            seed=5,
            workers=workers,
            cache_mb=cache_mb,
        )

    train(cfg("a", 2), progress=False)
    train(cfg("b", 2, workers=1), progress=False)  # augmentation is seeded per sample, not per worker
    train(cfg("c", 1), progress=False)
    train(cfg("c", 2), resume=True, progress=False)
    train(cfg("d", 2, cache_mb=0), progress=False)  # decoded images kept in memory or not: the same run
    a, b, c, d = (load_checkpoint(tmp_path / r / "last.pt").state_dict for r in "abcd")
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert all(torch.equal(a[k], c[k]) for k in a)
    assert all(torch.equal(a[k], d[k]) for k in a)
    assert load_checkpoint(tmp_path / "c" / "last.pt").provenance["epochs"] == 2
    with pytest.raises(SimgraspError, match="already holds a run"):
        train(cfg("a", 3), resume=False, progress=False)
    with pytest.raises(SimgraspError, match="already trained 2 of 2"):
        train(cfg("a", 2), resume=True, progress=False)
    # re-running the same command (no resume flag) continues the run, and a finished one is left alone
    train(cfg("c", 3), progress=False)
    ck = load_checkpoint(tmp_path / "c" / "last.pt")
    assert ck.provenance["epochs"] == 3 and len(ck.provenance["resumed_with"]) == 2
    assert train(cfg("c", 3), progress=False).epochs_done == 3
    assert load_checkpoint(tmp_path / "c" / "last.pt").provenance["epochs"] == 3
    with pytest.raises(SimgraspError, match="settings differ"):
        train(TrainConfig(**{**cfg("c", 4).to_dict(), "lr": 1e-4}), progress=False)


@pytest.mark.slow
def test_bf16_training_is_seeded_learns_and_writes_a_plain_fp32_checkpoint(data, tmp_path):
    def cfg(out, precision):
        return TrainConfig(
            data=str(data),
            out=str(tmp_path / out),
            size=SIZE,
            epochs=3,
            batch_size=8,
            fractions=(0.6, 0.2, 0.2),
            threads=1,
            lr_step=2,
            seed=5,
            precision=precision,
        )

    res = train(cfg("bf", "bf16"), progress=False)
    train(cfg("bf2", "bf16"), progress=False)
    a, b = (load_checkpoint(tmp_path / r / "last.pt") for r in ("bf", "bf2"))
    assert all(torch.equal(a.state_dict[k], b.state_dict[k]) for k in a.state_dict)  # same seed, same weights
    assert all(v.dtype != torch.bfloat16 and v.is_contiguous() for v in a.state_dict.values())
    assert res.log[-1]["train_loss"] < res.log[0]["train_loss"]
    assert a.provenance["train_config"]["precision"] == "bf16"
    Detector.from_checkpoint(tmp_path / "bf" / "best.pt")  # loads into a plain fp32 model
    with pytest.raises(SimgraspError, match="settings differ"):  # precision is part of the run
        train(TrainConfig(**{**cfg("bf", "fp32").to_dict(), "epochs": 4}), progress=False)
    with pytest.raises(SimgraspError, match="precision must be one of"):
        TrainConfig(data=str(data), out=str(tmp_path / "x"), precision="fp16")


def test_native_bf16_agrees_with_the_cpu_flags():
    flags = cpu_flags()
    if not flags:
        pytest.skip("no x86 CPU flags in /proc/cpuinfo")
    assert train_mod.native_bf16() == bool(flags & {"amx_tile", "avx512_bf16"})


@pytest.mark.slow
def test_bf16_on_a_cpu_that_emulates_it_warns_and_keeps_bf16(data, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(train_mod, "native_bf16", lambda: False)

    def cfg(out, precision):
        return TrainConfig(
            data=str(data),
            out=str(tmp_path / out),
            size=SIZE,
            epochs=1,
            batch_size=8,
            fractions=(0.6, 0.2, 0.2),
            threads=1,
            seed=5,
            precision=precision,
        )

    train(cfg("bf", "bf16"), progress=False)
    assert "without AMX or AVX512-BF16" in capsys.readouterr().err
    assert load_checkpoint(tmp_path / "bf" / "last.pt").provenance["train_config"]["precision"] == "bf16"
    train(cfg("fp", "fp32"), progress=False)
    assert "AVX512-BF16" not in capsys.readouterr().err
    monkeypatch.setattr(train_mod, "native_bf16", lambda: True)
    train(cfg("bf2", "bf16"), progress=False)
    assert "AVX512-BF16" not in capsys.readouterr().err


@pytest.mark.slow
def test_clear_errors(data, run, tmp_path):
    assert main(["train", "--data", str(tmp_path / "missing"), "--out", str(tmp_path / "r"), *ARGS]) == 2
    (tmp_path / "empty").mkdir()
    with pytest.raises(SimgraspError, match="no Jacquard"):
        train(TrainConfig(data=str(tmp_path / "empty"), out=str(tmp_path / "r")), progress=False)
    with pytest.raises(SimgraspError, match="image-wise split"):
        evaluate_checkpoint(str(data), str(run / "best.pt"), split="object")
    with pytest.raises(SimgraspError, match="not found"):
        evaluate_checkpoint(str(data), str(tmp_path / "none.pt"))
    other = tmp_path / "other"
    write_fixture(other, n=20, seed=9)
    with pytest.raises(SimgraspError, match="not the dataset"):
        evaluate_checkpoint(str(other), str(run / "best.pt"))


@pytest.mark.slow
def test_eval_fold_all_scores_a_dataset_the_checkpoint_was_not_trained_on(data, run, tmp_path, capsys):
    foreign = tmp_path / "foreign"
    write_fixture(tmp_path / "two", n=2, n_objects=2, seed=11)  # 2 images: too few for the 3-fold split
    with pytest.raises(SimgraspError, match="too few for a"):
        evaluate_checkpoint(str(tmp_path / "two"), str(run / "best.pt"))
    assert evaluate_checkpoint(str(tmp_path / "two"), str(run / "best.pt"), fold="all").n_images == 2
    write_fixture(foreign, n=6, n_objects=2, seed=11)
    with pytest.raises(SimgraspError, match="not the dataset"):
        evaluate_checkpoint(str(foreign), str(run / "best.pt"))
    res = evaluate_checkpoint(str(foreign), str(run / "best.pt"), fold="all")
    assert res.n_images == 6 and res.fold == "all" and len(res.best_iou) == len(res.width_err) == 6
    assert res.decode["jaw_length"] == pytest.approx(0.12 * H * SIZE / H, rel=0.05)  # that dataset's own jaw
    # the same images scored one by one with the metric agree
    ck = load_checkpoint(run / "best.pt")
    ds = GraspDataset(open_reader(foreign), None, ck.pre)
    again = evaluate_net(Detector.from_checkpoint(ck, channels_last=False).net, ds, res.decode)
    assert again.best_iou == res.best_iou and again.accuracy_width == res.accuracy_width
    assert all(w <= a for w, a in zip(res.best_iou_width, res.best_iou))
    assert (
        main(
            [
                "eval",
                "--data",
                str(foreign),
                "--checkpoint",
                str(run / "best.pt"),
                "--fold",
                "all",
                "--json",
                "--threads",
                "1",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["n_images"] == 6 and out["accuracy"]["0.25"] == res.accuracy[0.25]
    assert out["accuracy_width"]["0.25"] == res.accuracy_width[0.25]
    assert (
        main(["eval", "--data", str(foreign), "--checkpoint", str(run / "best.pt"), "--fold", "all", "--threads", "1"])
        == 0
    )
    assert "width within 25%" in capsys.readouterr().out
    # its own training data is refused: --fold all is for data it has not seen
    with pytest.raises(SimgraspError, match="was trained on"):
        evaluate_checkpoint(str(data), str(run / "best.pt"), fold="all")


def test_a_run_resumed_on_another_cpu_records_each_machine_with_its_own_epochs_and_cpu_time(
    data, tmp_path, monkeypatch
):
    """The brief's machines change between sessions: a model card must state every CPU that trained the
    model and what it cost there, not only the last one's (issue 32: compute stated per model)."""

    def cfg(epochs):
        return TrainConfig(
            data=str(data), out=str(tmp_path / "r"), size=SIZE, epochs=epochs, batch_size=8,
            fractions=(0.6, 0.2, 0.2), threads=1, seed=5, precision="fp32",
        )  # fmt: skip

    here = train_mod._machine()
    train(cfg(2), progress=False)
    monkeypatch.setattr(train_mod, "_machine", lambda: {**here, "cpu": "Other CPU", "isa": "avx2"})
    train(cfg(3), progress=False)
    prov = load_checkpoint(tmp_path / "r" / "last.pt").provenance
    runs = prov["machines"]
    assert [(m["cpu"], m["isa"], m["epochs"]) for m in runs] == [
        (here["cpu"], here["isa"], 2),
        ("Other CPU", "avx2", 1),
    ]
    assert all(m["cpu_seconds"] > 0 for m in runs)
    assert sum(m["cpu_seconds"] for m in runs) == pytest.approx(prov["cpu_seconds"])
    assert prov["machine"]["cpu"] == "Other CPU"  # the last one, as before
    # back on the first kind: its entry grows, no third one
    monkeypatch.setattr(train_mod, "_machine", lambda: here)
    train(cfg(4), progress=False)
    runs = load_checkpoint(tmp_path / "r" / "last.pt").provenance["machines"]
    assert [(m["cpu"], m["epochs"]) for m in runs] == [(here["cpu"], 3), ("Other CPU", 1)]


def test_a_run_from_before_machines_were_kept_counts_its_epochs_to_the_machine_it_names(data, tmp_path):
    cfg = dict(data=str(data), out=str(tmp_path / "r"), size=SIZE, batch_size=8, fractions=(0.6, 0.2, 0.2), threads=1)
    train(TrainConfig(epochs=1, **cfg), progress=False)
    last = tmp_path / "r" / "last.pt"
    ck = load_checkpoint(last)
    del ck.provenance["machines"]
    save_checkpoint(last, ck)
    train(TrainConfig(epochs=2, **cfg), progress=False)
    runs = load_checkpoint(last).provenance["machines"]
    assert [(m["epochs"], m.get("last_writer_only")) for m in runs] == [(2, True)]
