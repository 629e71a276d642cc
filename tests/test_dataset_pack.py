"""``simgrasp dataset pack|unpack``: byte-identical round trips, resumable both ways, one-line refusals."""

import hashlib
import json
import shutil

import numpy as np
import pytest

import simgrasp.datagen.pack as pack_mod
from simgrasp.cli import main
from simgrasp.datagen.generate import MANIFEST_NAME, TMP_DIR
from simgrasp.datagen.pack import (
    META,
    PACK_MANIFEST,
    UNPACK_STATE,
    depth_from_planes,
    depth_planes,
    pack,
    unpack,
)
from simgrasp.errors import SimgraspError

SEED = 5
N = 3
SHARD = 2  # 3 scenes: shards of 2 and 1


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """A freshly generated 3-scene dataset with noisy depth (few candidates: the images are what is packed)."""
    out = tmp_path_factory.mktemp("ds")
    argv = ["dataset", "generate", "--out", str(out), "--scenes", str(N), "--seed", str(SEED)]
    assert main([*argv, "--workers", "1", "--candidates", "4", "--no-progress"]) == 0
    return out


def _hashes(root):
    """sha256 of every file under ``root`` by relative path (the generator's empty temporary folder aside)."""
    return {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file() and TMP_DIR not in p.parts
    }


@pytest.fixture(scope="module")
def packed(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("pack") / "pk"
    res = pack(dataset, out, shard_scenes=SHARD)
    assert res.complete and res.shards_total == 2 and res.scenes == N
    return out, res


def test_depth_planes_round_trip_every_bit():
    rng = np.random.default_rng(0)
    d = (0.5 + rng.random((9, 13))).astype(np.float32)
    d[2, 3], d[4, 0], d[0, 0], d[8, 12] = np.nan, 0.0, -np.inf, np.float32(1e-38)
    back = depth_from_planes(depth_planes(d))
    assert back.dtype == np.float32 and np.array_equal(back.view(np.uint32), d.view(np.uint32))


@pytest.mark.sim
@pytest.mark.slow
def test_round_trip_is_byte_identical(dataset, packed, tmp_path):
    pk, res = packed
    names = {p.name for p in pk.iterdir()}
    assert names == {PACK_MANIFEST, META, "shard-00000.tar.xz", "shard-00001.tar.xz"}
    # every RGB, perfect depth and noisy depth came back from its compact form with the installed libraries
    assert res.stored_raw == 0
    stored = set()
    for shard in ("shard-00000.tar.xz", "shard-00001.tar.xz"):
        stored |= set(pack_mod._untar((pk / shard).read_bytes(), shard))
    assert not any(n.endswith(("_stereo_depth.tiff", "_RGB.png", "_perfect_depth.tiff")) for n in stored)
    assert res.bytes_total < sum(p.stat().st_size for p in dataset.rglob("*") if p.is_file()) / 5
    out = tmp_path / "back"
    assert main(["dataset", "unpack", str(pk), str(out)]) == 0
    want = _hashes(dataset)
    assert any(n.endswith("_stereo_depth.tiff") for n in want)
    assert _hashes(out) == want  # every file: images, labels, scene records, manifest, scenes.jsonl
    assert not (out / UNPACK_STATE).exists()


@pytest.mark.sim
@pytest.mark.slow
def test_pack_of_unfinished_dataset_keeps_finished_shards_and_continues(dataset, packed, tmp_path):
    partial = tmp_path / "ds"
    shutil.copytree(dataset, partial)
    man = json.loads((partial / MANIFEST_NAME).read_text())
    (partial / MANIFEST_NAME).write_text(json.dumps({**man, "status": "running"}))
    for p in partial.glob("*/000002_*"):  # the third scene not generated yet
        p.unlink()
    pk = tmp_path / "pk"
    first = pack(partial, pk, shard_scenes=SHARD)
    assert (first.shards_written, first.complete) == (1, False)
    assert not (pk / "shard-00001.tar.xz").exists()
    shard0 = (pk / "shard-00000.tar.xz").stat()
    shutil.rmtree(partial)
    shutil.copytree(dataset, partial)  # generation finished
    second = pack(partial, pk, shard_scenes=SHARD)
    assert (second.shards_written, second.complete) == (1, True)
    assert (pk / "shard-00000.tar.xz").stat().st_mtime_ns == shard0.st_mtime_ns  # kept, not rewritten
    ref = packed[0]
    for name in ("shard-00000.tar.xz", "shard-00001.tar.xz"):  # the same dataset packs to the same bytes
        assert (pk / name).read_bytes() == (ref / name).read_bytes()


@pytest.mark.sim
@pytest.mark.slow
def test_pack_stopped_mid_way_keeps_its_first_shard(dataset, tmp_path, monkeypatch):
    pk = tmp_path / "pk"
    real = pack_mod._tar
    calls = []

    def dies_on_second(members):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(members)

    monkeypatch.setattr(pack_mod, "_tar", dies_on_second)
    with pytest.raises(KeyboardInterrupt):
        pack(dataset, pk, shard_scenes=SHARD)
    monkeypatch.setattr(pack_mod, "_tar", real)
    pm = json.loads((pk / PACK_MANIFEST).read_text())
    assert list(pm["shards"]) == ["shard-00000.tar.xz"] and pm["status"] == "partial"
    again = pack(dataset, pk, shard_scenes=SHARD)
    assert (again.shards_written, again.complete) == (1, True)


@pytest.mark.sim
@pytest.mark.slow
def test_corrupt_shard_is_one_line_and_unpack_resumes(dataset, packed, tmp_path, capsys):
    pk = tmp_path / "pk"
    shutil.copytree(packed[0], pk)
    good = (pk / "shard-00001.tar.xz").read_bytes()
    (pk / "shard-00001.tar.xz").write_bytes(good[:-1] + bytes([good[-1] ^ 1]))
    out = tmp_path / "back"
    capsys.readouterr()
    assert main(["dataset", "unpack", str(pk), str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "shard-00001.tar.xz" in err and "corrupt" in err and len(err.splitlines()) == 1
    # nothing lost: the first shard's scenes are in place, the manifest is not (the dataset is not finished)
    assert (out / UNPACK_STATE).is_file() and not (out / MANIFEST_NAME).exists()
    assert len(list(out.glob("*/*_scene.json"))) == SHARD
    (pk / "shard-00001.tar.xz").write_bytes(good)
    res = unpack(pk, out)
    assert res.shards_unpacked == 1  # only the one left
    assert _hashes(out) == _hashes(dataset)


@pytest.mark.sim
@pytest.mark.slow
def test_missing_shard_other_version_and_full_folder_refused(dataset, packed, tmp_path, capsys):
    pk = tmp_path / "pk"
    shutil.copytree(packed[0], pk)
    (pk / "shard-00001.tar.xz").unlink()
    out = tmp_path / "back"
    capsys.readouterr()
    assert main(["dataset", "unpack", str(pk), str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "shard-00001.tar.xz is missing" in err and len(err.splitlines()) == 1
    assert not out.exists()  # checked before anything is written
    shutil.copy(packed[0] / "shard-00001.tar.xz", pk)
    pm = json.loads((pk / PACK_MANIFEST).read_text())
    (pk / PACK_MANIFEST).write_text(json.dumps({**pm, "version": 99}))
    with pytest.raises(SimgraspError, match="version 99; this simgrasp reads version 1"):
        unpack(pk, out)
    with pytest.raises(SimgraspError, match="version 99"):  # nor continued by pack
        pack(dataset, pk, shard_scenes=SHARD)
    with pytest.raises(SimgraspError, match="not empty"):
        unpack(packed[0], dataset)  # never over a dataset
    with pytest.raises(SimgraspError, match="not a simgrasp dataset"):
        pack(tmp_path / "nothing", tmp_path / "pk2")


@pytest.mark.sim
@pytest.mark.slow
def test_a_partial_pack_resumes_on_a_new_machine_to_the_whole_dataset(dataset, tmp_path):
    """A pack of a dataset still being generated holds the log of its packed scenes only: a scene finished
    after its shard's turn but not packed must be generated again after unpacking, not skipped as done."""
    partial = tmp_path / "ds"
    shutil.copytree(dataset, partial)
    man = json.loads((partial / MANIFEST_NAME).read_text())
    (partial / MANIFEST_NAME).write_text(json.dumps({**man, "status": "running"}))
    for p in partial.glob("*/000002_*"):  # shard 1 not packed (as when its other scenes are unfinished)
        p.unlink()
    pk = tmp_path / "pk"
    assert not pack(partial, pk, shard_scenes=SHARD).complete
    back = tmp_path / "back"
    unpack(pk, back)  # the lost machine's successor
    logged = [json.loads(x)["index"] for x in (back / "scenes.jsonl").read_text().splitlines()]
    assert sorted(logged) == [0, 1]
    argv = ["dataset", "generate", "--out", str(back), "--scenes", str(N), "--seed", str(SEED)]
    assert main([*argv, "--workers", "1", "--candidates", "4", "--no-progress"]) == 0
    want = {k: v for k, v in _hashes(dataset).items() if "/" in k}  # every scene's files
    assert {k: v for k, v in _hashes(back).items() if "/" in k} == want


@pytest.mark.sim
@pytest.mark.slow
def test_a_scene_remade_otherwise_is_an_error_naming_it_and_nothing_of_its_shard_is_written(
    dataset, packed, tmp_path, capsys
):
    """Another machine's OpenCV or numpy could remake a PNG, TIFF or noisy depth other than it was packed: the
    digest each scene was packed with makes that loud (here a digest stands for the other machine)."""
    pk = tmp_path / "pk"
    shutil.copytree(packed[0], pk)
    pm = json.loads((pk / PACK_MANIFEST).read_text())
    assert pm["packed_with"]["opencv"] and pm["packed_with"]["numpy"]
    for info in pm["shards"].values():  # every packed scene has its digest
        assert sorted(info["scene_sha256"]) == sorted(str(i) for i in info["scenes"])
    assert unpack(packed[0], tmp_path / "ok").checked == N
    pm["shards"]["shard-00001.tar.xz"]["scene_sha256"]["2"] = "0" * 64
    (pk / PACK_MANIFEST).write_text(json.dumps(pm))
    out = tmp_path / "back"
    capsys.readouterr()
    assert main(["dataset", "unpack", str(pk), str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "shard-00001.tar.xz" in err and "scene 000002" in err and "--accept-remade" in err
    assert len(err.splitlines()) == 1
    assert len(list(out.glob("*/*_scene.json"))) == SHARD  # the first shard in place, nothing of the second
    assert not list(out.glob("*/000002_*")) and not (out / MANIFEST_NAME).exists()
    assert main(["dataset", "unpack", str(pk), str(out), "--accept-remade"]) == 0
    assert "warning: 1 scenes written other than packed" in capsys.readouterr().out
    assert _hashes(out) == _hashes(dataset)  # (here the bytes are the same: only the recorded digest was not)


@pytest.mark.sim
@pytest.mark.slow
def test_a_pack_from_before_the_digests_gets_them_from_its_dataset_without_rewriting_a_shard(dataset, packed, tmp_path):
    pk = tmp_path / "pk"
    shutil.copytree(packed[0], pk)
    pm = json.loads((pk / PACK_MANIFEST).read_text())
    want = {n: s.pop("scene_sha256") for n, s in pm["shards"].items()}
    (pk / PACK_MANIFEST).write_text(json.dumps(pm))
    assert unpack(pk, tmp_path / "old").checked == 0  # an old pack unpacks as before, unchecked
    res = pack(dataset, pk, shard_scenes=SHARD)
    assert res.shards_written == 0
    got = json.loads((pk / PACK_MANIFEST).read_text())["shards"]
    assert {n: s["scene_sha256"] for n, s in got.items()} == want
    for name in want:
        assert (pk / name).read_bytes() == (packed[0] / name).read_bytes()
