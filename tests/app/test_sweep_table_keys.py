"""The sweep's closing table tells apart every configuration that varies, and only those."""

import pandas as pd

from mbnav.cli.run import table_keys


def test_hidden_units_and_rates_are_told_apart():
    # an InfoMax sweep: N_H varies, two N_H share one rate, one N_H has two rates
    rows = [{"model": "InfoMax", "readout.n_hidden": h, "readout.learning_rate": lr,
             "encoder.seed": s, "readout.seed": s, "noise.image": 0.0}
            for h, lr in ((4, 0.0625), (16, 0.0625), (16, 0.03125), (64, 0.015625))
            for s in range(3)]
    keys = table_keys(pd.DataFrame(rows))
    assert keys == ["model", "readout.n_hidden", "readout.learning_rate"]


def test_keys_that_follow_from_others_and_seeds_are_left_out():
    rows = [{"model": m, "encoder.n_kc": n, "readout.n_kc": n, "encoder.seed": s,
             "world.name": w, "world.seed": ws, "route.seed": ws,
             "world.density": 0.5 if w == "tussocks" else float("nan")}
            for m in ("PM",) for n in (1000,) for s in range(2)
            for w in ("apartment_textured", "tussocks") for ws in (100, 101)]
    assert table_keys(pd.DataFrame(rows)) == ["model", "encoder.n_kc", "world.name",
                                              "world.seed"]


def test_a_noise_ladder_level_is_a_row():
    rows = [{"model": "PM", "noise.wheel": lvl, "encoder.seed": s}
            for lvl in (0.0, 0.5, 1.0) for s in range(2)]
    assert table_keys(pd.DataFrame(rows)) == ["model", "noise.wheel"]
