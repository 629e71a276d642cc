"""Films of replayed trials: side view of the arm, the RGB-D camera inset, the grasp, gap and squeeze curves.

A :class:`Film` hangs on the cell's ``step_callback`` (set when the replay hands it
an attempt, see :class:`simgrasp.bench.replay.RecordedPolicy`) and renders a frame
every 1/30 s of simulated time with its own :class:`mujoco.Renderer`, so filming
reads the physics and never steers it (a filmed replay gives the same outcome as
an unfilmed one: tested).  Each frame is::

    +-------------------------+------------+
    | side view ("overview"   | RGB-D view |
    | camera), grasp drawn:   | + grasp    |
    | w_o blue, w_c red       +------------+
    |                         | gap (mm) & |
    |                         | squeeze (N)|
    +-------------------------+------------+
    | trial, object, attempt, time, recorded outcome |

Sinks: ``.mp4`` / ``.avi`` through OpenCV's writer (H.264 where the build has
it, else MPEG-4 part 2), ``.gif`` and ``.webp`` (animated) through Pillow.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import cv2
import mujoco
import numpy as np
from PIL import Image, ImageSequence

from simgrasp.bench import film_states as states
from simgrasp.bench.film_states import FPS, squeeze_force
from simgrasp.bench.pictures import draw_grasp
from simgrasp.bench.replay import attempts_of, describe, executed_grasp, replay
from simgrasp.bench.summary import kind
from simgrasp.camera import CameraModel
from simgrasp.errors import SimgraspError
from simgrasp.grasp.world import to_image

__all__ = ["FPS", "Film", "Sink", "film", "film_recorded", "frame_count", "frame_strip", "squeeze_force"]
SIDE_CAMERA = "overview"
RGBD_CAMERA = "rgbd"
SIDE_W, SIDE_H = 320, 240
INSET_W, INSET_H = 160, 120
BAND_H = 40
#: Seconds the last frame is held, with the replayed outcome written on it.
HOLD_END = 1.0

BLUE = (40, 90, 255)  # RGB, as the figure-5 pictures
RED = (235, 30, 30)
GAP_COLOR = (30, 150, 60)
FORCE_COLOR = (230, 120, 20)
#: Full scale of the force curve (N); larger forces are drawn at the top edge.
FORCE_SCALE = 100.0


# --------------------------------------------------------------------------- sinks
class Sink:
    """Frames (H, W, 3 uint8 RGB) to one file; the format follows the file's suffix."""

    def __init__(self, path: Path, fps: float = FPS, stride: int = 1) -> None:
        self.path = Path(path)
        self.fps, self.stride = fps, max(1, int(stride))
        self.suffix = self.path.suffix.lower()
        if self.suffix not in (".mp4", ".avi", ".gif", ".webp"):
            raise SimgraspError(f"video {self.path}: use .mp4, .avi, .gif or .webp")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer: Any = None  # cv2.VideoWriter, opened at the first frame
        self._frames: list = []
        self._n = 0
        self.frames_written = 0

    def add(self, frame: np.ndarray) -> None:
        self._n += 1
        if (self._n - 1) % self.stride:
            return
        self.frames_written += 1
        if self.suffix in (".gif", ".webp"):
            img = Image.fromarray(frame)
            # Quantise as it comes (a GIF needs it anyway): a third of the memory per frame.
            if self.suffix == ".gif":
                img = img.quantize(colors=128, method=Image.Quantize.MEDIANCUT)
            self._frames.append(img)
            return

        if self._writer is None:
            h, w = frame.shape[:2]
            # mp4v (MPEG-4 part 2) is in every OpenCV build; trying H.264 first only fills stderr
            # with FFmpeg's complaints where its encoder is missing (the pip wheels).
            for fourcc in ("mp4v",) if self.suffix == ".mp4" else ("MJPG",):
                code = cv2.VideoWriter_fourcc(*fourcc)  # type: ignore[attr-defined]  # missing from cv2's stubs
                wr = cv2.VideoWriter(str(self.path), code, self.fps / self.stride, (w, h))
                if wr.isOpened():
                    self._writer = wr
                    break
                wr.release()
            if self._writer is None:
                raise SimgraspError(f"OpenCV cannot write {self.path} (no mp4v / H.264 encoder in this build)")
        self._writer.write(np.ascontiguousarray(frame[..., ::-1]))

    def close(self) -> Path:
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        elif self._frames:
            ms = int(round(1000.0 * self.stride / self.fps))
            kw = {"loop": 0, "duration": ms, "save_all": True, "append_images": self._frames[1:]}
            if self.suffix == ".webp":
                kw.update(quality=40, method=4)  # 0.6x the bytes of quality 70 (measured), still legible
            else:
                kw.update(optimize=False, disposal=1)
            self._frames[0].save(self.path, **kw)
            self._frames = []
        return self.path


# --------------------------------------------------------------------------- drawing
def _project(cam: Any, p: np.ndarray) -> tuple[int, int] | None:
    u, v, z = cam.world_to_pixel(p)
    if z <= 0:
        return None
    return int(round(u)), int(round(v))


def _draw_world_grasp(img: np.ndarray, cam: Any, g: Any) -> None:
    """w_o (blue) and w_c (red) as segments between the jaws' positions, projected into the side view."""

    p = np.asarray(g.position, float)
    e = np.array([np.cos(g.yaw), np.sin(g.yaw), 0.0])
    for w, color, th in ((g.width_open, BLUE, 3), (g.width_close, RED, 2)):
        a, b = _project(cam, p - 0.5 * w * e), _project(cam, p + 0.5 * w * e)
        if a is not None and b is not None:
            cv2.line(img, a, b, color, th, cv2.LINE_AA)
            for q in (a, b):
                cv2.circle(img, q, th, color, -1, cv2.LINE_AA)


def _plot(series: list[tuple[float, float, float]], t0: float, t1: float) -> np.ndarray:
    """Finger gap (mm, green, 0-80) and squeeze force (N, orange, 0-FORCE_SCALE) against time."""

    img = np.full((INSET_H, INSET_W, 3), 255, np.uint8)
    x0, x1, y0, y1 = 4, INSET_W - 4, 16, INSET_H - 12
    cv2.rectangle(img, (x0, y0), (x1, y1), (200, 200, 200), 1)
    cv2.putText(img, "gap mm", (4, 11), cv2.FONT_HERSHEY_SIMPLEX, 0.33, GAP_COLOR, 1, cv2.LINE_AA)
    cv2.putText(
        img, f"squeeze N (0-{FORCE_SCALE:g})", (52, 11), cv2.FONT_HERSHEY_SIMPLEX, 0.33, FORCE_COLOR, 1, cv2.LINE_AA
    )
    if series:
        t = np.array([s[0] for s in series])
        span = max(t1 - t0, 1e-6)
        xs = x0 + (x1 - x0) * np.clip((t - t0) / span, 0, 1)
        for col, scale, color in ((1, 80.0, GAP_COLOR), (2, FORCE_SCALE, FORCE_COLOR)):
            v = np.clip(np.array([s[col] for s in series]) / scale, 0, 1)
            ys = y1 - (y1 - y0) * v
            pts = np.round(np.stack([xs, ys], 1)).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(img, [pts], False, color, 1, cv2.LINE_AA)
        gap, f = series[-1][1], series[-1][2]
        cv2.putText(
            img,
            f"{gap:4.1f} mm  {f:5.1f} N",
            (6, INSET_H - 2),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.35,
            (0, 0, 0),
            1,
            cv2.LINE_AA,
        )
    return img


def _band(lines: list[str], width: int, color=(0, 0, 0), bg=(255, 255, 255)) -> np.ndarray:
    band = np.full((BAND_H, width, 3), bg, np.uint8)
    for i, text in enumerate(lines[:2]):
        cv2.putText(band, text[:78], (6, 16 + 18 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.42, color, 1, cv2.LINE_AA)
    return band


# --------------------------------------------------------------------------- the recorder
class Film:
    """Records a replay into ``sinks``; pass :meth:`on_plan` as the replay's ``on_plan`` hook.

    ``stride``: keep one frame in ``stride`` (a sped-up film of a long clutter episode).
    """

    def __init__(self, sinks: list[Sink], title: str, stride: int = 1) -> None:
        self.sinks = sinks
        self.title = title
        self.stride = max(1, int(stride))
        self.cell: Any = None
        self._side: Any = None  # mujoco.Renderer, made for the first attempt's cell
        self._inset: Any = None
        self._view: Any = None  # mujoco.MjData the frames are drawn from (see compose)
        self._cache: dict = {}
        self._grasp: Any = None
        self._image_grasp: Any = None
        self._label = ""
        self._series: list[tuple[float, float, float]] = []
        self._t_attempt = 0.0
        self._next_t = 0.0
        self._count = 0
        self.frames = 0
        self._last: np.ndarray | None = None

    # hook called by RecordedPolicy before each attempt is executed
    def on_plan(self, k: int, obs: Any, cell: Any, grasp: Any, rec: dict) -> None:
        self._open(cell)
        cell.step_callback = self._on_step
        self._start(k, obs.camera, grasp, rec)
        self._next_t = self._t_attempt
        self._frame(force=True)  # the scene as the camera saw it (an IK failure never moves the arm)

    def _open(self, cell: Any) -> None:
        if cell is not self.cell:
            self._close_renderers()
            self.cell = cell
            # Without a GPU (software GL) 4x multisampling is 2.4x a 320x240 frame's CPU (measured: 23 ms ->
            # 9.7 ms); a film's renderers do without it, the cell's camera (the observations) keeps it.
            q = cell.model.vis.quality
            samples, q.offsamples = q.offsamples, 0
            try:
                self._side = mujoco.Renderer(cell.model, SIDE_H, SIDE_W)
                self._inset = mujoco.Renderer(cell.model, INSET_H, INSET_W)
            finally:
                q.offsamples = samples
            for r in (self._side, self._inset):
                # Without a GPU (software GL) shadows and reflections are 4/5 of a frame's cost
                # (measured 44 ms -> 9 ms per 320x240 frame); a debugging film can do without them.
                r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
                r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            self._cache = {}
            self._view = mujoco.MjData(cell.model)

    def _start(self, k: int, camera: Any, grasp: Any, rec: dict) -> None:
        """An attempt's overlay: its grasp (in the side view and, through ``camera``, the inset) and label."""
        self._grasp = grasp
        self._image_grasp = None
        if grasp is not None:
            try:
                self._image_grasp = to_image(grasp, camera)
            except (SimgraspError, ValueError, FloatingPointError):
                pass

        tgt = rec.get("target") or "whatever it squeezes"
        self._label = (f"attempt {k}: " if "attempt" in rec else "") + f"target {tgt}; recorded {kind(rec)}"
        self._series = []
        self._t_attempt = float(self.cell.data.time)

    def _on_step(self) -> None:
        if self.cell.data.time + 1e-9 >= self._next_t:
            self._frame()

    def _frame(self, force: bool = False) -> None:
        d = self.cell.data
        while self._next_t <= d.time + 1e-9:
            self._next_t += 1.0 / FPS
        self._show((float(d.time), 1000.0 * self.cell.gripper_width(), squeeze_force(self.cell, self._cache)), force)

    def _show(self, sample: tuple[float, float, float], force: bool = False) -> None:
        """Add (time, gap mm, squeeze N) to the curves; render the cell's state as a frame, one in ``stride``."""
        self._series.append(sample)
        self._count += 1
        if not force and (self._count - 1) % self.stride:
            return
        img = self.compose()
        self._last = img
        for s in self.sinks:
            s.add(img)
        self.frames += 1

    def compose(self, outcome: str | None = None, bad: bool = False) -> np.ndarray:
        m, d = self.cell.model, self._view
        # The state is drawn from its qpos alone (forwarded on a data of the film's own): after mj_step the
        # cell's positions are those of the step's start, and a film made from recorded qpos
        # (simgrasp.bench.film_states) must show what a replay's film shows, frame for frame.
        d.qpos[:] = self.cell.data.qpos
        d.time = self.cell.data.time
        mujoco.mj_forward(m, d)
        self._side.update_scene(d, camera=SIDE_CAMERA)
        side = self._side.render().copy()
        if self._grasp is not None:
            cid = m.camera(SIDE_CAMERA).id
            cam = CameraModel.from_mujoco(m.cam_fovy[cid], SIDE_W, SIDE_H, d.cam_xpos[cid], d.cam_xmat[cid])
            _draw_world_grasp(side, cam, self._grasp)
        self._inset.update_scene(d, camera=RGBD_CAMERA)
        inset = self._inset.render().copy()
        if self._image_grasp is not None:
            s = INSET_W / float(self.cell.config.width)
            g = self._image_grasp
            inset = draw_grasp(
                inset,
                replace(
                    g,
                    x=g.x * s,
                    y=g.y * s,
                    width_open=g.width_open * s,
                    width_close=g.width_close * s,
                    length=None if g.length is None else g.length * s,
                ),
                thickness=1,
            )
        t1 = max(self._t_attempt + 4.0, self._series[-1][0] if self._series else 0.0)
        right = np.vstack([inset, _plot(self._series, self._t_attempt, t1)])
        top = np.hstack([side, right])
        lines = [f"{self.title}  t={d.time:5.2f} s", outcome or self._label]
        band = _band(lines, top.shape[1], color=(200, 0, 0) if bad else (0, 0, 0))
        return np.vstack([top, band])

    def finish(self, outcome: str, bad: bool = False) -> list[Path]:
        """Hold the last frame with ``outcome`` written on it; close the sinks; return their paths."""
        if self.cell is not None:
            img = self.compose(outcome, bad)
            for s in self.sinks:
                for _ in range(int(round(HOLD_END * s.fps))):
                    s.add(img)
        self._close_renderers()
        if self.cell is not None:
            self.cell.step_callback = None
        return [s.close() for s in self.sinks]

    def _close_renderers(self) -> None:
        for r in (self._side, self._inset):
            if r is not None:
                r.close()
        self._side = self._inset = None


def _new_film(
    trial_id: str, outputs: list[Path], stride: int, sink_stride: dict | None, playback_fps: float | None
) -> Film:
    """The film of :func:`film` and :func:`film_recorded`: one sink per output file."""
    # A film keeping one frame in ``stride`` plays at FPS / stride: real time, whatever the stride.
    fps = playback_fps or FPS / max(1, stride)
    sinks = [Sink(p, fps, (sink_stride or {}).get(Path(p).suffix.lower(), 1)) for p in outputs]
    return Film(sinks, trial_id, stride)


def film(
    run_dir: Path,
    trial_id: str,
    outputs: list[Path],
    stride: int = 1,
    objects: dict | None = None,
    sink_stride: dict | None = None,
    playback_fps: float | None = None,
) -> tuple[Any, list[Path], int]:
    """Replay ``trial_id`` of ``run_dir`` into the video files ``outputs``; (Replay, paths, frames filmed).

    ``stride``: film one frame in N of the 30 fps replay; the files play at ``playback_fps``
    (default 30 / stride: real time; more: sped up).  ``sink_stride``: per suffix, keep one
    frame in N in that file (GIFs at 15 fps: half the size).
    """

    f = _new_film(trial_id, outputs, stride, sink_stride, playback_fps)
    try:
        r = replay(run_dir, trial_id, on_plan=f.on_plan, objects=objects)
    except BaseException:
        f._close_renderers()
        raise

    text = (
        f"replayed: {describe(r.record)} = recorded"
        if r.matches
        else f"MISMATCH: replayed {describe(r.record)}, recorded {describe(r.recorded)}"
    )
    paths = f.finish(text, bad=not r.matches)
    return r, paths, f.frames


def film_recorded(
    run_dir: Path,
    trial_id: str,
    outputs: list[Path],
    stride: int = 1,
    objects: dict | None = None,
    sink_stride: dict | None = None,
    playback_fps: float | None = None,
) -> tuple[dict, list[Path], int] | None:
    """Film ``trial_id`` of ``run_dir`` from the states recorded during the trial (:mod:`simgrasp.bench.film_states`).

    The frames :func:`film` would make of a replay, without re-simulating: each recorded state is
    set (qpos, time), forwarded and rendered.  Returns (the record, paths, frames filmed), or None
    when the trial has no recorded states (a run made without them, or pruned): :func:`film` then.
    """
    from simgrasp.bench import protocols  # lazy: the protocols import the report's sections
    from simgrasp.bench.common import WorkerContext, load_objects
    from simgrasp.bench.replay import load
    from simgrasp.sensors import make_cell

    run_dir = Path(run_dir)
    cfg, rec = load(run_dir, trial_id)
    st = states.load(states.state_path(run_dir / states.FILM_STATES, trial_id), rec.get("seed"))
    if st is None:
        return None
    run = protocols.run_config(cfg["run"])
    if objects is None:
        objects = {o.name: o for o in load_objects(run.objects)}
    if any(n not in objects for n in st.objects):
        return None  # the object set changed: the replay says so in its own words
    ctx = WorkerContext(f"film:{trial_id}", run.context(), None, objects)  # type: ignore[arg-type]  # no policy
    cell = make_cell([objects[n] for n in st.objects], ctx.sensor, ctx.cell_config)
    if st.qpos.shape[1] != cell.model.nq:
        cell.close()
        return None  # recorded on another model (another version's scene): re-simulate instead
    f = _new_film(trial_id, outputs, stride, sink_stride, playback_fps)
    d = cell.data
    attempts = attempts_of(rec)
    try:
        f._open(cell)
        for k, frames in enumerate(st.attempts()):
            a = attempts[k] if k < len(attempts) else {"no_grasp": True}
            for j, i in enumerate(frames):
                d.qpos[:] = st.qpos[i]  # what compose draws
                d.time = st.time[i]
                if j == 0:
                    w, h = (int(v) for v in st.wh[k])
                    f._start(k, CameraModel(st.K[k], st.T[k], w, h), executed_grasp(a, k)[0], a)
                f._show((float(st.time[i]), float(st.gap[i]), float(st.squeeze[i])), force=j == 0)
        paths = f.finish(f"recorded during the trial: {describe(rec)}")
    finally:
        f._close_renderers()
        cell.close()
    return rec, paths, f.frames


def frame_count(film_file: Path) -> int:
    """Frames the written film holds (read back from the file: a GIF merges repeated frames, so what a
    sink was given is not what the file holds)."""
    film_file = Path(film_file)
    if film_file.suffix.lower() in (".webp", ".gif"):
        with Image.open(film_file) as im:
            return int(getattr(im, "n_frames", 1))
    cap = cv2.VideoCapture(str(film_file))
    n = 0
    while cap.grab():  # decoding each frame, not the container's header count (estimated for some codecs)
        n += 1
    cap.release()
    return n


def frame_strip(film_file: Path, out_png: Path, n: int = 4) -> Path:
    """``n`` frames of a film (animated WebP / GIF / MP4), evenly spaced, side by side in one PNG.

    A still that a README or a printed page can show where a film cannot play.
    """

    film_file = Path(film_file)
    frames: list[np.ndarray] = []
    if film_file.suffix.lower() in (".webp", ".gif"):
        with Image.open(film_file) as im:
            frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]
    else:
        cap = cv2.VideoCapture(str(film_file))
        while True:
            ok, f = cap.read()
            if not ok:
                break
            frames.append(f[..., ::-1])
        cap.release()
    if not frames:
        raise SimgraspError(f"{film_file}: no frames")
    idx = np.linspace(0, len(frames) - 1, min(n, len(frames))).round().astype(int)
    strip = np.hstack([frames[i] for i in idx])
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out_png), cv2.cvtColor(strip, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    return out_png
