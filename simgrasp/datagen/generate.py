"""Generate a simulated grasp dataset in the Jacquard format (issue 6).

One scene, from its own seed ``derive_seed(run seed, scene index)`` only:

1. **Objects** (``objects``): the procedural stream (:mod:`simgrasp.objects.procedural`),
   the rescaled pybullet ``random_urdfs`` meshes (:mod:`simgrasp.objects.random_urdfs`),
   ``both`` (even groups procedural, odd groups random_urdfs), or a trainable
   set / folder; never household50, ycb50 or a YCB-derived object (checked
   by :func:`simgrasp.objects.library.require_trainable`).  Scenes come in
   *object groups*: group g owns the objects
   ``<g * objects_per_group + k>`` of its stream and the ``scenes_per_group``
   scenes ``g * scenes_per_group ...``; each scene shows one object of its
   group alone (``p_single``) or a small pile of 2-5 of them.  The group is
   the scene's object id (its folder name, what object-wise splits group on),
   so no object of a test group is ever seen in training, piles included.
2. **Placement** (:mod:`simgrasp.cell.placement`, in the benchmark's own
   :class:`~simgrasp.simulation.Cell`): a random stable pose and yaw, or the
   VGN clutter dump.
3. **Rendering**: the settled objects in a :class:`~simgrasp.datagen.rig.Rig`
   (the same work cell and camera, the hand parked out of view) give RGB,
   perfect depth and the object mask; :mod:`simgrasp.sensors.depth_noise` (the
   benchmark's own sensor model, preset ``stereo``) makes the noisy "stereo"
   depth from the perfect one.
4. **Candidates** (:mod:`simgrasp.policies.candidates`): antipodal top-down
   pairs from the object geometry, and random grasps (random surface point,
   random yaw, no antipodal test: ``random_fraction`` of the budget, and
   whatever the antipodal ones leave of it), tried until
   ``candidates_per_scene`` have been run in the physics (or
   ``max_draws_factor`` times that many were drawn).
5. **Execution exactly as the benchmark would**: each candidate becomes an
   image grasp (pixel, angle, opening in pixels), which goes through the
   benchmark's own image-to-world conversion (:func:`simgrasp.grasp.world.executable`:
   depth read at the pixel, TCP ``tcp_depth`` below it, clamped above the table) and
   width rule (``apply_width``: w_c = mu * w_o); the opening is the label
   rule (:mod:`simgrasp.policies.labels`) of the object's width at the height
   the TCP will actually reach (a random grasp wider than the hand opens fully).
6. **Verification in the physics** (:mod:`simgrasp.datagen.verify`), one
   trial per candidate from the same saved state.
7. **Labels**: every successful grasp becomes a rectangle centred on its
   pixel, opening = the label rule of W, the finger gap measured at contact
   (:func:`simgrasp.policies.labels.opening_for`: W + 2 min(10 mm, 0.25 W)),
   jaw size = the finger pad, both in pixels at the grasp depth; W itself is
   stored beside it (``_widths.txt``), and every failed trial is written as a
   rectangle at its tested opening (``_failures.txt``).  The benchmark will
   open to exactly the label's opening, so a label whose opening differs from
   the one tested by more than ``relabel_tolerance`` is verified again at its
   own opening (if that fails, the tested opening, also verified, is used).

Output (``DIR``): ``<object id>/<scene id>_RGB.png``, ``_perfect_depth.tiff``,
``_stereo_depth.tiff``, ``_mask.png``, ``_camera.json``, ``_grasps.txt``,
``_widths.txt``, ``_failures.txt`` (the Jacquard writer of :mod:`simgrasp.data.writer`) and ``_scene.json``
(objects, poses, every candidate and its outcome); ``scenes.jsonl`` (one
record per finished scene with its wall and CPU time: the resume log and the
progress on disk) and ``manifest.json``.  A scene's
files are written to a temporary folder and moved into place, the scene
record last, so an interrupted run never leaves a half-written scene that
counts as done.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, cast

import numpy as np

from simgrasp.cell import placement
from simgrasp.data.jacquard import GRASPS_SUFFIX
from simgrasp.data.sample import Sample
from simgrasp.data.writer import write_depth_tiff, write_sample
from simgrasp.datagen.rig import PlacedObject, Rig
from simgrasp.datagen.verify import VerifyConfig, verify_grasp
from simgrasp.embodiments import default_hand
from simgrasp.errors import SimgraspError
from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.grasp.rect import as_rects
from simgrasp.grasp.world import GRASP_DEPTH, executable, to_image
from simgrasp.objects import procedural, random_urdfs
from simgrasp.objects.library import load_object_set, require_trainable
from simgrasp.policies.base import apply_width
from simgrasp.policies.candidates import (
    CandidateConfig,
    contacts_at,
    object_hulls,
    random_candidates,
    ray_union,
    sample_candidates,
)
from simgrasp.policies.labels import fits, opening_for
from simgrasp.runner import TrialSpec, derive_seed, run_trials
from simgrasp.sensors.depth_noise import DepthNoise, apply_depth_noise
from simgrasp.sensors.presets import NOISE_PRESETS, TRAINING_NOISE
from simgrasp.simulation import Cell

#: Bumped whenever a change alters the generated data for a given seed and config.  3: the labels'
#: grasps go simgrasp.grasp.world.tcp_depth below the seen top (was a fixed 20 mm).
#: 4: one grasp executor for labels and benchmark (simgrasp.cell.executor), success as a person judges it.
GENERATOR_VERSION = "4"
#: Generator versions whose scenes (objects, poses, images) this code rebuilds exactly, for the
#: simulated grasp trials of :mod:`simgrasp.datagen.sgt`: version 3 changed only the labels' grasp depth.
REBUILDS_SCENES_OF = ("2", "3", "4")
SCENE_SUFFIX = "_scene.json"
STEREO_SUFFIX = "_stereo_depth.tiff"
LOG_NAME = "scenes.jsonl"
MANIFEST_NAME = "manifest.json"
TMP_DIR = ".partial"


@dataclass(frozen=True)
class GenerateConfig:
    """Everything that decides the generated data (stored in the manifest; a resume must match it)."""

    seed: int = 0
    # procedural | procedural2 | random_urdfs | both | both2 (streams of ``seed``), or a trainable set / folder
    objects: str = "procedural"
    objects_per_group: int = 5
    scenes_per_group: int = 6
    p_single: float = 0.4
    pile_min: int = 2
    pile_max: int = 5
    # Physics-tried candidates per scene (issue 14: at least 128, so that failures are labelled too)
    candidates_per_scene: int = 128
    random_fraction: float = 0.5  # of the budget for random (non-antipodal) grasps: half and half
    max_draws_factor: int = (
        3  # candidates drawn at most this many times the budget (untried ones: no depth, no contact)
    )
    noise: bool = True
    # the training preset is a noise model (not the 'none' preset's None)
    depth_noise: DepthNoise = field(default_factory=lambda: cast(DepthNoise, NOISE_PRESETS[TRAINING_NOISE]))
    candidates: CandidateConfig = field(default_factory=CandidateConfig)
    verify: VerifyConfig = field(default_factory=VerifyConfig)
    rig_settle_time: float = 0.1
    relabel_tolerance: float = 0.002  # m: a label opening further than this from the tested one is re-verified
    # MuJoCo island sleeping in the verification rig: resting objects are not integrated until
    # something touches them; 2-2.5x faster in piles.  Checked against every object simulated and
    # awake (benchmarks/bench_datagen.py --check-physics): 571 of 571 trial outcomes agreed.
    sleep: bool = True

    def to_dict(self) -> dict:
        d = asdict(self)
        d["verify"] = self.verify.to_dict()  # (its options at their defaults left out: the manifests as they were)
        d["generator_version"] = GENERATOR_VERSION
        d["benchmark"] = benchmark_constants()
        # The sensor model by name too (``simgrasp bench --depth-noise NAME`` applies the same one).
        d["depth_noise_preset"] = (
            "none" if not self.noise else next((k for k, v in NOISE_PRESETS.items() if v == self.depth_noise), "custom")
        )
        return d

    @classmethod
    def from_dict(cls, d: dict) -> GenerateConfig:
        d = dict(d)
        d.pop("generator_version", None)
        d.pop("benchmark", None)
        d.pop("depth_noise_preset", None)
        sub = {"depth_noise": DepthNoise, "candidates": CandidateConfig, "verify": VerifyConfig}
        kw: dict[str, Any] = {}
        for k, v in d.items():
            if k in sub:
                kw[k] = VerifyConfig.from_dict(v) if k == "verify" else sub[k](**v)
            elif k in cls.__dataclass_fields__:
                kw[k] = v
        return cls(**kw)


def benchmark_constants() -> dict:
    """The benchmark's numbers the labels depend on (recorded: a resume must see the same ones)."""

    hand = default_hand()  # the generator's hand (its Rig's default)
    return {
        "min_tcp_height": hand.min_tcp_height,
        "grasp_depth": GRASP_DEPTH,
        "gripper_kp": hand.kp,
        "gripper_kv": hand.kv,
        "max_width": hand.max_width,
    }


# ----------------------------------------------------------------------------- scene plan


def scene_id(index: int) -> str:
    return f"{int(index):06d}"


_SET_CACHE: dict[str, list] = {}


#: Endless, seeded object streams (everything else is a finite set or folder): the procedural stream's
#: version 1 (``procedural``) and 2 (``procedural2``: the families of issue 32 added), random_urdfs, and
#: ``both`` / ``both2``, a procedural version's groups alternating with random_urdfs'.
STREAMS = ("procedural", "procedural2", "random_urdfs", "both", "both2")
#: The procedural version each procedural stream draws.
_PROCEDURAL_VERSION = {"procedural": 1, "procedural2": 2}
#: Folder-name tags of the streams' object groups: version 1's as they always were ("proc" + seed), later
#: versions' with a separator so that no seed makes one of them read as another ("proc2_3", not "proc23").
_TAGS = {"procedural": "proc{seed}", "procedural2": "proc2_{seed}", "random_urdfs": "rurdf{seed}"}


def _object_set(cfg: GenerateConfig) -> list | None:
    """The finite object set of ``cfg.objects`` (None for an endless stream), checked trainable."""
    if cfg.objects in STREAMS:
        return None
    hit = _SET_CACHE.get(cfg.objects)
    if hit is None:
        hit = require_trainable(load_object_set(cfg.objects), "dataset generation")
        if len(hit) < cfg.objects_per_group:
            raise SimgraspError(
                f"object set {cfg.objects!r} has {len(hit)} objects, fewer than the "
                f"{cfg.objects_per_group} of one object group"
            )
        _SET_CACHE[cfg.objects] = hit
    return hit


def group_of(cfg: GenerateConfig, index: int) -> int:
    """The object group of scene ``index``; a finite set's groups repeat (same objects, same object id)."""
    g = int(index) // cfg.scenes_per_group
    objs = _object_set(cfg)
    return g if objs is None else g % (len(objs) // cfg.objects_per_group)


def _stream(cfg: GenerateConfig, group: int) -> tuple[str, int]:
    """(stream name, group within that stream) of an endless source; ``both`` alternates them."""
    if cfg.objects in ("both", "both2"):
        proc = "procedural" if cfg.objects == "both" else "procedural2"
        return (proc, "random_urdfs")[group % 2], group // 2
    return cfg.objects, group


def object_id(cfg: GenerateConfig, group: int) -> str:
    """The scene's object id (folder name): its object group."""
    if cfg.objects in STREAMS:
        tag = _TAGS[_stream(cfg, group)[0]].format(seed=cfg.seed)
    else:
        tag = "set"
    return f"{tag}_g{group:05d}"


def group_objects(cfg: GenerateConfig, group: int):
    """The objects of a group (deterministic), checked trainable (household50, ycb50, YCB-derived refused)."""

    objs = _object_set(cfg)
    k = cfg.objects_per_group
    if objs is None:
        name, sub = _stream(cfg, group)
        if name in _PROCEDURAL_VERSION:
            objs = procedural.sample(cfg.seed, k, start=sub * k, version=_PROCEDURAL_VERSION[name])
        else:
            objs = random_urdfs.sample(cfg.seed, k, start=sub * k)
    else:
        objs = objs[group * k : (group + 1) * k]
    return require_trainable(objs, "dataset generation")


def plan_scene(cfg: GenerateConfig, index: int, rng: np.random.Generator) -> list[int]:
    """Indices (within the group) of the objects scene ``index`` shows."""
    if rng.uniform() < cfg.p_single:
        return [int(rng.integers(cfg.objects_per_group))]
    hi = min(cfg.pile_max, cfg.objects_per_group)
    n = int(rng.integers(min(cfg.pile_min, hi), hi + 1))
    return sorted(int(i) for i in rng.choice(cfg.objects_per_group, size=n, replace=False))


def scene_streams(
    cfg: GenerateConfig, index: int
) -> tuple[int, list[int], np.random.Generator, np.random.Generator, np.random.Generator]:
    """Scene ``index``'s seed, chosen objects and its placement, depth-noise and candidate streams.

    Every random choice of the scene comes from its own seed, in this fixed order; the noise stream
    alone lets :mod:`simgrasp.datagen.pack` remake the noisy depth from the perfect one bit for bit.
    """
    seed = derive_seed(cfg.seed, index)
    rng = np.random.default_rng(seed)
    chosen = plan_scene(cfg, index, rng)
    place_rng, noise_rng, cand_rng = (np.random.default_rng(rng.integers(2**63)) for _ in range(3))
    return int(seed), chosen, place_rng, noise_rng, cand_rng


def noisy_depth(cfg: GenerateConfig, index: int, depth: np.ndarray, fx: float) -> np.ndarray:
    """The noisy ("stereo") depth scene ``index`` was written with, from its perfect ``depth`` (float32)."""
    return apply_depth_noise(depth, scene_streams(cfg, index)[3], cfg.depth_noise, fx=fx)


# ----------------------------------------------------------------------------- one scene


_CELLS: dict[tuple, Any] = {}


def _group_cell(cfg: GenerateConfig, group: int, objs):
    """The benchmark cell holding a group's objects, kept per worker process.

    Scenes of one group reuse its compiled model and its renderer (the GL
    context is the costly part of rendering a new model); the cell is reset
    before every scene, so results never depend on what it did before.
    """

    key = (cfg.seed, cfg.objects, group)
    cell = _CELLS.get(key)
    if cell is None:
        for old in list(_CELLS):
            _CELLS.pop(old).close()
        cell = Cell(objs)
        _CELLS[key] = cell
    return cell


def _place_and_observe(cfg: GenerateConfig, group: int, objs, chosen: list[int], rng: np.random.Generator):
    """Place the scene's objects in the benchmark cell (single pose or clutter dump) and take its picture.

    Returns ({body name: (pos, quat)}, {body name: ObjectSpec}, workspace,
    placement info, Observation with mask).
    """

    cell = _group_cell(cfg, group, objs)
    cell.reset()
    all_names = cell.object_names()
    names = [all_names[i] for i in chosen]
    if len(names) == 1:
        single = placement.place_single(cell, names[0], rng)
        info = {"kind": "single", "settled": single.settled}
    else:
        pile = placement.dump_clutter(cell, names, rng)
        info = {"kind": "pile", "settled": pile.settled, "out_of_workspace": pile.out_of_workspace}
    active = cell.active_objects()
    poses = {n: cell.object_pose(n) for n in active}
    specs = {n: cell.spec(n) for n in active}
    obs = cell.observe(mask=True)
    return poses, specs, cell.workspace, info, obs


def _image_grasp(camera, position, yaw: float, width_open: float, jaw: float, surface_z: float):
    """The image grasp whose pixel is the visible surface above ``position`` (what to_world reads)."""

    top = np.array([position[0], position[1], surface_z])
    wg = WorldGrasp(position=top, yaw=float(yaw), width_open=float(width_open), width_close=float(width_open))
    g = to_image(wg, camera, depth_offset=0.0)
    px_per_m = g.width_open / max(float(width_open), 1e-9)
    g.length = jaw * px_per_m
    return g


@dataclass
class _Scene:
    """A placed, pictured scene and its verification rig: what every candidate is tried on."""

    cfg: GenerateConfig
    obs: Any  # Observation (rgb, perfect depth, camera, mask)
    workspace: Any
    specs: dict
    hulls: dict
    rig: Any
    state: np.ndarray


def _try_candidate(sc: _Scene, c, kind: str) -> tuple[dict, Any, Any]:
    """One candidate through the benchmark's image -> world conversion and the physics.

    ``kind``: "antipodal" or "random".  Returns the trial record, the label if
    it succeeded and the failed grasp (at its tested opening) if the physics
    said no, each as (image Grasp, W in pixels at the grasp depth, W in m), W
    the object's width at the contact (also the record's ``object_width``).
    """

    cfg, cc, camera = sc.cfg, sc.cfg.candidates, sc.obs.camera
    trial: dict[str, Any] = {"kind": kind, "target": c.target, "yaw": round(float(c.yaw), 5)}
    if np.isfinite(c.width):
        trial["width_geom"] = round(c.width, 5)
    surf = _surface_z([h for hs in sc.hulls.values() for h in hs], c.position[:2], sc.workspace.table_z)
    guess = c.width if np.isfinite(c.width) else 0.5 * sc.rig.hand.max_width  # only the proposal's pixel scale
    g = _image_grasp(camera, c.position, c.yaw, opening_for(guess), cc.jaw, surf)
    try:
        wg = executable(g, sc.obs.depth, camera, sc.workspace.table_z)
    except Exception as exc:  # noqa: BLE001 - a degenerate camera ray etc.: not executable
        wg, trial["error"] = None, str(exc)[:120]
    if wg is None:  # the benchmark would skip this grasp (no valid depth under its pixel)
        trial["status"] = "not_executable"
        return trial, None, None
    # The object's width where the TCP will actually be; a random grasp may need more than the hand
    # has: it opens fully and the physics says what happens.
    need = contacts_at(
        sc.hulls[c.target], wg.position, wg.yaw, replace(cc, max_opening=np.inf), table_z=sc.workspace.table_z
    )
    if need is None or (kind == "antipodal" and not fits(need)):
        trial.update(status="no_contact_at_height", z=round(float(wg.position[2]), 4))
        return trial, None, None
    wg.width_open = opening_for(need)
    wg = apply_width(wg, "adaptive", cfg.verify.mu)
    res = verify_grasp(sc.rig, sc.state, c.target, wg, cfg.verify)
    trial.update(res.to_dict())
    trial["position"] = [round(float(v), 5) for v in wg.position]
    trial["pixel"] = [round(float(g.x), 2), round(float(g.y), 2)]
    trial["width_need"] = round(float(need), 6)

    def image(width_open: float, width: float):
        img = _image_grasp(camera, wg.position, wg.yaw, width_open, cc.jaw, surf)
        img.x, img.y = g.x, g.y  # centred on the pixel the benchmark read; only the opening changes
        return img, width * img.width_open / max(width_open, 1e-9), width

    if not res.success:
        trial["object_width"] = round(float(need), 6)
        return trial, None, image(wg.width_open, need)
    # W is the gap the fingers met the object at (measured; the geometric width if only one
    # finger touched), the label's opening the rule's for W.  The benchmark will open to exactly
    # that, so when it differs from the opening just tested the grasp is verified again at the
    # label's opening; if that fails, the tested (also verified) opening is the label.
    width = res.contact_width if res.contact_width is not None else need
    w_label = opening_for(width)
    trial["label_opening"] = "contact"
    if abs(w_label - wg.width_open) > cfg.relabel_tolerance:
        at_label = apply_width(replace(wg, width_open=w_label), "adaptive", cfg.verify.mu)
        again = verify_grasp(sc.rig, sc.state, c.target, at_label, cfg.verify)
        trial["relabel"] = again.to_dict()
        if not again.success:
            trial["label_opening"] = "tested"
            w_label = wg.width_open
    label = image(w_label, width)
    trial["object_width"] = round(float(width), 6)
    trial["label_width"] = round(float(w_label), 6)
    trial["label_width_px"] = round(float(label[0].width_open), 3)
    return trial, label, None


def _write_scene(
    out_dir: Path, oid: str, sid: str, sc: _Scene, labels: list, failures: list, stereo, scene_doc: dict
) -> None:
    """Write the scene's files into a temporary folder, then move them into ``out_dir/oid``, the record last."""

    tmp_root = out_dir / TMP_DIR / sid
    if tmp_root.exists():
        shutil.rmtree(tmp_root)
    obs = sc.obs

    def rects(gs):
        return as_rects([x[0] for x in gs]) if gs else np.zeros((0, 4, 2))

    def widths(gs):
        return np.array([x[1:] for x in gs], float).reshape(-1, 2)

    sample = Sample(
        rgb=obs.rgb,
        depth=obs.depth,
        rects=rects(labels),
        object_id=oid,
        sample_id=sid,
        camera=obs.camera,
        widths=widths(labels),
        failures=rects(failures),
        failure_widths=widths(failures),
    )
    prefix = write_sample(tmp_root, sample, mask=(obs.mask >= 0))
    if stereo is not None:
        write_depth_tiff(prefix.with_name(sid + STEREO_SUFFIX), stereo)
    prefix.with_name(sid + SCENE_SUFFIX).write_text(json.dumps(scene_doc))
    dest = out_dir / oid
    dest.mkdir(parents=True, exist_ok=True)
    last = (GRASPS_SUFFIX, SCENE_SUFFIX)
    for f in sorted(prefix.parent.iterdir(), key=lambda p: tuple(p.name.endswith(x) for x in last)):
        os.replace(f, dest / f.name)
    shutil.rmtree(tmp_root, ignore_errors=True)


def run_scene(cfg: GenerateConfig, index: int, out_dir: Path) -> dict:
    """Generate, verify and write scene ``index``; returns its record (also in its ``_scene.json``)."""

    t_start = time.perf_counter()
    cpu_start = (
        time.process_time()
    )  # CPU s of this process (renderer threads too): what a busy machine does not inflate
    out_dir = Path(out_dir)
    sid = scene_id(index)
    group = group_of(cfg, index)
    oid = object_id(cfg, group)
    final = out_dir / oid / (sid + SCENE_SUFFIX)
    if final.is_file():  # finished by an earlier run whose log line was lost
        return json.loads(final.read_text())["record"]

    seed, chosen, place_rng, noise_rng, cand_rng = scene_streams(cfg, index)
    objs = group_objects(cfg, group)
    poses, specs, workspace, place_info, obs = _place_and_observe(cfg, group, objs, chosen, place_rng)
    names = list(poses)
    stereo = apply_depth_noise(obs.depth, noise_rng, cfg.depth_noise, fx=obs.camera.fx) if cfg.noise else None
    timing = {"place_render": time.perf_counter() - t_start}

    # The verification rig starts from the pictured poses (settled: they stay within a fraction of a mm).
    t = time.perf_counter()
    rig = Rig([PlacedObject(n, specs[n], *poses[n]) for n in names], sleep=cfg.sleep)
    rig.settle(max_time=cfg.rig_settle_time)
    settled = {n: rig.object_pose(n) for n in names}
    # The trials start from a rig built at the settled poses, at rest: exactly the state that
    # ``datagen.sgt.SceneReplay`` rebuilds from the poses in _scene.json, so a label replays to the
    # same outcome (the settled rig's residual velocities and solver warm start are not saved).
    rig = Rig([PlacedObject(n, specs[n], *settled[n]) for n in names], sleep=cfg.sleep)
    hulls = {n: object_hulls(specs[n], *settled[n]) for n in names}
    sc = _Scene(cfg, obs, workspace, specs, hulls, rig, rig.get_state())
    start_poses = {n: [v.tolist() for v in settled[n]] for n in names}
    timing["rig"] = time.perf_counter() - t

    # Antipodal candidates per object, their share of the budget spread evenly; then random
    # grasps on randomly chosen objects until the budget of physics-tried candidates is spent.
    t = time.perf_counter()
    budget = cfg.candidates_per_scene
    n_anti = budget - int(round(cfg.random_fraction * budget))
    per_obj = max(1, int(np.ceil(n_anti / max(len(names), 1)))) if n_anti > 0 else 0
    ccfg = replace(cfg.candidates, per_object=per_obj)
    anti = []
    for n in names if per_obj else []:
        others = [h for k in names if k != n for h in hulls[k]]
        anti += sample_candidates(n, hulls[n], others, workspace.table_z, cand_rng, ccfg)
    anti = anti[:n_anti]
    timing["candidates"] = time.perf_counter() - t

    t = time.perf_counter()
    trials, labels, failures = [], [], []
    tried = 0

    def attempt(c, kind: str) -> None:
        nonlocal tried
        trial, label, failure = _try_candidate(sc, c, kind)
        trials.append(trial)
        tried += "success" in trial
        if label is not None:
            labels.append(label)
        if failure is not None:
            failures.append(failure)

    for c in anti:
        attempt(c, "antipodal")
    draws = len(anti)
    while tried < budget and draws < cfg.max_draws_factor * budget:
        n = names[int(cand_rng.integers(len(names)))]
        for c in random_candidates(n, hulls[n], workspace.table_z, cand_rng, 1, cfg.candidates):
            # The grasp is on whatever the camera sees there (a side point of n may lie under another object).
            c.target = _top_object(hulls, c.position[:2]) or n
            attempt(c, "random")
        draws += 1
    timing["verify"] = time.perf_counter() - t

    t = time.perf_counter()
    n_ok = sum(1 for tr in trials if tr.get("success"))
    record = {
        "scene": sid,
        "index": int(index),
        "object_id": oid,
        "group": group,
        "objects": [specs[n].name for n in names],
        "n_objects": len(names),
        "placement": place_info,
        "candidates": len(trials),
        "verified": tried,
        "verified_random": sum(1 for tr in trials if "success" in tr and tr["kind"] == "random"),
        "succeeded_random": sum(1 for tr in trials if tr.get("success") and tr["kind"] == "random"),
        "reverified": sum(1 for tr in trials if "relabel" in tr),
        "succeeded": n_ok,
        "grasps": len(labels),
        "success": n_ok > 0,
        "seed": int(seed),
    }
    # Only deterministic content in the scene file (timings go to the run log), so the same
    # seed gives byte-identical files.
    _write_scene(
        out_dir, oid, sid, sc, labels, failures, stereo, {"record": record, "poses": start_poses, "trials": trials}
    )
    timing["write"] = time.perf_counter() - t
    record = dict(record, timing={k: round(v, 4) for k, v in timing.items()})
    record["wall_time"] = round(time.perf_counter() - t_start, 4)
    record["cpu_time"] = round(time.process_time() - cpu_start, 4)
    return record


def _top_object(hulls: dict, xy) -> str | None:
    """The object whose surface is highest above (x, y) (what SGT's replay takes as the target)."""

    best, best_t = None, np.inf
    o, d = np.array([[xy[0], xy[1], 1.0]]), np.array([[0.0, 0.0, -1.0]])
    for name, hs in hulls.items():
        t = ray_union(hs, o, d)[0][0]
        if np.isfinite(t) and t < best_t:
            best, best_t = name, float(t)
    return best


def _surface_z(hulls, xy, table_z: float) -> float:
    """Height of the highest surface above (x, y): what the camera's depth sees there."""

    top = 1.0
    t, _, _, _ = ray_union(hulls, np.array([[xy[0], xy[1], top]]), np.array([[0.0, 0.0, -1.0]]))
    return float(top - t[0]) if np.isfinite(t[0]) else float(table_z)


# ----------------------------------------------------------------------------- the run


def _scene_job(spec) -> dict:
    """Worker entry point (module level: sent to worker processes)."""
    cfg = GenerateConfig.from_dict(spec.params["config"])
    return run_scene(cfg, int(spec.params["index"]), Path(spec.params["out"]))


def _write_json(path: Path, obj: Any) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=1, sort_keys=True))
    os.replace(tmp, path)


def _normalised(config: Any) -> Any:
    """``config`` with missing fields at their defaults; its generator version and benchmark constants kept."""
    try:
        d = GenerateConfig.from_dict(config).to_dict()
    except (TypeError, ValueError, AttributeError):
        return config
    for k in ("generator_version", "benchmark"):
        d[k] = config.get(k)
    return d


def build_manifest(cfg: GenerateConfig, n_scenes: int, results: list[dict], status: str) -> dict:
    """The dataset's manifest: config, per-scene objects and counts, totals."""
    scenes = []
    for r in results:
        if r.get("sim_error") or "scene" not in r:
            scenes.append({"id": r.get("id"), "error": r.get("error", "unknown")})
            continue
        scenes.append(
            {
                k: r[k]
                for k in ("scene", "object_id", "objects", "n_objects", "candidates", "verified", "succeeded", "grasps")
            }
        )
    ok = [s for s in scenes if "error" not in s]
    tried = sum(s["verified"] for s in ok)
    won = sum(s["succeeded"] for s in ok)
    return {
        "generator_version": GENERATOR_VERSION,
        "seed": cfg.seed,
        "n_scenes": n_scenes,
        "status": status,
        "config": cfg.to_dict(),
        "format": "jacquard: <object_id>/<scene>_{RGB.png,perfect_depth.tiff,stereo_depth.tiff,mask.png,camera.json,"
        "grasps.txt,widths.txt,failures.txt,failure_widths.txt,scene.json}",
        "totals": {
            "scenes_done": len(ok),
            "scenes_failed": len(scenes) - len(ok),
            "candidates_verified": tried,
            "candidates_succeeded": won,
            "candidate_success_rate": round(won / tried, 4) if tried else None,
            "grasps": sum(s["grasps"] for s in ok),
            "scenes_without_grasp": sum(1 for s in ok if s["grasps"] == 0),
            "object_groups": len({s["object_id"] for s in ok}),
        },
        "scenes": scenes,
    }


def generate(
    out: str | Path,
    n_scenes: int,
    cfg: GenerateConfig,
    workers: int = 1,
    progress: bool = True,
    backend: str = "local",
    ray_address: str | None = None,
) -> dict:
    """Generate (or resume) ``n_scenes`` scenes into ``out``; returns the manifest.

    Scenes already finished are skipped; a different config for the same
    folder is refused (the data would be a mix of two generators).
    """

    out = Path(out)
    if n_scenes < 1:
        raise SimgraspError(f"--scenes must be at least 1, got {n_scenes}")
    out.mkdir(parents=True, exist_ok=True)
    man_path = out / MANIFEST_NAME
    if man_path.is_file():
        try:
            old = json.loads(man_path.read_text())
        except json.JSONDecodeError:
            old = None
        # Normalised through from_dict: a manifest written before a field existed reads it as its
        # default (new sensor-model fields default to "off", which leaves the data unchanged).
        if old is not None and _normalised(old.get("config")) != cfg.to_dict():
            raise SimgraspError(
                f"{out} holds a dataset made with a different seed or configuration "
                f"(see {man_path}); use another --out folder"
            )
    _write_json(man_path, build_manifest(cfg, n_scenes, [], "running"))
    specs = [
        TrialSpec(
            id=scene_id(i), seed=derive_seed(cfg.seed, i), params={"config": cfg.to_dict(), "index": i, "out": str(out)}
        )
        for i in range(n_scenes)
    ]
    # Ray workers write a scene on their own node and send its files back ("out": the folder they write)
    results = run_trials(
        specs,
        _scene_job,
        out / LOG_NAME,
        workers=workers,
        desc="scenes",
        progress=progress,
        backend=backend,
        ray_address=ray_address,
        outputs=("out",),
    )
    manifest = build_manifest(cfg, n_scenes, results, "complete")
    _write_json(man_path, manifest)
    shutil.rmtree(out / TMP_DIR, ignore_errors=True)
    return manifest
