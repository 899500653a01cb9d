"""``python -m mbnav.report RESULTS_DIR [--out DIR]``: figures and a markdown summary, no Jupyter.

Reads a run or multirun folder with ``mbnav.analysis.load_results`` and writes to ``--out``
(default ``RESULTS_DIR/report``):

* ``fig3a_trajectories_<model>.png`` — 10 sample trajectories per N_KC over the world map;
* ``fig3b_final_positions_<model>.png`` — final positions of all trials;
* ``fig4a_success_vs_nkc.png`` — success rate vs N_KC with 95 % Wilson intervals;
* ``fig4b_success_vs_item_bits.png`` — success vs bits per stored item, measured and bound;
* ``success_vs_memory_bits.png`` — success vs total memory (when ``memory_bits`` is recorded);
* ``summary.md`` — success per configuration, and the command that regenerates every figure.
"""

from __future__ import annotations

import argparse
import re
import shlex
import sys
from pathlib import Path

from mbnav import analysis as an
from mbnav.analysis.summary import config_table, to_markdown


def _slug(name: str) -> str:
    name = name.replace("κ=", "kappa").replace("+", "plus")
    return re.sub(r"[^A-Za-z0-9.]+", "_", name).strip("_").lower()


def make_figures(df, out: Path, n_per_group: int = 10) -> dict[str, str]:
    """Write every report figure for results ``df`` into ``out``; return {file: caption}."""
    figs: dict[str, tuple] = {}
    hash_models = sorted(df.loc[df["encoder.n_kc"].notna(), "model"].unique()) \
        if "encoder.n_kc" in df else []
    for model in hash_models or sorted(df["model"].unique()):
        sub = an.select_model(df, model, with_perfect=True)
        slug = _slug(model)
        figs[f"fig3a_trajectories_{slug}.png"] = (
            an.plot_trajectories(sub, by="encoder.n_kc" if hash_models else None,
                                 n_per_group=n_per_group),
            f"{model}: {n_per_group} sample trajectories per N_KC (perfect memory as N_KC: none)")
        figs[f"fig3b_final_positions_{slug}.png"] = (
            an.plot_final_positions(sub, by="encoder.n_kc" if hash_models else None),
            f"{model}: final positions of all {len(sub)} trials")
    if hash_models:
        figs["fig4a_success_vs_nkc.png"] = (an.plot_success_vs_nkc(df),
                                            "success rate vs N_KC, 95% Wilson intervals")
        figs["fig4b_success_vs_item_bits.png"] = (
            an.plot_success_vs_item_bits(df),
            "success vs bits per stored item: measured and entropy bound N_KC·H(κ)")
    if "memory_bits" in df.columns and df["memory_bits"].notna().any():
        figs["success_vs_memory_bits.png"] = (an.plot_success_vs_memory(df),
                                              "success vs total memory held by the readout")
    captions = {}
    for name, (fig, caption) in figs.items():
        fig.savefig(out / name, dpi=130)
        captions[name] = caption
    return captions


def write_report(results_dir: str | Path, out: str | Path | None = None,
                 n_per_group: int = 10) -> list[Path]:
    """Write figures and ``summary.md`` for ``results_dir``; return the paths written."""
    results = Path(results_dir)
    df = an.load_results(results)
    out = Path(out) if out is not None else results / "report"
    out.mkdir(parents=True, exist_ok=True)
    captions = make_figures(df, out, n_per_group=n_per_group)
    cmd = "python -m mbnav.report " + shlex.quote(str(results))
    if out != results / "report":
        cmd += " --out " + shlex.quote(str(out))
    lines = [f"# mbnav results: {results}", "",
             f"{len(df)} trials in {df['run_dir'].nunique()} run folder(s).",
             f"Regenerate everything here with: `{cmd}`", "",
             "## Success per configuration (95% Wilson intervals)", "",
             to_markdown(config_table(df)), "", "## Figures", ""]
    for name, caption in captions.items():
        lines += [f"### {name}", "", f"![{caption}]({name})", "",
                  f"{caption}. Regenerate: `{cmd}`", ""]
    (out / "summary.md").write_text("\n".join(lines))
    return [out / "summary.md", *(out / n for n in captions)]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m mbnav.report", description=__doc__.split("\n")[0])
    p.add_argument("results_dir", help="a run folder or a multirun folder written by mbnav.run")
    p.add_argument("--out", default=None, help="output folder (default RESULTS_DIR/report)")
    p.add_argument("--n-per-group", type=int, default=10, help="trajectories per N_KC panel")
    a = p.parse_args(argv)
    try:
        paths = write_report(a.results_dir, a.out, a.n_per_group)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
