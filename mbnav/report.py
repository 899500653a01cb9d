"""``python -m mbnav.report RESULTS_DIR [--out DIR]``: figures and a markdown summary, no Jupyter.

Reads a run or multirun folder with ``mbnav.analysis.load_results`` and writes to ``--out``
(default ``RESULTS_DIR/report``) the figures of the three notebooks as PNGs:

* ``fig3a_trajectories_<model>.png`` — 10 sample trajectories per N_KC over the world map;
* ``fig3b_final_positions_<model>.png`` — final positions of all trials;
* ``fig4a_success_vs_nkc.png`` — success rate vs N_KC with 95 % Wilson intervals;
* ``fig4b_success_vs_item_bits.png`` — success vs bits per stored item, measured and bound;
* ``success_vs_memory_bits.png`` — success vs total memory held by the readout;
* ``memory_vs_mbon_*.png`` — sparse FlyHash (κ ∈ {0.05, 0.1}) with both readouts, if present;
* ``capacity_false_familiar.png`` — formula vs measured false familiarity on the run's route
  views (builds small models; ``--no-capacity`` skips it);
* ``ladder.png`` — for a sweep over several levels of the ladder's knob (``noise.image``, e.g.
  ``experiment=ladder``): success against N_KC at each level. The figures above are then drawn
  at the knob's lowest level only, and summary.md adds the ladder's two tables;

and ``summary.md``: success per configuration, Tables 1 and 2, and for every figure the command
that regenerates it.
"""

from __future__ import annotations

import argparse
import re
import shlex
import sys
import tempfile
from pathlib import Path

from mbnav import analysis as an
from mbnav.analysis import ladder
from mbnav.analysis.summary import config_table, paired_table, to_markdown
from mbnav.checks import check_int, fail

CAPACITY_KCS = [25, 50, 100, 200, 400]


def _slug(name: str) -> str:
    name = name.replace("κ=", "kappa").replace("+", "plus")
    return re.sub(r"[^A-Za-z0-9.]+", "_", name).strip("_").lower()


def _hash_models(df) -> list[str]:
    if "encoder.n_kc" not in df.columns:
        return []
    return sorted(df.loc[df["encoder.n_kc"].notna(), "model"].unique())


def paper_figures(df, n_per_group: int = 10, frame: str = "world") -> dict[str, tuple]:
    """{file: (Figure, caption)} for Fig. 3A/3B per hash model (maps in ``frame``) and Fig.
    4A/4B."""
    figs, hashes = {}, _hash_models(df)
    for model in hashes or sorted(df["model"].unique()):
        sub = an.select_model(df, model, with_perfect=True)
        by = "encoder.n_kc" if hashes else None
        figs[f"fig3a_trajectories_{_slug(model)}.png"] = (
            an.plot_trajectories(sub, by=by, n_per_group=n_per_group, frame=frame),
            f"{model}: up to {n_per_group} sample trajectories per N_KC over the world map "
            "(perfect memory as N_KC: none), training route in black")
        figs[f"fig3b_final_positions_{_slug(model)}.png"] = (
            an.plot_final_positions(sub, by=by, frame=frame),
            f"{model}: final positions of {len(sub)} trials")
    if hashes:
        figs["fig4a_success_vs_nkc.png"] = (an.plot_success_vs_nkc(df),
                                            "success rate vs N_KC, 95% Wilson intervals")
        figs["fig4b_success_vs_item_bits.png"] = (
            an.plot_success_vs_item_bits(df),
            "success vs bits per stored item: measured, and the entropy bound N_KC·H(κ)")
    return figs


def memory_figures(df) -> dict[str, tuple]:
    """{file: (Figure, caption)} for success vs total memory, and stored memory vs MBON."""
    d = an.add_memory_bits(df)
    figs = {"success_vs_memory_bits.png": (an.plot_success_vs_memory(d),
                                           "success vs total memory held by the readout")}
    if "encoder.kappa" in d.columns:
        sparse = d[d["encoder"].eq("FlyHash") & d["encoder.kappa"].isin([0.05, 0.1])]
        if sparse["readout"].nunique() > 1:
            figs["memory_vs_mbon_success_vs_nkc.png"] = (
                an.plot_success_vs_nkc(sparse),
                "sparse FlyHash, stored memory vs MBON: success vs N_KC")
            figs["memory_vs_mbon_success_vs_memory_bits.png"] = (
                an.plot_success_vs_memory(sparse),
                "sparse FlyHash, stored memory vs MBON: success vs total memory bits")
    return figs


def capacity_figure(results: Path) -> tuple[dict[str, tuple], object]:
    """The false-familiar figure and its table, or ({}, None) if the run kept no route views."""
    try:
        views = an.route_views(results)
    except ValueError:
        return {}, None
    table = an.capacity_table(views, CAPACITY_KCS, kappas=[0.05, 0.1], n_seeds=4, n_random=100)
    caption = (f"MBON false-familiar rate: formula vs measured on {len(views)} route views "
               "(even stored, odd queried), random images and random k-subsets")
    return {"capacity_false_familiar.png": (an.plot_false_familiar(table), caption)}, table


def ladder_section(df, knob: str = ladder.KNOB) -> tuple[dict[str, tuple], list[str]]:
    """The ladder's figure and its two tables as markdown lines, if ``df`` holds two or more
    levels of ``knob``; else ({}, [])."""
    if knob not in df.columns or df[knob].nunique() < 2:
        return {}, []
    levels = ", ".join(f"{v:g}" for v in sorted(df[knob].unique()))
    figs = {"ladder.png": (ladder.plot_ladder(df, knob),
                           f"success against N_KC at each level of {knob} ({levels})")}
    lines = [f"## Difficulty ladder: {knob} = {levels}", "",
             "Successes / trials (median final distance):", "",
             to_markdown(ladder.ladder_table(df, knob)), "",
             "Where success falls to 50% (linear between the measured levels):", "",
             to_markdown(ladder.fifty_percent_table(df, knob)), ""]
    return figs, lines


def _markdown(results: Path, df, captions: dict[str, str], cmd: str, capacity,
              ladder_lines: list[str] = ()) -> str:
    lines = [f"# mbnav results: {results}", "",
             f"{len(df)} trials in {df['run_dir'].nunique()} run folder(s). "
             f"Regenerate this page and its figures with: `{cmd}`", "",
             "## Success per configuration (95% Wilson intervals)", "",
             to_markdown(config_table(df)), ""]
    paired = paired_table(df)
    if paired is not None:
        lines += ["## Each configuration against perfect memory, trial by trial", "",
                  "Trial i of every cell starts from the same pose, so each cell pairs up with "
                  "perfect memory's: how many pairs both succeed, only one of them, and McNemar's "
                  "exact p on the pairs where they differ (mbnav.analysis.paired_success).", "",
                  to_markdown(paired), ""]
    lines += ["## Table 1 — model sizes in bits (mbnav.theory, N_PN = 726, κ = 0.05)", "",
              to_markdown(an.model_size_table()), "",
              "## Table 2 — operations per view and per stored item (mbnav.theory)", "",
              to_markdown(an.operation_table()), ""]
    if capacity is not None:
        cols = ["kappa", "n_kc", "m", "predicted", "predicted_fixed_k", "control",
                "random_views", "random", "route"]
        lines += ["## MBON false familiarity: formula vs measured", "",
                  to_markdown(capacity[cols]), ""]
    lines += [*ladder_lines, "## Figures", ""]
    for name, caption in captions.items():
        lines += [f"### {name}", "", f"![{caption}]({name})", "",
                  f"{caption}. Regenerate: `{cmd}`", ""]
    return "\n".join(lines)


def write_report(results_dir: str | Path, out: str | Path | None = None,
                 n_per_group: int = 10, capacity: bool = True,
                 frame: str = "world") -> list[Path]:
    """Write the figures and ``summary.md`` for ``results_dir``; return the paths written."""
    results = Path(results_dir)
    df = an.load_results(results)
    out = Path(out) if out is not None else results / "report"
    out.mkdir(parents=True, exist_ok=True)
    ladder_figs, ladder_lines = ladder_section(df)
    base = df
    if ladder_figs:             # the paper's figures at the knob's lowest level, not pooled
        lowest = df[ladder.KNOB].min()
        base = df[df[ladder.KNOB] == lowest]
    figs = {**paper_figures(base, n_per_group, frame), **memory_figures(base)}
    if ladder_figs:
        figs = {k: (f, f"{c} ({ladder.KNOB} = {lowest:g})") for k, (f, c) in figs.items()}
        figs.update(ladder_figs)
    table = None
    if capacity:
        cap, table = capacity_figure(results)
        figs.update(cap)
    captions = {}
    for name, (fig, caption) in figs.items():
        fig.savefig(out / name, dpi=130, bbox_inches="tight")
        captions[name] = caption
    cmd = "python -m mbnav.report " + shlex.quote(str(results))
    if out != results / "report":
        cmd += " --out " + shlex.quote(str(out))
    if not capacity:
        cmd += " --no-capacity"
    if frame != "world":
        cmd += f" --frame {frame}"
    (out / "summary.md").write_text(_markdown(results, df, captions, cmd, table, ladder_lines))
    return [out / "summary.md", *(out / n for n in captions)]


def _writable_folder(folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write_test.", suffix=".tmp"):
            pass
    except OSError as err:
        raise fail("--out", folder, f"a folder that can be written ({err.strerror or err})",
                   as_typed=True) from None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m mbnav.report",
                                description="Figures and a markdown summary of mbnav results.")
    p.add_argument("results_dir", help="a run folder or a multirun folder written by mbnav.run")
    p.add_argument("--out", default=None, help="output folder (default RESULTS_DIR/report)")
    p.add_argument("--n-per-group", type=int, default=10, help="trajectories per N_KC panel")
    p.add_argument("--no-capacity", action="store_true",
                   help="skip the false-familiar measurement (the one part that builds models)")
    p.add_argument("--frame", choices=["world", "paper"], default="world",
                   help="map frame: world (x, y), or paper: (y, -x) as the paper's Fig. 3")
    a = p.parse_args(argv)
    try:
        check_int("--n-per-group", a.n_per_group, 1)
        if a.out is not None:
            _writable_folder(Path(a.out))
        paths = write_report(a.results_dir, a.out, a.n_per_group, capacity=not a.no_capacity,
                             frame=a.frame)
    except ValueError as e:
        print(f"error: {str(e).splitlines()[0]}", file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
