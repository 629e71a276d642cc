"""The benchmark protocols end to end, with a few real simulated trials each (primitives, oracle)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import VOLATILE, records

from simgrasp.bench.examples import RECORDED
from simgrasp.bench.protocols.single import trial_plan
from simgrasp.cli import main
from simgrasp.runner import read_results


def _bench(*argv, videos="0"):
    """``simgrasp bench ...``; no report films unless asked (``videos=None``: the default), they cost seconds each."""
    extra = [] if videos is None else ["--report-videos", videos]
    assert main(["bench", *argv, "--no-progress", *extra]) == 0


def _records(run):
    return records(run, drop=VOLATILE)


SINGLE = ["single", "--policy", "oracle", "--set", "primitives", "--trials", "4", "--seed", "3"]


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    """One uninterrupted 4-trial oracle run, shared by the tests that compare against it."""
    run = tmp_path_factory.mktemp("bench") / "full"
    _bench(*SINGLE, "--out", str(run), videos=None)
    return run


@pytest.mark.sim
@pytest.mark.slow
def test_single_oracle_writes_the_run_folder(full_run):
    run = full_run
    for f in (
        "config.json",
        "trials.jsonl",
        "summary.json",
        "timing.json",
        "report.md",
        "report.html",
        "plots/per_object_success.png",
        "videos/index.json",
    ):
        assert (run / f).is_file(), f
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["run"]["trials"] == 4 and cfg["run"]["policy"]["kind"] == "ceiling"
    assert cfg["provenance"]["command"].startswith("simgrasp bench single --policy oracle")
    recs = _records(run)
    # The seeded plan of --seed 3 (simgrasp.bench.protocols.single.trial_plan): each object once, then a second round.
    plan = trial_plan(["box", "cylinder", "sphere"], 4, 3)
    assert [(r["object"], r["pose"]) for r in recs] == plan
    assert sorted(o for o, _ in plan[:3]) == ["box", "cylinder", "sphere"] and [p for _, p in plan] == [0, 0, 0, 1]
    s = json.loads((run / "summary.json").read_text())
    assert s["total"]["trials"] == 4
    assert s["total"]["success"] == sum(r["success"] for r in recs) > 0
    assert s["per_object"][plan[3][0]]["trials"] == 2
    assert "wall" not in json.dumps(s)  # timing lives in timing.json only
    assert all("grasp" in r and "image_grasp" in r and not r.get("crash") for r in recs)
    report = (run / "report.md").read_text()
    assert "Table 5" in report and "real robot" in report and cfg["provenance"]["command"] in report
    # The end of a run films a few example trials (by default), from the states they recorded as they ran.
    films = json.loads((run / "videos" / "index.json").read_text())
    assert films and all(f["message"] == RECORDED for f in films.values())
    # `simgrasp bench report` regenerates it from the run folder's files alone.
    (run / "report.md").unlink()
    (run / "plots" / "per_object_success.png").unlink()
    assert main(["bench", "report", str(run)]) == 0
    assert (run / "report.md").read_text() == report and (run / "plots" / "per_object_success.png").is_file()


@pytest.mark.sim
@pytest.mark.slow
def test_interrupted_run_resumes_to_the_same_results(full_run, tmp_path):
    """Kill a real run mid-way (SIGKILL), rerun the same command: same trials and summary as uninterrupted."""
    part = tmp_path / "part"
    cmd = [sys.executable, "-m", "simgrasp.cli", "bench", *SINGLE, "--out", str(part), "--no-progress"]
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    trials = part / "trials.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if trials.exists() and trials.read_text().count("\n") >= 1:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    n_before = len(read_results(trials))
    assert 1 <= n_before < 4, "the kill should land mid-run"
    assert not (part / "summary.json").exists()

    _bench(*SINGLE, "--out", str(part))
    assert _records(part) == _records(full_run)
    assert (part / "summary.json").read_text() == (full_run / "summary.json").read_text()


@pytest.mark.sim
@pytest.mark.slow
def test_results_do_not_depend_on_workers(full_run, tmp_path):
    _bench(*SINGLE, "--workers", "2", "--out", str(tmp_path / "w2"))
    assert _records(tmp_path / "w2") == _records(full_run)
    assert (tmp_path / "w2" / "summary.json").read_text() == (full_run / "summary.json").read_text()


@pytest.mark.sim
@pytest.mark.slow
def test_changed_settings_refuse_to_resume(tmp_path, capsys):
    run = tmp_path / "r"
    _bench("single", "--policy", "oracle", "--set", "primitives", "--trials", "1", "--out", str(run))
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
            "--mu",
            "0.3",
            "--out",
            str(run),
            "--no-progress",
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "mu: 0.4 -> 0.3" in err


@pytest.mark.sim
@pytest.mark.slow
def test_clutter_episode_runs_to_an_end_condition(tmp_path):
    run = tmp_path / "clutter"
    _bench(
        "clutter", "--policy", "oracle", "--set", "primitives", "--episodes", "1", "--n-objects", "3", "--out", str(run)
    )
    (ep,) = _records(run)
    assert ep["end_reason"] in {"cleared", "no_grasp", "consecutive_failures", "max_attempts"}
    assert ep["attempts"] == len(ep["attempt_log"]) <= 6
    assert ep["successes"] == sum(a["success"] for a in ep["attempt_log"])
    assert ep["removed"] + len(ep["remaining"]) + ep["left_workspace"] <= 3
    if ep["end_reason"] == "cleared":
        assert not ep["remaining"]
    s = json.loads((run / "summary.json").read_text())
    assert s["total"]["attempts"] == ep["attempts"] and s["total"]["n_objects"] == 3
    pushed = {n for a in ep["attempt_log"] for n in a.get("pushed_out", [])}
    assert s["total"]["n_start"] == 3 - len(set(ep["left_workspace_objects"]) - pushed)
    assert "Table 6" in (run / "report.md").read_text() and "declutter, of start" in (run / "report.md").read_text()
    # a run summarized before the figure existed gets it back from its records, the rest unchanged
    old = {**s, "total": {k: v for k, v in s["total"].items() if k not in ("n_start", "declutter_rate_start")}}
    (run / "summary.json").write_text(json.dumps(old))
    assert main(["bench", "report", str(run), "--resummarize", "--videos", "0"]) == 0
    assert json.loads((run / "summary.json").read_text()) == s


@pytest.mark.sim
@pytest.mark.slow
def test_user_policy_module_function_is_loaded_and_used(tmp_path, monkeypatch):
    """`--policy module:function`: the user's detector is imported and its grasps are executed."""
    (tmp_path / "userpol.py").write_text(
        "from pathlib import Path\n"
        "import sys\n"
        f"sys.path.insert(0, {str(Path(__file__).resolve().parents[1] / 'examples')!r})\n"
        "from my_policy import detect as _detect\n"
        f"LOG = {str(tmp_path / 'calls.txt')!r}\n"
        "def detect(rgb, depth, K):\n"
        "    with open(LOG, 'a') as fh:\n"  # the detector runs in a worker process
        "        fh.write(str(depth.shape) + '\\n')\n"
        "    return _detect(rgb, depth, K)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    run = tmp_path / "user"
    _bench("single", "--policy", "userpol:detect", "--set", "primitives", "--trials", "2", "--out", str(run))
    assert (tmp_path / "calls.txt").read_text().splitlines() == ["(480, 640)", "(480, 640)"]
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["run"]["policy"] == {
        "name": "userpol:detect",
        "kind": "user",
        "checkpoint": None,
        "checkpoint_sha256": None,
    }
    recs = _records(run)
    assert all(r.get("grasp") and not r.get("crash") for r in recs), recs


def _untrained_checkpoint(path, name="edinet", mode="rgbd"):
    """A real checkpoint file of a randomly initialised network (plumbing only: no claim about its grasps)."""
    import torch

    from simgrasp.data.preprocess import PreprocessConfig
    from simgrasp.nets.checkpoint import Checkpoint, save_checkpoint
    from simgrasp.nets.registry import ModelConfig, build_model

    torch.manual_seed(0)
    cfg = ModelConfig(name=name, input_mode=mode)
    pre = PreprocessConfig(mode=mode, output_size=224)
    from dataclasses import asdict

    save_checkpoint(
        path, Checkpoint(model=cfg, input_size=224, preprocess=asdict(pre), state_dict=build_model(cfg).state_dict())
    )
    return path


@pytest.mark.sim
@pytest.mark.slow
def test_network_policy_runs_from_a_checkpoint(tmp_path, capsys):
    ckpt = _untrained_checkpoint(tmp_path / "edinet.pt")
    run = tmp_path / "net"
    _bench(
        "single",
        "--policy",
        "edinet",
        "--checkpoint",
        str(ckpt),
        "--set",
        "primitives",
        "--trials",
        "1",
        "--out",
        str(run),
    )
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["run"]["policy"]["kind"] == "network" and len(cfg["run"]["policy"]["checkpoint_sha256"]) == 64
    (rec,) = _records(run)
    assert not rec.get("crash"), rec.get("traceback")
    assert rec.get("grasp") or rec.get("no_grasp")
    # The checkpoint must hold the architecture the policy names.
    rc = main(["bench", "single", "--policy", "ggcnn", "--checkpoint", str(ckpt), "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "edinet" in err


@pytest.mark.sim
@pytest.mark.slow
def test_mu_sweep_grasps_the_same_scenes_at_every_mu(tmp_path):
    run = tmp_path / "mu"
    _bench(
        "mu-sweep", "--policy", "oracle", "--set", "primitives", "--trials", "2", "--mu", "0.2,0.5", "--out", str(run)
    )
    recs = _records(run)
    assert [r["mu_key"] for r in recs] == ["0.2", "0.2", "0.5", "0.5"]
    assert [r["seed"] for r in recs[:2]] == [r["seed"] for r in recs[2:]]  # paired scenes
    for a, b in zip(recs[:2], recs[2:]):
        assert b["grasp"]["width_open"] == a["grasp"]["width_open"]
        assert (
            abs(b["grasp"]["width_close"] - 2.5 * a["grasp"]["width_close"]) < 1e-5
        )  # w_c = mu * w_o (records keep 6 digits)
    s = json.loads((run / "summary.json").read_text())
    assert sorted(s["per_mu"]) == ["0.2", "0.5"] and s["per_mu"]["0.2"]["trials"] == 2
    assert (run / "plots" / "mu_sweep.png").is_file()


@pytest.mark.sim
@pytest.mark.slow
def test_objects_folder_is_an_object_set(tmp_path, capsys):
    """`--objects DIR`: a folder of stored objects (as `simgrasp objects import` writes) runs like a built-in set."""
    from simgrasp.objects.primitives import box
    from simgrasp.objects.store import save_object

    save_object(box("my_box"), tmp_path / "objs")
    run = tmp_path / "run"
    _bench("single", "--policy", "oracle", "--objects", str(tmp_path / "objs"), "--trials", "1", "--out", str(run))
    (rec,) = _records(run)
    assert rec["object"] == "my_box" and rec.get("grasp")
    assert json.loads((run / "config.json").read_text())["run"]["objects"] == str((tmp_path / "objs").resolve())
    (tmp_path / "empty").mkdir()
    assert (
        main(
            [
                "bench",
                "single",
                "--policy",
                "oracle",
                "--objects",
                str(tmp_path / "empty"),
                "--out",
                str(tmp_path / "x"),
            ]
        )
        == 2
    )
    assert "holds no simgrasp objects" in capsys.readouterr().err
