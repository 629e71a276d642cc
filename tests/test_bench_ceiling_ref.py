"""Reports print the committed ceiling run on the same trials beside their own result, for every protocol."""

import json

import pytest

from simgrasp.bench import ceiling_ref

RUN = {
    "protocol": "mu-sweep",
    "objects": "ycb50",
    "seed": 0,
    "trials": 10,
    "mus": [0.2, 0.4],
    "grasp_force": 40.0,
    "width": "adaptive",
}


def _commit(root, name, run, summary):
    d = root / name
    d.mkdir(parents=True)
    (d / "config.json").write_text(json.dumps({"run": run, "provenance": {"git_commit": "abc123"}}))
    (d / "summary.json").write_text(json.dumps(summary))


@pytest.fixture
def results(tmp_path, monkeypatch):
    monkeypatch.setattr(ceiling_ref, "results_dir", lambda: tmp_path)
    return tmp_path


def test_mu_sweep_prints_the_ceiling_per_mu(results):
    """A mu-sweep summary has no 'total' (it failed with KeyError): its ceiling is given per mu."""
    _commit(
        results,
        "mu-sweep-oracle",
        {**RUN, "policy": {"kind": "ceiling"}},
        {"per_mu": {"0.2": {"success_rate": 0.96}, "0.4": {"success_rate": 0.9}}},
    )
    lines = ceiling_ref.ceiling_lines({**RUN, "policy": {"kind": "geometric"}}, "mu 0.2: 80 %")
    assert "mu 0.2: 96 %, mu 0.4: 90 %" in lines[0] and "mu-sweep-oracle" in lines[0]


def test_single_and_clutter_ceilings(results):
    single = {**RUN, "protocol": "single", "mus": None, "mu": 0.4}
    _commit(
        results,
        "single-oracle",
        {**single, "policy": {"kind": "ceiling"}},
        {"total": {"success": 9, "trials": 10, "success_rate": 0.9}},
    )
    assert "9/10 (90.0 %)" in ceiling_ref.ceiling_lines({**single, "policy": {"kind": "network"}}, "x")[0]
    clutter = {**single, "protocol": "clutter", "episodes": 2}
    _commit(
        results,
        "clutter-oracle",
        {**clutter, "policy": {"kind": "ceiling"}},
        {"total": {"successes": 8, "attempts": 10, "grasp_success_rate": 0.8, "declutter_rate": 0.5}},
    )
    line = ceiling_ref.ceiling_lines({**clutter, "policy": {"kind": "network"}}, "x")[0]
    assert "grasp success 8/10 (80.0 %), declutter 50.0 %" in line
    # a different seed is not the same trials
    assert "no committed ceiling" in ceiling_ref.ceiling_lines({**single, "seed": 1, "policy": {"kind": "x"}}, "x")[0]


def test_a_vgn_run_is_set_beside_the_ceiling_of_its_own_scenes_and_carrier(results):
    """Defect: SAME lacked the preset's scene, workspace and carrier, so a vgn-pile run with the arm was set
    beside the packed scenes' ceiling or the floating hand's, whichever folder sorted first, and called
    "the same trials"."""
    pile = {
        **RUN,
        "protocol": "clutter",
        "mus": None,
        "mu": 0.4,
        "episodes": 100,
        "n_objects": 5,
        "preset": "vgn-pile",
        "scene": "pile",
        "workspace": 0.3,
    }
    packed = {**pile, "preset": "vgn-packed", "scene": "packed"}
    floating = {**pile, "carrier": "floating"}
    for name, run, ok in [("a-packed", packed, 1), ("b-floating", floating, 2), ("c-pile", pile, 3)]:
        _commit(
            results,
            name,
            {**run, "policy": {"kind": "ceiling"}},
            {"total": {"successes": ok, "attempts": 10, "grasp_success_rate": ok / 10, "declutter_rate": 0.5}},
        )
    for run, want in [(pile, "c-pile"), (packed, "a-packed"), (floating, "b-floating")]:
        assert ceiling_ref.find_ceiling({**run, "policy": {"kind": "network"}})[0] == want
    # another hand, or the fingers closed by force, are other conditions: not the same ceiling either
    assert ceiling_ref.find_ceiling({**pile, "embodiment": "robotiq_2f85", "policy": {"kind": "network"}}) is None
    assert ceiling_ref.find_ceiling({**pile, "close": {"mode": "force"}, "policy": {"kind": "network"}}) is None
