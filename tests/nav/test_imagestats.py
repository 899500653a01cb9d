"""Image statistics: spectra of synthetic images and contrast (mbnav.analysis.imagestats), RIDF,
TIDF and world_stats on the real apartment (mbnav.measure.views), and the reference photographs
through the robot's pipeline (mbnav.measure.photos)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mbnav.analysis import imagestats as S
from mbnav.measure import photos as P
from mbnav.measure import views as V
from mbnav.nav import Vision, get_route, train


def power_law_noise(n: int, a: float, seed: int) -> np.ndarray:
    """(n, n) image whose amplitude spectrum is 1/f^a (random phases), grey levels around 128."""
    rng = np.random.default_rng(seed)
    f = np.fft.fftfreq(n) * n
    r = np.hypot(*np.meshgrid(f, f, indexing="ij"))
    r[0, 0] = 1.0
    img = np.real(np.fft.ifft2(r ** -a * np.exp(2j * np.pi * rng.random((n, n)))))
    return 128 + 40 * img / img.std()


@pytest.mark.parametrize("a", [1.0, 2.0])
def test_slope_of_power_law_noise_is_recovered(a):
    slopes = [S.amplitude_slope(power_law_noise(128, a, seed)) for seed in range(3)]
    assert np.all(np.abs(np.array(slopes) + a) < 0.15), slopes


@pytest.mark.parametrize("a", [1.0, 2.0])
def test_slope_at_the_view_size_is_recovered_on_average(a):
    # 33x33: 16 frequency bins, few coefficients in the lowest ones: one image scatters by ~0.1
    slopes = [S.amplitude_slope(power_law_noise(33, a, seed)) for seed in range(8)]
    assert abs(np.mean(slopes) + a) < 0.15, slopes


def test_white_noise_has_a_flat_spectrum():
    img = np.random.default_rng(1).normal(128, 30, (64, 64))
    assert abs(S.amplitude_slope(img)) < 0.15
    freqs, amp = S.spectrum(img)
    assert freqs[0] == 1 and freqs[-1] == 32 and amp.shape == (32,)


def test_blur_steepens_the_slope():
    img = power_law_noise(64, 1.0, 0).astype(np.float32)
    import cv2

    assert S.amplitude_slope(cv2.blur(img, (7, 7))) < S.amplitude_slope(img) - 0.5


def test_contrast():
    assert S.rms_contrast(np.full((33, 33), 77, np.uint8)) == 0.0
    assert S.rms_contrast(np.zeros((33, 33), np.uint8)) == 0.0
    half = np.zeros((4, 4))
    half[:2] = 200                       # mean 100, std 100
    assert S.rms_contrast(half) == pytest.approx(1.0)
    assert math.isnan(S.amplitude_slope(np.full((16, 16), 5.0)))


@pytest.mark.parametrize("view", [np.zeros(33), np.zeros((33, 33, 3)), np.zeros((33, 22)),
                                  np.zeros((2, 2))])
def test_a_view_that_is_not_a_square_grey_image_is_refused(view):
    with pytest.raises(ValueError, match=r"^view\.shape=\(.*\) is invalid: must be a square 2-D"):
        S.amplitude_slope(view)


def test_contrast_refuses_non_2d():
    with pytest.raises(ValueError, match=r"^view\.shape=\(33, 33, 3\) is invalid: must be a 2-D"):
        S.rms_contrast(np.zeros((33, 33, 3)))


def test_half_width_and_at_distance():
    angles = [-90, -10, 0, 10, 90]
    assert S.half_width(angles, [40, 30, 0, 10, 40]) == pytest.approx(10.0)  # (30+10)/2 = 20
    assert S.half_width([0, 5, 10, 90], [0, 10, 30, 40]) == pytest.approx(7.5)
    assert math.isnan(S.half_width([0, 45], [0, 10]))        # no value at 90 degrees
    assert S.at_distance([-0.1, 0, 0.1, 0.5], [2, 0, 4, np.nan], 0.1) == pytest.approx(3.0)
    assert math.isnan(S.at_distance([-0.1, 0, 0.1, 0.5], [2, 0, 4, np.nan], 0.5))


@pytest.fixture(scope="module")
def apartment():
    from mbnav.sim import Simulation

    vision = Vision()
    with Simulation(0) as sim:
        yield sim, vision, train(sim, get_route("paper"), vision)


def test_training_views_are_the_renders_at_the_snapshot_poses(apartment):
    sim, vision, training = apartment
    views = V.training_views(training, vision)            # put together from the fields
    assert views.shape == (25, 33, 33) and views.dtype == np.uint8
    for i in (0, 12, 24):
        np.testing.assert_array_equal(views[i], vision.process(
            sim.render_at(*training.snapshot_poses[i])))
        np.testing.assert_array_equal(vision.split(views[i])["middle"], training.views[i])


def test_ridf_is_zero_at_zero_and_grows_with_the_turn(apartment):
    sim, vision, training = apartment
    for pose in training.snapshot_poses[[0, 12]]:
        r = V.ridf(sim, *pose, vision, [0, 2, 10, 45])
        assert r[0] == 0.0
        assert 0 < r[1] < r[2] < r[3], r


def test_tidf_is_zero_at_zero_and_nan_where_the_robot_does_not_fit(apartment):
    sim, vision, training = apartment
    x, y, th = training.snapshot_poses[12]
    t = V.tidf(sim, x, y, th, vision, [0.0, 0.05, 0.3, 20.0])
    assert t[0] == 0.0
    assert 0 < t[1] < t[2], t
    assert math.isnan(t[3])                                 # 20 m ahead: outside the walls


@pytest.mark.parametrize("fn, name", [(V.ridf, "angles_deg"), (V.tidf, "offsets_m")])
@pytest.mark.parametrize("bad", [[], [0.0, float("nan")], [[0.0, 1.0]], ["left"], 5.0])
def test_empty_or_bad_lists_are_refused(apartment, fn, name, bad):
    sim, vision, training = apartment
    with pytest.raises(ValueError, match=rf"^{name}=.* is invalid: must be a non-empty 1-D list"):
        fn(sim, *training.snapshot_poses[0], vision, bad)



def test_world_stats_are_the_curves_and_numbers_of_the_training_views(apartment):
    """world_stats on world seed 0 (its own simulation and training) gives the same views as the
    apartment fixture's training, and its numbers are the pure functions of those views."""
    sim, vision, training = apartment
    angles, offsets = [-90, -10, 0, 10, 90], [-0.1, 0.0, 0.1]
    out = V.world_stats(world_seed=0, n_views=2, angles_deg=angles, offsets_m=offsets)
    views = V.training_views(training, vision)[:2]
    np.testing.assert_array_equal(out["views"], views)
    np.testing.assert_array_equal(out["poses"], training.snapshot_poses[:2])
    for i, pose in enumerate(training.snapshot_poses[:2]):
        np.testing.assert_array_equal(out["ridf"][i], V.ridf(sim, *pose, vision, angles))
        np.testing.assert_array_equal(out["tidf"][i], V.tidf(sim, *pose, vision, offsets))
    assert out["slope_mean"] == S.view_stats(views)["slope_mean"]
    assert out["ridf_half_width_deg"] == S.half_width(angles, out["ridf"].mean(axis=0))
    assert out["ridf_90"] == pytest.approx(out["ridf"][:, [0, 4]].mean())
    assert out["tidf_0.1"] == S.at_distance(offsets, np.nanmean(out["tidf"], axis=0), 0.1)
    assert out["slope_mean_unblurred"] > out["slope_mean"]   # the blur steepens the spectrum

def test_reference_photos_through_the_pipeline():
    vision = Vision()
    every = P.reference_photos(vision, names=None)
    assert sorted(every) == sorted(P.PHOTOS)                 # all ship in the wheel
    assert all(v.shape[1:] == (33, 33) and v.dtype == np.uint8 for v in every.values())
    assert len(P.reference_photos(vision, tiles=2)["astronaut"]) == 4  # 512x512: 2x2 crops
    views = P.reference_photos(vision)                       # the reference set: whole scenes
    assert sorted(views) == sorted(P.SCENES) and len(views["astronaut"]) == 1
    blurred = np.concatenate(list(views.values()))
    sharp = np.concatenate(list(P.reference_photos(V.unblurred(vision)).values()))
    s_sharp = S.view_stats(sharp)["slope_mean"]
    s_blur = S.view_stats(blurred)["slope_mean"]
    assert -1.6 < s_sharp < -1.0, s_sharp             # photographs of scenes at 33x33
    assert s_blur < s_sharp - 0.5, (s_blur, s_sharp)  # the 7x7 blur steepens it (to about -2.3)
    surfaces = np.concatenate(list(P.reference_photos(V.unblurred(vision),
                                                      names=P.SURFACES).values()))
    assert S.view_stats(surfaces)["slope_mean"] > s_sharp + 0.5  # one fine pattern: flatter


def test_unknown_photo_is_refused():
    with pytest.raises(ValueError, match=r"^photo='skin' is invalid: must be one of"):
        P.reference_photos(Vision(), names=["skin"])


def test_docstring_examples_run():
    import doctest

    result = doctest.testmod(S)
    assert result.attempted > 0 and result.failed == 0
