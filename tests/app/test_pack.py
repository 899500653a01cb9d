"""A packed results folder (mbnav.analysis.pack) reads as the sweep it was packed from: the same
trial table, trajectories, worlds, route views and summaries; the packs that ship in
docs/results agree with themselves."""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mbnav import analysis as an
from mbnav.analysis import pack as pk

ROOT = next(p for p in Path(__file__).resolve().parents if (p / "pyproject.toml").is_file())
SHIPPED = sorted(p.parent for p in (ROOT / "docs" / "results").glob("*/pack.json"))


@pytest.fixture(scope="module")
def packed(tiny_results, tmp_path_factory):
    out = tmp_path_factory.mktemp("packed") / "tiny"
    pk.pack_results(tiny_results, out, n_trajectories=2, trajectory_dtype="float64")
    return out


def _relative(df: pd.DataFrame, root: Path) -> pd.DataFrame:
    df = df.copy()
    df["run_dir"] = [Path(r).relative_to(root.resolve()).as_posix() for r in df["run_dir"]]
    return df


def test_packed_table_is_the_sweep_table(tiny_results, packed):
    sweep, pack = an.load_results(tiny_results), an.load_results(packed)
    assert an.is_packed(packed) and not an.is_packed(tiny_results)
    assert [c for c in pack.columns if c not in ("final_x", "final_y")] == list(sweep.columns)
    pd.testing.assert_frame_equal(_relative(sweep, tiny_results),
                                  _relative(pack, packed).drop(columns=["final_x", "final_y"]))
    for (_, a), (_, b) in zip(sweep.iterrows(), pack.iterrows(), strict=True):
        assert an.final_xy(a) == an.final_xy(b)      # arrays' last sample == packed column


def test_packed_runs_read_like_the_sweep_runs(tiny_results, packed):
    sweep, pack = an.load_results(tiny_results), an.load_results(packed)
    assert len(an.find_run_dirs(packed)) == len(an.find_run_dirs(tiny_results)) == 5
    for run_a, run_b in zip(sweep["run_dir"].unique(), pack["run_dir"].unique(), strict=True):
        assert an.load_world(run_b) == an.load_world(run_a)
        assert an.load_summary(run_b) == an.load_summary(run_a) != {}
        ta, tb = an.load_training(run_a), an.load_training(run_b)
        assert sorted(ta) == sorted(tb) and all(np.array_equal(ta[k], tb[k]) for k in ta)
        for trial in (0, 1):
            a, b = an.trial_arrays(run_a, trial), an.trial_arrays(run_b, trial)
            assert sorted(a) == sorted(b) and all(np.array_equal(a[k], b[k]) for k in a)
        with pytest.raises(ValueError, match=r"^trial=2 is invalid: must be a trial whose arrays"
                                             r" the packed folder .* keeps .*\(trials 0–1\)$"):
            an.trial_arrays(run_b, 2)
        one = an.load_results(run_b)          # one packed run, as one run folder
        assert len(one) == 3 and set(one["run_dir"]) == {run_b}
    with pytest.raises(ValueError, match=r"^run_dir='.*nope' is invalid: must be a run of the "):
        an.load_results(packed / "nope")
    assert np.array_equal(an.route_views(packed), an.route_views(tiny_results))
    # one world and one training file for the five runs of one world and route
    assert len(list(packed.glob("world-*.json"))) == 1


def test_packed_figures_draw_the_same_paths(tiny_results, packed):
    def lines(df):
        fig = an.plot_trajectories(df, by="encoder.n_kc", n_per_group=2)
        return [ln.get_xydata() for ax in fig.axes for ln in ax.lines if ln.get_gid() == "trial"]
    a, b = lines(an.load_results(tiny_results)), lines(an.load_results(packed))
    assert len(a) == len(b) > 0 and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_float32_pack_and_readme(tiny_results, tmp_path):
    (tmp_path / "p").mkdir()
    for other in ("world-000000000000.json", "summary.md"):   # an earlier pack's, someone's
        (tmp_path / "p" / other).write_text("{}")
    out = pk.pack_results(tiny_results, tmp_path / "p", n_trajectories=1, command="my command",
                          note="A note.")
    assert not (out / "world-000000000000.json").exists() and (out / "summary.md").is_file()
    run = an.load_results(out)["run_dir"].iloc[0]
    a = an.trial_arrays(run, 0)
    b = an.trial_arrays(an.load_results(tiny_results)["run_dir"].iloc[0], 0)
    assert a["x"].dtype == np.float32 and np.allclose(a["x"], b["x"], rtol=1e-6, atol=1e-6)
    readme = (out / "README.md").read_text()
    assert "`my command`" in readme and "A note." in readme and pk.cpu_model() in readme
    assert "15 trials of 5 runs (3 per run)" in readme
    # trials.csv.gz is a plain gzip'd CSV any tool reads
    with gzip.open(out / "trials.csv.gz", "rt") as f:
        assert f.readline().startswith("trial,")


def test_pack_command_line(tiny_results, tmp_path, capsys):
    assert pk.main([str(tiny_results), str(tmp_path / "cli"), "--trajectories", "0"]) == 0
    assert '"bytes"' in capsys.readouterr().out
    assert an.is_packed(tmp_path / "cli") and len(an.load_results(tmp_path / "cli")) == 15
    assert pk.main([str(tmp_path / "cli"), str(tmp_path / "again")]) == 2
    assert "sweep_dir=" in capsys.readouterr().err


@pytest.mark.parametrize("kwargs, message", [
    ({"n_trajectories": -1}, r"^n_trajectories=-1 is invalid: must be an integer >= 0$"),
    ({"n_trajectories": 1.5}, r"^n_trajectories=1.5 is invalid: must be an integer >= 0$"),
    ({"n_trajectories": None}, r"^n_trajectories=None is invalid: must be an integer >= 0$"),
    ({"trajectory_dtype": "float16"},
     r"^trajectory_dtype='float16' is invalid: must be 'float32' or 'float64'$"),
])
def test_pack_bad_arguments(tiny_results, tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=message):
        pk.pack_results(tiny_results, tmp_path / "x", **kwargs)


def test_pack_bad_folders(tmp_path):
    with pytest.raises(ValueError, match=r"^sweep_dir='.*nowhere' is invalid: must be an existing"):
        pk.pack_results(tmp_path / "nowhere", tmp_path / "x")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match=r"^sweep_dir='.*empty' is invalid: must be a folder "):
        pk.pack_results(tmp_path / "empty", tmp_path / "x")


def test_damaged_pack_index_names_the_file(tmp_path):
    (tmp_path / "pack.json").write_text('{"format": 99, "runs": []}')
    with pytest.raises(ValueError, match=r"^file='.*pack.json' is invalid: must be a pack index"):
        an.find_run_dirs(tmp_path)


def test_results_path_finds_the_shipped_packs_from_anywhere(tmp_path, monkeypatch):
    monkeypatch.delenv("MBNAV_RESULTS", raising=False)
    monkeypatch.chdir(tmp_path)            # outside the checkout: found through the package
    assert an.results_path("docs/results/readouts") == ROOT / "docs" / "results" / "readouts"
    monkeypatch.setenv("MBNAV_READOUTS", str(tmp_path))
    assert an.results_path("docs/results/readouts", env="MBNAV_READOUTS") == tmp_path
    assert an.results_path("docs/results/readouts") == ROOT / "docs" / "results" / "readouts"


@pytest.mark.parametrize("folder", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_pack_agrees_with_its_summaries(folder):
    """Each run's trials in the shipped table add up to the run's own summary.json, and every
    kept trajectory ends where its row says."""
    df = an.load_results(folder)
    index = an.load.loads((folder / "pack.json").read_text())
    assert (folder / "README.md").is_file()
    assert index["provenance"]["command"] in (folder / "README.md").read_text()
    assert df["run_dir"].nunique() == len(index["runs"])
    for run, g in df.groupby("run_dir", sort=False):
        summary = an.load_summary(run)
        assert (len(g), int(g["success"].sum())) == (summary["n_trials"], summary["successes"])
        trial = int(g["trial"].iloc[0])
        a, row = an.trial_arrays(run, trial), g.iloc[0]
        assert (a["x"][-1], a["y"][-1]) == pytest.approx((row["final_x"], row["final_y"]),
                                                         abs=1e-5)
    sizes = sum(f.stat().st_size for f in folder.iterdir()
                if f.suffix in (".gz", ".npz", ".json"))
    assert sizes < 8e6, f"{folder.name}: {sizes / 1e6:.1f} MB"
