"""Trajectory metrics against the training path (a polyline of the training poses).

* deviation of a point = its distance to the nearest point of the polyline;
* progress of a point = arc length s of that nearest point, divided by the path length;
* coverage = the largest progress among trajectory points within ``coverage_radius`` of the path,
  i.e. how far along the route the robot got while still on it (0 if it never was near it).
"""

from __future__ import annotations

import numpy as np

from mbnav.nav.geometry import polyline_length, project


def path_metrics(xy: np.ndarray, path_xy: np.ndarray, end_xy, success_radius: float,
                 coverage_radius: float = 0.5) -> dict:
    """Scalars for a trajectory ``xy`` (T, 2) against the training path ``path_xy`` (S+1, 2)."""
    dist, s = project(np.asarray(xy, float), np.asarray(path_xy, float))
    length = polyline_length(path_xy)
    near = dist <= coverage_radius
    final = float(np.hypot(xy[-1, 0] - end_xy[0], xy[-1, 1] - end_xy[1]))
    return {
        "final_distance": final,
        "success": bool(final < success_radius),
        "mean_deviation": float(dist.mean()),
        "max_deviation": float(dist.max()),
        "coverage": float(s[near].max() / length) if near.any() and length > 0 else 0.0,
    }
