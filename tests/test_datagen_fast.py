"""The cheaper trial loop of issue 32 writes the generator's bytes exactly; its drop stop is an option.

``simgrasp.cell.executor.DEFER_CONTACTS`` folds a :func:`run_steps` call's contact forces once at its
end (:meth:`ContactMonitor.record` / :meth:`ContactMonitor.flush`) instead of after every step
(:meth:`ContactMonitor.update`, the loop before issue 32, kept behind the switch for this file): every
file a generation writes must be the same, byte for byte, and so must a trial of the benchmark's arm cell.
"""

import json
from dataclasses import replace

import numpy as np
import pytest

import simgrasp.cell.executor as executor
from simgrasp.cell.contacts import ContactMonitor
from simgrasp.cli import main
from simgrasp.datagen.generate import LOG_NAME, MANIFEST_NAME, GenerateConfig, generate
from simgrasp.datagen.verify import VerifyConfig
from simgrasp.objects import random_urdfs

#: Timing fields of a scenes.jsonl record: the only bytes allowed to differ.
TIMING = ("cpu_time", "wall_time", "timing")
#: Two tiny scenes, one per object group: procedural2 then random_urdfs (where pybullet is installed).
CFG = GenerateConfig(
    seed=3,
    objects="both2" if random_urdfs.available() else "procedural2",
    scenes_per_group=1,
    candidates_per_scene=6,
)
N = 2


def _generate(out, monkeypatch, defer: bool, cfg: GenerateConfig = CFG):
    monkeypatch.setattr(executor, "DEFER_CONTACTS", defer)
    generate(out, N, cfg, workers=1, progress=False)
    return out


def _written(root) -> dict[str, bytes]:
    """Every file of a generated folder, scenes.jsonl's records without their timing fields."""
    out = {}
    for p in sorted(root.rglob("*")):
        if not p.is_file():
            continue
        data = p.read_bytes()
        if p.name == LOG_NAME:
            recs = [json.loads(x) for x in data.decode().splitlines() if x.strip()]
            for r in recs:
                for k in TIMING:
                    r.get("result", r).pop(k, None)
            data = json.dumps(sorted(recs, key=json.dumps), sort_keys=True).encode()
        out[p.relative_to(root).as_posix()] = data
    return out


@pytest.fixture(scope="module")
def per_step(tmp_path_factory):
    """The generation with the loop as it was: contacts folded after every step."""
    mp = pytest.MonkeyPatch()
    try:
        yield _generate(tmp_path_factory.mktemp("per_step"), mp, defer=False)
    finally:
        mp.undo()


@pytest.mark.sim
@pytest.mark.slow
def test_deferred_contacts_write_the_same_bytes(per_step, tmp_path, monkeypatch):
    fast = _generate(tmp_path / "fast", monkeypatch, defer=True)
    a, b = _written(per_step), _written(fast)
    assert sorted(a) == sorted(b)
    assert any(k.endswith("_scene.json") for k in a) and MANIFEST_NAME in a
    for k in a:
        assert a[k] == b[k], k
    # the trials did touch, squeeze and lift (not a comparison of empty records)
    trials = [t for k in a if k.endswith("_scene.json") for t in json.loads(a[k])["trials"] if "success" in t]
    assert trials and any(t["peak_force"] > 0 for t in trials) and any(t["success"] for t in trials)


@pytest.mark.sim
@pytest.mark.slow
def test_drop_stop_is_an_option_that_keeps_the_labels(per_step, tmp_path, monkeypatch, capsys):
    cfg = replace(CFG, verify=replace(CFG.verify, drop_stop_time=0.1))
    stop = _generate(tmp_path / "stop", monkeypatch, defer=True, cfg=cfg)
    a, b = _written(per_step), _written(stop)
    assert sorted(a) == sorted(b)
    # the same labels and failures; the trial records may hold an earlier final state
    for k in a:
        if k.endswith(("_grasps.txt", "_failures.txt", "_widths.txt", "_failure_widths.txt")):
            assert a[k] == b[k], k
    for k in a:
        if k.endswith("_scene.json"):
            ta, tb = json.loads(a[k])["trials"], json.loads(b[k])["trials"]
            assert [t.get("status") for t in ta] == [t.get("status") for t in tb], k
    # recorded in the manifest: a resume of the data made without it refuses to mix them
    assert json.loads(b[MANIFEST_NAME])["config"]["verify"]["drop_stop_time"] == 0.1
    assert "drop_stop_time" not in json.loads(a[MANIFEST_NAME])["config"]["verify"]
    rc = main(["dataset", "generate", "--out", str(per_step), "--scenes", str(N), "--drop-stop", "0.1"])
    assert rc == 2 and "different seed or configuration" in capsys.readouterr().err


def test_drop_stop_is_off_by_default_and_checked():
    assert VerifyConfig().drop_stop_time is None
    assert "drop_stop_time" not in VerifyConfig().to_dict()  # the manifests of earlier data, byte for byte
    on = replace(VerifyConfig(), drop_stop_time=0.1)
    assert VerifyConfig.from_dict(on.to_dict()) == on
    assert VerifyConfig.from_dict(VerifyConfig().to_dict()) == VerifyConfig()
    assert GenerateConfig().to_dict()["verify"] == VerifyConfig().to_dict()  # the manifest's
    assert GenerateConfig.from_dict(replace(CFG, verify=on).to_dict()).verify == on


@pytest.mark.parametrize("bad", ["0", "-0.1", "nan"])
def test_drop_stop_refuses_a_bad_value(bad, tmp_path, capsys):
    rc = main(["dataset", "generate", "--out", str(tmp_path / "x"), "--scenes", "1", "--drop-stop", bad])
    assert rc == 2 and "--drop-stop must be a positive" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.sim
@pytest.mark.slow
def test_record_and_flush_give_update_s_bits(box_rig_trial):
    """Step by step, a monitor fed by record() and flushed holds what update() after each step holds."""
    rig, steps = box_rig_trial
    per, rec = ContactMonitor(rig.contacts), ContactMonitor(rig.contacts)
    for k, d in enumerate(steps):
        per.update(d, True, True)
        rec.record(d, True)
        assert rec.squeeze_now(0) == per.squeeze[0]
        if k % 7 == 0 or k == len(steps) - 1:
            rec.flush()
            for f in ("robot_touch", "body_touch", "peak_force", "peak_squeeze", "squeeze"):
                assert np.array_equal(getattr(rec, f), getattr(per, f)), f
            assert rec.table_touch == per.table_touch
    assert per.peak_squeeze[0] > 0 and per.robot_touch[0]


@pytest.fixture
def box_rig_trial():
    """A floating hand closing on a box and lifting it: (rig, a copy of the data after each step)."""
    import copy

    import mujoco

    from simgrasp.datagen.rig import PlacedObject, Rig
    from simgrasp.objects.primitives import box

    rig = Rig([PlacedObject("box", box(), np.array([0.5, 0.0, 0.0301]))])
    rig.settle(0.3)
    m, d = rig.model, rig.data
    rig.set_hand(0.5, 0.0, 0.04, 0.0, 0.07)  # jaws open across the box's 5 cm side
    mujoco.mj_forward(m, d)
    steps = []
    for i in range(400):
        d.ctrl[rig.gripper_act] = max(0.0, 0.07 - 0.0005 * i)  # close, squeeze
        if i > 250:  # lift
            d.ctrl[rig.carrier_act[2]] = 0.04 + 0.0003 * (i - 250)
        mujoco.mj_step(m, d)
        steps.append(copy.copy(d))
    return rig, steps
