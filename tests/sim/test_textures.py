"""The textured apartment (mbnav.sim.textures, world=apartment_textured): patterns, atlas, cache,
and that texture changes the look but not the geometry."""

from __future__ import annotations

import logging

import cv2
import numpy as np
import pytest

from mbnav.sim import Simulation, make_world, textures
from mbnav.sim.build import world_faces

POSES = [(-1.0, -0.2, 0.0), (0.3, -1.0, -1.2), (0.7, -3.0, -1.57), (-1.0, -0.2, 3.14)]


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MBNAV_TEXTURE_CACHE", str(tmp_path / "textures"))
    return tmp_path / "textures"


def _slope(img: np.ndarray) -> float:
    a = np.abs(np.fft.fftshift(np.fft.fft2(img - img.mean())))
    h, w = img.shape
    yy, xx = np.indices(img.shape)
    r = np.hypot(yy - h // 2, xx - w // 2).astype(int)
    f = np.arange(2, min(h, w) // 4)
    amp = np.array([a[r == k].mean() for k in f])
    return float(np.polyfit(np.log(f), np.log(amp), 1)[0])


def test_patterns_are_unit_deviation_and_pink_noise_has_its_slope():
    rng = np.random.default_rng(0)
    for name, make in textures.PATTERNS.items():
        pat = make(60, 90, rng, 0.02)
        assert pat.shape == (60, 90), name
        assert abs(pat.mean()) < 1e-9 and pat.std() == pytest.approx(1.0), name
    for beta in (1.0, 2.0):
        noise = textures.pink_noise(256, 256, np.random.default_rng(1), beta=beta, min_period=2.0)
        assert _slope(noise) == pytest.approx(-beta, abs=0.2)


def test_every_photo_loads_offline_and_pictures_keep_their_frame():
    for name in textures.PHOTOS:
        img = textures.photo(name)
        assert img.ndim == 3 and img.shape[2] == 3 and 0 <= img.min() and img.max() <= 1, name
    pic = textures.picture(40, 30, np.random.default_rng(0), 0.02, (0.08, 0.08, 0.08), 1.0)
    np.testing.assert_allclose(pic[:2], 0.08)          # the 3 cm frame
    assert pic[5:-5, 5:-5].std() > 0.05                # the photograph inside


def test_faces_are_counter_clockwise_from_outside():
    from mbnav.sim.world import Box

    for f in textures.box_faces(Box("b", 0, 1, 0, 2, 3), bottom=True):
        c = np.asarray(f.corners)
        n = np.cross(c[1] - c[0], c[3] - c[0])
        np.testing.assert_allclose(n / np.linalg.norm(n), f.normal, atol=1e-12)


def test_zero_contrast_draws_the_flat_world(cache):
    """At texture_contrast = 0 the atlas holds each box's flat colour: the image is the flat
    apartment's (within rounding to 8-bit texels), so the mesh, UVs and collision-only bodies
    change nothing that is seen."""
    with Simulation(0, world="apartment", render_size=96) as flat, Simulation(
            0, world="apartment_textured", world_options={"texture_contrast": 0.0},
            render_size=96) as tex:
        for pose in POSES:
            a = flat.render_at(*pose).astype(int)
            b = tex.render_at(*pose).astype(int)
            assert np.abs(a - b).mean() < 1.5, pose
            off = np.abs(a - b).max(axis=2) > 12        # triangulation differs at silhouettes
            lap = np.abs(cv2.Laplacian(a.mean(axis=2).astype(np.float32), cv2.CV_32F)) > 3
            edge = cv2.dilate(lap.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
            assert off.mean() < 0.03 and (off & ~edge).mean() < 0.01, pose


def test_texture_adds_fine_structure_but_keeps_geometry_and_collisions(cache):
    with Simulation(0, world="apartment", render_size=96) as flat, \
            Simulation(0, world="apartment_textured", render_size=96) as tex:
        assert tex.world.bounds == flat.world.bounds
        assert [b.name for b in tex.world.obstacles] == [b.name for b in flat.world.obstacles]
        lap = [np.abs(cv2.Laplacian(s.render_at(*POSES[1]).mean(axis=2), cv2.CV_64F)).mean()
               for s in (flat, tex)]
        assert lap[1] > 1.5 * lap[0]                    # more edges and grain
        first = []
        for s in (flat, tex):                           # the same shelf stops both robots
            s.reset(1.0, -1.35, 0.0)
            hits = [h for _ in range(30) for h in s.step(0.3, 0.0)]
            first.append(hits[:1])
        assert first == [["shelf_east"], ["shelf_east"]], first
        assert tex.settings()["world_digest"] != flat.settings()["world_digest"]


def test_textures_follow_the_seed_and_are_cached(cache):
    w0, w1 = make_world("apartment_textured", 0), make_world("apartment_textured", 1)
    f0 = world_faces(w0)
    png, obj = textures.load_or_build(f0, 0, 0.02, 1.0)
    again = textures.load_or_build(f0, 0, 0.02, 1.0)
    assert again == (png, obj) and len(list(cache.glob("atlas_*.png"))) == 1
    other = textures.load_or_build(world_faces(w1), 1, 0.02, 1.0)
    assert other[0] != png
    a = cv2.imread(str(png))
    img, text = textures.atlas_and_mesh(f0, 0, 0.02, 1.0)
    np.testing.assert_array_equal(a[:, :, ::-1], img)  # deterministic, written losslessly
    assert text == obj.read_text()


@pytest.mark.parametrize("victim", ["png", "obj", "json"])
def test_a_corrupt_texture_cache_is_rebuilt_never_used(cache, caplog, victim):
    faces = world_faces(make_world("apartment_textured", 2, texture_contrast=0.5))
    png, obj = textures.load_or_build(faces, 2, 0.02, 0.5)
    good = png.read_bytes(), obj.read_bytes()
    path = {"png": png, "obj": obj, "json": png.with_suffix(".json")}[victim]
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data[: len(data) - 3]))
    with caplog.at_level(logging.WARNING, logger="mbnav.sim.textures"):
        assert textures.load_or_build(faces, 2, 0.02, 0.5) == (png, obj)
    assert "does not match its manifest; rebuilding" in caplog.text
    assert (png.read_bytes(), obj.read_bytes()) == good


@pytest.mark.parametrize("options,match", [
    ({"texture_contrast": -0.1}, r"^texture_contrast=-0.1 is invalid: must be a finite number "
                                 r"in \[0, 3\]$"),
    ({"texture_contrast": float("nan")}, r"^texture_contrast=nan is invalid"),
    ({"texel_size": 0.0}, r"^texel_size=0.0 is invalid: must be a finite number in "
                          r"\[0.005, 0.2\] \(m\)$"),
    ({"tussocks": 3}, r"^world.tussocks=3 is invalid: world='apartment_textured'"),
])
def test_bad_texture_options_name_the_key(options, match):
    with pytest.raises(ValueError, match=match):
        make_world("apartment_textured", 0, **options)


def test_flat_worlds_take_no_texture_options():
    with pytest.raises(ValueError, match=r"^world.texel_size=0.02 is invalid: "
                                         r"world='apartment' takes no options"):
        make_world("apartment", 0, texel_size=0.02)
