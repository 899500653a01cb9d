"""Plane geometry of routes: polyline length and projection, and exact unicycle steps.

* ``polyline_length(xy)`` = Σ_k |p_{k+1} − p_k| of a polyline (K, 2);
* ``project(points, path)``: distance to and arc-length position s of the nearest point of a
  polyline, for every point (the trajectory metrics);
* ``Polyline``: the arc-length parametrisation p(s) with a windowed, monotone projection (pure
  pursuit);
* ``integrate``: one step of the unicycle ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω at constant (v, ω).
"""

from __future__ import annotations

import math

import numpy as np


def arc_lengths(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment lengths (K−1,) and cumulative arc lengths (K,), from 0, of a polyline (K, 2)."""
    seg = np.diff(pts, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    return seg_len, np.concatenate([[0.0], np.cumsum(seg_len)])


def polyline_length(xy) -> float:
    """Length (m) of the polyline ``xy`` (K, 2): Σ |p_{k+1} − p_k|."""
    return float(np.hypot(*np.diff(np.asarray(xy, float), axis=0).T).sum())


def project(points: np.ndarray, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances (P,) and arc-length positions (P,) of ``points`` (P, 2) on a polyline (S+1, 2)."""
    a = path[:-1]  # (S, 2)
    ab = path[1:] - a
    seg, cum = arc_lengths(path)
    s0 = cum[:-1]
    denom = np.where(seg > 0, seg**2, 1.0)
    ap = points[:, None, :] - a[None]  # (P, S, 2)
    u = np.clip((ap * ab[None]).sum(-1) / denom, 0.0, 1.0)  # (P, S)
    nearest = a[None] + u[..., None] * ab[None]
    d = np.hypot(*(points[:, None, :] - nearest).transpose(2, 0, 1))  # (P, S)
    j = d.argmin(axis=1)
    i = np.arange(len(points))
    return d[i, j], s0[j] + u[i, j] * seg[j]


class Polyline:
    """Arc-length parametrised polyline (K, 2) for pure pursuit."""

    def __init__(self, pts: np.ndarray):
        self.pts = pts
        self.seg_len, self.cum = arc_lengths(pts)
        self.length = float(self.cum[-1])

    def project(self, p, s_min: float, s_max: float) -> float:
        """Arc length of the point nearest p with s in [s_min, s_max] (progress stays monotone)."""
        best_s, best_d = s_min, math.inf
        for k in range(len(self.seg_len)):
            if self.cum[k + 1] < s_min or self.cum[k] > s_max or self.seg_len[k] == 0:
                continue
            a, d = self.pts[k], self.pts[k + 1] - self.pts[k]
            u = float(np.clip(np.dot(p - a, d) / self.seg_len[k] ** 2, 0.0, 1.0))
            s = float(np.clip(self.cum[k] + u * self.seg_len[k], s_min, s_max))
            q = self.point(s)
            dist = math.hypot(p[0] - q[0], p[1] - q[1])
            if dist < best_d:
                best_s, best_d = s, dist
        return best_s

    def point(self, s: float) -> np.ndarray:
        s = min(max(s, 0.0), self.length)
        k = int(np.searchsorted(self.cum, s, side="right") - 1)
        k = min(k, len(self.seg_len) - 1)
        u = 0.0 if self.seg_len[k] == 0 else (s - self.cum[k]) / self.seg_len[k]
        return self.pts[k] + u * (self.pts[k + 1] - self.pts[k])


def integrate(x: float, y: float, theta: float, v: float, omega: float, dt: float):
    """Exact unicycle step: constant (v, ω) for dt is a circular arc of radius v/ω.

    x' = x + (v/ω)(sin(θ + ωdt) − sin θ),  y' = y − (v/ω)(cos(θ + ωdt) − cos θ),  θ' = θ + ωdt
    (straight line when |ω·dt| < 1e-9).
    """
    dth = omega * dt
    if abs(dth) < 1e-9:
        return x + v * dt * math.cos(theta), y + v * dt * math.sin(theta), theta
    r = v / omega
    return (x + r * (math.sin(theta + dth) - math.sin(theta)),
            y - r * (math.cos(theta + dth) - math.cos(theta)),
            theta + dth)
