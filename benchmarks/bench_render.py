"""Render time with and without the hidden faces, per world and render size, and where it goes.

    python benchmarks/bench_render.py [--repeats 3] [--random-poses 200] [--sizes 16 33 48 64]
    python benchmarks/bench_render.py --costs        # also: the cost model and the work counts
    python benchmarks/bench_render.py --smoke        # a few poses (checks that it runs)

Per world (``apartment_textured`` along the paper route, ``tussocks`` along ``tussock_east``,
both on world seed 0, at the route's poses every 5 cm), two simulations hold the same world:
"old" builds the whole textured mesh (``mbnav.sim.build.CULL = False``), "new" leaves out the
hidden faces (:func:`mbnav.sim.build.hidden_faces`). Every pose is rendered by both in turn
(interleaved, in this thread's CPU time, ``time.thread_time``, so a shared machine's waits for a
core are left out); the table gives the median per render over ``repeats`` passes. The render
size is set on the camera directly, so 16 (below ``camera.render_size``'s range) is timed too.

The identity table compares old and new renders at 48² at the route's poses and at
``--random-poses`` free poses (uniform position, the robot's radius clear of every obstacle,
uniform heading): pixels that differ in any RGB channel, greyscale pixels (OpenCV's
RGB-to-grey) more than one level apart, and the largest difference.

``--costs`` adds, per world at 48² on the route's poses:

* a cost model from renders of controlled scenes: the fixed cost of an empty scene, the cost of
  a triangle (the world's mesh rendered into a 1x1 image, where every triangle is transformed
  and almost none is rasterised), of a shaded fragment (a textured quad filling the view, less
  an empty render) and of a bounding-box test (a second full quad drawn behind the first: all
  its fragments fail the depth test);
* the work of one render, counted by a re-implementation of TinyRenderer's loop in numpy
  (backface test, near-plane clip, the bounding box of each triangle, the depth test in draw
  order): triangles, back faces, bounding-box pixels tested, fragments shaded and pixels
  covered (shaded / covered is the overdraw).
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

import mbnav.sim.build as build_module
from mbnav.nav.pursuit import replay
from mbnav.nav.routes import resolve_route
from mbnav.sim import Simulation, make_world
from mbnav.sim.camera import Camera

CASES = (("apartment_textured", "paper"), ("tussocks", "tussock_east"))


def simulations(world: str) -> dict[str, Simulation]:
    """{"old": whole mesh, "new": hidden faces left out}, both of ``world`` on seed 0."""
    out = {}
    saved = build_module.CULL
    try:
        for name, cull in (("old", False), ("new", True)):
            build_module.CULL = cull
            out[name] = Simulation(0, world=world)
    finally:
        build_module.CULL = saved
    return out


def route_poses(world: str, route: str, limit: int | None = None) -> np.ndarray:
    return replay(*_route_args(world, route), step=0.05)[:limit]


def _route_args(world: str, route: str):
    r = resolve_route(route, make_world(world, 0))
    return r.start, r.commands


def random_poses(world, n: int, seed: int = 0, radius: float = 0.28) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xmin, xmax, ymin, ymax = world.bounds
    out = []
    while len(out) < n:
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        if world.is_free(x, y, radius):
            out.append((x, y, rng.uniform(-math.pi, math.pi)))
    return np.array(out)


def identity(old: np.ndarray, new: np.ndarray) -> dict:
    """Pixel statistics of two stacks of RGB images (N, H, W, 3)."""
    grey = [np.stack([cv2.cvtColor(i, cv2.COLOR_RGB2GRAY) for i in s]).astype(int)
            for s in (old, new)]
    dg = np.abs(grey[0] - grey[1])
    drgb = np.abs(old.astype(int) - new.astype(int)).max(axis=-1)
    return {"pixels": int(drgb.size), "rgb_differ": int((drgb > 0).sum()),
            "grey_over_1": int((dg > 1).sum()), "max_diff": int(drgb.max()),
            "grey_within_1": float((dg <= 1).mean())}


def time_renders(sims: dict[str, Simulation], poses, size: int, repeats: int) -> dict[str, float]:
    """Median ms per render of each simulation, interleaved pose by pose."""
    for s in sims.values():
        s.camera.size = size
        s.render_at(*poses[0])
    ts = {k: [] for k in sims}
    for _ in range(repeats):
        for q in poses:
            for k, s in sims.items():
                t = time.thread_time()
                s.render_at(*q)
                ts[k].append(time.thread_time() - t)
    for s in sims.values():
        s.camera.size = 48
    return {k: 1000 * float(np.median(v)) for k, v in ts.items()}


# ---- the cost model ----
def _quad_obj(folder: Path, name: str, x: float, half: float, z: float) -> Path:
    """A textured square facing -x at distance ``x``, ``half`` wide, centred at height ``z``."""
    text = (f"v {x} {half} {z - half}\nv {x} {-half} {z - half}\nv {x} {-half} {z + half}\n"
            f"v {x} {half} {z + half}\nvn -1 0 0\nvt 0.1 0.1\nvt 0.2 0.1\nvt 0.2 0.2\n"
            "vt 0.1 0.2\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n")
    path = folder / f"{name}.obj"
    path.write_text(text)
    return path


def _median_ms(cam: Camera, pose, n: int) -> float:
    ts = []
    for _ in range(n):
        t = time.thread_time()
        cam.render(*pose)
        ts.append(time.thread_time() - t)
    return 1000 * float(np.median(ts))


def cost_model(sim: Simulation, poses, n: int = 100) -> dict[str, float]:
    """µs per triangle, per shaded fragment and per bounding-box test; ms of an empty render."""
    from mbnav.sim import textures

    cam = sim.camera
    cam.size = 1
    one_px = float(np.median([_median_ms(cam, q, 3) for q in poses]))
    cam.size = 48
    ntri = 2 * sum(1 for line in _mesh_text(sim).splitlines() if line.startswith("vn "))
    atlas = next(textures.cache_root().glob("atlas_*.png"), None)
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        times = {}
        for case in ("empty_1px", "empty", "one", "two"):
            client = p.connect(p.DIRECT)
            try:
                tex = p.loadTexture(str(atlas), physicsClientId=client) if atlas else -1
                quads = {"empty_1px": [], "empty": [], "one": [(1.0, 1.2)],
                         "two": [(1.0, 1.2), (2.0, 2.4)]}[case]
                for k, (x, half) in enumerate(quads):
                    vis = p.createVisualShape(p.GEOM_MESH, fileName=str(
                        _quad_obj(folder, f"{case}{k}", x, half, 0.6)), physicsClientId=client)
                    body = p.createMultiBody(0, -1, vis, physicsClientId=client)
                    if tex >= 0:
                        p.changeVisualShape(body, -1, textureUniqueId=tex, physicsClientId=client)
                c = Camera(client, 48)
                c.size = 1 if case == "empty_1px" else 48
                times[case] = _median_ms(c, (0.0, 0.0, 0.0), n)
            finally:
                p.disconnect(client)
    empty_1px = times["empty_1px"]
    out["empty render 48² (ms)"] = times["empty"]
    out["per triangle (µs)"] = 1000 * max(one_px - empty_1px, 0.0) / ntri
    out["per shaded fragment (µs)"] = 1000 * (times["one"] - times["empty"]) / 48**2
    out["per bounding-box test (µs)"] = 1000 * (times["two"] - times["one"]) / (2 * 48**2)
    return out


def _mesh_text(sim: Simulation) -> str:
    """The OBJ text of the world's visual mesh (the one body drawn with a mesh file)."""
    for uid in range(p.getNumBodies(physicsClientId=sim.client)):
        for shape in p.getVisualShapeData(uid, physicsClientId=sim.client):
            if shape[2] == p.GEOM_MESH and shape[4]:
                return Path(shape[4].decode()).read_text()
    raise ValueError("the simulation holds no mesh body (not a textured world)")


# ---- TinyRenderer's loop, counted ----
def _triangles(obj_text: str) -> np.ndarray:
    v = np.array([[float(t) for t in line.split()[1:4]] for line in obj_text.splitlines()
                  if line.startswith("v ")])
    quads = v.reshape(-1, 4, 3)
    return np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]], axis=1).reshape(-1, 3, 3)


def _clip_near(c: np.ndarray) -> list[np.ndarray]:
    """TinyRenderer's clipTriangleAgainstNearplane: the parts with w > 0 and z > -w, a fan."""
    def inside(q):
        return q[3] > 0 and q[2] > -q[3]
    pts = []
    for a, b in ((0, 1), (1, 2), (2, 0)):
        qa, qb = c[a], c[b]
        if inside(qa) and inside(qb):
            pass
        elif inside(qa) or inside(qb):
            d0, d1 = qa[2] + qa[3], qb[2] + qb[3]
            new = (qa * d1 - qb * d0) / (d1 - d0)
            qa, qb = (qa, new) if inside(qa) else (new, qb)
        else:
            continue
        if not pts or not np.allclose(pts[-1], qa):
            pts.append(qa)
        pts.append(qb)
    if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts.pop()
    return [np.array([pts[0], pts[i], pts[i + 1]]) for i in range(1, len(pts) - 1)]


def count_work(tris: np.ndarray, cam: Camera, pose) -> dict[str, int]:
    """Work of one render of ``tris`` (N, 3, 3, in draw order) from ``pose``."""
    size = cam.size
    view = np.array(cam.view_matrix(*pose)).reshape(4, 4).T
    proj = np.array(cam.projection).reshape(4, 4).T
    m = proj @ view
    eye = np.array([pose[0], pose[1], cam.height])
    far = proj[2, 3] / (proj[2, 2] + 1)
    zbuf = np.full((size, size), -far)
    covered = np.zeros((size, size), bool)
    n = {"triangles": len(tris), "back faces": 0, "bbox tests": 0, "shaded": 0}
    with np.errstate(divide="ignore", invalid="ignore"):
        for tri in tris:
            if np.dot(tri[0] - eye, np.cross(tri[1] - tri[0], tri[2] - tri[0])) >= 0:
                n["back faces"] += 1
                continue
            clip = (m @ np.c_[tri, np.ones(3)].T).T
            if (clip[:, 3] < 0).all():
                continue
            for c in ([clip] if (clip[:, 3] >= 0).all() else _clip_near(clip)):
                scr = (c[:, :2] / c[:, 3:4] + 1) * size / 2
                if not np.isfinite(scr).all():
                    continue
                x0, y0 = max(0.0, scr[:, 0].min()), max(0.0, scr[:, 1].min())
                x1, y1 = min(size - 1.0, scr[:, 0].max()), min(size - 1.0, scr[:, 1].max())
                xs, ys = np.arange(int(x0), math.floor(x1) + 1), np.arange(int(y0),
                                                                           math.floor(y1) + 1)
                if not (len(xs) and len(ys)):
                    continue
                px, py = np.meshgrid(xs, ys, indexing="ij")
                n["bbox tests"] += px.size
                a, b, cc = scr
                ux, uy = cc[0] - a[0], b[0] - a[0]
                vx, vy = cc[1] - a[1], b[1] - a[1]
                wx, wy = a[0] - px, a[1] - py
                cz = ux * vy - uy * vx
                if abs(cz) <= 1e-2:
                    continue
                cx = uy * wy - wx * vy
                cy = wx * vx - ux * wy
                bar = np.stack([1 - (cx + cy) / cz, cy / cz, cx / cz])
                bc = bar / c[:, 3][:, None, None]
                bc = bc / bc.sum(axis=0)
                depth = -(c[:, 2][:, None, None] * bc).sum(axis=0)
                ok = (bar >= 0).all(axis=0) & (zbuf[px, py] <= depth)
                n["shaded"] += int(ok.sum())
                zbuf[px[ok], py[ok]] = depth[ok]
                covered[px[ok], py[ok]] = True
    n["covered"] = int(covered.sum())
    return n


def _fmt_row(cells, widths) -> str:
    return "  ".join(str(c).rjust(w) for c, w in zip(cells, widths, strict=True))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--random-poses", type=int, default=200)
    ap.add_argument("--sizes", type=int, nargs="+", default=[16, 33, 48, 64])
    ap.add_argument("--costs", action="store_true", help="cost model and counted work per render")
    ap.add_argument("--smoke", action="store_true", help="a few poses: checks that it runs")
    args = ap.parse_args()
    limit = 6 if args.smoke else None
    if args.smoke:
        args.repeats, args.random_poses, args.sizes = 1, 4, [16, 48]
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    cv2.setNumThreads(1)
    timing, ident, costs = [], [], []
    for world, route in CASES:
        sims = simulations(world)
        try:
            poses = route_poses(world, route, limit)
            hidden = build_module.hidden_faces(sims["new"].world)
            for size in args.sizes:
                ms = time_renders(sims, poses, size, args.repeats)
                timing.append((world, size, len(poses), f"{ms['old']:.3f}", f"{ms['new']:.3f}",
                               f"{ms['new'] / ms['old']:.2f}"))
            rand = random_poses(sims["new"].world, args.random_poses)
            for label, ps in (("route", poses), (f"{len(rand)} random", rand)):
                imgs = {k: np.stack([s.render_at(*q) for q in ps]) for k, s in sims.items()}
                st = identity(imgs["old"], imgs["new"])
                ident.append((world, label, st["pixels"], st["rgb_differ"], st["grey_over_1"],
                              st["max_diff"], f"{100 * st['grey_within_1']:.3f}%"))
            if args.costs:
                model = cost_model(sims["old"], poses[:: max(1, len(poses) // 10)])
                for k in ("old", "new"):
                    tris = _triangles(_mesh_text(sims[k]))
                    sample = poses[:: max(1, len(poses) // (3 if args.smoke else 20))]
                    tot: dict[str, float] = {}
                    for q in sample:
                        q = (q[0], q[1], sims[k]._safe_heading(*q))
                        for key, val in count_work(tris, sims[k].camera, q).items():
                            tot[key] = tot.get(key, 0) + val / len(sample)
                    costs.append((world, k, tot, model if k == "old" else None))
            print(f"{world}: {sum(hidden)} of {len(hidden)} faces hidden", flush=True)
        finally:
            for s in sims.values():
                s.close()
    w = (20, 5, 6, 9, 9, 6)
    print("\nms per render (median, thread CPU time), old: whole mesh, new: hidden faces left out")
    print(_fmt_row(("world", "size", "poses", "old ms", "new ms", "new/old"), w))
    for row in timing:
        print(_fmt_row(row, w))
    w = (20, 11, 8, 11, 12, 9, 14)
    print("\npixels, old against new (48²)")
    print(_fmt_row(("world", "poses", "pixels", "RGB differ", "grey > 1 off", "max diff",
                    "grey within 1"), w))
    for row in ident:
        print(_fmt_row(row, w))
    if costs:
        print("\nwork of one render at 48² (mean over route poses, counted) and the cost model")
        for world, k, tot, model in costs:
            print(f"  {world} {k}: " + ", ".join(f"{key} {val:.0f}" for key, val in tot.items())
                  + f", overdraw {tot['shaded'] / max(tot['covered'], 1):.2f}, bbox tests per "
                  f"covered pixel {tot['bbox tests'] / max(tot['covered'], 1):.2f}")
            if model:
                print("    " + ", ".join(f"{key} {val:.3f}" for key, val in model.items()))


if __name__ == "__main__":
    main()
