"""How busy a sweep kept its workers: job start and end times, and the same jobs in other orders.

    python benchmarks/bench_protocol.py outputs/multirun/paper_fig3        # a finished sweep
    python benchmarks/bench_protocol.py --run                               # run a slice both ways
    python benchmarks/bench_protocol.py --run --overrides "trials=3 encoder.n_kc=8000,32000"

A job's start is when Hydra wrote its ``.hydra/`` files (before the job's own code runs), its end
the last file written under its folder (the figures, after ``summary.json``). With W workers and
a makespan T from the first start to the last end, the busy fraction is the jobs' summed wall
time over W·T; the jobs are laid onto W workers by their start times, so the table also gives
each worker's idle tail before T (a straggler shows as one worker busy alone at the end).

Each sweep's jobs are then scheduled again, on paper, from their measured durations, in four
orders: the grids' order (``hydra.sweeper.order=given``), the order the sweep really used (its
``hydra.job.num``), decreasing :func:`hydra_plugins.mbnav_sweeper.estimated_cost` of each job's
overrides composed by this tree (``longest_first`` as it would order them today), and
decreasing measured duration (the best any fixed order can do by list scheduling). Workers
take the next job as they free up, first in first out, as joblib's loky backend does. The
durations were measured in one order, so a re-scheduled order leaves out how the jobs' sharing
of the machine would change (two large LSH jobs read memory side by side).

``--run`` runs ``python -m mbnav.run -m experiment=paper_fig3 <overrides>`` with
``hydra.sweeper.order=given`` and ``longest_first``, alternated (``--rounds`` each), each into a
fresh folder on this machine's cores, then analyses both. Its default slice (trials=3 at 8000 and
32,000 KCs: 9 jobs) puts the 32,000-KC LSH job last in the grids' order.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from omegaconf import OmegaConf

DEFAULT_SLICE = "trials=3 encoder.n_kc=8000,32000"


@dataclass
class Job:
    folder: Path
    num: int
    overrides: tuple[str, ...]
    start: float
    end: float
    cost: float | None

    @property
    def duration(self) -> float:
        return self.end - self.start

    @property
    def name(self) -> str:
        return ",".join(o for o in self.overrides
                        if not o.startswith(("experiment=", "trials=", "cache_dir=", "hydra.")))


def read_jobs(sweep: Path) -> list[Job]:
    """Every finished job folder of ``sweep`` (one with ``.hydra/`` and ``summary.json``)."""
    from hydra_plugins.mbnav_sweeper import estimated_cost

    jobs = []
    for hydra_dir in sorted(sweep.glob("*/.hydra")):
        folder = hydra_dir.parent
        if not (folder / "summary.json").is_file():
            continue
        start = min(f.stat().st_mtime for f in hydra_dir.iterdir())
        end = max(f.stat().st_mtime for f in folder.rglob("*") if f.is_file())
        hydra = OmegaConf.load(hydra_dir / "hydra.yaml").hydra
        overrides = tuple(OmegaConf.load(hydra_dir / "overrides.yaml"))
        cost = job_cost(overrides, hydra_dir / "config.yaml", estimated_cost)
        jobs.append(Job(folder, int(hydra.job.num), overrides, start, end, cost))
    if not jobs:
        raise SystemExit(f"bench_protocol.py: error: sweep={sweep} is invalid: must be a sweep "
                         "folder with finished job folders (.hydra/ and summary.json)")
    return jobs


def job_cost(overrides: tuple[str, ...], recorded: Path, estimated_cost) -> float | None:
    """Today's estimate of a job: its overrides composed by this tree (as the sweeper does), or
    else the config it recorded; None where neither can be estimated."""
    from mbnav.experiment import compose

    for load in (lambda: compose(list(overrides)), lambda: OmegaConf.load(recorded)):
        try:
            return estimated_cost(load())
        except Exception:        # an override this tree does not know; a config without a key
            continue
    return None


def lay_onto_workers(jobs: list[Job], workers: int) -> list[list[Job]]:
    """The jobs by start time onto ``workers`` lanes, each to the lane that freed up last before
    its start (joblib's free worker); a job that starts while all lanes are busy (clock skew of
    a file's time) goes to the lane that frees first."""
    lanes: list[list[Job]] = [[] for _ in range(workers)]
    for job in sorted(jobs, key=lambda j: j.start):
        free = [w for w in range(workers) if not lanes[w] or lanes[w][-1].end <= job.start + 1.0]
        pick = (max(free, key=lambda w: lanes[w][-1].end if lanes[w] else -1.0) if free else
                min(range(workers), key=lambda w: lanes[w][-1].end))
        lanes[pick].append(job)
    return lanes


def concurrency(jobs: list[Job]) -> int:
    events = sorted([(j.start, 1) for j in jobs] + [(j.end, -1) for j in jobs])
    now = peak = 0
    for _, d in events:
        now += d
        peak = max(peak, now)
    return peak


def list_schedule(durations: list[float], workers: int) -> tuple[float, float]:
    """(makespan, busy fraction) of the durations in this order, each to the first free worker."""
    free = [0.0] * workers
    for d in durations:
        w = min(range(workers), key=free.__getitem__)
        free[w] += d
    makespan = max(free)
    return makespan, sum(durations) / (workers * makespan)


def given_order(sweep: Path, jobs: list[Job]) -> list[Job] | None:
    """The jobs in the grids' order (``hydra.sweeper.order=given``), from the sweep's
    ``multirun.yaml``; None where it cannot be rebuilt."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from hydra_plugins.mbnav_sweeper import GridsSweeper

    try:
        cfg = OmegaConf.load(sweep / "multirun.yaml")
        sweeper = GridsSweeper(grids=OmegaConf.to_container(cfg.hydra.sweeper.grids),
                               order="given")
        overrides = OverridesParser.create().parse_overrides(list(cfg.hydra.overrides.task))
        order = sweeper._jobs(overrides)
    except Exception:
        return None
    by_set = {frozenset(j.overrides): j for j in jobs}
    out = [by_set.get(frozenset(o)) for o in order]
    return out if all(out) and len(out) == len(jobs) else None


def analyse(sweep: Path, workers: int | None = None, show_jobs: bool = True) -> dict:
    jobs = read_jobs(sweep)
    w = workers or concurrency(jobs)
    t0 = min(j.start for j in jobs)
    makespan = max(j.end for j in jobs) - t0
    busy = sum(j.duration for j in jobs) / (w * makespan)
    lanes = lay_onto_workers(jobs, w)
    tails = sorted(makespan - (lane[-1].end - t0) if lane else makespan for lane in lanes)
    occupied = 1.0 - sum(tails) / (w * makespan)
    gaps = [b.start - a.end for lane in lanes for a, b in zip(lane, lane[1:], strict=False)]
    gap = statistics.mean(gaps) if gaps else 0.0
    print(f"\n## {sweep}\n\n{len(jobs)} jobs on {w} workers: makespan {makespan:.1f} s, jobs' "
          f"summed wall {sum(j.duration for j in jobs):.1f} s, **busy {100 * busy:.1f}%** "
          f"(inside jobs); the launcher's gap between one job's end and a worker's next start "
          f"{gap:.1f} s on average; idle tail of each worker before the end: "
          + ", ".join(f"{t:.1f} s" for t in tails)
          + f", so workers held until their last job ended: {100 * occupied:.1f}%")
    if show_jobs:
        print("\n| job num | job | start (s) | end (s) | wall (s) | estimated cost |")
        print("|---|---|---|---|---|---|")
        for j in sorted(jobs, key=lambda j: j.start):
            cost = f"{j.cost:.4g}" if j.cost is not None else "—"
            print(f"| {j.num} | {j.name} | {j.start - t0:.1f} | {j.end - t0:.1f} "
                  f"| {j.duration:.1f} | {cost} |")
    orders = {"recorded (hydra.job.num)": sorted(jobs, key=lambda j: j.num)}
    given = given_order(sweep, jobs)
    if given is not None:
        orders["given (the grids' order)"] = given
    if all(j.cost is not None for j in jobs):
        base = given or orders["recorded (hydra.job.num)"]
        orders["longest_first (estimated_cost)"] = sorted(base, key=lambda j: -j.cost)
    orders["by measured duration (best fixed order)"] = sorted(jobs, key=lambda j: -j.duration)
    print(f"\nthe same measured durations scheduled in each order on {w} workers:\n")
    print("| order | makespan (s) | busy |")
    print("|---|---|---|")
    sim = {}
    for name, order in orders.items():
        ms, b = list_schedule([j.duration for j in order], w)
        sim[name] = (ms, b)
        print(f"| {name} | {ms:.1f} | {100 * b:.1f}% |")
    longest = max(jobs, key=lambda j: j.duration)
    rank = sorted(jobs, key=lambda j: j.start).index(longest)
    print(f"\nlongest job: {longest.name} ({longest.duration:.1f} s), started {rank + 1} of "
          f"{len(jobs)}")
    return {"makespan": makespan, "busy": busy, "occupied": occupied, "gap": gap, "workers": w,
            "tails": tails, "simulated": sim}


def run_both(overrides: list[str], rounds: int, keep: bool, warm_up: bool = True) -> None:
    scratch = Path(tempfile.mkdtemp(prefix="mbnav_protocol_"))
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(root)}
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    results: dict[str, list] = {"given": [], "longest_first": []}
    cache = scratch / "cache"
    warm = [o for o in overrides if not o.startswith("trials=")] + ["trials=1"]
    for r in range(-1 if warm_up else 0, rounds):   # -1: untimed, fills the view cache
        for order in (("given",) if r < 0 else ("given", "longest_first") if r % 2 == 0 else
                      ("longest_first", "given")):
            folder = scratch / f"{order}_{r + 1}"
            cmd = [sys.executable, "-m", "mbnav.run", "-m", "experiment=paper_fig3",
                   *(overrides if r >= 0 else warm), f"hydra.sweeper.order={order}",
                   f"hydra.sweep.dir={folder}", f"cache_dir={cache}"]
            t = time.perf_counter()
            proc = subprocess.run(cmd, cwd=scratch, env=env, capture_output=True, text=True)
            wall = time.perf_counter() - t
            if proc.returncode != 0:
                raise SystemExit(f"bench_protocol.py: error: {' '.join(cmd)} exited "
                                 f"{proc.returncode}: {(proc.stderr or proc.stdout)[-2000:]}")
            if r >= 0:
                print(f"\n### order={order}, round {r + 1}: command wall {wall:.1f} s")
                results[order].append((wall, analyse(folder)))
    print("\n## both orders\n")
    print("| order | command wall (s) | makespan (s) | busy inside jobs | workers held "
          "| idle tails (s) |")
    print("|---|---|---|---|---|---|")
    for order, rs in results.items():
        def med(key, rs=rs):
            return statistics.median(a[key] for _, a in rs)
        walls = statistics.median(w for w, _ in rs)
        tails = ", ".join(f"{t:.1f}" for t in rs[len(rs) // 2][1]["tails"])
        print(f"| {order} | {walls:.1f} | {med('makespan'):.1f} | {100 * med('busy'):.1f}% "
              f"| {100 * med('occupied'):.1f}% | {tails} |")
    print(f"\nload average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if keep:
        print(f"folders kept: {scratch}")
    else:
        import shutil

        shutil.rmtree(scratch, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweeps", nargs="*", type=Path, help="finished sweep folders to analyse")
    ap.add_argument("--workers", type=int, default=None,
                    help="workers the sweep ran on (default: the most jobs seen running at once)")
    ap.add_argument("--run", action="store_true", help="run a slice with both orders")
    ap.add_argument("--overrides", default=DEFAULT_SLICE,
                    help=f"the slice's overrides with --run (default '{DEFAULT_SLICE}')")
    ap.add_argument("--rounds", type=int, default=1, help="runs of each order with --run")
    ap.add_argument("--keep", action="store_true", help="keep --run's folders")
    ap.add_argument("--smoke", action="store_true",
                    help="tiny sizes: --run with trials=1 encoder.n_kc=250, one round, no warm-up")
    a = ap.parse_args(argv)
    if a.workers is not None and a.workers < 1:
        raise SystemExit(f"bench_protocol.py: error: --workers={a.workers} is invalid: must be "
                         "an integer >= 1")
    if a.rounds < 1:
        raise SystemExit(f"bench_protocol.py: error: --rounds={a.rounds} is invalid: must be "
                         "an integer >= 1")
    if a.smoke:
        a.run, a.overrides, a.rounds = True, "trials=1 encoder.n_kc=250", 1
    if not a.sweeps and not a.run:
        ap.error("give a sweep folder or --run")
    for sweep in a.sweeps:
        analyse(sweep, a.workers)
    if a.run:
        run_both(a.overrides.split(), a.rounds, a.keep, warm_up=not a.smoke)
    return 0


if __name__ == "__main__":
    sys.exit(main())
