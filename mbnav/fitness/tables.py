"""Tables of the fitness check: one row per world seed × route × controller (``cell_table``),
one per controller over all cells with its 95 % Wilson interval and target (``summary_table``),
their Markdown forms, and the "name×count" strings of first contacts."""

from __future__ import annotations

import math

import pandas as pd

from mbnav.fitness.scores import familiarity_scores, signal_score, signal_slope, turn_gain

TARGETS = {"pm_euclidean": (">=", 0.95), "pm_cosine": (">=", 0.90), "blind": ("<=", 0.10),
           "flyhash": (">=", 0.80)}
CELL_COLUMNS = ["world_seed", "route", "controller", "trials", "successes", "success_rate",
                "median_final_distance", "median_mean_deviation", "median_coverage", "collisions",
                "within_1m", "first_contacts", "rf_error_deg", "rf_depth", "rf_restoring",
                "rf_slope", "turn_gain", "route_length", "seconds"]


def cell_table(results: list[dict]) -> pd.DataFrame:
    """One row per world seed × route × controller (CELL_COLUMNS)."""
    rows = []
    for res in results:
        df = pd.DataFrame(res["trials"])
        fam = res["familiarity"]
        for ctrl in res["job"]["controllers"]:
            d = df[df.controller == ctrl]
            key = "pm_euclidean" if ctrl == "blind" else ctrl
            curve, sig = fam["curves"].get(key), fam["signals"].get(key)
            err, depth = ((math.nan, math.nan) if curve is None
                          else familiarity_scores(fam["offsets_deg"], curve))
            restoring = math.nan if sig is None else signal_score(fam["offsets_deg"], sig)
            slope = math.nan if sig is None else signal_slope(fam["offsets_deg"], sig)
            st = fam["steering"].get(key)
            gain = math.nan if st is None else turn_gain(st["needed"], st["predicted"])
            rows.append({
                "world_seed": res["job"]["world_seed"], "route": res["job"]["label"],
                "controller": ctrl, "trials": len(d), "successes": int(d.success.sum()),
                "success_rate": float(d.success.mean()),
                "median_final_distance": float(d.final_distance.median()),
                "median_mean_deviation": float(d.mean_deviation.median()),
                "median_coverage": float(d.coverage.median()),
                "collisions": int((d.n_collisions > 0).sum()),
                "first_contacts": _count_names(d.first_contact),
                "within_1m": float((d.final_distance < 1.0).mean()),
                "rf_error_deg": err, "rf_depth": depth, "rf_restoring": restoring,
                "rf_slope": slope, "turn_gain": gain,
                "route_length": res["route_length"], "seconds": res["seconds"]})
    return pd.DataFrame(rows, columns=CELL_COLUMNS)


def _count_names(names, top: int = 3) -> str:
    """'a×5, b×2' for the ``top`` most frequent non-empty names (ties by name)."""
    vc = pd.Series([n for n in names if isinstance(n, str) and n]).value_counts()
    items = sorted(vc.items(), key=lambda kv: (-kv[1], kv[0]))[:top]
    return ", ".join(f"{k}×{v}" for k, v in items)


def merge_counts(strings, top: int = 3) -> str:
    """Merge several ``_count_names`` strings into one."""
    total: dict[str, int] = {}
    for s in strings:
        for item in filter(None, str(s).split(", ")) if isinstance(s, str) else []:
            name, n = item.rsplit("×", 1)
            total[name] = total.get(name, 0) + int(n)
    items = sorted(total.items(), key=lambda kv: (-kv[1], kv[0]))[:top]
    return ", ".join(f"{k}×{v}" for k, v in items)


def summary_table(cells: pd.DataFrame) -> pd.DataFrame:
    """Per controller over all cells: success rate, its 95 % Wilson interval, medians, target."""
    from mbnav.analysis import wilson_interval

    rows = []
    for ctrl in cells.controller.unique():
        d = cells[cells.controller == ctrl]
        n, k = int(d.trials.sum()), int(d.successes.sum())
        lo, hi = wilson_interval(k, n) if n else (math.nan, math.nan)
        op, thr = TARGETS.get(ctrl, (None, None))
        rate = k / n if n else math.nan
        ok = None if op is None else (rate >= thr if op == ">=" else rate <= thr)
        rows.append({"controller": ctrl, "trials": n, "successes": k, "success_rate": rate,
                     "ci_low": lo, "ci_high": hi,
                     "median_final_distance": float(d.median_final_distance.median()),
                     "median_coverage": float(d.median_coverage.median()),
                     "collided": float(d.collisions.sum() / n) if n else math.nan,
                     "first_contacts": merge_counts(d.first_contacts),
                     "cells_all_success": int((d.success_rate == 1).sum()), "cells": len(d),
                     "rf_error_deg": float(d.rf_error_deg.median()),
                     "rf_depth": float(d.rf_depth.median()),
                     "rf_restoring": float(d.rf_restoring.median()),
                     "rf_slope": float(d.rf_slope.median()),
                     "turn_gain": float(d.turn_gain.median()),
                     "within_1m": float((d.within_1m * d.trials).sum() / n) if n else math.nan,
                     "target": "" if op is None else f"{op} {thr:.0%}",
                     "meets_target": "" if ok is None else ("yes" if ok else "NO")})
    return pd.DataFrame(rows)


def markdown(table: pd.DataFrame) -> str:
    """``table`` (cells already formatted as text) as a GitHub Markdown table
    (``DataFrame.to_markdown``, tabulate), the text of every cell kept as it is."""
    return table.to_markdown(index=False, tablefmt="github", disable_numparse=True,
                             stralign="left")


SUMMARY_HEADER = ("controller", "success", "95% CI", "< 1 m", "median final dist (m)",
                  "coverage", "collided", "cells 100%", "rf error (deg)", "rf depth",
                  "rf restoring", "rf slope", "turn gain", "target", "pass", "first contacts")


def format_summary(summary: pd.DataFrame) -> str:
    """Markdown table of ``summary_table``."""
    rows = [(r.controller, f"{r.successes}/{r.trials} = {r.success_rate:.0%}",
             f"{r.ci_low:.0%}–{r.ci_high:.0%}", f"{r.within_1m:.0%}",
             f"{r.median_final_distance:.2f}", f"{r.median_coverage:.2f}", f"{r.collided:.0%}",
             f"{r.cells_all_success}/{r.cells}", f"{r.rf_error_deg:.0f}", f"{r.rf_depth:.2f}",
             f"{r.rf_restoring:.2f}", f"{r.rf_slope:.2f}", f"{r.turn_gain:.2f}", r.target,
             r.meets_target, r.first_contacts) for r in summary.itertuples()]
    return markdown(pd.DataFrame(rows, columns=list(SUMMARY_HEADER), dtype=object))


def format_cells(cells: pd.DataFrame) -> str:
    """Markdown grid: success rate (median final distance) per world seed × route × controller."""
    ctrls = list(cells.controller.unique())
    rows = []
    for (seed, route), d in cells.groupby(["world_seed", "route"], sort=False):
        by = d.set_index("controller")
        rows.append([str(seed), str(route),
                     *(f"{by.successes[c]}/{by.trials[c]} ({by.median_final_distance[c]:.2f} m)"
                       for c in ctrls)])
    return markdown(pd.DataFrame(rows, columns=["seed", "route", *ctrls], dtype=object))
