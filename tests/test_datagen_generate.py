"""``simgrasp dataset generate`` end to end on tiny scenes: format, determinism, resume, refusals."""
import json
import os
from dataclasses import replace

import numpy as np
import pytest

from simgrasp.cli import main
from simgrasp.data.jacquard import JacquardReader
from simgrasp.datagen.generate import LOG_NAME, MANIFEST_NAME, TMP_DIR, GenerateConfig, generate

SEED = 11
N = 3
CANDIDATES = 4


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds1")
    rc = main(["dataset", "generate", "--out", str(out), "--scenes", str(N), "--seed", str(SEED),
               "--workers", "1", "--candidates", str(CANDIDATES), "--no-progress"])
    assert rc == 0
    return out


def _files(root):
    return {p.relative_to(root).as_posix(): p for p in sorted(root.rglob("*")) if p.is_file()
            and p.name not in (LOG_NAME, MANIFEST_NAME)}


def test_writes_jacquard_the_reader_parses(one_worker):
    reader = JacquardReader(one_worker)
    assert len(reader) == N
    stereo = JacquardReader(one_worker, depth="stereo")
    man = json.loads((one_worker / MANIFEST_NAME).read_text())
    assert man["status"] == "complete" and man["seed"] == SEED and man["generator_version"]
    assert man["config"]["candidates_per_scene"] == CANDIDATES
    n_rects = 0
    for i in range(N):
        s = reader.load(i)
        h, w = s.depth.shape
        assert (h, w) == (480, 640) and s.camera is not None
        r = s.rects
        n_rects += len(r)
        if len(r):
            assert (r[..., 0] >= 0).all() and (r[..., 0] < w).all() and (r[..., 1] >= 0).all() and (r[..., 1] < h).all()
        scene = man["scenes"][i]
        assert scene["object_id"] == s.object_id and scene["grasps"] == len(r)
        assert all(o.startswith("proc_") for o in scene["objects"])
        assert scene["succeeded"] <= scene["verified"] <= scene["candidates"] <= CANDIDATES + scene["n_objects"]
        noisy = stereo.load(i).depth
        assert (noisy == 0).any() and not np.array_equal(noisy, s.depth)  # holes and noise in stereo depth
        assert np.isfinite(s.depth).all() and (s.depth > 0).all()  # perfect depth untouched
    assert n_rects > 0
    assert man["totals"]["grasps"] == n_rects


def test_same_seed_same_data_with_two_workers_and_resume(one_worker, tmp_path):
    out = tmp_path / "ds2"
    cfg = replace(GenerateConfig(seed=SEED), candidates_per_scene=CANDIDATES)
    generate(out, N, cfg, workers=2, progress=False)
    a, b = _files(one_worker), _files(out)
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].read_bytes() == b[k].read_bytes(), k

    # Interrupt: scene 1 lost entirely (files and log line), a stale partial folder left
    # behind, scene 2 finished but its log line lost.  A rerun redoes only scene 1.
    log = out / LOG_NAME
    lines = [json.loads(x) for x in log.read_text().splitlines()]
    log.write_text("".join(json.dumps(r) + "\n" for r in lines if r["id"] == "000000"))
    for p in out.rglob("000001_*"):
        p.unlink()
    (out / TMP_DIR / "000001" / "junk").mkdir(parents=True)
    kept = {k: os.stat(p).st_mtime_ns for k, p in _files(out).items()}
    generate(out, N, cfg, workers=1, progress=False)
    c = _files(out)
    assert c.keys() == a.keys()
    for k in a:
        assert c[k].read_bytes() == a[k].read_bytes(), k
        if k in kept:
            assert os.stat(c[k]).st_mtime_ns == kept[k], f"{k} was rewritten"
    assert not (out / TMP_DIR).exists()


def test_refuses_household50_and_a_changed_config(one_worker, tmp_path, capsys):
    rc = main(["dataset", "generate", "--out", str(tmp_path / "x"), "--scenes", "1", "--objects", "household50"])
    assert rc == 2
    assert "household50" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    rc = main(["dataset", "generate", "--out", str(one_worker), "--scenes", str(N), "--seed", str(SEED + 1),
               "--no-progress"])
    assert rc == 2 and "different seed or configuration" in capsys.readouterr().err


def test_labels_convert_back_to_the_verified_grasps(one_worker):
    """The benchmark's own image -> world conversion of a label gives the grasp the physics verified."""
    from simgrasp.grasp.rect import angle_diff, rect_to_grasp
    from simgrasp.grasp.world import to_world
    from simgrasp.hand import MIN_TCP_HEIGHT

    reader = JacquardReader(one_worker)
    checked = 0
    for i in range(len(reader)):
        s = reader.load(i)
        scene = json.loads((reader.prefixes[i].parent / f"{s.sample_id}_scene.json").read_text())
        won = [t for t in scene["trials"] if t.get("success")]
        assert len(won) == len(s.rects)
        for rect, t in zip(s.rects, won):
            wg = to_world(rect_to_grasp(rect), s.depth, s.camera)
            z_min = MIN_TCP_HEIGHT  # the image policy raises grasps to the lowest safe TCP height
            assert np.allclose(wg.position[:2], t["position"][:2], atol=1e-3)
            assert max(wg.position[2], z_min) == pytest.approx(t["position"][2], abs=1e-3)
            assert angle_diff(wg.yaw, t["yaw"]) < 1e-3
            assert wg.width_open == pytest.approx(t["label_width"], abs=1e-3)
            if t["label_opening"] == "contact":  # the finger gap at contact + 2 x 1 cm clearance
                assert t["label_width"] == pytest.approx(min(t["contact_width"] + 0.02, 0.08), abs=1e-6)
            else:  # re-verified at that opening, it failed: the label keeps the tested opening
                assert not t["relabel"]["success"] and t["label_width"] == pytest.approx(t["width_open"], abs=1e-6)
            checked += 1
    assert checked > 0
