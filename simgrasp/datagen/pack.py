"""``simgrasp dataset pack|unpack``: the exact training-only form of a generated dataset (issue 32 item 3).

A dataset folder (:mod:`simgrasp.datagen.generate`) is about 1 MiB a scene, three quarters of it the
noisy depth TIFF, which is a function of the perfect depth and the scene's seed
(:func:`simgrasp.datagen.generate.noisy_depth`).  A pack keeps what cannot be remade and remakes the
rest bit for bit:

* ``_RGB.png`` is stored as lossless WebP and written back as the PNG the generator wrote
  (:func:`simgrasp.data.writer.write_rgb_png`, the same encoder call);
* ``_stereo_depth.tiff`` is not stored: unpacking draws it again from the perfect depth, the camera's
  focal length and the scene's noise stream, and writes it with the generator's TIFF writer;
* every other file (perfect depth, mask, camera, labels, scene record) is stored as it is.

Packing checks each scene: a PNG or noisy TIFF that does not come back byte for byte from its stored
form (a dataset written by another OpenCV/libpng build, say) is stored as it is instead, and counted
in ``pack.json`` (``stored_raw``).  So an unpacked dataset is byte-identical to the packed one, file
for file, ``scenes.jsonl`` (its timings) and ``manifest.json`` included.

Layout of a pack folder: ``shard-NNNNN.tar.xz`` (the scenes of indices ``N * shard_scenes ...``, a
tar with fixed metadata, xz-compressed: the same dataset packs to the same bytes), ``meta.tar.xz``
(the dataset's top-level files) and ``pack.json`` (format, version, the generator config, and per
shard its scenes, size and SHA-256).  Each file is written to a temporary name and renamed, and
``pack.json`` is rewritten after every shard, so packing that stops keeps the shards it finished and
the same command continues; a shard is written only once all its scenes are (or the dataset is
complete), so a dataset still being generated packs as far as it has got.  Unpacking checks every
shard's hash before using it, records the shards it has put in place (``.unpack.json`` in the
dataset folder, removed at the end) and writes ``manifest.json`` last, so it resumes too.

The remade files depend on the unpacking machine's libraries: the PNG and TIFF bytes on its OpenCV
build (libpng, libtiff, zlib), the noisy depth on its numpy and OpenCV arithmetic.  So ``pack.json``
keeps, per shard, a digest of each scene's files as they were packed (:func:`scene_digest`) and the
library versions that packed them, and unpacking compares every scene it remakes: a scene that comes
back other than it went in is an error naming the scene and both machines' versions, with nothing of
its shard written, never a dataset that is silently not the one packed (``accept_remade`` writes it
anyway and lists those scenes).  Measured on the project's AVX-512 machine with numpy's and OpenCV's
AVX-512 and AVX2 code paths switched off (``NPY_DISABLE_CPU_FEATURES``, ``OPENCV_CPU_DISABLE``):
the first shard unpacks byte-identical at each level (docs/training.md).
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import re
import shutil
import tarfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from simgrasp.camera import CameraModel
from simgrasp.data.jacquard import CAMERA_SUFFIX, DEPTH_SUFFIX, RGB_SUFFIX
from simgrasp.data.writer import write_depth_tiff, write_rgb_png
from simgrasp.datagen.generate import (
    LOG_NAME,
    MANIFEST_NAME,
    SCENE_SUFFIX,
    STEREO_SUFFIX,
    TMP_DIR,
    GenerateConfig,
    noisy_depth,
)
from simgrasp.errors import SimgraspError

FORMAT = "simgrasp-dataset-pack"
#: Bumped whenever a pack's layout changes; unpack refuses any other version.
VERSION = 1
PACK_MANIFEST = "pack.json"
META = "meta.tar.xz"
#: Scenes per shard: 50 scenes are about 3 MiB, a loss of minutes of packing at most.
DEFAULT_SHARD_SCENES = 50
#: The RGB's stored form (lossless: the decoded pixels are the PNG's, checked for every scene).
WEBP_SUFFIX = "_RGB.webp"
#: cv2's WebP quality above 100 selects lossless compression.
WEBP_PARAMS = [cv2.IMWRITE_WEBP_QUALITY, 101]
#: The perfect depth's stored form (:func:`depth_planes`).
PLANES_SUFFIX = "_perfect_depth.planes"
#: Unpacking's progress record in the dataset folder (removed when the last shard is in).
UNPACK_STATE = ".unpack.json"
_UNPACK_TMP = ".unpack-partial"
_SCENE_FILE = re.compile(r"^(\d{6})" + re.escape(SCENE_SUFFIX) + "$")


def scene_digest(files: dict[str, bytes]) -> str:
    """SHA-256 over one scene's files (relative name and content hash, in name order), as ``pack.json`` keeps it."""
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(f"{name}\t{_sha256(files[name])}\n".encode())
    return h.hexdigest()


def _libraries() -> dict[str, str]:
    """The versions of what remakes an unpacked scene's bytes (recorded by pack, named by unpack's errors)."""
    return {"opencv": str(cv2.__version__), "numpy": str(np.__version__)}


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _tar(members: dict[str, bytes]) -> bytes:
    """An xz tar of ``members`` (name -> bytes) with fixed metadata, in name order: same input, same bytes."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:xz", format=tarfile.PAX_FORMAT, preset=9) as tar:
        for name in sorted(members):
            info = tarfile.TarInfo(name)
            info.size, info.mtime, info.mode = len(members[name]), 0, 0o644
            tar.addfile(info, io.BytesIO(members[name]))
    return buf.getvalue()


def _untar(data: bytes, what: str) -> dict[str, bytes]:
    try:
        with tarfile.open(fileobj=io.BytesIO(data), mode="r:xz") as tar:
            out = {}
            for m in tar.getmembers():
                if not m.isfile() or m.name.startswith("/") or ".." in Path(m.name).parts:
                    raise SimgraspError(f"{what}: unexpected member {m.name!r}")
                f = tar.extractfile(m)
                out[m.name] = f.read() if f is not None else b""
            return out
    except (tarfile.TarError, EOFError, OSError) as exc:
        raise SimgraspError(f"{what}: not a readable shard ({type(exc).__name__}: {exc})") from None


def _read_json(path: Path, what: str) -> dict:
    try:
        d = json.loads(path.read_text())
    except FileNotFoundError:
        raise SimgraspError(f"{path.parent}: not a {what} (no {path.name})") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SimgraspError(f"{path}: unreadable ({type(exc).__name__}: {exc})") from None
    if not isinstance(d, dict):
        raise SimgraspError(f"{path}: not a {what} manifest")
    return d


# ----------------------------------------------------------------------------- one scene


def _encode_png_as(rgb_png: bytes, tmp: Path) -> tuple[str, bytes]:
    """(stored name suffix, stored bytes) of a scene's RGB: lossless WebP when the PNG comes back exactly."""
    bgr = cv2.imdecode(np.frombuffer(rgb_png, np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:  # not an image: kept as it is
        return RGB_SUFFIX, rgb_png
    ok, webp = cv2.imencode(".webp", bgr, WEBP_PARAMS)
    if ok and _png_bytes(_decode_webp(webp.tobytes()), tmp) == rgb_png:
        return WEBP_SUFFIX, webp.tobytes()
    return RGB_SUFFIX, rgb_png


def _decode_webp(data: bytes) -> np.ndarray:
    """RGB uint8 (H, W, 3) of a stored WebP."""
    bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise SimgraspError("a stored WebP image does not decode")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _png_bytes(rgb: np.ndarray, tmp: Path) -> bytes:
    """The PNG file the generator's writer makes of ``rgb``."""
    path = tmp / ("x" + RGB_SUFFIX)
    write_rgb_png(path, rgb)
    return path.read_bytes()


def _tiff_bytes(depth: np.ndarray, tmp: Path) -> bytes:
    """The depth TIFF file the generator's writer makes of ``depth``."""
    path = tmp / ("x" + DEPTH_SUFFIX["perfect"])
    write_depth_tiff(path, depth)
    return path.read_bytes()


def _tiff_planes(tiff: bytes, tmp: Path) -> bytes | None:
    """The perfect depth's stored form, or None when the TIFF does not come back from it byte for byte."""
    path = tmp / ("in" + DEPTH_SUFFIX["perfect"])
    path.write_bytes(tiff)
    depth = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if depth is None or depth.dtype != np.float32 or depth.ndim != 2:
        return None
    planes = depth_planes(depth)
    return planes if _tiff_bytes(depth_from_planes(planes), tmp) == tiff else None


def _stereo_bytes(cfg: GenerateConfig, index: int, perfect_tiff: bytes, camera_json: bytes, tmp: Path) -> bytes:
    """The noisy depth TIFF of scene ``index`` remade from its perfect depth TIFF and camera file."""
    src = tmp / ("x" + DEPTH_SUFFIX["perfect"])
    src.write_bytes(perfect_tiff)
    depth = cv2.imread(str(src), cv2.IMREAD_UNCHANGED)
    if depth is None or depth.dtype != np.float32:
        raise SimgraspError(f"scene {index:06d}: its perfect depth does not decode as float32")
    fx = CameraModel.from_dict(json.loads(camera_json)).fx
    out = tmp / ("x" + STEREO_SUFFIX)
    write_depth_tiff(out, noisy_depth(cfg, index, depth, fx))
    return out.read_bytes()


def depth_planes(depth: np.ndarray) -> bytes:
    """Float32 depth (H, W) as a lossless byte stream that xz compresses about 1.8x better than the TIFF.

    The float bits as uint32, minus the planar prediction left + up - up-left (wrapping, so any bits
    come back, NaN included), zigzag-coded and split into byte planes: a rendered depth map is piecewise
    smooth, so the residuals are mostly 0 and their high bytes nearly always.
    """
    u = np.ascontiguousarray(depth, np.float32).view(np.uint32).astype(np.int64)
    e = u.copy()  # u - left - up + up-left, zero outside the image
    e[:, 1:] -= u[:, :-1]
    e[1:, :] -= u[:-1, :]
    e[1:, 1:] += u[:-1, :-1]
    r = (e % 2**32).astype(np.uint32).view(np.int32).astype(np.int64)
    zz = ((r << 1) ^ (r >> 63)).astype(np.uint32)
    head = np.array(depth.shape, np.uint32).tobytes()
    return head + zz.view(np.uint8).reshape(*zz.shape, 4).transpose(2, 0, 1).tobytes()


def depth_from_planes(data: bytes) -> np.ndarray:
    """The float32 depth :func:`depth_planes` encoded, bit for bit."""
    h, w = (int(v) for v in np.frombuffer(data[:8], np.uint32))
    zz = np.frombuffer(data[8:], np.uint8).reshape(4, h, w).transpose(1, 2, 0).copy().view(np.uint32)[..., 0]
    z = zz.astype(np.int64)
    r = (z >> 1) ^ -(z & 1)
    u = np.cumsum(np.cumsum(r % 2**32, axis=0), axis=1) % 2**32  # (sums stay below 2**53)
    return u.astype(np.uint32).view(np.float32)


def _pack_scene(cfg: GenerateConfig, index: int, files: dict[str, bytes], tmp: Path) -> tuple[dict[str, bytes], int]:
    """The stored members of one scene (names relative to the dataset) and how many files went in raw."""
    out, raw = {}, 0
    for name, data in files.items():
        if name.endswith(RGB_SUFFIX):
            suffix, stored = _encode_png_as(data, tmp)
            raw += suffix == RGB_SUFFIX
            out[name[: -len(RGB_SUFFIX)] + suffix] = stored
        elif name.endswith(DEPTH_SUFFIX["perfect"]):
            planes = _tiff_planes(data, tmp)
            raw += planes is None
            if planes is None:
                out[name] = data
            else:
                out[name[: -len(DEPTH_SUFFIX["perfect"])] + PLANES_SUFFIX] = planes
        elif name.endswith(STEREO_SUFFIX):
            stem = name[: -len(STEREO_SUFFIX)]
            remade = _stereo_bytes(cfg, index, files[stem + DEPTH_SUFFIX["perfect"]], files[stem + CAMERA_SUFFIX], tmp)
            if remade != data:
                out[name], raw = data, raw + 1
        else:
            out[name] = data
    return out, raw


def _unpack_scene(cfg: GenerateConfig, index: int, members: dict[str, bytes], tmp: Path) -> dict[str, bytes]:
    """The dataset files of one scene from its stored members."""
    out = {}
    for name, data in members.items():
        if name.endswith(WEBP_SUFFIX):
            out[name[: -len(WEBP_SUFFIX)] + RGB_SUFFIX] = _png_bytes(_decode_webp(data), tmp)
        elif name.endswith(PLANES_SUFFIX):
            out[name[: -len(PLANES_SUFFIX)] + DEPTH_SUFFIX["perfect"]] = _tiff_bytes(depth_from_planes(data), tmp)
        else:
            out[name] = data
    if cfg.noise:
        for name in list(out):
            if name.endswith(SCENE_SUFFIX):
                stem = name[: -len(SCENE_SUFFIX)]
                if stem + STEREO_SUFFIX not in out:
                    perfect, camera = out[stem + DEPTH_SUFFIX["perfect"]], out[stem + CAMERA_SUFFIX]
                    out[stem + STEREO_SUFFIX] = _stereo_bytes(cfg, index, perfect, camera, tmp)
    return out


# ----------------------------------------------------------------------------- pack


def _scenes(data: Path) -> dict[int, list[Path]]:
    """The finished scenes of a dataset (their ``_scene.json`` is written last) and their files, by index."""
    found: dict[int, list[Path]] = {}
    for scene in data.glob("*/*" + SCENE_SUFFIX):
        m = _SCENE_FILE.match(scene.name)
        if m and scene.parent.name not in (TMP_DIR, _UNPACK_TMP):
            sid = m.group(1)
            found[int(sid)] = sorted(p for p in scene.parent.glob(sid + "_*") if p.is_file())
    return found


def _meta_file(path: Path, packed: set[int], whole: bool) -> bytes:
    """A top-level file as the pack stores it: the log keeps only the lines of packed scenes.

    A scene finished while its shard still waited for the others is in the log but not in the pack; a
    dataset unpacked from such a pack must generate it again on resuming, not skip it as done.  The log
    of a finished dataset packed whole (``whole``) is stored as it is, byte for byte, failed scenes' lines
    included.
    """
    data = path.read_bytes()
    if path.name != LOG_NAME or whole:
        return data
    keep = [line for line in data.splitlines(keepends=True) if line.strip() and _logged(line) in packed]
    return b"".join(keep)


def _logged(line: bytes) -> int | None:
    """The scene index of a log line (None for a line that is not a scene's record)."""
    try:
        rec = json.loads(line)
    except ValueError:
        return None
    return rec.get("index") if isinstance(rec, dict) and isinstance(rec.get("index"), int) else None


def _shard_name(k: int) -> str:
    return f"shard-{k:05d}.tar.xz"


@dataclass
class PackResult:
    out: Path
    shards_written: int
    shards_total: int
    complete: bool
    stored_raw: int
    bytes_total: int
    scenes: int


def pack(
    data: str | Path,
    out: str | Path,
    shard_scenes: int = DEFAULT_SHARD_SCENES,
    progress: Callable[[str], None] | None = None,
) -> PackResult:
    """Pack (or continue packing) dataset ``data`` into folder ``out``; see the module doc."""
    data, out = Path(data), Path(out)
    man = _read_json(data / MANIFEST_NAME, "simgrasp dataset")
    if "config" not in man or "n_scenes" not in man:
        raise SimgraspError(f"{data / MANIFEST_NAME}: not a generated dataset's manifest (no config / n_scenes)")
    if shard_scenes < 1:
        raise SimgraspError(f"--shard-scenes must be at least 1, got {shard_scenes}")
    cfg = GenerateConfig.from_dict(man["config"])
    n_scenes, complete = int(man["n_scenes"]), man.get("status") == "complete"
    out.mkdir(parents=True, exist_ok=True)
    pm_path = out / PACK_MANIFEST
    head = {"format": FORMAT, "version": VERSION, "config": man["config"], "shard_scenes": int(shard_scenes)}
    shards: dict[str, dict] = {}
    if pm_path.is_file():
        old = _check_pack_manifest(_read_json(pm_path, "dataset pack"), pm_path)
        if {k: old.get(k) for k in head} != head:
            raise SimgraspError(
                f"{out} holds a pack of another dataset or shard size (see {pm_path}); use another folder"
            )
        shards = dict(old.get("shards", {}))
    found = _scenes(data)
    tmp = out / ".pack-tmp"
    tmp.mkdir(exist_ok=True)
    written, n_shards = 0, math.ceil(n_scenes / shard_scenes)
    try:
        for k in range(n_shards):
            name = _shard_name(k)
            indices = range(k * shard_scenes, min((k + 1) * shard_scenes, n_scenes))
            have = [i for i in indices if i in found]
            prev = shards.get(name)
            if prev is not None and prev["scenes"] == have and _file_sha(out / name) == prev["sha256"]:
                if "scene_sha256" not in prev:  # packed before the digests were kept: they come from the dataset
                    # (pack.json takes them at the end of this run; one that stops first makes them again)
                    prev["scene_sha256"] = {str(i): scene_digest(_scene_files(data, found[i])) for i in have}
                continue  # finished by an earlier run
            if len(have) < len(indices) and not complete:
                continue  # scenes still being generated: packed by a later run
            members, raw, digests = {}, 0, {}
            for i in have:
                files = _scene_files(data, found[i])
                stored, r = _pack_scene(cfg, i, files, tmp)
                members.update(stored)
                raw += r
                digests[str(i)] = scene_digest(files)
            blob = _tar(members)
            _write_atomic(out / name, blob)
            shards[name] = {
                "scenes": have,
                "bytes": len(blob),
                "sha256": _sha256(blob),
                "stored_raw": raw,
                "scene_sha256": digests,
            }
            _write_pack_manifest(pm_path, head, shards, n_shards, False, None)  # complete once meta is in
            written += 1
            if progress is not None:
                progress(f"{name}: {len(have)} scenes, {len(blob) / 2**10:.0f} KiB")
        packed = {i for s in shards.values() for i in s["scenes"]}
        meta = _tar(
            {
                n: _meta_file(data / n, packed, complete and len(shards) == n_shards)
                for n in (MANIFEST_NAME, LOG_NAME)
                if (data / n).is_file()
            }
        )
        _write_atomic(out / META, meta)
        done = complete and len(shards) == n_shards
        _write_pack_manifest(pm_path, head, shards, n_shards, done, {"bytes": len(meta), "sha256": _sha256(meta)})
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    total = sum(s["bytes"] for s in shards.values()) + len(meta)
    return PackResult(
        out=out,
        shards_written=written,
        shards_total=n_shards,
        complete=done,
        stored_raw=sum(s["stored_raw"] for s in shards.values()),
        bytes_total=total,
        scenes=sum(len(s["scenes"]) for s in shards.values()),
    )


def _scene_files(data: Path, paths: list[Path]) -> dict[str, bytes]:
    """One scene's files by their name relative to the dataset, as a shard stores them."""
    return {p.relative_to(data).as_posix(): p.read_bytes() for p in paths}


def _file_sha(path: Path) -> str | None:
    return _sha256(path.read_bytes()) if path.is_file() else None


def _write_pack_manifest(
    path: Path, head: dict, shards: dict, n_shards: int, complete: bool, meta: dict | None
) -> None:
    doc = {
        **head,
        "status": "complete" if complete else "partial",
        "n_shards": n_shards,
        "scenes": sum(len(s["scenes"]) for s in shards.values()),
        "bytes": sum(s["bytes"] for s in shards.values()) + (meta["bytes"] if meta else 0),
        "stored_raw": sum(s["stored_raw"] for s in shards.values()),
        "packed_with": _libraries(),
        "meta": meta,
        "shards": dict(sorted(shards.items())),
    }
    _write_atomic(path, json.dumps(doc, indent=1).encode())


def _check_pack_manifest(pm: dict, path: Path) -> dict:
    if pm.get("format") != FORMAT:
        raise SimgraspError(f"{path}: not a simgrasp dataset pack (format {pm.get('format')!r})")
    if pm.get("version") != VERSION:
        raise SimgraspError(
            f"{path}: pack format version {pm.get('version')!r}; this simgrasp reads version {VERSION} "
            f"(unpack it with the simgrasp that packed it)"
        )
    return pm


# ----------------------------------------------------------------------------- unpack


@dataclass
class UnpackResult:
    out: Path
    shards_unpacked: int
    shards_total: int
    scenes: int
    #: Scenes written although they came back other than packed (``accept_remade``), by index.
    remade: list[int]
    #: Scenes checked against their packed digest (a pack from before the digests has none).
    checked: int


def unpack(
    pack_dir: str | Path,
    out: str | Path,
    progress: Callable[[str], None] | None = None,
    accept_remade: bool = False,
) -> UnpackResult:
    """Unpack (or continue unpacking) the pack in ``pack_dir`` into dataset folder ``out``.

    Each remade scene is compared with the digest it was packed with (module doc); one that differs
    raises :class:`SimgraspError` before its shard is written, unless ``accept_remade``.
    """
    pack_dir, out = Path(pack_dir), Path(out)
    pm_path = pack_dir / PACK_MANIFEST
    pm = _check_pack_manifest(_read_json(pm_path, "dataset pack"), pm_path)
    shards: dict[str, dict] = pm.get("shards", {})
    missing = [n for n in [*shards, META] if not (pack_dir / n).is_file()]
    if missing or pm.get("meta") is None:
        name = missing[0] if missing else META
        raise SimgraspError(f"{pack_dir}: {name} is missing ({len(missing)} of {len(shards) + 1} files); copy it again")
    cfg = GenerateConfig.from_dict(pm["config"])
    pack_id = _sha256(json.dumps({k: pm[k] for k in ("config", "shards", "meta")}, sort_keys=True).encode())
    state_path = out / UNPACK_STATE
    if state_path.is_file():
        state = _read_json(state_path, "unpacking")
        if state.get("pack") != pack_id:
            raise SimgraspError(f"{out} is being unpacked from another pack ({state_path}); use another folder")
    elif out.exists() and any(out.iterdir()):
        raise SimgraspError(f"{out} is not empty; unpack into a new folder")
    else:
        state = {"pack": pack_id, "done": []}
    out.mkdir(parents=True, exist_ok=True)
    _write_atomic(state_path, json.dumps(state).encode())
    tmp = out / _UNPACK_TMP
    n, checked, remade = 0, 0, []
    try:
        for name, info in sorted(shards.items()):
            if name in state["done"]:
                continue
            members = _verified(pack_dir / name, info["sha256"])
            digests = info.get("scene_sha256") or {}
            files: dict[str, bytes] = {}
            differ = []
            for i in info["scenes"]:
                sid = f"{int(i):06d}_"
                mine = {k: v for k, v in members.items() if Path(k).name.startswith(sid)}
                tmp.mkdir(exist_ok=True)
                scene = _unpack_scene(cfg, int(i), mine, tmp)
                if str(i) in digests:
                    checked += 1
                    if scene_digest(scene) != digests[str(i)]:
                        differ.append(int(i))
                files.update(scene)
            if differ and not accept_remade:
                raise SimgraspError(
                    f"{pack_dir / name}: {len(differ)} of {len(info['scenes'])} scenes unpack to other bytes than "
                    f"were packed (first: scene {differ[0]:06d}): this machine remakes their PNG, TIFF or noisy "
                    f"depth with {_versions(_libraries())}, the pack was made with "
                    f"{_versions(pm.get('packed_with') or {})}. Nothing of this shard was written; install "
                    f"those versions and run the same command again, or pass --accept-remade to write them "
                    f"anyway (their RGB pixels and perfect depth are exact by construction, their noisy depth "
                    f"is drawn again on this machine)"
                )
            remade += differ
            _place(out, files, tmp)
            state["done"].append(name)
            _write_atomic(state_path, json.dumps(state).encode())
            n += 1
            if progress is not None:
                progress(f"{name}: {len(info['scenes'])} scenes")
        _place(out, _verified(pack_dir / META, pm["meta"]["sha256"]), tmp)  # manifest.json last
        state_path.unlink()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return UnpackResult(
        out=out,
        shards_unpacked=n,
        shards_total=len(shards),
        scenes=int(pm.get("scenes", 0)),
        remade=remade,
        checked=checked,
    )


def _versions(libs: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in sorted(libs.items())) or "unrecorded library versions"


def _verified(path: Path, sha: str) -> dict[str, bytes]:
    blob = path.read_bytes()
    if _sha256(blob) != sha:
        raise SimgraspError(f"{path}: corrupt (its SHA-256 is not the one in {PACK_MANIFEST}); copy it again")
    return _untar(blob, str(path))


def _place(out: Path, files: dict[str, bytes], tmp: Path) -> None:
    """Write ``files`` under ``out`` through a temporary folder; each scene's ``_scene.json`` last."""
    tmp.mkdir(exist_ok=True)
    staged: list[tuple[str, Path]] = []
    for name, data in files.items():
        t = tmp / f"{len(staged):07d}"
        t.write_bytes(data)
        staged.append((name, t))
    last = (SCENE_SUFFIX, MANIFEST_NAME)
    for name, t in sorted(staged, key=lambda x: x[0].endswith(last)):
        dest = out / name
        dest.parent.mkdir(parents=True, exist_ok=True)
        os.replace(t, dest)
