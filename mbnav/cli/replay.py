"""``mbnav-replay RUN_DIR --trial N`` (or ``python -m mbnav.replay``): watch one trial as a video.

    mbnav-replay outputs/runs/encoder=flyhash --trial 3              # → RUN_DIR/replay/000003.mp4
    mbnav-replay outputs/runs/encoder=flyhash --trial 3 --out t3.gif --every 2
    mbnav-replay outputs/runs/encoder=flyhash --trial 3 --out t3.png # the last frame only

Frame k (one control period, t_k = k·control_dt) shows, side by side:

- the top-down map (mbnav.analysis.worldmap) with the training route (grey), the trajectory up to
  pose k (blue) and the robot (a disc with its heading);
- the robot's 33×33 view at pose k, with the left field (columns 0–21, red) and the right field
  (11–32, blue) outlined;
- the two fields enlarged, each with the novelty d_L, d_R the model computed from it, and a strip
  of both novelties up to t_k against time, with axes (time in s, novelty) and a cursor at t_k
  (ω turns towards the smaller one).

The views are re-rendered from the stored poses ``trials/NNNNNN.npz`` (x, y, θ) with the world,
camera and vision settings the trial's ``NNNNNN.json`` records, so they are the views the robot
saw, less the image noise (``noise.image``, zero by default). The novelties are the stored ones.
``.mp4`` is H.264 (libx264, yuv420p, ``+faststart``), which browsers and repository previews
play, written by the ffmpeg that the ``imageio-ffmpeg`` wheel ships. ``.gif`` (Pillow) is at half
size with one 32-colour palette for the whole trial and only the changed pixels stored per
frame: the paper route's 31 s trial (309 frames, ``--every 1``) is 1.5 MB as a GIF, 0.6 MB as
an MP4. ``.png`` is the last frame. Every file is written to a temporary name and moved into
place, so a failed or interrupted replay leaves no partial file.

Every option is checked before any frame is drawn; bad input exits with status 2 and one line
``mbnav-replay: error: <option>=<value> is invalid: must be <allowed>``.
"""

from __future__ import annotations

import os
import sys
from collections import deque
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from mbnav.cli.console import Parser, output_file
from mbnav.config import Int, Rule, fail
from mbnav.io import load_npz, read_json, temporary_name
from mbnav.run_folder import TRAINING_FILE, TRIALS_DIR, WORLD_FILE, RunFolder

SCALE_VIEW, SCALE_FIELD = 8, 5          # pixels per view pixel: the view, the two fields
MAP_PX = 520                            # map panel: MAP_PX × MAP_PX
RED, BLUE, GREY, BLACK = (40, 40, 220), (220, 90, 30), (150, 150, 150), (0, 0, 0)   # BGR


#: The arrays every ``trials/NNNNNN.npz`` holds: poses (K + 1) and per control period (K).
POSE_KEYS, PERIOD_KEYS = ("t", "x", "y", "theta"), ("d_left", "d_right", "omega")
FPS = Rule(0.1, 120.0, unit="frames per second")
EVERY = Int(1, 100_000, "control periods")
TRIAL = Int(0, 999_999)
SUFFIXES = (".mp4", ".gif", ".png")
GIF_SCALE, GIF_COLOURS = 0.5, 32          # GIFs: half size, one 32-colour palette


def _corrupt(path: Path, allowed: str, err: BaseException | None = None) -> ValueError:
    why = "" if err is None else f" ({type(err).__name__}: {' '.join(str(err).split())})"
    return ValueError(str(fail("file", repr(str(path)), f"{allowed}{why}", as_typed=True))[:300])


def _json_file(path: Path, what: str) -> dict:
    """The JSON object in ``path``; ValueError naming the file if it is not one."""
    try:
        obj = read_json(path)
    except (ValueError, OSError) as err:      # JSONDecodeError, UnicodeDecodeError, EACCES
        raise _corrupt(path, f"{what} in whole, strict JSON", err) from None
    if not isinstance(obj, dict):
        raise _corrupt(path, f"{what}: a JSON object, not {type(obj).__name__}")
    return obj


def load_trial(run_dir: str | Path, trial: int) -> tuple[dict, dict[str, np.ndarray]]:
    """(parameters, arrays) of trial ``trial``; ValueError naming RUN_DIR, --trial or the file
    when the folder, the trial or its files are absent, unreadable, corrupt or incomplete."""
    run = Path(run_dir)
    folder = RunFolder(run)
    shown = repr(str(run_dir))
    if not run.is_dir():
        what = "it is not a folder" if run.exists() else "no such folder"
        raise fail("RUN_DIR", shown, f"a run folder written by mbnav.run ({what})", as_typed=True)
    if not os.access(run, os.R_OK | os.X_OK):
        raise fail("RUN_DIR", shown, "a folder that can be read", as_typed=True)
    if not folder.trials_dir.is_dir() or not folder.world.is_file():
        raise fail("RUN_DIR", shown, f"a run folder written by mbnav.run (it has no {TRIALS_DIR}/ "
                   f"or {WORLD_FILE}; for a multirun, name one of its run folders)", as_typed=True)
    done = folder.trials_on_disk()
    js, npz = folder.trial_paths(trial)
    if not (js.is_file() and npz.is_file()):
        have = f"trials {done[0]}..{done[-1]} ({len(done)} done)" if done else "no trials"
        raise fail("--trial", trial, f"a trial on disk ({run} holds {have})", as_typed=True)
    params = _json_file(js, "a trial's parameters")
    missing = [k for k in ("world.name", "world.seed") if k not in params]
    if missing:
        raise _corrupt(js, f"a trial's parameters, with {', '.join(missing)}")
    try:
        arrays = load_npz(npz)
    except PermissionError as err:
        raise _corrupt(npz, "a readable .npz", err) from None
    missing = [k for k in (*POSE_KEYS, *PERIOD_KEYS) if k not in arrays]
    if missing:
        raise _corrupt(npz, f"a trial's arrays, with {', '.join(missing)}")
    poses = {len(np.ravel(arrays[k])) for k in POSE_KEYS}
    periods = {len(np.ravel(arrays[k])) for k in PERIOD_KEYS}
    if len(poses) != 1 or len(periods) != 1 or not 1 <= min(periods) <= min(poses):
        raise _corrupt(npz, f"a trial's arrays: {', '.join(POSE_KEYS)} of one length K + 1, "
                       f"{', '.join(PERIOD_KEYS)} of length K >= 1")
    for k in (*POSE_KEYS, "omega"):
        if not (np.issubdtype(arrays[k].dtype, np.number)
                and np.isfinite(arrays[k]).all()):
            raise _corrupt(npz, f"a trial's arrays, with finite numbers in {k}")
    return params, arrays


def _section(params: dict, name: str) -> dict:
    return {k.split(".", 1)[1]: v for k, v in params.items() if k.startswith(name + ".")}


def render_views(params: dict, poses: np.ndarray) -> tuple[np.ndarray, object]:
    """(K, size, size) uint8 views at ``poses`` (K, 3) and the Vision that made them."""
    from mbnav.nav import Vision
    from mbnav.sim import Simulation

    vision = Vision(**_section(params, "vision"))
    kwargs = {**_section(params, "robot"), **_section(params, "camera"),
              **_section(params, "physics")}
    options = {k: v for k, v in _section(params, "world").items() if k not in ("name", "seed")}
    with Simulation(int(params["world.seed"]), world=params["world.name"],
                    world_options=options, **kwargs) as sim:
        views = np.stack([vision.process(sim.render_at(*pose)) for pose in poses])
    return views, vision


class MapPanel:
    """The world map drawn once by matplotlib; the trajectory is drawn per frame with OpenCV."""

    def __init__(self, world: dict, route_xy: np.ndarray | None, success_radius: float | None):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from mbnav.analysis.worldmap import draw_world

        fig = Figure(figsize=(MAP_PX / 100, MAP_PX / 100), dpi=100)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes((0.11, 0.09, 0.86, 0.88))
        draw_world(ax, world, success_radius=success_radius)
        if route_xy is not None:
            ax.plot(route_xy[:, 0], route_xy[:, 1], color="0.45", lw=1.2, ls="--", label="route")
        ax.legend(loc="upper right", fontsize=7)
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
        self.image = cv2.cvtColor(rgba, cv2.COLOR_RGBA2BGR)
        self._data_to_px, self._height = ax.transData, rgba.shape[0]
        self._m_per_px = 1.0 / abs(ax.transData.transform((1, 0))[0]
                                   - ax.transData.transform((0, 0))[0])

    def px(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) metres → (N, 2) int pixel coordinates of the panel (row 0 at the top)."""
        d = self._data_to_px.transform(np.asarray(xy, float).reshape(-1, 2))
        return np.round(np.column_stack([d[:, 0], self._height - d[:, 1]])).astype(np.int32)

    def draw(self, xy: np.ndarray, theta: float, radius: float) -> np.ndarray:
        img = self.image.copy()
        pts = self.px(xy)
        cv2.polylines(img, [pts], False, BLUE, 2, cv2.LINE_AA)
        r = max(3, int(round(radius / self._m_per_px)))
        tip = self.px(xy[-1] + radius * 1.6 * np.array([np.cos(theta), np.sin(theta)]))[0]
        cv2.circle(img, tuple(pts[-1]), r, BLUE, 2, cv2.LINE_AA)
        cv2.line(img, tuple(pts[-1]), tuple(tip), BLACK, 2, cv2.LINE_AA)
        return img


def _text(img: np.ndarray, s: str, at: tuple[int, int], scale: float = 0.45,
          color: tuple = BLACK) -> None:
    cv2.putText(img, s, at, cv2.FONT_HERSHEY_SIMPLEX, scale, color, 1, cv2.LINE_AA)


def _big(a: np.ndarray, s: int) -> np.ndarray:
    return cv2.cvtColor(cv2.resize(a, None, fx=s, fy=s, interpolation=cv2.INTER_NEAREST),
                        cv2.COLOR_GRAY2BGR)


def _rgb(bgr: tuple) -> tuple[float, float, float]:
    return (bgr[2] / 255, bgr[1] / 255, bgr[0] / 255)


class NoveltyStrip:
    """d_L (red) and d_R (blue) against time: axes, ticks and labels (time in s, novelty) drawn
    once by matplotlib for the whole trial; the curves up to t_k and a cursor per frame."""

    def __init__(self, t: np.ndarray, d_l: np.ndarray, d_r: np.ndarray, w: int, h: int = 150):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.t, self.d_l, self.d_r = np.asarray(t, float), np.asarray(d_l, float), \
            np.asarray(d_r, float)
        finite = np.r_[self.d_l, self.d_r][np.isfinite(np.r_[self.d_l, self.d_r])]
        top = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
        fig = Figure(figsize=(w / 100, h / 100), dpi=100)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes((0.2, 0.27, 0.77, 0.6))
        t_end = float(self.t[len(self.d_l) - 1]) if len(self.d_l) > 1 else 1.0
        ax.set_xlim(float(self.t[0]), max(t_end, float(self.t[0]) + 1e-6))
        ax.set_ylim(0.0, top * 1.08)
        ax.set_xlabel("time (s)", fontsize=7, labelpad=1)
        ax.set_ylabel("novelty", fontsize=7, labelpad=1)
        ax.tick_params(labelsize=6, length=2, pad=1)
        ax.yaxis.get_offset_text().set_fontsize(6)
        for label, colour in (("$d_L$", RED), ("$d_R$", BLUE)):
            ax.plot([], [], color=_rgb(colour), lw=1.2, label=label)
        ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, fontsize=6, frameon=False,
                  borderaxespad=0.1, handlelength=1.2)
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
        self.image = cv2.cvtColor(rgba, cv2.COLOR_RGBA2BGR)
        self._to_px, self._height = ax.transData, rgba.shape[0]
        self._clip = ax.get_window_extent()

    def _px(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        d = self._to_px.transform(np.column_stack([x, y]))
        return np.round(np.column_stack([d[:, 0], self._height - d[:, 1]])).astype(np.int32)

    def draw(self, k: int) -> np.ndarray:
        img = self.image.copy()
        for d, colour in ((self.d_l, RED), (self.d_r, BLUE)):
            seg = d[:k + 1]
            ok = np.isfinite(seg)
            if ok.any():
                pts = self._px(self.t[:k + 1][ok], seg[ok])
                cv2.polylines(img, [pts], False, colour, 1, cv2.LINE_AA)
        x0, y0 = self._px(np.array([self.t[k]]), np.array([0.0]))[0]
        top = self._height - int(round(self._clip.y1))
        cv2.line(img, (int(x0), int(y0)), (int(x0), top), GREY, 1)
        return img


def view_panel(view: np.ndarray, vision, d_l: np.ndarray, d_r: np.ndarray, k: int,
               strip: NoveltyStrip | None = None, t: np.ndarray | None = None) -> np.ndarray:
    """The view with both fields outlined, the fields enlarged with their novelty, and the strip
    of both novelties against time (``t``: the trial's times; default 0.1 s periods)."""
    size, w = vision.size, vision.field_width
    big = _big(view, SCALE_VIEW)
    for name, colour, inset in (("left", RED, 1), ("right", BLUE, 3)):
        c = vision.columns[name] * SCALE_VIEW
        cv2.rectangle(big, (c + inset, inset), (c + w * SCALE_VIEW - 1 - inset,
                                                size * SCALE_VIEW - 1 - inset), colour, 2)
    fields = []
    for name, colour, d in (("left", RED, d_l[k]), ("right", BLUE, d_r[k])):
        c = vision.columns[name]
        f = cv2.copyMakeBorder(_big(np.ascontiguousarray(view[:, c:c + w]), SCALE_FIELD),
                               22, 4, 4, 4, cv2.BORDER_CONSTANT, value=(255, 255, 255))
        _text(f, f"{name} d={d:.4g}", (4, 15), 0.42, colour)
        fields.append(f)
    row = np.hstack(fields)
    width = max(big.shape[1], row.shape[1])
    if strip is None or strip.image.shape[1] != width:
        strip = NoveltyStrip(np.arange(len(d_l) + 1) * 0.1 if t is None else t, d_l, d_r, width)
    pad = lambda a: cv2.copyMakeBorder(a, 0, 0, 0, width - a.shape[1], cv2.BORDER_CONSTANT,  # noqa: E731
                                       value=(255, 255, 255))
    return np.vstack([pad(big), pad(row), strip.draw(k)])


def check_trial(run_dir: str | Path, trial: int) -> tuple[dict, dict[str, np.ndarray], MapPanel]:
    """(params, arrays, map panel) of a trial, every file checked: ValueError naming the file
    for a missing, unreadable, corrupt or incomplete ``world.json`` or ``training.npz``."""
    from mbnav.nav import Vision
    from mbnav.sim.worlds import WORLDS

    params, a = load_trial(run_dir, trial)
    folder = RunFolder(run_dir)
    world_json = folder.world
    world = _json_file(world_json, "the run's world")
    tr = folder.training
    if not tr.is_file():
        raise fail("RUN_DIR", repr(str(run_dir)), "a run folder written by mbnav.run (it has no "
                   f"{TRAINING_FILE})", as_typed=True)
    try:
        train = load_npz(tr)
    except PermissionError as err:
        raise _corrupt(tr, "a readable .npz", err) from None
    if "x" not in train and "path" in train and train["path"].ndim == 2 \
            and train["path"].shape[1] >= 3:
        train["x"], train["y"] = train["path"][:, 1], train["path"][:, 2]
    if params["world.name"] not in WORLDS:
        raise _corrupt(folder.trial_paths(trial)[0],
                       f"a trial's parameters, with world.name one of {sorted(WORLDS)}")
    try:
        Vision(**_section(params, "vision"))
    except (TypeError, ValueError) as err:
        raise _corrupt(folder.trial_paths(trial)[0],
                       "a trial's parameters, with a valid vision.*", err) from None
    route = np.column_stack([train["x"], train["y"]]) if "x" in train else None
    try:
        panel = MapPanel(world, route, params.get("trial.success_radius"))
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as err:
        raise _corrupt(world_json, "a world written by mbnav.run", err) from None
    return params, a, panel


def frames(run_dir: str | Path, trial: int, every: int = 1) -> Iterator[np.ndarray]:
    """BGR frames of trial ``trial``: control periods 0, every, 2·every, … (see the docstring)."""
    yield from _frames(*check_trial(run_dir, trial), trial, every)


def _frames(params: dict, a: dict, panel: MapPanel, trial: int, every: int
            ) -> Iterator[np.ndarray]:
    n = len(a["d_left"])
    steps = np.arange(0, n, every)
    poses = np.column_stack([a["x"], a["y"], a["theta"]])
    views, vision = render_views(params, poses[steps])
    t = a["t"]
    strip = None
    for view, k in zip(views, steps, strict=True):
        left = panel.draw(poses[:k + 1, :2], poses[k, 2], float(params.get("robot.base_radius",
                                                                            0.28)))
        if strip is None:
            width = max(view.shape[1] * SCALE_VIEW,
                        2 * (vision.field_width * SCALE_FIELD + 8))
            strip = NoveltyStrip(t, a["d_left"], a["d_right"], width)
        right = view_panel(view, vision, a["d_left"], a["d_right"], int(k), strip)
        h, w = max(left.shape[0], right.shape[0]) + 30, left.shape[1] + 10 + right.shape[1]
        frame = np.full((h + h % 2, w + w % 2, 3), 255, np.uint8)     # even sizes for H.264
        frame[30:30 + left.shape[0], :left.shape[1]] = left
        frame[30:30 + right.shape[0], w - right.shape[1]:w] = right
        _text(frame, f"trial {trial}   t = {t[k]:5.1f} s   omega = {a['omega'][k]:+.2f} rad/s"
              f"   d_L = {a['d_left'][k]:.4g}   d_R = {a['d_right'][k]:.4g}", (10, 20), 0.5)
        yield frame


def _write_mp4(tmp: Path, images: Iterator[np.ndarray], fps: float) -> int:
    import imageio_ffmpeg

    writer, n = None, 0
    try:
        for im in images:
            if writer is None:
                h, w = im.shape[:2]
                if h % 2 or w % 2:
                    raise fail("frame size", f"{w}x{h}", "even for yuv420p", as_typed=True)
                writer = imageio_ffmpeg.write_frames(
                    str(tmp), (w, h), fps=fps, codec="libx264", pix_fmt_in="rgb24",
                    pix_fmt_out="yuv420p", macro_block_size=1, quality=None,
                    ffmpeg_log_level="error",
                    output_params=["-crf", "23", "-preset", "veryfast", "-movflags",
                                   "+faststart", "-f", "mp4"])
                writer.send(None)
            writer.send(np.ascontiguousarray(im[:, :, ::-1]))
            n += 1
    finally:
        if writer is not None:
            writer.close()
    return n


#: Colours every GIF palette keeps (RGB): the drawing's red and blue, black, white, and the
#: map's start (green) and route end (red).
KEY_COLOURS = ((220, 40, 40), (30, 90, 220), (0, 0, 0), (255, 255, 255), (0, 128, 0), (255, 0, 0))


def _write_gif(tmp: Path, images: Iterator[np.ndarray], fps: float, scale: float,
               colours: int) -> int:
    """Frames at ``scale`` with one palette for the whole trial: ``colours`` − 1 colours (the
    first frame's, by median cut, and KEY_COLOURS), no dithering; the last index is transparent
    and marks every pixel that did not change since the previous frame, so each frame after the
    first stores only what moved (the map, labels and axes stay put)."""
    from PIL import Image

    pics, palette, flat, prev = [], None, None, None
    clear = colours - 1
    for im in images:
        small = cv2.resize(im, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA) \
            if scale != 1 else im
        rgb = Image.fromarray(np.ascontiguousarray(small[:, :, ::-1]))
        if palette is None:
            own = rgb.quantize(colors=clear - len(KEY_COLOURS), method=Image.Quantize.MEDIANCUT)
            n_own = clear - len(KEY_COLOURS)
            flat = own.getpalette()[:3 * n_own] + [c for rgb_ in KEY_COLOURS for c in rgb_]
            flat += [0, 0, 0] * (clear - len(flat) // 3)
            palette = Image.new("P", (1, 1))
            palette.putpalette(flat)
        q = np.asarray(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
        delta = q if prev is None else np.where(q == prev, clear, q).astype(np.uint8)
        prev = q
        pic = Image.fromarray(delta, "P")
        pic.putpalette(flat + [255, 0, 255])
        pics.append(pic)
    if pics:
        pics[0].save(tmp, format="GIF", save_all=True, append_images=pics[1:], loop=0,
                     duration=max(20, round(1000 / fps / 10) * 10), transparency=clear,
                     disposal=1, optimize=False)
    return len(pics)


def write(path: str | Path, images: Iterator[np.ndarray], fps: float, *,
          gif_scale: float = GIF_SCALE, gif_colours: int = GIF_COLOURS) -> int:
    """Write BGR ``images`` to ``path`` (.mp4: H.264, .gif, or .png: the last one) through a
    temporary file moved into place; return the number of frames written."""
    path = Path(path)
    kind = path.suffix.lower()
    if kind not in SUFFIXES:
        raise fail("path", repr(str(path)), f"end in {', '.join(SUFFIXES)}", as_typed=True)
    FPS.check("fps", fps)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_name(path)
    try:
        if kind == ".png":
            last = deque(images, maxlen=1)
            ok, data = cv2.imencode(".png", last[0]) if last else (False, None)
            if not ok:
                raise fail("images", [], "hold at least one frame")
            tmp.write_bytes(data.tobytes())
            n = 1
        elif kind == ".gif":
            n = _write_gif(tmp, images, fps, gif_scale, gif_colours)
        else:
            n = _write_mp4(tmp, images, fps)
        if n == 0:
            raise fail("images", [], "hold at least one frame")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return n


def _parser() -> Parser:
    ap = Parser(prog="mbnav-replay", description="Watch one trial of a run as a video (.mp4, "
                ".gif) or its last frame (.png): the map, the robot's view and fields, and their "
                "novelty against time.")
    ap.add_argument("run_dir", metavar="RUN_DIR",
                    help=f"a run folder written by mbnav.run (with {TRIALS_DIR}/ and "
                    f"{WORLD_FILE})")
    ap.add_argument("--trial", type=int, required=True,
                    help=f"trial number ({TRIALS_DIR}/NNNNNN), an integer in [0, "
                    f"{TRIAL.high:g}]")
    ap.add_argument("--out", default=None,
                    help="output file: .mp4 (H.264), .gif (half size, 32 colours) or .png "
                    "(the last frame only); default RUN_DIR/replay/NNNNNN.mp4")
    ap.add_argument("--every", type=int, default=1,
                    help=f"keep every k-th control period, k in [1, {EVERY.high:g}] (default 1)")
    ap.add_argument("--fps", type=float, default=10.0,
                    help=f"frames per second in [{FPS.low:g}, {FPS.high:g}] (default 10: real "
                    "time at --every 1; GIF delays are whole 10 ms, at least 20 ms)")
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = _parser()
    a = ap.parse_args(argv)
    try:
        TRIAL.check("--trial", a.trial)
        EVERY.check("--every", a.every)
        FPS.check("--fps", a.fps)
        checked = check_trial(a.run_dir, a.trial)
        out = RunFolder(a.run_dir).replay_file(a.trial) if a.out is None else a.out
        out = output_file("--out", out, SUFFIXES)
        n = write(out, _frames(*checked, a.trial, a.every), a.fps)
    except ValueError as err:
        ap.error(str(err))
    print(f"{out}  ({n} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
