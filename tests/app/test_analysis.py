"""Tests of mbnav.analysis: intervals against known values; every plot against a real tiny run.

The results folder (``tiny_results``, tests/conftest.py) is made once per session by
``mbnav.experiment.run``: real PyBullet, real torch models, real Hydra composition.
"""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pandas as pd
import pytest
from conftest import TINY_GRID

from mbnav import analysis as an
from mbnav import measure
from mbnav.analysis import wilson_interval


@pytest.fixture(scope="session")
def df(tiny_results) -> pd.DataFrame:
    return an.load_results(tiny_results)


# --- intervals --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("k", "n", "conf", "expected"),
    [
        # Wilson score interval; the 95 % rows are Newcombe (1998), Stat. Med. 17:857, Table I.
        (81, 263, 0.95, (0.2553, 0.3662)),
        (15, 148, 0.95, (0.0624, 0.1605)),
        (0, 20, 0.95, (0.0, 0.1611)),
        (1, 29, 0.95, (0.0061, 0.1718)),
        (8, 10, 0.95, (0.4902, 0.9433)),
        (10, 10, 0.95, (0.7225, 1.0)),
        (50, 100, 0.95, (0.4038, 0.5962)),
    ],
)
def test_wilson_interval_known_values(k, n, conf, expected):
    low, high = wilson_interval(k, n, conf)
    assert low == pytest.approx(expected[0], abs=1e-4)
    assert high == pytest.approx(expected[1], abs=1e-4)


def test_wilson_interval_contains_rate_and_narrows_with_n():
    lo1, hi1 = wilson_interval(5, 10)
    lo2, hi2 = wilson_interval(50, 100)
    lo3, hi3 = wilson_interval(50, 100, confidence=0.99)
    assert lo1 < 0.5 < hi1 and lo2 < 0.5 < hi2
    assert hi2 - lo2 < hi1 - lo1 < 1
    assert lo3 < lo2 and hi3 > hi2


@pytest.mark.parametrize(
    ("k", "n", "conf", "param"),
    [(11, 10, 0.95, "successes"), (-1, 10, 0.95, "successes"), (0, 0, 0.95, "n"),
     (1, 2, 1.0, "confidence"), (1.5, 3, 0.95, "successes")],
)
def test_wilson_interval_rejects_bad_input(k, n, conf, param):
    with pytest.raises(ValueError, match=param):
        wilson_interval(k, n, conf)


def test_binary_entropy_matches_paper():
    # The paper: hashes compress to at most 0.4690 N_KC (κ = 0.1) and 0.2864 N_KC (κ = 0.05).
    assert an.binary_entropy(0.1) == pytest.approx(0.4690, abs=1e-4)
    assert an.binary_entropy(0.05) == pytest.approx(0.2864, abs=1e-4)
    assert an.binary_entropy(0.5) == 1.0 and an.binary_entropy(0.0) == 0.0
    with pytest.raises(ValueError, match="kappa"):
        an.binary_entropy(1.5)


# --- loading ----------------------------------------------------------------------------------
def test_load_results_multirun_and_single(tiny_results, df):
    assert len(df) == sum(t for _, t in TINY_GRID)
    assert df["run_dir"].nunique() == len(TINY_GRID)
    for col in ("final_distance", "success", "encoder._target_", "seed", "trial", "model"):
        assert col in df.columns
    assert df["success"].dtype == bool
    assert set(df["model"]) == {"PerfectMemory", "FlyHash κ=0.1", "FlyHash κ=0.1 + MBON", "LSH"}
    one = an.load_results(tiny_results / "1")
    assert len(one) == 3 and one["run_dir"].nunique() == 1
    assert one["encoder.n_kc"].eq(300).all()


def test_load_results_falls_back_to_trial_json(tiny_results, tmp_path):
    run = tmp_path / "interrupted"
    shutil.copytree(tiny_results / "2", run)
    (run / "trials.csv").unlink()            # as if killed before trials.csv was assembled
    (run / "trials" / "000002.json").unlink()  # ... and before trial 2 finished
    got = an.load_results(run)
    full = an.load_results(tiny_results / "2")
    assert list(got["trial"]) == [0, 1]
    for col in ("final_distance", "success", "steps", "encoder.n_kc"):
        np.testing.assert_allclose(got[col].astype(float), full[col].astype(float)[:2])


def test_load_results_rejects_empty_folder(tmp_path):
    with pytest.raises(ValueError, match="path="):
        an.load_results(tmp_path)
    with pytest.raises(ValueError, match="path="):
        an.load_results(tmp_path / "missing")


# --- trajectories and final positions ----------------------------------------------------------
def _lines(ax, gid):
    return [ln for ln in ax.get_lines() if ln.get_gid() == gid]


def test_plot_trajectories_draws_each_trial_over_the_map(df):
    sub = an.select_model(df, "FlyHash κ=0.1", with_perfect=True)
    fig = an.plot_trajectories(sub, by="encoder.n_kc", n_per_group=2)
    axes = fig.axes
    assert len(axes) == 3                      # N_KC ∈ {300, 1200, no KC (perfect memory)}
    titles = [ax.get_title() for ax in axes]
    assert titles[0].startswith("N_KC = 300 ") and titles[1].startswith("N_KC = 1200 ")
    assert titles[2].startswith("no KC (perfect memory)")
    for ax in axes:
        assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
        assert len(_lines(ax, "trial")) == 2
        assert any(p.get_gid() == "obstacle" for p in ax.patches)
    ax = axes[[i for i, t in enumerate(titles) if "= 300" in t][0]]
    row = sub[sub["encoder.n_kc"] == 300].iloc[0]
    arr = an.trial_arrays(row["run_dir"], row["trial"])
    np.testing.assert_allclose(_lines(ax, "trial")[0].get_xdata(), arr["x"])
    np.testing.assert_allclose(_lines(ax, "trial")[0].get_ydata(), arr["y"])
    tr = an.load_training(row["run_dir"])
    np.testing.assert_allclose(_lines(ax, "training")[0].get_xdata(), tr["x"])


def test_paper_frame_plots_y_and_minus_x(df):
    """frame="paper": every trajectory, the map and the route ends drawn as (y, -x)."""
    sub = an.select_model(df, "FlyHash κ=0.1", with_perfect=False).head(1)
    ax = an.plot_trajectories(sub, n_per_group=1, frame="paper").axes[0]
    row = sub.iloc[0]
    arr = an.trial_arrays(row["run_dir"], row["trial"])
    np.testing.assert_allclose(_lines(ax, "trial")[0].get_xdata(), arr["y"])
    np.testing.assert_allclose(_lines(ax, "trial")[0].get_ydata(), -arr["x"])
    assert ax.get_xlabel() == "world y (m)" and ax.get_ylabel() == "world −x (m)"
    world = an.load_world(row["run_dir"])
    xmin, xmax, ymin, ymax = an.worldmap.world_bounds(world)
    walls = next(p for p in ax.patches if p.get_gid() == "walls")
    assert walls.get_x() == pytest.approx(ymin) and walls.get_y() == pytest.approx(-xmax)
    assert walls.get_width() == pytest.approx(ymax - ymin)
    fp = an.plot_final_positions(sub, frame="paper").axes[0]
    np.testing.assert_allclose(fp.collections[0].get_offsets()[0], [arr["y"][-1], -arr["x"][-1]])
    assert an.worldmap.to_frame(-1.0, -0.2, "paper") == (-0.2, 1.0)
    with pytest.raises(ValueError, match="frame='north' is invalid"):
        an.worldmap.to_frame(0.0, 0.0, "north")


def test_plot_final_positions_scatters_last_pose_of_every_trial(df):
    fig = an.plot_final_positions(df, by="model")
    ax = fig.axes[0]
    offsets = np.vstack([c.get_offsets() for c in ax.collections])
    assert len(offsets) == len(df)
    expected = np.array([an.trial_arrays(r.run_dir, r.trial)["x"][-1] for r in df.itertuples()])
    np.testing.assert_allclose(np.sort(offsets[:, 0]), np.sort(expected))
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "model = LSH" in labels and "training" in labels
    circle = next(p for p in ax.patches if p.get_gid() == "success_radius")
    assert circle.get_radius() == pytest.approx(df["trial.success_radius"].iloc[0])
    start, end = an.worldmap.route_endpoints(an.load_world(df["run_dir"].iloc[0]))
    assert circle.center == pytest.approx(end[:2])


def test_save_run_figures_writes_pngs(tiny_results):
    run = tiny_results / "1"
    for f in ("trajectories.png", "final_positions.png"):   # mbnav.run already called it
        assert (run / f).stat().st_size > 1000
    paths = an.save_run_figures(run)
    assert [p.name for p in paths] == ["trajectories.png", "final_positions.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


def _inside(inner, outer) -> bool:
    """Whether display bbox ``inner`` overlaps ``outer``."""
    return inner.overlaps(outer)


def test_maps_explain_their_colours_and_name_the_model_and_world(df):
    """Fig. 3A: a figure legend for start, end, training route, the success circle and the two
    trial colours, below the panels; a title with model and world; panels close together.
    Fig. 3B: its legend right of the map, not over it."""
    sub = an.select_model(df, "FlyHash κ=0.1", with_perfect=True)
    fig = an.plot_trajectories(sub, by="encoder.n_kc", n_per_group=2, frame="paper")
    assert fig._suptitle.get_text() == ("FlyHash κ = 0.1, stored memory — apartment_textured, "
                                        "route paper")
    (legend,) = fig.legends
    texts = [t.get_text() for t in legend.get_texts()]
    assert texts == ["start", "route end", "training route", "success radius (2 m)",
                     "trial: success", "trial: failure"]
    styles = {h.get_label(): h for h in legend.legend_handles}
    assert styles["success radius (2 m)"].get_linestyle() == "--"
    assert styles["trial: success"].get_color() == "tab:green"
    assert styles["trial: failure"].get_color() == "tab:orange"
    for ax in fig.axes:      # every trial line in one of the two legend colours
        assert {ln.get_color() for ln in _lines(ax, "trial")} <= {"tab:green", "tab:orange"}
    fig.draw_without_rendering()
    boxes = [ax.get_window_extent() for ax in fig.axes]
    for ax_box in boxes:
        assert not legend.get_window_extent().overlaps(ax_box)
    two_rows = an.plot_trajectories(sub, by="encoder.n_kc", n_per_group=1, ncols=2)
    two_rows.draw_without_rendering()
    top, _, bottom = (ax.get_window_extent() for ax in two_rows.axes)
    gap = (top.y0 - bottom.y1) / two_rows.dpi   # between rows: x label and next title, no more
    assert 0 < gap < 0.9, gap
    legend = two_rows.legends[0].get_window_extent()
    assert 0 <= legend.x0 and legend.x1 <= two_rows.bbox.width      # the legend fits the figure
    fp = an.plot_final_positions(sub, by="encoder.n_kc")
    ax = fp.axes[0]
    assert ax.get_title().startswith("FlyHash κ = 0.1, stored memory — apartment_textured")
    fp.draw_without_rendering()
    leg = ax.get_legend()
    assert "success radius (2 m):\na trial ending inside succeeds" in [
        t.get_text() for t in leg.get_texts()]
    assert leg.get_window_extent().x0 >= ax.get_window_extent().x1     # outside the map
    one = sub[sub["encoder.n_kc"] == 300]
    labels = [c.get_label() for c in an.plot_final_positions(one).axes[0].collections]
    assert set(labels) <= {"trial: success", "trial: failure"} and labels
    mbon = df[df["model"] == "FlyHash κ=0.1 + MBON"]
    assert an.trajectories.run_title(mbon).startswith("FlyHash κ = 0.1, MBON — ")
    assert an.trajectories.run_title(df[df["model"] == "PerfectMemory"]).startswith(
        "perfect memory — ")


def test_success_curves_keep_their_legend_off_the_data(df):
    for fig in (an.plot_success_vs_nkc(df), an.plot_success_vs_memory(df)):
        ax = fig.axes[0]
        fig.draw_without_rendering()
        assert ax.get_legend().get_window_extent().x0 >= ax.get_window_extent().x1
        assert "apartment_textured, route paper" in ax.get_title()
    fig = an.plot_success_vs_item_bits(df)
    fig.draw_without_rendering()
    (legend,) = fig.legends
    assert all(not legend.get_window_extent().overlaps(ax.get_window_extent())
               for ax in fig.axes)
    assert "FlyHash κ=0.1" in [t.get_text() for t in legend.get_texts()]


# --- success against size -----------------------------------------------------------------------
def _curve(ax, label):
    """The data line of the errorbar curve labelled ``label`` (or a plain line so labelled)."""
    found = [c.lines[0] for c in ax.containers if c.get_label() == label]
    found += [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert found, f"no curve {label!r}: {[c.get_label() for c in ax.containers]}"
    return found[0]


def _bars(ax, label):
    """(low, high) ends of the error bars of the curve labelled ``label``."""
    cont = next(c for c in ax.containers if c.get_label() == label)
    segs = cont.lines[2][0].get_segments()
    return np.array([s[0][1] for s in segs]), np.array([s[1][1] for s in segs])


def test_success_table_matches_wilson(df):
    t = an.success_table(df, ["model", "encoder.n_kc"])
    assert t["n"].sum() == len(df)
    for r in t.itertuples():
        assert (r.low, r.high) == pytest.approx(wilson_interval(r.successes, r.n))
    with pytest.raises(ValueError, match="by="):
        an.success_table(df, ["nope"])


def test_plot_success_vs_nkc_by_world_shares_axes(df):
    other = df.copy()
    other["success"] = ~other["success"].astype(bool)
    fig = an.plot_success_vs_nkc_by_world({"apartment": df, "tussocks": other})
    a, b = fig.axes[:2]
    assert [a.get_title(), b.get_title()] == ["apartment", "tussocks"]
    assert a.get_ylim() == b.get_ylim() and a.get_xlim() == b.get_xlim()
    for ax, d in ((a, df), (b, other)):
        fh = d[d["model"] == "FlyHash κ=0.1"]
        np.testing.assert_allclose(_curve(ax, "FlyHash κ=0.1").get_ydata(),
                                   fh.groupby("encoder.n_kc")["success"].mean().to_numpy())
    with pytest.raises(ValueError, match="^results={} is invalid"):
        an.plot_success_vs_nkc_by_world({})


def test_plot_success_vs_nkc_data(df):
    fig = an.plot_success_vs_nkc(df)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and "N_{KC}" in ax.get_xlabel()
    assert "success" in ax.get_ylabel()
    fh = df[df["model"] == "FlyHash κ=0.1"]
    line = _curve(ax, "FlyHash κ=0.1")
    np.testing.assert_array_equal(line.get_xdata(), [300, 1200])
    rates = fh.groupby("encoder.n_kc")["success"].mean().to_numpy()
    np.testing.assert_allclose(line.get_ydata(), rates)
    low, high = _bars(ax, "FlyHash κ=0.1")
    counts = fh.groupby("encoder.n_kc")["success"].agg(["sum", "size"])
    expected = np.array([wilson_interval(int(k), int(n)) for k, n in counts.to_numpy()])
    np.testing.assert_allclose(low, expected[:, 0])
    np.testing.assert_allclose(high, expected[:, 1])
    perfect = [ln for ln in ax.get_lines() if ln.get_gid() == "PerfectMemory"]
    assert len(perfect) == 1
    rate = df.loc[df["model"] == "PerfectMemory", "success"].mean()
    np.testing.assert_allclose(perfect[0].get_ydata(), [rate, rate])


def test_item_bits_agree_with_the_models_own_sizes(df, tiny_results):
    d = an.add_item_bits(df)
    n_views = len(an.load_training(tiny_results / "0")["snapshot_poses"])
    stored = d[d["readout"] == "StoredMemory"]
    # bits per item (Table 1 convention) × number of stored views = MushroomBody.size_bits()
    np.testing.assert_allclose(stored["item_bits"] * n_views, stored["memory_bits"])
    fh = d[d["model"] == "FlyHash κ=0.1"]
    np.testing.assert_allclose(fh["item_entropy_bits"], fh["encoder.n_kc"] * 0.4689955936)
    perfect = d[d["model"] == "PerfectMemory"]
    assert (perfect["item_bits"] == 8 * 726).all()


def test_plot_success_vs_item_bits_data(df):
    fig = an.plot_success_vs_item_bits(df)
    left, right = fig.axes
    assert left.get_xscale() == right.get_xscale() == "log"
    assert "measured" in left.get_title() and "entropy" in right.get_title()
    np.testing.assert_allclose(_curve(left, "FlyHash κ=0.1").get_xdata(), [300, 1200])
    np.testing.assert_allclose(_curve(right, "FlyHash κ=0.1").get_xdata(),
                               np.array([300, 1200]) * an.binary_entropy(0.1))
    np.testing.assert_allclose(_curve(right, "LSH").get_xdata(), [300])
    np.testing.assert_allclose(_curve(left, "PerfectMemory").get_xdata(), [5808])


def test_plot_success_vs_memory_uses_recorded_bits(df):
    d = an.add_memory_bits(df)
    np.testing.assert_allclose(d["memory_bits"], df["memory_bits"])   # recorded: kept as is
    fig = an.plot_success_vs_memory(d)
    ax = fig.axes[0]
    mbon = d[d["model"] == "FlyHash κ=0.1 + MBON"]
    np.testing.assert_allclose(_curve(ax, "FlyHash κ=0.1 + MBON").get_xdata(),
                               sorted(mbon["memory_bits"].unique()))
    stored = d[d["model"] == "FlyHash κ=0.1"]
    assert mbon["memory_bits"].max() < stored["memory_bits"].min()   # one neuron vs 25+ hashes


def _synthetic(cells) -> pd.DataFrame:
    """Trials of a tiny made-up sweep: cells of (encoder, readout, kappa, bits, rate, outcomes),
    with the columns load_results gives (``*._target_``, then add_model_columns' labels)."""
    from mbnav.analysis.load import add_model_columns

    rows = []
    for enc, ro, kappa, bits, rate, outcomes in cells:
        for i, ok in enumerate(outcomes):
            rows.append({"encoder._target_": f"mbnav.models.{enc}", "encoder.kappa": kappa,
                         "readout._target_": f"mbnav.models.{ro}", "readout.learning_rate": rate,
                         "memory_bits": bits, "success": bool(ok), "trial": i,
                         "final_distance": 0.5 if ok else 4.0, "world.name": "w",
                         "route.name": "paper"})
    return add_model_columns(pd.DataFrame(rows))


def test_the_memory_bits_figure_takes_an_infomax_sweep_beside_the_grid_and_the_mbons():
    grid = _synthetic([("FlyHash", "StoredMemory", 0.1, 6250, None, [1, 0, 0, 0]),
                       ("FlyHash", "StoredMemory", 0.1, 25000, None, [1, 1, 0, 0]),
                       ("LSH", "StoredMemory", None, 6250, None, [1, 1, 1, 0]),
                       ("PerfectMemory", "StoredMemory", None, 145200, None, [1, 1, 1, 1])])
    mbon = _synthetic([("FlyHash", "StoredMemory", 0.1, 6250, None, [1, 1, 1, 1]),
                       ("FlyHash", "MBON", 0.1, 250, 1.0, [0, 1, 0, 0])])
    ladder = [("PerfectMemory", "InfoMax", None, 23232, 0.25, [0, 0, 1, 0]),
              ("PerfectMemory", "InfoMax", None, 46464, 0.125, [1, 1, 0, 0])]
    infomax = _synthetic(ladder)
    d = an.memory_bits_frame(grid, mbon, infomax)
    assert len(d) == 16 + 4 + 8                      # mbon's stored-memory cell left out
    assert d.groupby("sweep").size().to_dict() == {"grid": 16, "infomax": 8, "mbon": 4}
    ax = an.plot_success_vs_memory(d).axes[0]
    labels = {c.get_label() for c in ax.containers}
    assert labels == {"FlyHash κ=0.1", "LSH", "PerfectMemory", "FlyHash κ=0.1 + MBON",
                      "InfoMax on pixels"}
    line = _curve(ax, "InfoMax on pixels")
    np.testing.assert_allclose(line.get_xdata(), [23232, 46464])
    np.testing.assert_allclose(line.get_ydata(), [0.25, 0.5])
    low, high = _bars(ax, "InfoMax on pixels")
    np.testing.assert_allclose(low, [wilson_interval(1, 4)[0], wilson_interval(2, 4)[0]])
    np.testing.assert_allclose(_curve(ax, "FlyHash κ=0.1 + MBON").get_ydata(), [0.25])
    # a second rate at one N_H: no point pools the two, each is labelled with its rate
    two = an.memory_bits_frame(grid, infomax=_synthetic(
        [*ladder, ("PerfectMemory", "InfoMax", None, 46464, 0.03125, [0, 0, 0, 0])]))
    ax = an.plot_success_vs_memory(two).axes[0]
    labels = {c.get_label() for c in ax.containers}
    assert "InfoMax on pixels" not in labels
    assert {"InfoMax on pixels, η = 0.25", "InfoMax on pixels, η = 0.125",
            "InfoMax on pixels, η = 0.03125"} <= labels
    np.testing.assert_allclose(_curve(ax, "InfoMax on pixels, η = 0.03125").get_ydata(), [0.0])
    # a sweep without InfoMax is drawn as before; a table of the wrong kind is refused
    assert an.label_infomax(grid) is grid
    with pytest.raises(ValueError, match=r"^infomax=\(16 trials\) is invalid: must be a table "
                                         r"with infomax readout trials$"):
        an.memory_bits_frame(grid, infomax=grid)
    with pytest.raises(ValueError, match=r"^mbon=\(8 trials\) is invalid"):
        an.memory_bits_frame(grid, mbon=infomax)


def test_add_memory_bits_estimates_missing_column(df):
    est = an.add_memory_bits(df.drop(columns=["memory_bits"]))
    # the estimate (Table 1 conventions, 25 stored views by default) is positive and MBON < memory
    assert (est["memory_bits"] > 0).all()
    fh = est[est["encoder"] == "FlyHash"]
    assert fh.loc[fh["readout"] == "MBON", "memory_bits"].max() < \
        fh.loc[fh["readout"] == "StoredMemory", "memory_bits"].min()


def test_config_table_one_row_per_run(df):
    t = an.config_table(df)
    assert len(t) == len(TINY_GRID)
    assert "encoder.n_kc" in t.columns and "model" in t.columns
    assert t["n"].tolist() == [3] * len(TINY_GRID)
    md = an.to_markdown(t)
    assert md.count("\n") == len(t) + 1 and "FlyHash κ=0.1 + MBON" in md


def _cells(md: str) -> list[list[str]]:
    rows = [[c.strip() for c in re.split(r"(?<!\\)\|", ln.strip()[1:-1])]
            for ln in md.splitlines()]
    return [rows[0], *rows[2:]]


def test_to_markdown_keeps_the_numbers_in_one_format_per_column():
    """Through ``DataFrame.to_markdown``: every cell reads back as the table's number (whole
    numbers exactly, others to 3 significant digits), and each column has one format."""
    t = measure.model_size_table()
    rows = _cells(an.to_markdown(t))
    assert rows[0] == [str(c) for c in t.columns] and len(rows) == len(t) + 1
    for j, col in enumerate(t.columns):
        texts = [r[j] for r in rows[1:]]
        for text, value in zip(texts, t[col].astype(object), strict=True):
            if value is None or value is pd.NA or (isinstance(value, float) and np.isnan(value)):
                assert text == "–"
            elif isinstance(value, str):
                assert text == value
            elif float(value).is_integer():
                assert int(text.replace(",", "")) == value, (col, text, value)
            else:
                assert float(text.replace(",", "")) == pytest.approx(value, rel=5e-3, abs=0.5)
        numbers = [x for x in texts if x != "–" and x[0].isdigit()]
        big = [x for x in numbers if float(x.replace(",", "")) >= 1000]
        assert all("," in x for x in big), (col, big)           # 9,240 and 1,216 alike
    # the column that mixed "1,216" and "9240"
    measured = t.columns.get_loc("item bits (measured compressed, exact_k)")
    assert [r[measured] for r in rows[1:5]] == ["351", "1,216", "4,650", "9,240"]
    mixed = pd.DataFrame({"x": [0.5, 12.25, 1e-4], "n": pd.array([1, None, 25000], "Int64"),
                          "name": ["a|b", None, "c"]})
    assert _cells(an.to_markdown(mixed))[1:] == [["0.5", "1", "a\\|b"], ["12.2", "–", "–"],
                                                 ["0.0001", "25,000", "c"]]
    assert an.summary.column_format([1.0, 2.0, np.nan]) == ",d"
    assert an.summary.column_format([150.5, 9240.0]) == ",.0f"
    assert an.summary.column_format([71.6, 32000.0]) == ",.1f"          # not 3.2e+04
    assert an.summary.format_column([71.6, 32000.0, np.nan]) == ["71.6", "32,000.0", "–"]


def test_world_json_has_route_endpoints(tiny_results):
    world = json.loads((tiny_results / "0" / "world.json").read_text())
    from mbnav.analysis.worldmap import route_endpoints, world_bounds

    start, end = route_endpoints(world)
    xmin, xmax, ymin, ymax = world_bounds(world)
    assert start is not None and end is not None
    assert xmin < start[0] < xmax and ymin < end[1] < ymax


# --- capacity (mbnav.measure.capacity builds the models; analysis plots) --------------------------
def test_route_views_are_the_runs_training_views(tiny_results):
    views = an.route_views(tiny_results)
    poses = an.load_training(tiny_results / "0")["snapshot_poses"]
    assert views.dtype == np.uint8 and views.shape == (len(poses), 726)
    assert views.std() > 5                     # real images, not blanks


def test_false_familiar_rates_against_formula_on_real_views(tiny_results):
    from mbnav import theory

    views = an.route_views(tiny_results)
    t = measure.false_familiar_rates(views, n_kcs=[40, 400], kappa=0.1, n_seeds=4, n_random=100)
    assert list(t["n_kc"]) == [40, 400] and (t["m"] == (len(views) + 1) // 2).all()
    np.testing.assert_allclose(t["predicted"], [theory.p_err(m, n, 0.1)
                                                for m, n in zip(t["m"], t["n_kc"], strict=True)])
    # independent k-subsets follow the exact fixed-k formula (within sampling error)
    se = np.sqrt(t["predicted_fixed_k"] * (1 - t["predicted_fixed_k"]) / (4 * 100))
    assert (abs(t["control"] - t["predicted_fixed_k"]) < 4 * se + 0.02).all()
    # correlated route views: held-out views look familiar far more often than the formula says
    assert (t["route"] > t["predicted"] + 0.2).all()
    # alike route views depress fewer KCs than independent views would
    assert (t["depressed_fraction"] < t["independent_depressed_fraction"]).all()
    fig = an.plot_false_familiar(t)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and "κ = 0.1" in ax.get_title()
    route = next(ln for ln in ax.get_lines() if ln.get_label().endswith("held-out route views"))
    np.testing.assert_allclose(route.get_ydata(), t["route"])


def test_false_familiar_rates_rejects_bad_input():
    with pytest.raises(ValueError, match="views.shape"):
        measure.false_familiar_rates(np.zeros((1, 726), np.uint8), [100])
    with pytest.raises(ValueError, match="n_seeds"):
        measure.false_familiar_rates(np.zeros((4, 726), np.uint8), [100], n_seeds=0)


# --- tables (Tables 1 and 2: mbnav.measure.tables) ------------------------------------------------
def test_model_size_table_matches_paper_table1():
    t = measure.model_size_table(n_pn=726, n_kcs=[16000, 32000], kappa=0.05, n_items=25)
    fh = t[t["model"] == "FlyHash κ=0.05"].set_index("N_KC")
    lsh = t[t["model"] == "LSH"].set_index("N_KC")
    assert fh.loc[32000, "W bits (paper)"] == 726 * 32000          # binary W
    assert lsh.loc[32000, "W bits (paper)"] == 64 * 726 * 32000    # 64-bit reals
    assert fh.loc[32000, "item bits"] == 32000
    assert fh.loc[32000, "item entropy bound"] == pytest.approx(0.2864 * 32000, rel=1e-3)
    assert fh.loc[32000, "item bits (index list)"] == pytest.approx(0.8 * 32000)  # paper §4
    perfect = t[t["model"] == "PerfectMemory"].iloc[0]
    assert perfect["item bits"] == 5808 and perfect["W bits (paper)"] == 0
    assert len(t) == 5


def test_operation_table_matches_paper_table2():
    t = measure.operation_table(n_pn=726, n_kcs=[1000], kappa=0.05).set_index("model")
    assert t.loc["FlyHash κ=0.05", "encoding: addition"] == 9 * 1000
    assert t.loc["FlyHash κ=0.05", "encoding: multiplication"] == 0
    assert t.loc["FlyHash κ=0.05", "evaluating: addition"] == pytest.approx(2 * 0.05 * 1000)
    assert t.loc["LSH", "encoding: multiplication"] == 726 * 1000
    assert t.loc["LSH", "encoding: addition"] == 725 * 1000
    assert t.loc["PerfectMemory", "evaluating: multiplication"] == 727
    assert t.loc["PerfectMemory", "evaluating: addition"] == 2 * 726 - 1


def test_step_time_table_from_runs(df):
    t = an.step_time_table(df)
    assert t["trials"].sum() == len(df)
    assert (t["median step (ms)"] > 0).all()
    with pytest.raises(ValueError, match="time_per_step_s"):
        an.step_time_table(df.drop(columns=["time_per_step_s"]))


def test_route_views_are_the_learned_views(tiny_results):
    """route_views returns the run's stored training views: 25 middle fields of 726 uint8 PNs."""
    views = an.route_views(tiny_results)
    with np.load(tiny_results / "0" / "training.npz") as z:
        np.testing.assert_array_equal(views, z["views"])
        assert len(views) == len(z["snapshot_poses"])
    assert views.dtype == np.uint8 and views.shape[1] == 726


def test_mcnemar_exact_is_the_two_sided_binomial_tail():
    from math import comb

    assert an.mcnemar_exact(0, 0) == 1.0 and an.mcnemar_exact(4, 4) == 1.0
    assert an.mcnemar_exact(0, 5) == pytest.approx(2 / 32)
    assert an.mcnemar_exact(6, 28) == pytest.approx(2 * sum(comb(34, i) for i in range(7)) / 2**34)
    assert an.mcnemar_exact(28, 6) == an.mcnemar_exact(6, 28)
    with pytest.raises(ValueError, match=r"^only_b=-1 is invalid: must be an integer >= 0$"):
        an.mcnemar_exact(1, -1)


def test_paired_success_counts_pairs_by_trial():
    ok_a = [True, True, True, False, True, False]
    ok_b = [True, False, False, False, True, True]
    rows = [{"model": m, "trial": i, "success": s}
            for m, col in (("A", ok_a), ("B", ok_b)) for i, s in enumerate(col)]
    rows.append({"model": "B", "trial": 9, "success": True})      # unpaired: left out
    out = an.paired_success(pd.DataFrame(rows), "A", "B")
    assert out == {"pairs": 6, "both": 2, "only_a": 2, "only_b": 1, "neither": 1,
                   "p": an.mcnemar_exact(2, 1)}
    twice = pd.DataFrame(rows + [{"model": "A", "trial": 0, "success": False}])
    with pytest.raises(ValueError, match=r"^model='A' is invalid: it holds trial=0 more than"):
        an.paired_success(twice, "A", "B")
    with pytest.raises(ValueError, match=r"^model='C' is invalid: must be one of \['A', 'B'\]"):
        an.paired_success(pd.DataFrame(rows), "A", "C")


def test_paired_success_on_real_runs(df):
    """Trial i of every cell starts from the same pose, so the real cells pair up trial by trial."""
    out = an.paired_success(df, "PerfectMemory", "LSH")
    assert out["pairs"] == 3
    assert out["both"] + out["only_a"] + out["only_b"] + out["neither"] == 3
    assert 0.0 < out["p"] <= 1.0
    run = {m: df.loc[df["model"] == m, "run_dir"].iloc[0] for m in ("PerfectMemory", "LSH")}
    for i in range(3):
        a, b = (an.trial_arrays(run[m], i) for m in ("PerfectMemory", "LSH"))
        assert (a["x"][0], a["y"][0], a["theta"][0]) == (b["x"][0], b["y"][0], b["theta"][0])


def test_paired_table_pairs_every_configuration_with_perfect_memory(df):
    table = an.paired_table(df)
    assert len(table) == len(TINY_GRID) - 1               # every cell but perfect memory itself
    assert set(table["pairs"]) == {3}
    counts = table[["both", "only_PerfectMemory", "only_model"]].sum(axis=1)
    assert (counts <= 3).all() and table["p"].between(0, 1).all()
    mbon = table[table["model"] == "FlyHash κ=0.1 + MBON"].iloc[0]
    assert mbon["p"] == an.mcnemar_exact(mbon["only_model"], mbon["only_PerfectMemory"])
    assert an.paired_table(df[df["model"] != "PerfectMemory"]) is None
