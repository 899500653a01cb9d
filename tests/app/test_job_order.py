"""benchmarks/bench_protocol.py: a sweep's job times read from its folders, the workers' busy
fraction, and the same jobs scheduled in the grids' order and longest first; benchmarks/compare.py's
bad input. Fast: the sweep folders here are written by the test with set file times."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

ROOT = next(p for p in Path(__file__).resolve().parents if (p / "pyproject.toml").is_file())


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module          # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


bp = _load("bench_protocol")

GRIDS = [{"encoder": "flyhash", "encoder.n_kc": [250, 500]},
         {"encoder": "lsh", "encoder.n_kc": [32000]}]
TASK = ["experiment=x", "trials=2"]


def _job(sweep: Path, num: int, overrides: list[str], start: float, end: float,
         encoder: dict) -> None:
    """A finished job folder as Hydra and mbnav.run leave it, its files dated start and end."""
    folder = sweep / ",".join(o for o in overrides if not o.startswith(("experiment", "trials")))
    hydra = folder / ".hydra"
    hydra.mkdir(parents=True)
    OmegaConf.save(OmegaConf.create({"hydra": {"job": {"num": num}}}), hydra / "hydra.yaml")
    OmegaConf.save(OmegaConf.create(overrides), hydra / "overrides.yaml")
    OmegaConf.save(OmegaConf.create({"encoder": encoder, "trials": 2,
                                     "vision": {"size": 33, "field_width": 22}}),
                   hydra / "config.yaml")
    for f in hydra.iterdir():
        os.utime(f, (start, start))
    (folder / "summary.json").write_text("{}")
    os.utime(folder / "summary.json", (end - 1, end - 1))
    (folder / "trajectories.png").write_bytes(b"")
    os.utime(folder / "trajectories.png", (end, end))


def _sweep(tmp_path: Path, order: str) -> Path:
    """Three jobs on 2 workers: two FlyHash jobs of 10 s and an LSH job of 100 s, started in the
    grids' order (the LSH job last: a straggler) or longest first."""
    sweep = tmp_path / order
    sweep.mkdir()
    OmegaConf.save(OmegaConf.create({"hydra": {"sweeper": {"grids": GRIDS},
                                               "overrides": {"task": TASK}}}),
                   sweep / "multirun.yaml")
    fh = {"_target_": "mbnav.models.FlyHash", "fan_in": 10.0}
    lsh = {"_target_": "mbnav.models.LSH"}
    t = 1.0e9
    a = ["encoder=flyhash", "encoder.n_kc=250", *TASK]
    b = ["encoder=flyhash", "encoder.n_kc=500", *TASK]
    c = ["encoder=lsh", "encoder.n_kc=32000", *TASK]
    if order == "given":
        _job(sweep, 0, a, t, t + 10, {**fh, "n_kc": 250})
        _job(sweep, 1, b, t, t + 10, {**fh, "n_kc": 500})
        _job(sweep, 2, c, t + 10, t + 110, {**lsh, "n_kc": 32000})
    else:
        _job(sweep, 0, c, t, t + 100, {**lsh, "n_kc": 32000})
        _job(sweep, 1, a, t, t + 10, {**fh, "n_kc": 250})
        _job(sweep, 2, b, t + 10, t + 20, {**fh, "n_kc": 500})
    return sweep


def test_read_jobs_gives_each_jobs_start_end_number_and_estimate(tmp_path):
    jobs = {j.name: j for j in bp.read_jobs(_sweep(tmp_path, "given"))}
    lsh = jobs["encoder=lsh,encoder.n_kc=32000"]
    assert lsh.num == 2 and lsh.duration == pytest.approx(100.0)
    assert jobs["encoder=flyhash,encoder.n_kc=250"].duration == pytest.approx(10.0)
    assert lsh.cost > jobs["encoder=flyhash,encoder.n_kc=500"].cost > \
        jobs["encoder=flyhash,encoder.n_kc=250"].cost


def test_busy_fraction_and_tail_of_a_straggler_and_of_longest_first(tmp_path, capsys):
    given = bp.analyse(_sweep(tmp_path, "given"))
    assert given["workers"] == 2
    assert given["makespan"] == pytest.approx(110.0)
    assert given["busy"] == pytest.approx(120 / 220)
    assert given["tails"] == pytest.approx([0.0, 100.0])       # one worker alone at the end
    assert given["occupied"] == pytest.approx(120 / 220) and given["gap"] == pytest.approx(0.0)
    lpt = bp.analyse(_sweep(tmp_path, "longest_first"))
    assert lpt["makespan"] == pytest.approx(100.0)
    assert lpt["busy"] == pytest.approx(120 / 200)
    assert lpt["tails"] == pytest.approx([0.0, 80.0])
    assert lpt["occupied"] == pytest.approx(120 / 200)
    sim = given["simulated"]      # the grids' order rebuilt from multirun.yaml; LPT by estimate
    assert sim["given (the grids' order)"] == pytest.approx((110.0, 120 / 220))
    assert sim["longest_first (estimated_cost)"] == pytest.approx((100.0, 0.6))
    assert sim["by measured duration (best fixed order)"] == pytest.approx((100.0, 0.6))
    assert "busy 54.5%" in capsys.readouterr().out


def test_given_order_is_the_grids_order(tmp_path):
    sweep = _sweep(tmp_path, "longest_first")
    order = bp.given_order(sweep, bp.read_jobs(sweep))
    assert [j.name for j in order] == ["encoder=flyhash,encoder.n_kc=250",
                                       "encoder=flyhash,encoder.n_kc=500",
                                       "encoder=lsh,encoder.n_kc=32000"]


def test_list_schedule_takes_the_first_free_worker():
    assert bp.list_schedule([3, 3, 3, 3], 2) == (6, 1.0)
    assert bp.list_schedule([1, 1, 4], 2) == (5, 0.6)
    assert bp.list_schedule([4, 1, 1], 2) == (4, 0.75)
    assert bp.list_schedule([5], 3) == pytest.approx((5, 1 / 3))


def test_an_empty_folder_is_refused_in_one_line(tmp_path):
    with pytest.raises(SystemExit, match=r"sweep=.* is invalid: must be a sweep folder"):
        bp.read_jobs(tmp_path)


@pytest.mark.parametrize("args, line", [
    (["--only", "render,gpu"], "--only=render,gpu is invalid: must be a comma-separated list "
                               "of render, mb, step, slice"),
    (["--rounds", "0"], "--rounds=0 is invalid: must be an integer >= 1"),
    (["--base", "no-such-rev"], "--base=no-such-rev is invalid: must be a commit of this "
                                "repository"),
])
def test_compare_bad_input_is_one_line(args, line):
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "compare.py"), *args],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and out.stderr.strip() == f"compare.py: error: {line}"


def _composed(*overrides: str):
    from mbnav.experiment import compose

    return compose(["trials=10", *overrides])


def test_a_scanning_policy_costs_its_extra_renders():
    """readout=mbon_scan (steering=scan: 7 headings every 5 periods) is estimated dearer than
    the same MBON steered laterally, by 7/5 of a render and an encoding a step, and dearer than
    stored memory at 16 times its KCs; a scan every period dearer still."""
    from hydra_plugins.mbnav_sweeper import RENDER_MS, estimated_cost

    fly = ("encoder=flyhash", "encoder.kappa=0.05")
    scan = estimated_cost(_composed(*fly, "encoder.n_kc=1000", "readout=mbon_scan"))
    lateral = estimated_cost(_composed(*fly, "encoder.n_kc=1000", "readout=mbon"))
    encode = 1.0e-6 * 10 * 1000
    assert scan - lateral == pytest.approx(10 * 7 / 5 * (RENDER_MS + encode))
    assert scan > estimated_cost(_composed(*fly, "encoder.n_kc=16000", "readout=memory"))
    every = estimated_cost(_composed(*fly, "encoder.n_kc=1000", "readout=mbon_scan",
                                     "steering.every=1"))
    assert every > scan


def test_the_tussock_field_is_dearer_than_the_apartment():
    from hydra_plugins.mbnav_sweeper import estimated_cost

    apartment = estimated_cost(_composed("encoder=perfect"))
    tussocks = estimated_cost(_composed("encoder=perfect", "world=tussocks",
                                        "route=tussock_east"))
    assert tussocks > apartment == pytest.approx(10 * 2.2)


def _ranked(grids: list[dict], task: list[str]) -> list[list[str]]:
    """The sweeper's jobs of ``grids`` under ``task``, longest_first by estimated_cost."""
    from hydra import compose, initialize_config_dir
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from mbnav.experiment import CONF_DIR

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        compose("config", overrides=task, return_hydra_config=True)     # Hydra's plugin scan
        from hydra_plugins.mbnav_sweeper import GridsSweeper, estimated_cost

        jobs = GridsSweeper(grids=grids, order="given")._jobs(
            OverridesParser.create().parse_overrides(task))
        return sorted(jobs, key=lambda job: -estimated_cost(compose("config", overrides=job)))


def test_a_scanning_job_starts_before_stored_memory_at_16_times_its_kcs():
    ranked = _ranked([{"encoder": "flyhash", "encoder.kappa": 0.05,
                       "readout": ["memory", "mbon_scan"], "encoder.n_kc": [1000, 16000]}],
                     ["trials=10"])
    assert [(job[2], job[3]) for job in ranked] == [
        ("readout=mbon_scan", "encoder.n_kc=16000"), ("readout=mbon_scan", "encoder.n_kc=1000"),
        ("readout=memory", "encoder.n_kc=16000"), ("readout=memory", "encoder.n_kc=1000")]


@pytest.mark.slow
def test_readouts_sweep_starts_its_scanning_jobs_first():
    """experiment=readouts through the sweeper's own order: the six mbon_scan jobs, each about
    twice as long as the others (7 extra renders every 5 periods), start first, largest N_KC
    first; before the scan's cost was estimated they started last within each N_KC."""
    from omegaconf import OmegaConf as OC

    grids = OC.to_container(OC.load(ROOT / "conf" / "experiment" / "readouts.yaml")
                            .hydra.sweeper.grids)
    ranked = _ranked(grids, ["experiment=readouts"])
    first = [next(o for o in job if o.startswith("encoder.n_kc=")) for job in ranked[:6]
             if "readout=mbon_scan" in job]
    assert first == ["encoder.n_kc=16000"] * 2 + ["encoder.n_kc=4000"] * 2 + \
        ["encoder.n_kc=1000"] * 2
    assert all("readout=mbon_scan" not in job for job in ranked[6:])
