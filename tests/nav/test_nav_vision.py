"""Vision pipeline against a direct OpenCV computation; steering law; field checks."""

import cv2
import numpy as np
import pytest

from mbnav.nav import Vision, familiarity_signal, steer


def test_fields_match_direct_opencv():
    rng = np.random.default_rng(3)
    yy, xx = np.mgrid[0:64, 0:64]
    img = np.stack([(xx * 4) % 256, (yy * 3) % 256, (xx * yy) % 256], -1).astype(np.uint8)
    img[20:40, 10:30] = rng.integers(0, 256, (20, 20, 3))
    small = cv2.resize(img, (33, 33), interpolation=cv2.INTER_AREA)
    grey = cv2.cvtColor(small, cv2.COLOR_RGB2GRAY)
    view = cv2.blur(grey, (7, 7))
    f = Vision().fields(img)
    np.testing.assert_array_equal(Vision().process(img), view)
    np.testing.assert_array_equal(f["left"], view[:, 0:22].reshape(-1))
    np.testing.assert_array_equal(f["middle"], view[:, 5:27].reshape(-1))
    np.testing.assert_array_equal(f["right"], view[:, 11:33].reshape(-1))
    assert all(v.shape == (726,) and v.dtype == np.uint8 for v in f.values())


def test_left_field_sees_left_of_image():
    img = np.zeros((64, 64, 3), np.uint8)
    img[:, :10] = 255  # bright left edge
    f = Vision().fields(img)
    assert f["left"].mean() > f["middle"].mean() > f["right"].mean()


@pytest.mark.parametrize("kwargs, match", [
    ({"field_width": 34}, "field_width"), ({"right": 12}, "right"), ({"left": -1}, "left")])
def test_bad_fields(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Vision(**kwargs)


def test_steer_turns_toward_familiar_side():
    assert steer(1.0, 3.0, 1.0) == pytest.approx(0.5)    # left more familiar: CCW
    assert steer(3.0, 1.0, 2.0) == pytest.approx(-1.0)   # right more familiar: CW
    assert steer(0.0, 0.0, 1.0) == 0.0
    assert familiarity_signal(3.0, 1.0) == pytest.approx(0.5)


def test_interpolation_choices_and_errors():
    rgb = np.random.default_rng(0).integers(0, 256, (256, 256, 3), dtype=np.uint8)
    area, lin = Vision().process(rgb), Vision(interpolation="linear").process(rgb)
    assert area.shape == lin.shape == (33, 33)
    assert not np.array_equal(area, lin)          # bilinear samples, area averages
    # on pixel noise, bilinear from 256 px keeps more of the noise (it aliases): larger spread
    assert Vision(blur=1, interpolation="linear").process(rgb).std() > \
        Vision(blur=1).process(rgb).std()
    assert "interpolation" not in Vision().settings()   # area keeps the old cache keys
    assert Vision(interpolation="linear").settings()["interpolation"] == "linear"
    with pytest.raises(ValueError, match=r"^interpolation='bicubic' is invalid: must be one of"):
        Vision(interpolation="bicubic")
    with pytest.raises(ValueError, match=r"camera.render_size=20 is invalid: must be >= "
                                         r"vision.size=33"):
        Vision().check_render_size(20)
