"""Training that resumes on any machine (issue 32 item 4): the precision rule, GR-ConvNet's channel option,
mid-epoch resumable state that continues to the same weights, portable checkpoints, and the model queue."""

import json
import shutil

import pytest
import torch
from helpers import write_fixture

from simgrasp.cli import main
from simgrasp.errors import SimgraspError
from simgrasp.nets import train as train_mod
from simgrasp.nets.checkpoint import load_checkpoint
from simgrasp.nets.detector import Detector
from simgrasp.nets.evaluate import evaluate_checkpoint
from simgrasp.nets.registry import ModelConfig, build_model
from simgrasp.nets.train import TrainConfig, train

torch.set_num_threads(1)
SIZE = 64


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("resume_data")
    write_fixture(root, n=20, n_objects=10)  # object-wise folds of 8, 1 and 1 objects
    return root


def _cfg(data, out, **kw):
    base = dict(
        data=str(data), out=str(out), size=SIZE, epochs=2, batch_size=4, fractions=(0.6, 0.2, 0.2), threads=1, seed=3
    )
    return TrainConfig(**{**base, **kw})


def _weights(run):
    return load_checkpoint(run / "last.pt").state_dict


def _same(a, b):
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


@pytest.mark.slow
def test_resumed_mid_epoch_gives_the_weights_of_an_uninterrupted_run(data, tmp_path, monkeypatch):
    train(_cfg(data, tmp_path / "a", save_every=2), progress=False)  # 12 training images: 3 steps an epoch
    real = train_mod.train_step
    # dies in the 4th step (the first epoch's end is the state kept) or the 5th (the state after step 4, mid-epoch)
    for stop in (4, 5):
        calls = []

        def dies(*args, stop=stop, calls=calls, **kw):
            calls.append(1)
            if len(calls) == stop:
                raise KeyboardInterrupt
            return real(*args, **kw)

        out = tmp_path / f"b{stop}"
        monkeypatch.setattr(train_mod, "train_step", dies)
        with pytest.raises(KeyboardInterrupt):
            train(_cfg(data, out, save_every=2), progress=False)
        monkeypatch.setattr(train_mod, "train_step", real)
        tr = load_checkpoint(out / "last.pt").training
        assert (tr["epoch"], tr["step"]) == (1, 0 if stop == 4 else 1)  # mid-epoch: the first epoch done + 1 step
        assert "rng" in tr and "optimizer" in tr and "scheduler" in tr
        train(_cfg(data, out, save_every=2), resume=True, progress=False)
        assert _same(_weights(tmp_path / "a"), _weights(out))  # bit for bit
        a, b = (load_checkpoint(r / "best.pt").state_dict for r in (tmp_path / "a", out))
        assert _same(a, b)
        log_a, log_b = (load_checkpoint(r / "last.pt").provenance["curve"] for r in (tmp_path / "a", out))
        drop = ("seconds", "cpu_seconds")
        assert [{k: v for k, v in r.items() if k not in drop} for r in log_a] == [
            {k: v for k, v in r.items() if k not in drop} for r in log_b
        ]


@pytest.mark.slow
def test_state_every_k_steps_leaves_the_run_unchanged(data, tmp_path):
    """Writing the state mid-epoch draws no random number: the run is the one that writes it only per epoch."""
    train(_cfg(data, tmp_path / "per_epoch"), progress=False)
    train(_cfg(data, tmp_path / "every_step", save_every=1), progress=False)
    assert _same(_weights(tmp_path / "per_epoch"), _weights(tmp_path / "every_step"))


@pytest.mark.slow
def test_precision_auto_follows_the_cpu_an_explicit_flag_overrides_and_a_resume_keeps_it(
    data, tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(train_mod, "native_bf16", lambda: False)
    assert TrainConfig(data="x", out="y").precision == "auto"
    train(_cfg(data, tmp_path / "fp", epochs=1), progress=False)
    ck = load_checkpoint(tmp_path / "fp" / "last.pt")
    assert ck.provenance["train_config"]["precision"] == "fp32"
    assert ck.provenance["precision"] == {"chosen": "fp32", "asked": "auto", "native_bf16": False}
    monkeypatch.setattr(train_mod, "native_bf16", lambda: True)
    train(_cfg(data, tmp_path / "bf", epochs=1), progress=False)
    assert load_checkpoint(tmp_path / "bf" / "last.pt").provenance["train_config"]["precision"] == "bf16"
    train(_cfg(data, tmp_path / "forced", epochs=1, precision="fp32"), progress=False)
    assert load_checkpoint(tmp_path / "forced" / "last.pt").provenance["precision"]["chosen"] == "fp32"
    # the bf16 run resumed on a CPU without native bf16: it stays bf16 (its weights are a bf16 run's), with a warning
    monkeypatch.setattr(train_mod, "native_bf16", lambda: False)
    capsys.readouterr()
    train(_cfg(data, tmp_path / "bf", epochs=2), progress=False)
    assert "without AMX or AVX512-BF16" in capsys.readouterr().err
    ck = load_checkpoint(tmp_path / "bf" / "last.pt")
    assert ck.provenance["train_config"]["precision"] == "bf16" and ck.provenance["epochs"] == 2
    with pytest.raises(SimgraspError, match="settings differ from the run there: precision"):
        train(_cfg(data, tmp_path / "fp", epochs=2, precision="bf16"), progress=False)


@pytest.mark.slow
def test_grconvnet_channels_and_size_recorded_and_rebuilt(data, tmp_path, capsys):
    out = tmp_path / "gr16"
    argv = ["train", "--data", str(data), "--out", str(out), "--model", "grconvnet", "--channels", "16"]
    assert (
        main([*argv, "--size", "48", "--epochs", "1", "--batch-size", "4", "--fractions", "0.6,0.2,0.2", "--quiet"])
        == 0
    )
    ck = load_checkpoint(out / "best.pt")
    assert ck.model.base == 16 and ck.input_size == 48
    assert ck.provenance["train_config"]["channels"] == 16
    assert "--channels 16" in ck.provenance["command"]
    n16 = sum(p.numel() for p in build_model(ModelConfig("grconvnet", base=16)).parameters())
    n32 = sum(p.numel() for p in build_model(ModelConfig("grconvnet")).parameters())
    assert sum(p.numel() for p in ck.build().parameters()) == n16 < n32
    Detector.from_checkpoint(out / "best.pt")  # what a --policy grconvnet --checkpoint loads
    capsys.readouterr()
    assert (
        main(["train", "--data", str(data), "--out", str(tmp_path / "e"), "--model", "edinet", "--channels", "16"]) == 2
    )
    err = capsys.readouterr().err.strip()
    assert "--channels" in err and "grconvnet" in err and len(err.splitlines()) == 1
    with pytest.raises(SimgraspError, match="16, 32"):
        ModelConfig("grconvnet", base=24)


@pytest.mark.slow
def test_checkpoint_names_no_machine_path(data, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data").symlink_to(data)
    train(_cfg(tmp_path / "data", tmp_path / "runs" / "r", epochs=1), progress=False, command="simgrasp train")
    ck = load_checkpoint(tmp_path / "runs" / "r" / "best.pt")
    text = json.dumps(ck.provenance)
    assert str(tmp_path) not in text
    assert ck.provenance["dataset"] == "data" and ck.provenance["train_config"]["out"] == "runs/r"
    # without its path, the checkpoint still knows its data: a copy of it elsewhere is refused by --fold all
    copy = tmp_path / "elsewhere" / "copy"
    shutil.copytree(data, copy)
    with pytest.raises(SimgraspError, match="was trained on"):
        evaluate_checkpoint(str(copy), str(tmp_path / "runs" / "r" / "best.pt"), fold="all")
    other = tmp_path / "other"
    write_fixture(other, n=20, n_objects=10, seed=9)
    assert evaluate_checkpoint(str(other), str(tmp_path / "runs" / "r" / "best.pt"), fold="all").n_images == 20


def _dataset_manifest(data):
    (data / "manifest.json").write_text(json.dumps({"status": "complete", "config": {"seed": 3}}))


def test_train_models_lists_the_plan_with_measured_cpu_hours(experiment, data, tmp_path, capsys, monkeypatch):
    tm = experiment("train_models")
    calls = []

    def timed(
        data_dir, model_args, size, steps, precision
    ):  # the measured CPU s a step: known here, so the sum is checked
        calls.append(model_args)
        return {"cpu_s_per_step": 0.5, "steps": steps, "batch_size": tm.BATCH, "precision": "fp32"}

    monkeypatch.setattr(tm, "time_steps", timed)
    _dataset_manifest(data)
    try:
        argv = ["--data", str(data), "--list", "--runs", str(tmp_path / "runs"), "--split", "object"]
        assert tm.main(argv) == 0
    finally:
        (data / "manifest.json").unlink()
    lines = [x for x in capsys.readouterr().out.splitlines() if "CPU s/step" in x]
    assert [x.split(":")[0].strip() for x in lines] == [f"object/{n}" for n, _ in tm.MODELS]
    assert len(calls) == len(tm.MODELS)
    for line in lines:  # 100 k samples: ceil(100000 / n_train) epochs of ceil(n_train / 8) steps, 0.5 CPU s each
        steps = int(line.split(" steps of ")[0].rsplit(" ", 1)[1])
        assert steps >= 100_000 / 8 and f"= {steps * 0.5 / 3600:.2f} CPU-h" in line
    assert not (tmp_path / "runs").exists()  # a plan trains nothing


@pytest.mark.slow
def test_train_models_measures_a_real_step(experiment, data):
    tm = experiment("train_models")
    t = tm.time_steps(str(data), dict(tm.MODELS)["grconvnet"], 48, 1)
    assert t["cpu_s_per_step"] > 0 and t["precision"] in ("fp32", "bf16")


@pytest.mark.slow
def test_train_models_resumes_installs_and_removes_the_state(experiment, data, tmp_path, capsys):
    tm = experiment("train_models")
    runs, models = tmp_path / "runs", tmp_path / "models"
    argv = ["--data", str(data), "--runs", str(runs), "--models", str(models), "--only", "edinet_d"]
    small = ["--split", "object", "--samples", "12", "--size", "48"]
    _dataset_manifest(data)
    try:
        assert tm.main([*argv, *small]) == 0
        assert (runs / "object" / "edinet_d" / "last.pt").is_file()
        capsys.readouterr()
        assert tm.main([*argv, *small]) == 0
        assert "object/edinet_d: finished" in capsys.readouterr().out  # not trained again
        assert tm.main([*argv, "--install"]) == 0
        assert (models / "edinet_d.pt").is_file() and not (runs / "object" / "edinet_d").exists()
        capsys.readouterr()
        assert tm.main([*argv, *small]) == 0
        assert "object/edinet_d: installed" in capsys.readouterr().out
    finally:
        (data / "manifest.json").unlink()
    ck = load_checkpoint(models / "edinet_d.pt")
    assert str(tmp_path) not in json.dumps(ck.provenance)
    # best.pt's provenance stops at its epoch; the installed one also keeps the whole run's compute and curve
    run = ck.provenance["run"]
    assert run["epochs"] == len(run["curve"]) >= ck.provenance["epochs"] and run["cpu_seconds"] > 0
