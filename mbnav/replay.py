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
  of both novelties up to t_k (ω turns towards the smaller one).

The views are re-rendered from the stored poses ``trials/NNNNNN.npz`` (x, y, θ) with the world,
camera and vision settings the trial's ``NNNNNN.json`` records, so they are the views the robot
saw, less the image noise (``noise.image``, zero by default). The novelties are the stored ones.
Videos are written with OpenCV (``.mp4``: mp4v) or Pillow (``.gif``).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import deque
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

SCALE_VIEW, SCALE_FIELD = 8, 5          # pixels per view pixel: the view, the two fields
MAP_PX = 520                            # map panel: MAP_PX × MAP_PX
RED, BLUE, GREY, BLACK = (40, 40, 220), (220, 90, 30), (150, 150, 150), (0, 0, 0)   # BGR


def load_trial(run_dir: str | Path, trial: int) -> tuple[dict, dict[str, np.ndarray]]:
    """(parameters, arrays) of trial ``trial``; ValueError naming RUN_DIR or --trial if absent."""
    run = Path(run_dir)
    if not run.is_dir():
        raise ValueError(f"RUN_DIR={str(run_dir)!r} is invalid: no such folder")
    if not (run / "trials").is_dir() or not (run / "world.json").is_file():
        raise ValueError(f"RUN_DIR={str(run_dir)!r} is invalid: not a run folder (no trials/ or "
                         "world.json; for a multirun, name one of its run folders)")
    done = sorted(int(p.stem) for p in (run / "trials").glob("[0-9]*.json") if p.stem.isdigit())
    js, npz = run / "trials" / f"{trial:06d}.json", run / "trials" / f"{trial:06d}.npz"
    if not (js.is_file() and npz.is_file()):
        have = f"trials {done[0]}..{done[-1]} ({len(done)} done)" if done else "no trials"
        raise ValueError(f"--trial={trial} is invalid: {run} holds {have}")
    with np.load(npz) as z:
        return json.loads(js.read_text()), {k: z[k] for k in z.files}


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


def _strip(d_l: np.ndarray, d_r: np.ndarray, k: int, w: int, h: int) -> np.ndarray:
    """Novelty against time: d_L (red) and d_R (blue) for periods 0..k, scaled to the trial max."""
    img = np.full((h, w, 3), 255, np.uint8)
    top = max(float(np.nanmax(np.r_[d_l, d_r, 1e-12])), 1e-12)
    n = max(len(d_l) - 1, 1)
    for d, colour in ((d_l, RED), (d_r, BLUE)):
        pts = np.column_stack([np.arange(k + 1) * (w - 1) / n,
                               (h - 1) - d[:k + 1] / top * (h - 16)]).astype(np.int32)
        cv2.polylines(img, [pts], False, colour, 1, cv2.LINE_AA)
    cv2.rectangle(img, (0, 0), (w - 1, h - 1), GREY, 1)
    _text(img, f"novelty (max {top:.3g})", (4, 12), 0.38)
    return img


def view_panel(view: np.ndarray, vision, d_l: np.ndarray, d_r: np.ndarray, k: int) -> np.ndarray:
    """The view with both fields outlined, the fields enlarged with their novelty, and a strip."""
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
    pad = lambda a: cv2.copyMakeBorder(a, 0, 0, 0, width - a.shape[1], cv2.BORDER_CONSTANT,  # noqa: E731
                                       value=(255, 255, 255))
    return np.vstack([pad(big), pad(row), _strip(d_l, d_r, k, width, 90)])


def frames(run_dir: str | Path, trial: int, every: int = 1) -> Iterator[np.ndarray]:
    """BGR frames of trial ``trial``: control periods 0, every, 2·every, … (see the docstring)."""
    from mbnav.analysis.load import load_training, load_world

    params, a = load_trial(run_dir, trial)
    n = len(a["d_left"])
    steps = np.arange(0, n, every)
    poses = np.column_stack([a["x"], a["y"], a["theta"]])
    views, vision = render_views(params, poses[steps])
    train = load_training(run_dir)
    route = np.column_stack([train["x"], train["y"]]) if "x" in train else None
    panel = MapPanel(load_world(run_dir), route, params.get("trial.success_radius"))
    t = a["t"]
    for view, k in zip(views, steps, strict=True):
        left = panel.draw(poses[:k + 1, :2], poses[k, 2], float(params.get("robot.base_radius",
                                                                            0.28)))
        right = view_panel(view, vision, a["d_left"], a["d_right"], int(k))
        h, w = max(left.shape[0], right.shape[0]) + 30, left.shape[1] + 10 + right.shape[1]
        frame = np.full((h + h % 2, w + w % 2, 3), 255, np.uint8)     # even sizes for mp4
        frame[30:30 + left.shape[0], :left.shape[1]] = left
        frame[30:30 + right.shape[0], w - right.shape[1]:w] = right
        _text(frame, f"trial {trial}   t = {t[k]:5.1f} s   omega = {a['omega'][k]:+.2f} rad/s"
              f"   d_L = {a['d_left'][k]:.4g}   d_R = {a['d_right'][k]:.4g}", (10, 20), 0.5)
        yield frame


def write(path: str | Path, images: Iterator[np.ndarray], fps: float) -> int:
    """Write BGR ``images`` to ``path`` (.mp4, .gif, or .png: the last one); return the count."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    kind = path.suffix.lower()
    if kind == ".png":
        last = deque(images, maxlen=1)
        if not last or not cv2.imwrite(str(path), last[0]):
            raise OSError(f"cannot write {path}")
        return 1
    if kind == ".gif":
        from PIL import Image

        pics = [Image.fromarray(cv2.cvtColor(im, cv2.COLOR_BGR2RGB)) for im in images]
        pics[0].save(path, save_all=True, append_images=pics[1:], duration=1000 / fps, loop=0)
        return len(pics)
    writer, n = None, 0
    try:
        for im in images:
            if writer is None:
                writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps,
                                         (im.shape[1], im.shape[0]))
                if not writer.isOpened():
                    raise OSError(f"OpenCV cannot write {path}")
            writer.write(im)
            n += 1
    finally:
        if writer is not None:
            writer.release()
    return n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="mbnav-replay", description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", metavar="RUN_DIR", help="a run folder written by mbnav.run")
    ap.add_argument("--trial", type=int, required=True, help="trial number (trials/NNNNNN)")
    ap.add_argument("--out", default=None,
                    help=".mp4, .gif or .png (last frame); default RUN_DIR/replay/NNNNNN.mp4")
    ap.add_argument("--every", type=int, default=1, help="keep every k-th control period")
    ap.add_argument("--fps", type=float, default=10.0, help="frames per second (10 = real time)")
    a = ap.parse_args(argv)
    out = Path(a.out) if a.out else Path(a.run_dir) / "replay" / f"{a.trial:06d}.mp4"
    try:
        if a.every < 1:
            raise ValueError(f"--every={a.every} is invalid: must be >= 1")
        if not a.fps > 0:
            raise ValueError(f"--fps={a.fps} is invalid: must be > 0")
        if out.suffix.lower() not in (".mp4", ".gif", ".png"):
            raise ValueError(f"--out={a.out} is invalid: must end in .mp4, .gif or .png")
        load_trial(a.run_dir, a.trial)
    except ValueError as err:
        ap.error(str(err))
    n = write(out, frames(a.run_dir, a.trial, a.every), a.fps)
    print(f"{out}  ({n} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
