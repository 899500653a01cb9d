"""Rotational familiarity: how novelty and the steering signal vary with heading at route poses.

For each pose (x, y, θ) and heading offset δ the camera renders at (x, y, θ + δ) and the diagnostic
records the novelty of the middle field, d_L and d_R, and the steering signal
s = (d_L − d_R)/(d_L + d_R) (see :func:`mbnav.nav.steering.familiarity_signal`). A world fit for
route following shows, at on-route poses, a novelty minimum at δ = 0 and a signal that is positive
for δ > 0 (turned left of the route: the right side is more familiar, so the robot turns right,
clockwise, back) and negative for δ < 0, i.e. a negative slope of ω = −α·s through zero.

The model is reset and taught ``training.views`` first.
"""

from __future__ import annotations

import numpy as np

from mbnav.config import fail
from mbnav.nav.steering import familiarity_signal
from mbnav.nav.trial import novelties


def rotational_familiarity(model, sim, training, poses, offsets_deg, vision, learn: bool = True
                           ) -> dict:
    """Arrays (P, O) 'novelty', 'd_left', 'd_right', 'signal' plus 'poses' (P, 3), 'offsets_deg'."""
    poses = np.atleast_2d(np.asarray(poses, float))
    offs = np.asarray(offsets_deg, float)
    if poses.shape[1] != 3:
        raise fail("poses.shape", poses.shape, "(P, 3) x, y, theta", as_typed=True)
    if learn:
        model.reset()
        model.learn(training.views)
    P, O = len(poses), len(offs)
    out = {k: np.zeros((P, O)) for k in ("novelty", "d_left", "d_right", "signal")}
    for i, (x, y, th) in enumerate(poses):
        f = [vision.fields(sim.render_at(x, y, th + np.radians(o))) for o in offs]
        d = novelties(model, np.stack([g[k] for g in f for k in ("middle", "left", "right")]))
        d = d.reshape(O, 3)
        out["novelty"][i], out["d_left"][i], out["d_right"][i] = d[:, 0], d[:, 1], d[:, 2]
        out["signal"][i] = [familiarity_signal(a, b) for a, b in d[:, 1:]]
    out["poses"], out["offsets_deg"] = poses, offs
    return out


def plot_rotational_familiarity(result: dict, path, title: str = "") -> None:
    """Save a two-panel PNG: novelty (normalised per pose) and steering signal vs heading offset."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 3.6))
    FigureCanvasAgg(fig)
    a1, a2 = fig.subplots(1, 2)
    offs = result["offsets_deg"]
    for i in range(len(result["poses"])):
        n = result["novelty"][i]
        a1.plot(offs, n / max(n.max(), 1e-12), color="C0", alpha=0.35)
        a2.plot(offs, result["signal"][i], color="C1", alpha=0.35)
    a1.plot(offs, (result["novelty"] / result["novelty"].max(1, keepdims=True)).mean(0), "k", lw=2)
    a2.plot(offs, result["signal"].mean(0), "k", lw=2)
    a1.set(xlabel="heading offset (deg)", ylabel="middle-field novelty / max", title="novelty")
    a2.axhline(0, color="grey", lw=0.5)
    a2.axvline(0, color="grey", lw=0.5)
    a2.set(xlabel="heading offset (deg)", ylabel="(d_L - d_R)/(d_L + d_R)", title="steering signal")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
