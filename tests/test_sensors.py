"""The sensor model (issue 18): one seeded model for the dataset and the benchmark, camera presets,
calibration error moving the executed grasp by the stated amount."""

import json
from dataclasses import replace

import cv2
import numpy as np
import pytest
from helpers import VOLATILE, records

from simgrasp.camera import CameraModel
from simgrasp.cli import main
from simgrasp.errors import SimgraspError
from simgrasp.grasp.grasp import Grasp, WorldGrasp
from simgrasp.sensors import CAMERA_PRESETS, NOISE_PRESETS, SensorModel, apply_depth_noise
from simgrasp.sensors.calibration import as_told, calibration_error, told_camera
from simgrasp.sensors.depth_noise import occlusion_shadow
from simgrasp.sensors.presets import D435_BASELINE_M, D435_DEPTH_FOCAL_PX, D435_SUBPIXEL_RMS_PX


def _reference_stereo(depth, rng):
    """The dataset generator's noise as committed before issue 18 (datagen/noise.py, default parameters)."""
    from scipy.stats import norm

    def field(shape, cell):
        h, w = shape
        g = rng.standard_normal((int(np.ceil(h / cell)) + 1, int(np.ceil(w / cell)) + 1)).astype(np.float32)
        f = cv2.resize(g, (w, h), interpolation=cv2.INTER_CUBIC).astype(np.float64)
        return f / max(float(f.std()), 1e-12)

    clean = np.asarray(depth, np.float64)
    valid = np.isfinite(clean) & (clean > 0)
    shape = clean.shape
    scale = rng.gamma(1000.0, 0.001)
    additive = field(shape, 4.0) * 0.005
    edge_field = rng.random((int(np.ceil(shape[0] / 4)) + 1, int(np.ceil(shape[1] / 4)) + 1)).astype(np.float32)
    blob_field = field(shape, 12.0)
    pixel_u = rng.random(shape)
    noisy = np.where(valid, clean * scale + additive, 0.0)
    d = np.where(valid, clean, 0.0)
    edge = np.zeros(shape, bool)
    dx, dy = np.abs(np.diff(d, axis=1)) > 0.01, np.abs(np.diff(d, axis=0)) > 0.01
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    edge[1:, :] |= dy
    edge[:-1, :] |= dy
    band = cv2.dilate(edge.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    u = cv2.resize(edge_field, (shape[1], shape[0]), interpolation=cv2.INTER_NEAREST)
    holes = (band & (u < 0.5)) | (blob_field > norm.isf(0.005)) | (pixel_u < 0.002)
    out = np.where(valid & ~holes, noisy, 0.0)
    out[valid & ~holes & (out <= 0)] = 0.0
    return out.astype(np.float32)


def _step_depth():
    d = np.full((120, 160), 0.7, np.float32)
    d[40:80, 50:110] = 0.62
    d[:4, :4] = 0.0
    return d


def test_stereo_preset_is_the_training_noise_bit_for_bit():
    d = _step_depth()
    new = apply_depth_noise(d, np.random.default_rng(11), NOISE_PRESETS["stereo"], fx=300.0)
    assert np.array_equal(new, _reference_stereo(d, np.random.default_rng(11)))


def test_dataset_and_benchmark_share_one_sensor_model():
    import simgrasp.datagen.noise as legacy
    import simgrasp.sensors.depth_noise as dn
    from simgrasp.datagen import generate
    from simgrasp.datagen.generate import GenerateConfig

    assert legacy.apply_depth_noise is dn.apply_depth_noise and legacy.DepthNoise is dn.DepthNoise
    assert generate.DepthNoise is dn.DepthNoise
    cfg = GenerateConfig()
    assert cfg.depth_noise == NOISE_PRESETS["stereo"] == SensorModel().noise  # the benchmark's default
    d = cfg.to_dict()
    assert d["depth_noise_preset"] == "stereo" and d["depth_noise"] == NOISE_PRESETS["stereo"].to_dict()
    assert GenerateConfig.from_dict(d) == cfg
    assert replace(cfg, noise=False).to_dict()["depth_noise_preset"] == "none"


def test_old_manifest_without_new_noise_fields_still_resumes(tmp_path):
    from simgrasp.datagen.generate import GenerateConfig, _normalised

    old = GenerateConfig().to_dict()
    for k in ("disparity_rms_px", "depth_focal_px", "baseline", "occlusion_shadows"):
        old["depth_noise"].pop(k)
    old.pop("depth_noise_preset")
    assert _normalised(old) == GenerateConfig().to_dict()
    assert _normalised(dict(old, generator_version="0")) != GenerateConfig().to_dict()


def test_noise_is_seeded_and_missing_depth_is_zero_or_nan():
    from simgrasp.camera import intrinsics_from_fovy
    from simgrasp.observation import Observation

    cam = CameraModel(intrinsics_from_fovy(45, 160, 120), np.eye(4), 160, 120)
    obs = Observation(rgb=np.zeros((120, 160, 3), np.uint8), depth=_step_depth(), camera=cam)
    for name in ("stereo", "d435"):
        s = SensorModel(name)
        a, b, c = (s.observe(obs, seed).depth for seed in (5, 5, 6))
        assert np.array_equal(a, b) and not np.array_equal(a, c)
        assert (a == 0).any() and np.isfinite(a).all()
        assert np.array_equal(obs.depth, _step_depth())  # the render is not modified
    nan = apply_depth_noise(obs.depth, np.random.default_rng(0), replace(NOISE_PRESETS["stereo"], invalid_value=np.nan))
    zero = apply_depth_noise(obs.depth, np.random.default_rng(0), NOISE_PRESETS["stereo"])
    assert np.array_equal(np.isnan(nan), zero == 0)
    assert SensorModel("none").observe(obs, 5) is obs


def test_inference_treats_nan_and_zero_holes_alike():
    """The one preprocessing (training, evaluation, detection) inpaints both kinds of missing depth."""
    from simgrasp.data.preprocess import PreprocessConfig, preprocess

    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)
    zero = apply_depth_noise(_step_depth(), np.random.default_rng(1), NOISE_PRESETS["stereo"])
    nan = np.where(zero == 0, np.nan, zero).astype(np.float32)
    cfg = PreprocessConfig(mode="rgbd", output_size=64)
    a, b = preprocess(rgb, zero, cfg), preprocess(rgb, nan, cfg)
    assert np.isfinite(a.x).all() and np.array_equal(a.x, b.x)


def test_d435_noise_follows_the_published_rms_formula():
    z = 0.7
    d = np.full((240, 320), z, np.float32)
    m = replace(NOISE_PRESETS["d435"], gamma_shape=1e12, gamma_scale=1e-12)  # scale error off: RMS only
    stds = [np.std(apply_depth_noise(d, np.random.default_rng(s), m, fx=300.0) - z) for s in range(8)]
    expected = z**2 * D435_SUBPIXEL_RMS_PX / (D435_DEPTH_FOCAL_PX * D435_BASELINE_M)  # 1.76 mm at 0.7 m
    assert abs(np.mean(stds) - expected) < 0.1 * expected


def test_occlusion_shadow_has_the_width_the_baseline_gives():
    d = np.full((10, 200), 0.7)
    d[:, 100:150] = 0.6  # a 10 cm step
    fx, B = 600.0, 0.05
    sh = occlusion_shadow(d, fx, B)
    width = fx * B * (1 / 0.6 - 1 / 0.7)  # 7.1 px
    cols = np.flatnonzero(sh[0])
    assert cols.size and cols.max() == 99  # left of the near surface (left imager is the reference)
    assert abs(cols.size - width) <= 1
    assert not occlusion_shadow(np.full((10, 200), 0.7), fx, B).any()


def test_d435_camera_preset_renders_its_field_of_view():
    from simgrasp.objects.library import find_object
    from simgrasp.sensors import make_cell

    cell = make_cell([find_object("box")], SensorModel("d435", "d435"))
    try:
        cam = cell.camera()
        assert (cam.width, cam.height) == (640, 480)
        assert cam.fy == pytest.approx(240 / np.tan(np.deg2rad(21)), rel=1e-9)  # 42 deg vertical FOV
        obs = cell.observe()
        assert obs.depth.shape == (480, 640)
    finally:
        cell.close()
    assert CAMERA_PRESETS["default"].fovy_deg is None  # the default camera stays the scene's


def _camera():
    from simgrasp.camera import intrinsics_from_fovy

    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0]) @ np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    T[:3, 3] = [0.5, 0.0, 0.7]
    return CameraModel(intrinsics_from_fovy(45, 640, 480), T, 640, 480)


@pytest.mark.parametrize("mm, deg", [(2, 0), (10, 0), (0, 0.5), (0, 2), (5, 1)])
def test_calibration_error_moves_the_grasp_by_the_stated_amount(mm, deg):
    """Measured through the camera model: the same pixel and depth back-projected with the told pose."""
    from simgrasp.grasp.world import GRASP_DEPTH, to_world

    cam = _camera()
    depth = np.full((480, 640), 0.65, np.float32)
    g = Grasp(x=400.0, y=150.0, angle=0.3, width_open=40.0, width_close=16.0)
    for seed in range(5):
        told = told_camera(cam, calibration_error(mm, deg, np.random.default_rng(seed)))
        a, b = to_world(g, depth, cam), to_world(g, depth, told)
        C = cam.T_world_cam[:3, 3]
        shift = np.linalg.norm(told.T_world_cam[:3, 3] - C)
        assert shift == pytest.approx(mm * 1e-3, abs=1e-12)
        if deg == 0:
            assert np.linalg.norm(b.position - a.position) == pytest.approx(mm * 1e-3, abs=1e-9)
        # The camera frame turns by exactly deg; the pixel's viewing ray turns by the angle that
        # rotation gives a vector at its angle to the axis (deg when perpendicular, never more).
        dR = cam.T_world_cam[:3, :3].T @ told.T_world_cam[:3, :3]
        assert np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1))) == pytest.approx(deg, abs=1e-6)
        S_a = a.position + [0, 0, GRASP_DEPTH]
        S_b = b.position + [0, 0, GRASP_DEPTH] - (told.T_world_cam[:3, 3] - C)
        ray = (S_a - C) / np.linalg.norm(S_a - C)
        cosang = np.dot(ray, (S_b - C) / np.linalg.norm(S_b - C))
        if deg > 0:
            w, V = np.linalg.eig(dR)
            axis = cam.T_world_cam[:3, :3] @ np.real(V[:, np.argmin(np.abs(w - 1))])
            c = np.cos(np.deg2rad(deg))
            assert cosang == pytest.approx(c + (1 - c) * np.dot(axis, ray) ** 2, abs=1e-9)
        assert np.degrees(np.arccos(np.clip(cosang, -1, 1))) <= deg + 1e-6
        # A ground-truth grasp at that point moves exactly as the image grasp does.
        (o,) = as_told([WorldGrasp(S_a, a.yaw, 0.04, 0.016)], cam, told)
        assert np.linalg.norm(o.position - (b.position + [0, 0, GRASP_DEPTH])) < 1e-9


@pytest.mark.sim
@pytest.mark.slow
def test_executed_oracle_grasp_moves_by_the_calibration_error():
    """A real trial: the oracle's executed grasp is the unperturbed one moved by mm (translation error)."""
    from simgrasp.objects.library import find_object
    from simgrasp.trial import run_trial

    box = find_object("box")
    a = run_trial(box, 0, "oracle", sensor=SensorModel("none"))
    b = run_trial(box, 0, "oracle", sensor=SensorModel("none", extrinsics_error_mm=8.0))
    assert np.linalg.norm(b.grasp.position - a.grasp.position) == pytest.approx(0.008, abs=1e-9)
    assert b.context.sensor_model.extrinsics_error_mm == 8.0
    assert not np.array_equal(a.observation.camera.T_world_cam, b.observation.camera.T_world_cam)


def test_no_noise_gives_the_perfect_render_bit_for_bit():
    from simgrasp.objects.library import find_object
    from simgrasp.observation import perceive
    from simgrasp.sensors import make_cell
    from simgrasp.simulation import Cell

    box = find_object("box")
    plain, cell = Cell([box]), make_cell([box], SensorModel("none"))
    try:
        for c in (plain, cell):
            c.reset({"box": ([0.5, 0.0, 0.03], [1, 0, 0, 0])})
        ref, obs = plain.observe(), perceive(cell, SensorModel("none"), 3)
        assert np.array_equal(ref.depth, obs.depth) and np.array_equal(ref.rgb, obs.rgb)
        assert np.array_equal(ref.camera.K, obs.camera.K) and np.array_equal(
            ref.camera.T_world_cam, obs.camera.T_world_cam
        )
        noisy = perceive(cell, SensorModel("stereo"), 3)
        assert not np.array_equal(noisy.depth, ref.depth)
    finally:
        plain.close()
        cell.close()


@pytest.mark.parametrize(
    "flag, words",
    [
        ("--depth-noise=foo", "--depth-noise"),
        ("--camera=kinect", "--camera"),
        ("--extrinsics-error=2", "MM,DEG"),
        ("--extrinsics-error=-1,0", ">= 0"),
    ],
)
def test_bad_sensor_flags_give_one_line_errors(flag, words, capsys, tmp_path):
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
            flag,
            "--out",
            str(tmp_path / "x"),
            "--no-progress",
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and words in err
    assert not (tmp_path / "x").exists()


def _records(run):
    return records(run, drop=VOLATILE)


@pytest.mark.sim
@pytest.mark.slow
def test_noisy_miscalibrated_run_is_recorded_and_independent_of_workers(tmp_path):
    argv = [
        "bench",
        "single",
        "--policy",
        "examples/my_policy.py:detect",
        "--set",
        "primitives",
        "--trials",
        "2",
        "--extrinsics-error",
        "5,1",
        "--no-pictures",
        "--no-progress",
    ]
    assert main(argv + ["--out", str(tmp_path / "w1")]) == 0
    assert main(argv + ["--workers", "2", "--out", str(tmp_path / "w2")]) == 0
    assert _records(tmp_path / "w1") == _records(tmp_path / "w2")
    cfg = json.loads((tmp_path / "w1" / "config.json").read_text())
    s = cfg["run"]["sensor"]
    assert s["depth_noise"] == "stereo" and s["depth_noise_params"] == NOISE_PRESETS["stereo"].to_dict()
    assert (s["extrinsics_error_mm"], s["extrinsics_error_deg"]) == (5.0, 1.0) and s["camera"] == "default"
    cmd = cfg["provenance"]["command"]
    assert "--extrinsics-error 5,1" in (cmd if isinstance(cmd, str) else " ".join(cmd))


def test_dataset_generate_takes_the_benchmark_presets(tmp_path, capsys, monkeypatch):
    import simgrasp.datagen.generate as gen

    seen = []

    def fake_generate(out, n, cfg, workers=1, progress=True, **backend):  # the config is what matters here
        seen.append(cfg)
        raise SimgraspError("stop here")

    monkeypatch.setattr(gen, "generate", fake_generate)
    for flag in ("d435", "none", "foo"):
        assert main(["dataset", "generate", "--out", str(tmp_path / flag), "--scenes", "1", "--depth-noise", flag]) == 2
    assert seen[0].noise and seen[0].depth_noise == NOISE_PRESETS["d435"]
    assert not seen[1].noise and seen[1].to_dict()["depth_noise_preset"] == "none"
    assert len(seen) == 2 and "--depth-noise must be one of" in capsys.readouterr().err


def test_depth_scale_is_the_factor_the_observation_applies():
    from simgrasp.camera import intrinsics_from_fovy
    from simgrasp.observation import Observation

    cam = CameraModel(intrinsics_from_fovy(45, 160, 120), np.eye(4), 160, 120)
    obs = Observation(rgb=np.zeros((120, 160, 3), np.uint8), depth=np.full((120, 160), 0.6, np.float32), camera=cam)
    s = SensorModel("stereo")
    draws = []
    for seed in range(6):
        seen = s.observe(obs, seed).depth
        ratio = float(np.median(seen[seen > 0] / 0.6))  # the additive noise has zero median
        k = s.depth_scale(seed)
        assert k is not None and abs(ratio - k) < 2e-3
        draws.append(k)
    assert np.std(draws) > 5e-3  # the scale differs from image to image (std 3.2 % in this preset)
    assert SensorModel("none").depth_scale(3) is None
