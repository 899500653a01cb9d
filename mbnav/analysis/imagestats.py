"""Image statistics of given views: amplitude spectrum, contrast, and the numbers of RIDF and
TIDF curves. Pure numpy: nothing here renders.

What each number is (grey levels are the 0-255 values of the views):

* :func:`amplitude_slope`: the slope of the radially averaged amplitude spectrum in log-log
  coordinates (natural scenes give about -1; white noise 0; smoother images steeper).
* :func:`rms_contrast`: std / mean of the grey levels (dimensionless).
* :func:`half_width` and :func:`at_distance`: a rotational image-difference function's
  half-width (degrees) and a translational one's value at a distance (grey levels).

The views and curves come from :mod:`mbnav.measure.views` (a world's renders: ``ridf``,
``tidf``, ``world_stats``) and :mod:`mbnav.measure.photos` (natural photographs through the same
pipeline), which build the simulator or the vision pipeline; these functions take arrays.

>>> rng = np.random.default_rng(0)
>>> abs(amplitude_slope(rng.normal(128, 20, (64, 64)))) < 0.1   # white noise: a flat spectrum
True
>>> rms_contrast(np.full((33, 33), 100, np.uint8))
0.0
"""

from __future__ import annotations

import math

import numpy as np

from mbnav.config import fail


# ---- single images ---------------------------------------------------------------------------
def _grey(view, name: str = "view") -> np.ndarray:
    """``view`` as a float (N, N) array; ValueError unless it is square, 2-D, N >= 4, finite."""
    a = np.asarray(view)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] < 4:
        raise fail(f"{name}.shape", a.shape, "a square 2-D grey image (N, N) with N >= 4")
    a = a.astype(float)
    if not np.isfinite(a).all():
        raise fail(name, "an image with NaN or inf", "finite grey levels", as_typed=True)
    return a


def spectrum(view) -> tuple[np.ndarray, np.ndarray]:
    """Radially averaged amplitude spectrum of a square grey image.

    Returns ``(freqs, amplitude)``: ``freqs`` the integer radial frequencies 1 ... N//2
    (cycles/image; N//2 is the Nyquist radius), ``amplitude`` the mean |FFT| of the mean-subtracted,
    2-D Hann-windowed image over the frequencies (fx, fy) with round(sqrt(fx² + fy²)) = f
    (arbitrary units: grey levels times pixels).
    """
    a = _grey(view)
    n = a.shape[0]
    w = np.hanning(n + 2)[1:-1]   # no zero ends: every pixel counts
    amp = np.abs(np.fft.fft2((a - a.mean()) * np.outer(w, w)))
    f = np.fft.fftfreq(n) * n                     # cycles/image along each axis
    r = np.rint(np.hypot(*np.meshgrid(f, f, indexing="ij"))).astype(int)
    freqs = np.arange(1, n // 2 + 1)
    total = np.bincount(r.ravel(), amp.ravel(), minlength=n)
    count = np.bincount(r.ravel(), minlength=n)
    return freqs.astype(float), total[freqs] / count[freqs]


def amplitude_slope(view) -> float:
    """Slope of the amplitude spectrum in log-log coordinates (dimensionless).

    Method: the grey image as float, minus its mean, times a 2-D Hann window (the outer product
    of two 1-D windows, without their zero end points); the magnitude of its FFT, averaged over
    integer radial-frequency bins from 1 cycle/image up to the Nyquist radius N//2
    (:func:`spectrum`); the least-squares line of log10(amplitude) against log10(frequency) over
    the bins with amplitude > 0. Natural scenes give about -1 (amplitude ∝ 1/f), white noise 0;
    blur makes it steeper. NaN for a constant image (no bin above 0).
    """
    freqs, amp = spectrum(view)
    ok = amp > 1e-9 * max(float(amp.max()), 1e-300)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log10(freqs[ok]), np.log10(amp[ok]), 1)[0])


def rms_contrast(view) -> float:
    """RMS contrast: std / mean of the grey levels (dimensionless); 0 for an all-black image."""
    a = np.asarray(view)
    if a.ndim != 2 or a.size == 0:
        raise fail("view.shape", a.shape, "a 2-D grey image (H, W) with H, W >= 1")
    a = a.astype(float)
    if not np.isfinite(a).all() or a.min() < 0:
        raise fail("view", f"an image with values in [{a.min()}, {a.max()}]",
                    "finite grey levels >= 0", as_typed=True)
    mean = a.mean()
    return 0.0 if mean == 0 else float(a.std() / mean)


def rms_difference(a, b) -> float:
    """RMS difference of two images of the same shape (grey levels)."""
    d = np.asarray(a, float) - np.asarray(b, float)
    return float(np.sqrt(np.mean(d * d)))


# ---- image-difference curves -------------------------------------------------------------------
def half_width(angles_deg, curve, reference_deg: float = 90.0) -> float:
    """RIDF half-width (degrees): the smallest turn |a| at which the RIDF, averaged over the two
    directions (±a, over the angles given), first reaches half its value at ``reference_deg``;
    linear interpolation between the sampled turns. NaN if the curve never gets there or has no
    value at ``reference_deg``."""
    a, v = np.abs(np.asarray(angles_deg, float)), np.asarray(curve, float)
    turns = np.unique(a)
    sym = np.array([np.nanmean(v[a == t]) for t in turns])
    at = np.isclose(turns, reference_deg)
    if not at.any() or not np.isfinite(sym[at][0]) or sym[at][0] <= 0:
        return math.nan
    half = sym[at][0] / 2
    for i in range(1, len(turns)):
        if sym[i] >= half:
            t0, t1, v0, v1 = turns[i - 1], turns[i], sym[i - 1], sym[i]
            return float(t0 + (half - v0) / (v1 - v0) * (t1 - t0)) if v1 > v0 else float(t1)
    return math.nan


def at_distance(offsets_m, curve, d: float) -> float:
    """A TIDF at |offset| = ``d`` (m): the mean of its finite values at +d and -d
    (grey levels); NaN if neither was sampled or free."""
    o, v = np.asarray(offsets_m, float), np.asarray(curve, float)
    pick = np.isclose(np.abs(o), d) & np.isfinite(v)
    return float(v[pick].mean()) if pick.any() else math.nan


# ---- summaries ---------------------------------------------------------------------------------
def view_stats(views) -> dict:
    """Slope and contrast of a set of (N, n, n) views: mean and sd over the views (sd with
    ddof=0) and the per-view values."""
    views = np.asarray(views)
    if views.ndim != 3 or len(views) == 0:
        raise fail("views.shape", views.shape, "(N, n, n) with N >= 1")
    slopes = np.array([amplitude_slope(v) for v in views])
    contrast = np.array([rms_contrast(v) for v in views])
    return {"n_views": len(views), "slopes": slopes, "contrasts": contrast,
            "slope_mean": float(np.nanmean(slopes)), "slope_sd": float(np.nanstd(slopes)),
            "contrast_mean": float(contrast.mean()), "contrast_sd": float(contrast.std())}


def mean_spectrum(views) -> dict:
    """{"spectrum_freqs": (F,) cycles/image, "spectrum_mean": (F,) mean of the views'
    :func:`spectrum` amplitudes}."""
    spectra = [spectrum(v) for v in views]
    return {"spectrum_freqs": spectra[0][0], "spectrum_mean": np.mean([a for _, a in spectra], 0)}
