"""The Ray backend on a local Ray instance started here: the same records and files as the local pool.

Skipped when Ray (the ``ray`` extra, ``pip install -e ".[test]"`` installs it) is not importable.
"""

import json
import os
from dataclasses import replace
from pathlib import Path

import pytest

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'simgrasp[ray]')")

from helpers import VOLATILE, records  # noqa: E402

from simgrasp.cli import main  # noqa: E402
from simgrasp.runner import run_trials  # noqa: E402

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def local_ray():
    """One 2-CPU Ray instance for the module; Ray's workers import simgrasp and this folder's modules."""
    if ray.is_initialized():
        ray.shutdown()
    path = os.pathsep.join([str(HERE.parent), str(HERE)] + [p for p in [os.environ.get("PYTHONPATH")] if p])
    env = {"PYTHONPATH": path, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}
    ray.init(
        num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR", runtime_env={"env_vars": env}
    )
    yield ray
    ray.shutdown()


def _records(path):
    return records(path, drop=VOLATILE)


@pytest.mark.sim
@pytest.mark.slow
def test_bench_single_on_ray_writes_the_trials_of_the_local_pool(local_ray, tmp_path):
    argv = [
        "bench",
        "single",
        "--policy",
        "oracle",
        "--set",
        "primitives",
        "--trials",
        "6",
        "--workers",
        "2",
        "--seed",
        "3",
        "--no-progress",
        "--report-videos",
        "0",
    ]
    assert main(argv + ["--out", str(tmp_path / "local")]) == 0
    assert main(argv + ["--backend", "ray", "--out", str(tmp_path / "ray")]) == 0
    a, b = _records(tmp_path / "local" / "trials.jsonl"), _records(tmp_path / "ray" / "trials.jsonl")
    assert len(a) == 6 and a == b
    # the pictures came back from the workers as bytes and were written by the driver
    pa = sorted(p.name for p in (tmp_path / "local" / "pictures").glob("*.obs.png"))
    pb = sorted(p.name for p in (tmp_path / "ray" / "pictures").glob("*.obs.png"))
    assert pa == pb and pa == sorted(f"{r['id']}.obs.png" for r in a if r.get("picture"))
    for name in pa:
        assert (tmp_path / "local" / "pictures" / name).read_bytes() == (
            tmp_path / "ray" / "pictures" / name
        ).read_bytes()
    assert json.loads((tmp_path / "ray" / "timing.json").read_text())["backend"] == "ray"
    assert (tmp_path / "ray" / "summary.json").read_text() == (tmp_path / "local" / "summary.json").read_text()


@pytest.mark.sim
@pytest.mark.slow
def test_dead_and_hung_ray_workers_are_recorded_and_replaced(local_ray, tmp_path):
    from test_bench_faults import _faulty, _specs

    kinds = ["ok", "exit", "hang", "sysexit", "ok"]
    res = run_trials(
        _specs(kinds), _faulty, tmp_path / "t.jsonl", workers=2, trial_timeout=5, progress=False, backend="ray"
    )
    assert [r.get("status") for r in res] == [None, "worker_died", "timeout", "crash", None]
    assert res[1]["object"] == "obj1" and res[2]["timeout_s"] == 5 and "SystemExit: 3" in res[3]["error"]
    assert res[4]["value"] == 208


@pytest.mark.sim
@pytest.mark.slow
def test_dataset_on_ray_writes_the_same_files(local_ray, tmp_path):
    from simgrasp.datagen.generate import LOG_NAME, MANIFEST_NAME, GenerateConfig, generate

    cfg = replace(GenerateConfig(seed=11), candidates_per_scene=3)
    generate(tmp_path / "local", 2, cfg, workers=1, progress=False)
    generate(tmp_path / "ray", 2, cfg, workers=2, progress=False, backend="ray")

    def files(root):
        return {
            p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted(root.rglob("*"))
            if p.is_file() and p.name not in (LOG_NAME, MANIFEST_NAME)
        }

    a, b = files(tmp_path / "local"), files(tmp_path / "ray")
    assert len(a) >= 10 and a.keys() == b.keys() and all(a[k] == b[k] for k in a)
    assert _records(tmp_path / "local" / LOG_NAME) == _records(tmp_path / "ray" / LOG_NAME)


def test_ray_backend_without_ray_is_one_line(monkeypatch, capsys, tmp_path):
    import builtins

    real = builtins.__import__

    def no_ray(name, *a, **k):
        if name == "ray" or name.startswith("ray."):
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    rc = main(
        [
            "bench",
            "single",
            "--policy",
            "oracle",
            "--set",
            "primitives",
            "--trials",
            "1",
            "--backend",
            "ray",
            "--out",
            str(tmp_path / "x"),
            "--no-progress",
        ]
    )
    assert rc == 2
    assert "pip install 'simgrasp[ray]'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
