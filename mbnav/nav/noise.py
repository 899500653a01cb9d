"""The trials' physical, visual and neural noise (keys ``noise.*`` beyond the start, ω and
pixel noise of :class:`mbnav.nav.Noise`); every one is 0 by default, and at 0 a trial is the
same, bit for bit, as without it.

Physical, on the wheels (after ω's noise, each control period;
:meth:`mbnav.sim.robot.Robot.command`):

    u_L' = u_L · (1 − b/2) · (1 + g_L) + n_L,     u_R' = u_R · (1 + b/2) · (1 + g_R) + n_R

with u = the wheel speeds (rad/s) of the command (v, ω), ``wheel_bias`` b a fixed signed
difference for the whole trial (b > 0: the right wheel runs faster, the robot curves left at
ω = 0; it models unequal wheel radii or motors, not slip), g ~ N(0, ``wheel_gain``) and
n ~ N(0, ``wheel``) rad/s, independent per wheel and per period (a factor 1 + g below 0, which
wheel_gain near 1 allows, turns the wheel backwards). The recorded ω is the command: the wheel
noise acts below it.

Visual, a change between training and test (:meth:`mbnav.sim.camera.Camera.changed`, set
after the model is taught, put back when the trial ends): the directional light turned by
``light_angle`` degrees about z, ``ambient`` added to the ambient coefficient 0.85 (so [0, 2];
TinyRenderer clips colours at 255), the camera ``camera_height`` m higher
(camera.camera_height + this must lie in (0, 3] m). The training views (and their cache key)
are today's. On the paper route's 25 snapshot poses (apartment and textured apartment, world
seed 0) the 33×33 grey views change by a mean |Δ| of about 1.7, 3.9 and 5.9 grey levels at
light_angle 45, 90 and 180 (the light is mostly ambient), 22 at ambient ±0.2, and 5-6 at
camera_height ±0.1 m, 15 at +0.3 m.

Neural, on test views only (:class:`NeuralNoise`, around ``model.novelty``):

* ``pn``: σ in grey levels of N(0, σ) added to each PN, the uint8 grey pixel of a field
  (0-255) that the encoder reads; the sum is rounded and clipped to [0, 255] and stays uint8.
* ``kc_swap``: fraction f of each code's active KCs turned off, and as many inactive KCs turned
  on, chosen uniformly at random: FlyHash swaps round(f·k) of its k winners for losers (the
  count stays k), LSH flips round(f·n₁) of its n₁ one-bits and as many zero-bits (the count
  stays n₁); the swap is capped by the number of inactive KCs. Binary encoders only: a
  non-binary encoder (perfect memory: its codes are pixels) refuses f > 0. A readout that reads
  binary codes (stored memory, MBON, InfoMax on FlyHash) reads the swapped code.

The random ones (``wheel``, ``wheel_gain``, ``pn``, ``kc_swap``) draw from a child of the
trial's generator (:func:`stream`: ``rng.spawn(1)[0]``, drawn only when one of them is > 0), so
the start pose, pixel and ω noise of a trial are the same whatever these are set to. In each
period the child draws the two fields' PN noise, then their swaps, then those of a scan's views
(if the steering scans), then the wheels' n and g.
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np
import torch

from mbnav.config import fail

#: The keys this module applies, by kind.
PHYSICAL = ("wheel", "wheel_gain", "wheel_bias")
VISUAL = ("light_angle", "ambient", "camera_height")
NEURAL = ("pn", "kc_swap")
#: The keys that draw random numbers (from :func:`stream`'s child generator).
RANDOM = ("wheel", "wheel_gain", "pn", "kc_swap")
CAMERA_HEIGHT_MAX = 3.0  # m, FENCE["camera.camera_height"]'s upper end


def stream(noise, rng: np.random.Generator) -> np.random.Generator | None:
    """The generator the random keys draw from: a child of ``rng`` (``rng``'s own draws are
    untouched), or None when all of them are 0."""
    if not any(getattr(noise, k) > 0 for k in RANDOM):
        return None
    return rng.spawn(1)[0]


def wheel_perturbation(noise, rng: np.random.Generator | None
                       ) -> tuple[tuple[float, float] | None, tuple[float, float] | None]:
    """One period's (gain, offset) of the wheels (left, right) for ``Simulation.step``: None
    for each that is not perturbed (no draw). Draws n (if ``wheel``), then g (if ``wheel_gain``)."""
    gain = offset = None
    if noise.wheel > 0:
        n = rng.normal(0.0, noise.wheel, 2)
        offset = (float(n[0]), float(n[1]))
    if noise.wheel_bias != 0 or noise.wheel_gain > 0:
        gl, gr = 1.0 - noise.wheel_bias / 2, 1.0 + noise.wheel_bias / 2
        if noise.wheel_gain > 0:
            g = rng.normal(0.0, noise.wheel_gain, 2)
            gl, gr = gl * (1.0 + float(g[0])), gr * (1.0 + float(g[1]))
        gain = (gl, gr)
    return gain, offset


def check_camera_height(noise, camera_height: float) -> None:
    """Refuse a ``noise.camera_height`` that puts the test camera outside (0, 3] m."""
    h = camera_height + noise.camera_height
    if not 0.0 < h <= CAMERA_HEIGHT_MAX:
        raise fail("noise.camera_height", noise.camera_height,
                   f"such that camera.camera_height + noise.camera_height lies in "
                   f"(0, {CAMERA_HEIGHT_MAX:g}] m (camera.camera_height={camera_height:g})")


@contextmanager
def camera_for_test(sim, noise):
    """The test's camera within the block: ``sim.camera`` changed by the visual keys, put back
    afterwards (a block with all of them 0 changes nothing)."""
    check_camera_height(noise, sim.camera.height)
    with sim.camera.changed(noise.light_angle, noise.ambient, noise.camera_height):
        yield sim




def check_neural(noise, model) -> None:
    """Refuse ``noise.kc_swap`` > 0 for a model without a binary encoder (one line)."""
    if noise.kc_swap > 0:
        enc = getattr(model, "encoder", None)
        if not (getattr(enc, "binary", False) and hasattr(model, "readout")):
            name = type(enc).__name__ if enc is not None else type(model).__name__
            raise fail("noise.kc_swap", noise.kc_swap, f"0 with encoder {name}: KCs are swapped "
                       "only in binary codes (FlyHash, LSH)")


def noisy_pns(x: np.ndarray, sd: float, rng: np.random.Generator) -> np.ndarray:
    """``x`` (uint8 grey PNs) + N(0, sd), rounded, clipped to [0, 255], as uint8."""
    x = np.asarray(x)
    return np.clip(np.rint(x + rng.normal(0.0, sd, x.shape)), 0, 255).astype(np.uint8)


def swap_kcs(codes: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """A copy of the bool codes (B, n) where, in each row, round(fraction · active) active KCs
    (at most as many as are inactive) are turned off and as many inactive ones on, uniformly."""
    out = np.array(codes, dtype=bool, copy=True)
    for row in out:
        on, off = np.flatnonzero(row), np.flatnonzero(~row)
        m = min(round(fraction * len(on)), len(off))
        if m:
            row[rng.choice(on, m, replace=False)] = False
            row[rng.choice(off, m, replace=False)] = True
    return out


class NeuralNoise:
    """``model`` seen through the test's neural noise: :meth:`novelty` perturbs the PNs
    (``noise.pn``), encodes, swaps KCs (``noise.kc_swap``) and reads the novelty; all else
    is the model's. With ``kc_swap`` 0 it calls ``model.novelty`` on the perturbed views (a
    fused fast path is kept)."""

    def __init__(self, model, noise, rng: np.random.Generator):
        check_neural(noise, model)
        self.model, self.pn, self.kc_swap, self.rng = model, noise.pn, noise.kc_swap, rng

    def novelty(self, x):
        if isinstance(x, torch.Tensor):
            x = x.detach().cpu().numpy()
        if self.pn > 0:
            x = noisy_pns(x, self.pn, self.rng)
        if self.kc_swap == 0:
            return self.model.novelty(x)
        from mbnav.models.protocols import require_learned

        codes = self.model.encoder(x)
        was_1d = codes.ndim == 1
        arr = codes.detach().cpu().numpy().reshape(-1, codes.shape[-1])
        swapped = torch.from_numpy(swap_kcs(arr, self.kc_swap, self.rng))
        require_learned(self.model.readout.n_learned)
        return self.model.readout.novelty(swapped[0] if was_1d else swapped)

    def __getattr__(self, name):
        if name == "model":
            raise AttributeError(name)
        return getattr(self.model, name)


def wrap(model, noise, rng: np.random.Generator | None):
    """``model`` itself when ``pn`` and ``kc_swap`` are 0, else :class:`NeuralNoise` of it."""
    if noise.pn == 0 and noise.kc_swap == 0:
        return model
    return NeuralNoise(model, noise, rng)
