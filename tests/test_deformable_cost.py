"""experiments/deformable_cost.py: the deformable/rigid cost ratio of a run, from its trial records."""

import json
from types import SimpleNamespace


def test_ratio_of_a_run_is_its_deformable_trials_mean_over_its_rigid_ones(tmp_path, monkeypatch, experiment):
    mod = experiment("deformable_cost")
    monkeypatch.setattr(mod, "RESULTS", tmp_path)
    # the set's materials, without loading its meshes: 025_mug rigid, 065-a_cups a flex body
    specs = [
        SimpleNamespace(name=n, material=SimpleNamespace(deformable=d))
        for n, d in (("025_mug", False), ("065-a_cups", True))
    ]
    monkeypatch.setattr(mod, "load_object_set", lambda name: specs if name == "ycb50" else [])
    run = tmp_path / "run"
    run.mkdir()
    cfg = {"run": {"objects": "ycb50"}, "provenance": {"command": "simgrasp bench single"}}
    (run / "config.json").write_text(json.dumps(cfg))
    trials = [
        {"id": "m0", "object": "025_mug", "wall_time": 1.0, "execute_time": 0.1},
        {"id": "m1", "object": "025_mug", "wall_time": 3.0, "execute_time": 0.3},
        {"id": "c0", "object": "065-a_cups", "wall_time": 8.0, "execute_time": 1.0},
    ]
    (run / "trials.jsonl").write_text("".join(json.dumps(t) + "\n" for t in trials))
    name, lines = mod.run_rows("run")
    text = "\n".join(lines)
    assert "| rigid | 2 | 2.00 | 1.00 | 0.200 | 1.00 |" in text
    assert "| **deformable** | 1 | 8.00 | **4.00** | 1.000 | 5.0 |" in text
    assert "over the 3x budget" in text
    assert mod.run_rows("not-committed") is None
