"""The working tree against a baseline commit, side by side on this machine, interleaved.

    python benchmarks/compare.py                       # against df7b774, every part
    python benchmarks/compare.py --base HEAD~3 --rounds 9 --only render,mb
    python benchmarks/compare.py --quick               # a short check that every part runs

The baseline's files are exported (``git archive REV``) into a temporary folder. Each side runs
in its own long-lived worker process (this file with ``--serve``), with ``PYTHONPATH`` set to
its tree, so both use the same venv and packages and differ only in mbnav's code. The driver
asks the two workers in turn (A B A B ... ``--rounds`` rounds, after one untimed warm-up call
each) and prints the median of each side's rounds and the ratio new / base: under 1 is faster.
A worker waits for its next request while the other one is timed, so the two never run at once.

Parts (``--only``):

* ``render``: ``Simulation.render_at`` at the paper route's training poses in the textured
  apartment and at the tussock route's (``route=tussock_east``) in ``world=tussocks``. The poses
  come from the working tree and both sides render the same ones.
* ``mb``: ``MushroomBody.novelty`` of a left/right pair of route views against the 25 stored
  views: FlyHash κ = 0.05 and LSH, each at 32,000 and 8000 KCs. The views come from the working
  tree; both sides get the same.
* ``step``: one closed-loop test run (:func:`mbnav.nav.run_trial`, no noise) of FlyHash κ = 0.05
  at 32,000 KCs with stored memory on the paper route in the textured apartment and on the tussock
  route in the tussock field; CPU per control period, the learning of the 25 views included.
* ``slice``: ``python -m mbnav.run -m experiment=paper_fig3`` with a few jobs and trials
  (``--slice``, default ``trials=3 encoder.n_kc=32000``: FlyHash at three κ, LSH and perfect
  memory, 5 jobs on the joblib launcher), run as a subprocess in each tree into a fresh folder,
  wall time of the whole command. One untimed slice per side first fills the training-view cache.

In-process parts are timed in this thread's CPU time (``time.thread_time``): a shared machine's
waits for a core are left out; the slice is wall time. Only stable public entry points present in
both trees are called (``mbnav.sim.Simulation``, ``mbnav.models``' classes, ``mbnav.nav``'s
``train`` and ``run_trial``, ``compose``/``build_model`` from ``mbnav.experiment`` or, in older
trees, ``mbnav.run``); a part that a tree cannot run is reported as missing for that side, with
its error, and the other parts go on. ``--json PATH`` also writes every round's numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

#: The baseline of the speed targets (the commit they are ratios against).
DEFAULT_BASE = "df7b774"
ROOT = Path(__file__).resolve().parents[1]
PARTS = ("render", "mb", "step", "slice")
DEFAULT_SLICE = "trials=3 encoder.n_kc=32000"
MB_MODELS = (("FlyHash κ=0.05", "flyhash", 32000), ("LSH", "lsh", 32000),
             ("FlyHash κ=0.05", "flyhash", 8000), ("LSH", "lsh", 8000))
WORLDS = (("apartment_textured", "paper"), ("tussocks", "tussock_east"))


def fail(key: str, value, allowed: str) -> SystemExit:
    return SystemExit(f"compare.py: error: {key}={value} is invalid: must be {allowed}")


# ---- the worker: runs inside one tree ------------------------------------------------------------

class Worker:
    """One tree's side: builds what a request needs once, then times it on request."""

    def __init__(self):
        import cv2
        import torch

        torch.set_num_threads(1)
        cv2.setNumThreads(1)
        try:
            from mbnav.experiment import build_model, compose
        except ImportError:          # trees before mbnav.experiment
            from mbnav.run import build_model, compose
        self.compose, self.build_model = compose, build_model
        self.sims, self.trainings, self.models = {}, {}, {}

    # -- set-up, cached
    def _cfg(self, world: str, route: str, extra=()):
        return self.compose([f"world={world}", f"route={route}", *extra])

    def sim(self, world: str):
        if world not in self.sims:
            from mbnav.sim import Simulation

            self.sims[world] = Simulation(0, world=world)
        return self.sims[world]

    def training(self, world: str, route: str):
        key = (world, route)
        if key not in self.trainings:
            from mbnav.nav import Vision, get_route, train

            cfg = self._cfg(world, route)
            vision = Vision()
            try:
                r = get_route(route)
            except (KeyError, ValueError):   # a planned route: the tree's own resolver
                r = _planned_route(cfg)
            self.trainings[key] = (train(self.sim(world), r, vision), vision, cfg)
        return self.trainings[key]

    def model(self, kind: str, n_kc: int):
        key = (kind, n_kc)
        if key not in self.models:
            over = [f"encoder={kind}", f"encoder.n_kc={n_kc}"]
            if kind == "flyhash":
                over.append("encoder.kappa=0.05")
            self.models[key] = self.build_model(self.compose(over), 726, seed=0)
        return self.models[key]

    # -- requests
    def info(self, req):
        import torch

        import mbnav

        return {"mbnav": mbnav.__file__, "torch": torch.__version__, "pid": os.getpid()}

    def poses(self, req):
        training, _, _ = self.training(req["world"], req["route"])
        return {"poses": training.path[:: req.get("every", 3), 1:4].tolist()}

    def views(self, req):
        training, _, _ = self.training("apartment_textured", "paper")
        return {"views": training.views.tolist()}

    def render(self, req):
        sim = self.sim(req["world"])
        poses = [tuple(q) for q in req["poses"]]
        t0 = time.thread_time()
        for q in poses:
            sim.render_at(*q)
        return {"value": (time.thread_time() - t0) / len(poses) * 1e3, "unit": "ms"}

    def mb(self, req):
        import numpy as np

        views = np.asarray(req["views"], dtype=np.uint8)
        model = self.model(req["kind"], req["n_kc"])
        if req.get("fresh", True):
            model.reset()
            model.learn(views)
        pairs = [np.ascontiguousarray(views[[i, (i + 7) % len(views)]]) for i in range(len(views))]
        calls = req["calls"]
        t0 = time.thread_time()
        for i in range(calls):
            model.novelty(pairs[i % len(pairs)])
        return {"value": (time.thread_time() - t0) / calls * 1e6, "unit": "µs"}

    def step(self, req):
        from mbnav.nav import run_trial

        training, vision, cfg = self.training(req["world"], req["route"])
        model = self.model("flyhash", req["n_kc"])
        v_test = cfg.trial.v_test if cfg.trial.get("v_test") is not None else \
            0.4 * training.route.speed()
        t0 = time.thread_time()
        res = run_trial(self.sim(req["world"]), model, training, vision=vision,
                        v_test=float(v_test), alpha=float(cfg.steering.alpha))
        cpu = time.thread_time() - t0
        steps = len(res.v)
        return {"value": cpu / steps * 1e3, "unit": "ms", "steps": steps,
                "final_distance": float(res.summary()["final_distance"])}


def _planned_route(cfg):
    try:
        from mbnav.experiment.build import build_route
        return build_route(cfg)
    except ImportError:
        from mbnav.run import _route
        return _route(cfg)


def serve() -> None:
    """Answer one JSON request a line on stdin with one JSON line on stdout."""
    out = sys.stdout
    sys.stdout = sys.stderr            # library prints must not mix with the answers
    worker = None
    for line in sys.stdin:
        req = json.loads(line)
        try:
            if worker is None:
                worker = Worker()
            ans = {"ok": True, **getattr(worker, req["cmd"])(req)}
        except Exception as err:        # reported to the driver, which marks the part missing
            ans = {"ok": False, "error": f"{type(err).__name__}: {err}",
                   "trace": traceback.format_exc(limit=4)}
        out.write(json.dumps(ans) + "\n")
        out.flush()


# ---- the driver --------------------------------------------------------------------------------

class Side:
    def __init__(self, name: str, tree: Path, scratch: Path):
        self.name, self.tree = name, tree
        env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1",
               "MKL_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}
        self.env = env
        self.log = open(scratch / f"worker_{name}.log", "w")
        self.proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--serve"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=self.log, text=True, cwd=scratch, env=env)

    def ask(self, **req) -> dict:
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            return {"ok": False, "error": f"worker exited (see {self.log.name})"}
        return json.loads(line)

    def close(self) -> None:
        if self.log.closed:
            return
        if self.proc.poll() is None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        self.log.close()


def machine() -> str:
    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    return f"{model}, {os.cpu_count()} cores ({usable} usable)"


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def export_tree(rev: str, dest: Path) -> str:
    """``git archive rev`` unpacked into ``dest``; returns the commit's short hash and subject."""
    try:
        sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", f"{rev}^{{commit}}"],
                             check=True, capture_output=True, text=True).stdout.strip()
    except subprocess.CalledProcessError:
        raise fail("--base", rev, "a commit of this repository") from None
    dest.mkdir(parents=True)
    archive = subprocess.Popen(["git", "-C", str(ROOT), "archive", sha], stdout=subprocess.PIPE)
    subprocess.run(["tar", "-x", "-C", str(dest)], stdin=archive.stdout, check=True)
    if archive.wait() != 0:
        raise SystemExit(f"compare.py: error: git archive {sha} failed")
    subject = subprocess.run(["git", "-C", str(ROOT), "log", "-1", "--format=%s", sha],
                             capture_output=True, text=True).stdout.strip()
    return f"{sha} ({subject[:60]})"


def interleave(sides: list[Side], rounds: int, req: dict, results: dict, label: str,
               errors: dict) -> None:
    """One untimed call per side, then ``rounds`` rounds of A then B (B then A on odd rounds,
    so neither side always goes first); each side's values go to results[label][side]."""
    alive = []
    for s in sides:
        ans = s.ask(**req)
        if ans["ok"]:
            alive.append(s)
        else:
            errors[(label, s.name)] = ans["error"]
    results[label] = {s.name: [] for s in sides}
    for r in range(rounds):
        for s in (alive if r % 2 == 0 else alive[::-1]):
            ans = s.ask(**req)
            if ans["ok"]:
                results[label][s.name].append(ans["value"])
                results.setdefault("_unit", {})[label] = ans["unit"]
            else:
                errors[(label, s.name)] = ans["error"]
    print(f"  {label}: done (load {load()})", file=sys.stderr, flush=True)


def run_slice(side: Side, args: list[str], folder: Path, cache: Path) -> float | str:
    cmd = [sys.executable, "-m", "mbnav.run", "-m", "experiment=paper_fig3", *args,
           f"hydra.sweep.dir={folder}", f"cache_dir={cache}"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=folder.parent, env=side.env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    (folder.parent / f"{folder.name}.log").write_text(proc.stdout + proc.stderr)
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["no output"]
        return f"exit {proc.returncode}: {tail[0]}"
    return wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default=DEFAULT_BASE,
                    help=f"baseline commit (default {DEFAULT_BASE})")
    ap.add_argument("--rounds", type=int, default=None,
                    help="timed rounds per side (default 7; 3 with --quick; slice: 2, 1)")
    ap.add_argument("--only", default=",".join(PARTS),
                    help=f"comma-separated parts of {','.join(PARTS)}")
    ap.add_argument("--quick", action="store_true",
                    help="3 rounds, fewer calls, 8000 KCs only, a one-trial slice")
    ap.add_argument("--smoke", action="store_true",
                    help="tiny sizes (one round, 500 KCs, a one-trial slice): checks that it runs")
    ap.add_argument("--slice", default=None,
                    help=f"overrides of the protocol slice (default '{DEFAULT_SLICE}')")
    ap.add_argument("--json", default=None, help="also write every round's numbers here")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.serve:
        serve()
        return 0
    only = [x.strip() for x in a.only.split(",") if x.strip()]
    bad = [x for x in only if x not in PARTS]
    if bad or not only:
        raise fail("--only", a.only, f"a comma-separated list of {', '.join(PARTS)}")
    if a.rounds is not None and a.rounds < 1:
        raise fail("--rounds", a.rounds, "an integer >= 1")
    rounds = a.rounds or (1 if a.smoke else 3 if a.quick else 7)
    slice_rounds = a.rounds or (1 if a.quick or a.smoke else 2)
    quick_slice = "trials=1 encoder.n_kc=250" if a.smoke else "trials=1 encoder.n_kc=1000"
    slice_args = (a.slice if a.slice is not None else
                  quick_slice if a.quick or a.smoke else DEFAULT_SLICE).split()
    small = 500 if a.smoke else 8000 if a.quick else None     # the only N_KC timed

    def known(rev: str) -> bool:
        return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--verify", "--quiet",
                               f"{rev}^{{commit}}"], capture_output=True).returncode == 0

    if a.smoke and a.base == DEFAULT_BASE and not known(a.base) and known("HEAD"):
        # a shallow clone (CI) lacks the default baseline; the smoke run checks code paths only
        print(f"compare.py: {a.base} is not in this clone; --smoke compares HEAD instead")
        a.base = "HEAD"
    if not known(a.base):
        raise fail("--base", a.base, "a commit of this repository")
    scratch = Path(tempfile.mkdtemp(prefix="mbnav_compare_"))
    base_desc = export_tree(a.base, scratch / "base")
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--", "mbnav",
                            "conf", "hydra_plugins"], capture_output=True, text=True).stdout
    new_desc = f"working tree at {head}" + (" with uncommitted changes" if dirty.strip() else "")
    print(f"machine: {machine()}; load average before: {load()}")
    print(f"base: {base_desc}\nnew:  {new_desc}\n")
    sides = [Side("base", scratch / "base", scratch), Side("new", ROOT, scratch)]
    results: dict = {}
    errors: dict = {}
    notes: list[str] = []
    try:
        for s in sides:
            ans = s.ask(cmd="info")
            if not ans["ok"]:
                raise SystemExit(f"compare.py: error: the {s.name} worker cannot start: "
                                 f"{ans['error']}")
            if not ans["mbnav"].startswith(str(s.tree)):
                raise SystemExit(f"compare.py: error: the {s.name} worker imported "
                                 f"{ans['mbnav']}, not its tree {s.tree}")
        new = sides[1]
        if "render" in only:
            for world, route in WORLDS:
                p = new.ask(cmd="poses", world=world, route=route)
                if not p["ok"]:
                    errors[(f"render {world}", "new")] = p["error"]
                    continue
                poses = p["poses"][::5] if a.smoke else p["poses"]
                notes.append(f"render {world}: {len(poses)} poses of route={route}")
                interleave(sides, rounds, dict(cmd="render", world=world, poses=poses),
                           results, f"render, {world} ({route})", errors)
        if "mb" in only:
            v = new.ask(cmd="views")
            if v["ok"]:
                models = MB_MODELS if small is None else \
                    dict.fromkeys((name, kind, small) for name, kind, _ in MB_MODELS)
                for name, kind, n_kc in models:
                    calls = (3 if kind == "lsh" else 20) if small else \
                        (10 if kind == "lsh" else 100)
                    interleave(sides, rounds, dict(cmd="mb", kind=kind, n_kc=n_kc,
                                                   views=v["views"], calls=calls),
                               results, f"MB step, {name} N_KC={n_kc}", errors)
            else:
                errors[("MB step", "new")] = v["error"]
        if "step" in only:
            n_kc = small or 32000
            for world, route in WORLDS:
                interleave(sides, rounds, dict(cmd="step", world=world, route=route, n_kc=n_kc),
                           results, f"closed-loop step, FlyHash κ=0.05 N_KC={n_kc}, {world}",
                           errors)
        if "slice" in only:
            for s in sides:         # the in-process workers' memory is not needed any more
                s.close()
            label = f"protocol slice: paper_fig3 {' '.join(slice_args)} (wall)"
            results[label] = {"base": [], "new": []}
            results.setdefault("_unit", {})[label] = "s"
            for r in range(0 if a.smoke else -1, slice_rounds):   # -1: untimed, fills caches
                for s in (sides if r % 2 == 0 else sides[::-1]):
                    folder = scratch / f"slice_{s.name}_{r + 1}"
                    warm = [x for x in slice_args if not x.startswith("trials=")] + ["trials=1"]
                    out = run_slice(s, slice_args if r >= 0 else warm, folder,
                                    scratch / f"cache_{s.name}")
                    if isinstance(out, str):
                        errors[(label, s.name)] = f"{out} (log: {folder}.log)"
                    elif r >= 0:
                        results[label][s.name].append(out)
                    shutil.rmtree(folder, ignore_errors=True)
                print(f"  slice round {r + 1}: done (load {load()})", file=sys.stderr,
                      flush=True)
    finally:
        for s in sides:
            s.close()
    print_table(results, errors, rounds, slice_rounds)
    for n in notes:
        print(f"- {n}")
    print(f"\nload average after: {load()}")
    if a.json:
        from mbnav.io import atomic_write_json

        atomic_write_json(a.json, {"machine": machine(), "base": base_desc, "new": new_desc,
                                   "rounds": {k: v for k, v in results.items() if k != "_unit"},
                                   "units": results.get("_unit", {}),
                                   "errors": {f"{k[0]} [{k[1]}]": v for k, v in errors.items()}})
    if a.keep:
        print(f"temporary folder kept: {scratch}")
    else:
        shutil.rmtree(scratch, ignore_errors=True)
    return 1 if errors else 0


def print_table(results: dict, errors: dict, rounds: int, slice_rounds: int) -> None:
    units = results.get("_unit", {})
    sliced = any(k.startswith("protocol slice") for k in results)
    print(f"\nmedians of interleaved rounds ({rounds} a side"
          + (f"; slice {slice_rounds}" if sliced else "") + "); CPU time of this thread"
          + (" except the slice" if sliced else "") + "; new / base under 1 is faster\n")
    print("| part | unit | base | new | new / base | base range | new range |")
    print("|---|---|---|---|---|---|---|")
    med = {}
    for label, sides in results.items():
        if label == "_unit":
            continue
        cells = []
        for name in ("base", "new"):
            vals = sides.get(name, [])
            med[(label, name)] = statistics.median(vals) if vals else None
            cells.append(f"{med[(label, name)]:.4g}" if vals else "missing")
        b, n = med[(label, "base")], med[(label, "new")]
        ratio = f"**{n / b:.3f}**" if b and n else "—"
        rng = [f"{min(v):.4g}–{max(v):.4g}" if (v := sides.get(x)) else "—"
               for x in ("base", "new")]
        print(f"| {label} | {units.get(label, '')} | {cells[0]} | {cells[1]} | {ratio} "
              f"| {rng[0]} | {rng[1]} |")
    steps = [k for k in med if k[0].startswith("closed-loop step")]
    apt = {k[1]: med[k] for k in steps if "apartment_textured" in k[0]}
    tus = {k[1]: med[k] for k in steps if "tussocks" in k[0]}
    for name in ("base", "new"):
        if apt.get(name) and tus.get(name):
            print(f"\n{name}: tussock step / apartment step = {tus[name] / apt[name]:.2f}",
                  end="")
    if errors:
        print("\n\nnot timed:")
        for (label, side), err in errors.items():
            print(f"- {label} [{side}]: {err}")
    print()


if __name__ == "__main__":
    sys.exit(main())
