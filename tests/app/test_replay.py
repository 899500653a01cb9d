"""mbnav-replay: the video of a trial is H.264 with one frame per kept control period, the GIF
is small, and its views are the ones the robot saw (the model's novelty of the re-rendered fields
equals the stored one)."""

from __future__ import annotations

import re
import subprocess

import cv2
import numpy as np
import pytest
from conftest import TINY_COMMON, TINY_GRID
from PIL import Image

from mbnav.cli import replay


def _count_frames(path) -> tuple[int, int, tuple[int, int]]:
    cap = cv2.VideoCapture(str(path))
    assert cap.isOpened()
    declared, read, shape = int(cap.get(cv2.CAP_PROP_FRAME_COUNT)), 0, None
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        read, shape = read + 1, frame.shape[:2]
    cap.release()
    return declared, read, shape


def ffmpeg_probe(path) -> tuple[str, int, tuple[int, int]]:
    """(codec, frames, (width, height)) of the first video stream, from the ffmpeg that the
    imageio-ffmpeg wheel ships (no ffprobe): ``ffmpeg -i`` for the stream, a null decode for
    the frame count."""
    import imageio_ffmpeg

    exe = imageio_ffmpeg.get_ffmpeg_exe()
    info = subprocess.run([exe, "-hide_banner", "-i", str(path)], capture_output=True,
                          text=True).stderr
    m = re.search(r"Stream #\S+.*?: Video: (\w+).*?, (\d+)x(\d+)", info)
    assert m, info
    dec = subprocess.run([exe, "-hide_banner", "-i", str(path), "-map", "0:v:0", "-f", "null",
                          "-"], capture_output=True, text=True).stderr
    count = re.findall(r"frame=\s*(\d+)", dec)
    assert count, dec
    return m[1], int(count[-1]), (int(m[2]), int(m[3]))


def test_mp4_has_one_frame_per_kept_period(tiny_results, tmp_path, capsys):
    run = tiny_results / "1"
    n = len(replay.load_trial(run, 2)[1]["d_left"])
    out = tmp_path / "t2.mp4"
    assert replay.main([str(run), "--trial", "2", "--every", "10", "--out", str(out)]) == 0
    expected = len(range(0, n, 10))
    assert f"({expected} frames)" in capsys.readouterr().out
    declared, read, shape = _count_frames(out)
    assert declared == read == expected
    first = next(replay.frames(run, 2, every=10))
    assert shape == first.shape[:2] and shape[0] % 2 == 0 == shape[1] % 2
    codec, count, size = ffmpeg_probe(out)
    assert codec == "h264" and count == expected and size == (shape[1], shape[0])
    assert not list(tmp_path.glob(".*.tmp"))             # the temporary was moved into place


def test_gif_is_small_and_decodes_to_the_frames(tiny_results, tmp_path):
    """Every control period of a trial: under 2 MB for a 310-period trial (the paper route at
    its test speed), i.e. under 2 MB / 310 per frame; each frame decodes close to its source."""
    run = tiny_results / "0"
    every = replay.frames(run, 0, every=1)
    kept = []
    n = replay.write(tmp_path / "all.gif", (kept.append(f) or f for f in every), 10.0)
    size = (tmp_path / "all.gif").stat().st_size
    assert n == len(kept) == len(replay.load_trial(run, 0)[1]["d_left"])
    assert size / n < 2e6 / 310, f"{size} bytes for {n} frames"
    with Image.open(tmp_path / "all.gif") as gif:
        assert gif.n_frames == n
        for k in (0, n // 2, n - 1):
            gif.seek(k)
            got = np.asarray(gif.convert("RGB"), float)
            want = cv2.resize(kept[k], None, fx=replay.GIF_SCALE, fy=replay.GIF_SCALE,
                              interpolation=cv2.INTER_AREA)[:, :, ::-1]
            assert got.shape == want.shape and np.abs(got - want).mean() < 6


def test_novelty_strip_has_axes():
    """The strip's axes are drawn once: labels and ticks left of and below the plot area, and
    the curves end at the frame's time (the cursor)."""
    t = np.arange(31) * 0.1
    d = np.linspace(100.0, 400.0, 30)
    strip = replay.NoveltyStrip(t, d, d[::-1], 264)
    blank = strip.image
    x0, y1 = strip._px(np.array([0.0]), np.array([0.0]))[0]
    assert (blank[:, :x0 - 4] < 100).any(), "no y tick labels or label"
    assert (blank[y1 + 4:, :] < 100).any(), "no x tick labels or label"
    early, late = strip.draw(5), strip.draw(29)
    assert (early != blank).any() and ((late != blank).sum() > (early != blank).sum())


def test_gif_and_still(tiny_results, tmp_path):
    run = tiny_results / "0"
    n = len(replay.load_trial(run, 0)[1]["d_left"])
    assert replay.main([str(run), "--trial", "0", "--every", "40", "--out",
                        str(tmp_path / "t.gif")]) == 0
    with Image.open(tmp_path / "t.gif") as gif:
        assert gif.n_frames == len(range(0, n, 40))
    assert replay.main([str(run), "--trial", "0", "--every", "40", "--out",
                        str(tmp_path / "t.png")]) == 0
    still = cv2.imread(str(tmp_path / "t.png"))
    assert still is not None and still.std() > 10        # a drawn frame, not a blank one


def test_rerendered_views_give_the_stored_novelty(tiny_results):
    """The perfect-memory run: novelty of the replayed fields = d_L, d_R recorded by the trial."""
    from hydra import compose, initialize_config_dir

    from mbnav.analysis.load import load_training
    from mbnav.experiment import CONF_DIR, build_model

    run = tiny_results / "0"
    params, a = replay.load_trial(run, 1)
    steps = np.arange(0, len(a["d_left"]), 17)
    poses = np.column_stack([a["x"], a["y"], a["theta"]])[steps]
    views, vision = replay.render_views(params, poses)
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("config", overrides=[*TINY_GRID[0][0], *TINY_COMMON])
    model = build_model(cfg, vision.n_pn, cfg.seed + 1)
    model.learn(load_training(run)["views"])
    for view, k in zip(views, steps, strict=True):
        f = vision.split(view)
        d = model.novelty(np.stack([f["left"], f["right"]])).numpy()
        np.testing.assert_allclose(d, [a["d_left"][k], a["d_right"][k]], rtol=1e-6)


@pytest.mark.parametrize(("args", "message"), [
    (["{missing}", "--trial", "0"],
     "RUN_DIR='{missing}' is invalid: must be a run folder written by mbnav.run (no such folder)"),
    (["{multi}", "--trial", "0"],
     "RUN_DIR='{multi}' is invalid: must be a run folder written by mbnav.run (it has no trials/"),
    (["{run}", "--trial", "7"],
     "--trial=7 is invalid: must be a trial on disk ({run} holds trials 0..2 (3 done))"),
    (["{run}", "--trial", "0", "--every", "0"],
     "--every=0 is invalid: must be an integer in [1, 100000]"),
    (["{run}", "--trial", "0", "--out", "x.avi"],
     "--out=x.avi is invalid: must be a file name ending in .mp4, .gif, .png"),
])
def test_bad_input_is_one_line(tiny_results, tmp_path, capsys, args, message):
    names = {"missing": str(tmp_path / "nope"), "run": str(tiny_results / "0"),
             "multi": str(tiny_results)}
    with pytest.raises(SystemExit) as exc:
        replay.main([a.format(**names) for a in args])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mbnav-replay: error: ")
    assert message.format(**names) in err[0]
