"""The README's results block says which checkpoint made each network row."""

from __future__ import annotations

import hashlib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_a_network_row_names_its_checkpoint(experiment):
    rr = experiment("readme_results")
    shipped = ROOT / "models" / "edinet_rgbd.pt"
    sha = hashlib.sha256(shipped.read_bytes()).hexdigest()
    note = rr._model({"identity": {"checkpoint_sha256": sha}})
    from simgrasp.nets.checkpoint import load_checkpoint

    prov = load_checkpoint(shipped).provenance
    assert Path(prov["dataset"]).name in note and f"epoch {prov['epochs']}" in note
    assert rr._model({"identity": {"checkpoint_sha256": "0" * 64}}) == " *(an earlier checkpoint)*"
    assert rr._model({"identity": {"checkpoint_sha256": None}}) == ""  # the oracles run no network


def test_image_policy_rows_made_with_the_old_grasp_depth_are_marked(experiment):
    rr = experiment("readme_results")
    now = {"physics": rr.PHYSICS_VERSION}  # made on today's grasp physics (test_physics_version.py: the old mark)
    net = {"policy": {"kind": "network", "name": "edinet"}, "grasp_force": 40.0}
    assert "20 mm deep" in rr._physics({"run": net})  # a run config from before grasp_depth was recorded
    assert rr._physics({"run": dict(net, grasp_depth=0.03), "identity": now}) == "40 N, flex"
    oracle = {"policy": {"kind": "oracle", "name": "oracle"}, "grasp_force": 40.0}
    assert rr._physics({"run": oracle, "identity": now}) == "40 N, flex"  # the oracle always used the rule
    assert "1750 N/m" in rr._physics({"run": {"policy": {"kind": "oracle"}}})
    checked = dict(net, grasp_depth=0.03, check_fingers=True)
    assert "not the housing" in rr._physics({"run": checked})  # a finger check made before the housing's
    assert rr._physics({"run": dict(checked, clearance={"housing": True}), "identity": now}) == "40 N, flex"


def test_the_width_correlation_cell_shows_both_correlations_or_nothing(experiment):
    rr = experiment("readme_results")
    assert rr._width_r({"width_correlation": {"r_trials": 0.4087, "r_line": 0.4206}}) == "0.41 / 0.42"
    assert rr._width_r({"width_correlation": {"r_trials": None, "r_line": -0.0152}}) == "- / -0.02"
    assert rr._width_r({}) == ""  # a summary made before the correlation was computed


def test_the_committed_results_index_is_the_one_the_committed_runs_make(experiment):
    """experiments/results/bench.md lists each exported run's own headline and commit: a run copied in without
    regenerating it leaves a stale index (bench_results.py writes it after each export)."""
    br = experiment("bench_results")
    results = br.ROOT / "experiments" / "results"
    assert (results / "bench.md").read_text() == br.index_text(results)


def test_a_row_of_a_model_trained_on_an_older_generator_says_so_not_just_its_folder(experiment, monkeypatch):
    """Two datasets can share a folder name (sim2k was generated twice, generator 2 then 4): a GG-CNN trained on
    the first read "(sim2k, epoch 48)" beside EDINet's "(sim2k, epoch 51)" on the second, as if on the same data."""
    from simgrasp.datagen.generate import GENERATOR_VERSION

    rr = experiment("readme_results")
    prov = {"dataset": "data/sim2k", "epochs": 48, "dataset_manifest": {"generator_version": "2"}}
    monkeypatch.setattr(rr, "_shipped", lambda: {"a" * 64: prov})
    note = rr._model({"identity": {"checkpoint_sha256": "a" * 64}})
    assert note == " *(sim2k of generator 2, not retrained yet, epoch 48)*"
    assert rr.retrain_note(prov) == f"trained on generator-2 data (today's: {GENERATOR_VERSION})"
    today = dict(prov, dataset_manifest={"generator_version": GENERATOR_VERSION})
    monkeypatch.setattr(rr, "_shipped", lambda: {"a" * 64: today})
    assert rr._model({"identity": {"checkpoint_sha256": "a" * 64}}) == " *(sim2k, epoch 48)*"
    assert rr.retrain_note(today) is None
    assert "generator-?" in rr.retrain_note({"dataset": "data/x"})  # no manifest: not taken for today's
