"""``bench_results.py --stale``: which committed runs today's code would not reproduce, and why."""

from __future__ import annotations

import json
import shutil

import pytest

from simgrasp.bench.runfolder import stale_reasons
from simgrasp.cell import rules


def _config(**identity):
    base = {"checkpoint_sha256": None, "objects_sha256": "o" * 64, "physics": rules.PHYSICS_VERSION, "mujoco": "4.1.0"}
    return {"run": {"protocol": "single", "mu": 0.4, "trial_plan": "stratified-v1"}, "identity": {**base, **identity}}


def test_the_commit_alone_does_not_make_a_run_stale_but_physics_objects_and_settings_do():
    old = _config(git_commit="a" * 40, simgrasp_version="0.1.0")
    now = dict(_config(git_commit="b" * 40, simgrasp_version="0.2.0")["identity"])
    assert stale_reasons(old, old["run"], now) == []
    assert stale_reasons(old, dict(old["run"], mu=0.6), now) == ["mu: 0.4 -> 0.6"]
    assert stale_reasons(old, old["run"], dict(now, physics=rules.PHYSICS_VERSION + 1)) == [
        f"grasp physics version {rules.PHYSICS_VERSION} -> {rules.PHYSICS_VERSION + 1}"
    ]
    assert stale_reasons(old, old["run"], dict(now, objects_sha256="p" * 64))[0].startswith("object set")
    gone = {"run": {k: v for k, v in old["run"].items() if k != "trial_plan"}, "identity": old["identity"]}
    assert stale_reasons(gone, old["run"], now) == ["trial plan: alphabetical -> stratified-v1"]
    assert stale_reasons({"run": old["run"]}, old["run"], now)[0].startswith("identity")  # made before identities


@pytest.mark.slow  # builds a real ycb50 run: objects and hulls loaded
def test_a_committed_oracle_run_is_current_until_its_physics_changes(experiment, tmp_path):
    """A real experiment built as ``bench`` builds it: its committed copy is current; the same copy with another
    physics version or mu is to be re-run, with the reason; a missing one is to be run."""
    br = experiment("bench_results")
    exps = json.loads(br.CONFIGS.read_text())["experiments"]
    name = "single-oracle"
    shutil.copytree(br.ROOT / "experiments" / "results" / name, tmp_path / name)
    assert br.staleness(name, exps[name], tmp_path) == (br.CURRENT, [])
    cfg_path = tmp_path / name / "config.json"
    cfg = json.loads(cfg_path.read_text())
    cfg["identity"]["physics"] = rules.PHYSICS_VERSION - 1
    cfg["run"]["mu"] = 0.5
    cfg_path.write_text(json.dumps(cfg))
    state, why = br.staleness(name, exps[name], tmp_path)
    assert state == br.RERUN and why == [
        f"grasp physics version {rules.PHYSICS_VERSION - 1} -> {rules.PHYSICS_VERSION}",
        "mu: 0.5 -> 0.4",
    ]
    shutil.rmtree(tmp_path / name)
    assert br.staleness(name, exps[name], tmp_path) == (br.RERUN, ["not run yet"])
    table, rerun = br.stale_table({name: exps[name], "broken": ["single", "--policy", "nope.py:detect"]}, tmp_path)
    assert rerun == [name] and f"| {name} | {br.RERUN} | not run yet |" in table
    assert f"| broken | {br.CANNOT} |" in table  # a command bench refuses is a row, not the end of the table


@pytest.mark.slow  # builds a real ycb50 run twice
def test_a_rerun_resumes_its_own_interrupted_folder_and_restarts_another(experiment, tmp_path, monkeypatch):
    """``--rerun-stale`` passes ``--restart`` only where ``bench`` would refuse the folder: a session that stopped
    mid-way through a re-run continues it, while the folder of an older commit or other settings starts again."""
    br = experiment("bench_results")
    exps = json.loads(br.CONFIGS.read_text())["experiments"]
    name = "single-oracle"
    monkeypatch.setattr(br, "RUNS", tmp_path)
    assert not br.resumable(name, exps[name])  # no folder
    b = br._build(name, exps[name])
    (tmp_path / name).mkdir()
    cfg = {"run": json.loads(json.dumps(b.config.to_dict())), "identity": b.identity}
    (tmp_path / name / "config.json").write_text(json.dumps(cfg))
    assert br.resumable(name, exps[name])  # this code, this commit: resumed
    cfg["identity"] = dict(b.identity, git_commit="0" * 40)
    (tmp_path / name / "config.json").write_text(json.dumps(cfg))
    assert not br.resumable(name, exps[name])  # bench refuses another commit's folder: started again


def test_report_only_refuses_a_run_with_no_folder_here_and_exports_nothing(experiment, tmp_path, monkeypatch, capsys):
    br = experiment("bench_results")
    monkeypatch.setattr(br, "RUNS", tmp_path)
    monkeypatch.setattr(br, "export", lambda *a: pytest.fail("exported"))
    assert br.main(["--report-only", "single-oracle"]) == 2
    assert "no run folder" in capsys.readouterr().err
    assert br.main(["--report-only"]) == 2
