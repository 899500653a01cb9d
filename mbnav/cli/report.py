"""``mbnav-report RESULTS_DIR [--out DIR]`` (or ``python -m mbnav.report``): figures and a markdown
summary, no Jupyter.

Reads a run or multirun folder with ``mbnav.analysis.load_results`` and writes to ``--out``
(default ``RESULTS_DIR/report``) the figures of the three notebooks as PNGs — only those the
run's data can fill:

* ``fig3a_trajectories_<model>.png`` — 10 sample trajectories per N_KC over the world map;
* ``fig3b_final_positions_<model>.png`` — final positions of all trials;
* ``fig4a_success_vs_nkc.png`` — success rate vs N_KC with 95 % Wilson intervals, if some model
  was run at two or more N_KC;
* ``fig4b_success_vs_item_bits.png`` — success vs bits per stored item, measured and bound (same
  condition);
* ``success_vs_memory_bits.png`` — success vs total memory held by the readout, if the results
  hold two or more configurations;
* ``memory_vs_mbon_*.png`` — sparse FlyHash (κ ∈ {0.05, 0.1}) with both readouts, if present;
* ``capacity_false_familiar.png`` — formula vs measured false familiarity on the run's route
  views at the κ of its FlyHash MBONs, if it has any (builds small models; ``--no-capacity``
  skips it);
* ``ladder.png`` — for a sweep over several levels of the ladder's knob (``noise.image``, e.g.
  ``experiment=ladder``): success against N_KC at each level. The figures above are then drawn
  at the knob's lowest level only, and summary.md adds the ladder's two tables;
* ``noise_<family>.png`` — for a noise ladder (``experiment=noise_physical``, ``noise_visual``,
  ``noise_neural``): success against each knob's level, one line per model; the figures above
  are then drawn on the baseline cells (every knob at none), and summary.md adds each knob's
  tables (:mod:`mbnav.analysis.noise`);

and ``summary.md``: success per configuration, Tables 1 and 2 for the run's own encoders, κ and
N_KC (the MBON column only if it ran an MBON), and for every figure the command that
regenerates it. Every file is written atomically (:mod:`mbnav.io`).

Every option is checked before any work: a bad one exits with status 2 and one line,
``mbnav-report: error: --out=/etc/passwd/x is invalid: must be a folder that can be written
(Not a directory)``.
"""

from __future__ import annotations

import errno
import os
import re
import shlex
import sys
import tempfile
import zipfile
from pathlib import Path

import pandas as pd

from mbnav import analysis as an
from mbnav.analysis import ladder
from mbnav.analysis.noise import baseline as noise_baseline
from mbnav.analysis.noise import noise_section
from mbnav.analysis.summary import config_table, paired_table, to_markdown
from mbnav.analysis.trajectories import save_figure, where_label
from mbnav.cli.console import Parser
from mbnav.config import fail
from mbnav.io import atomic_write_bytes
from mbnav.measure import capacity_table, model_size_table, operation_table
from mbnav.run_folder import TABLE_FILE, TRIALS_DIR

PROG = "mbnav-report"
FRAMES = ("world", "paper")
MBON_READOUTS = ("MBON", "BilateralMBON", "OpponentMBON", "ScanningMBON")

CAPACITY_KCS = [25, 50, 100, 200, 400]


def _slug(name: str) -> str:
    name = name.replace("κ=", "kappa").replace("+", "plus")
    return re.sub(r"[^A-Za-z0-9.]+", "_", name).strip("_").lower()


def _hash_models(df) -> list[str]:
    if "encoder.n_kc" not in df.columns:
        return []
    return sorted(df.loc[df["encoder.n_kc"].notna(), "model"].unique())


def _multi_nkc(df) -> bool:
    """Whether some hash model of ``df`` was run at two or more N_KC (a curve, not a point)."""
    if "encoder.n_kc" not in df.columns:
        return False
    per_model = df.dropna(subset=["encoder.n_kc"]).groupby("model")["encoder.n_kc"].nunique()
    return bool((per_model >= 2).any())


def n_configurations(df) -> int:
    """How many configurations (rows of the success table) ``df`` holds."""
    return len(config_table(df))


def paper_figures(df, n_per_group: int = 10, frame: str = "world") -> dict[str, tuple]:
    """{file: (Figure, caption)} for Fig. 3A/3B per hash model (maps in ``frame``) and, if some
    model was run at two or more N_KC, Fig. 4A/4B."""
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
    if hashes and _multi_nkc(df):
        figs["fig4a_success_vs_nkc.png"] = (an.plot_success_vs_nkc(df),
                                            "success rate vs N_KC, 95% Wilson intervals")
        figs["fig4b_success_vs_item_bits.png"] = (
            an.plot_success_vs_item_bits(df),
            "success vs bits per stored item: measured, and the entropy bound N_KC·H(κ)")
    return figs


def memory_figures(df) -> dict[str, tuple]:
    """{file: (Figure, caption)} for success vs total memory (two or more configurations), and
    stored memory vs MBON (sparse FlyHash run with both readouts)."""
    figs = {}
    if n_configurations(df) < 2:
        return figs
    d = an.add_memory_bits(df)
    figs["success_vs_memory_bits.png"] = (an.plot_success_vs_memory(d),
                                          "success vs total memory held by the readout")
    if "encoder.kappa" in d.columns:
        sparse = d[d["encoder"].eq("FlyHash") & d["encoder.kappa"].isin([0.05, 0.1])]
        if sparse["readout"].nunique() > 1:
            if _multi_nkc(sparse):
                figs["memory_vs_mbon_success_vs_nkc.png"] = (
                    an.plot_success_vs_nkc(sparse),
                    "sparse FlyHash, stored memory vs MBON: success vs N_KC")
            figs["memory_vs_mbon_success_vs_memory_bits.png"] = (
                an.plot_success_vs_memory(sparse),
                "sparse FlyHash, stored memory vs MBON: success vs total memory bits")
    return figs


def mbon_kappas(df) -> list[float]:
    """The κ of the FlyHash MBON readouts in ``df`` (empty for a stored-memory run)."""
    if "encoder.kappa" not in df.columns:
        return []
    rows = df[df["readout"].isin(MBON_READOUTS) & df["encoder"].eq("FlyHash")]
    return sorted(float(k) for k in rows["encoder.kappa"].dropna().unique())


def capacity_figure(results: Path, kappas=(0.05, 0.1)) -> tuple[dict[str, tuple], object]:
    """The false-familiar figure and its table at each κ of ``kappas``, or ({}, None) if the run
    kept no route views or ``kappas`` is empty."""
    if not kappas:
        return {}, None
    try:
        views = an.route_views(results)
    except ValueError:
        return {}, None
    table = capacity_table(views, CAPACITY_KCS, kappas=list(kappas), n_seeds=4, n_random=100)
    caption = (f"MBON false-familiar rate: formula vs measured on {len(views)} route views "
               "(even stored, odd queried), random images and random k-subsets")
    return {"capacity_false_familiar.png": (an.plot_false_familiar(table), caption)}, table


def theory_tables(df) -> tuple[pd.DataFrame, pd.DataFrame, str]:
    """Tables 1 and 2 for what ``df`` ran: its encoders, its FlyHash κ (one block each) and its
    N_KC; the ``MBON bits`` column only if it ran an MBON readout. Also the heading's κ text."""
    encoders = set(df["encoder"].dropna())
    kappas = (sorted(float(k) for k in df.loc[df["encoder"].eq("FlyHash"), "encoder.kappa"]
                     .dropna().unique()) if "encoder.kappa" in df.columns else [])
    n_kcs = (sorted(int(n) for n in df["encoder.n_kc"].dropna().unique())
             if "encoder.n_kc" in df.columns else []) or [1000]
    ran = set()      # (Table 1's model label, N_KC) of every hash configuration run
    for _, r in df.dropna(subset=["encoder.n_kc"] if "encoder.n_kc" in df else []).iterrows():
        if r["encoder"] in ("FlyHash", "LSH") and "encoder.n_kc" in df:
            label = (f"FlyHash κ={float(r['encoder.kappa']):g}" if r["encoder"] == "FlyHash"
                     else "LSH")
            ran.add((label, int(r["encoder.n_kc"])))
    sizes, ops = [], []
    for i, kappa in enumerate(kappas or [0.05]):
        size, op = (model_size_table(n_kcs=n_kcs, kappa=kappa),
                    operation_table(n_kcs=n_kcs, kappa=kappa))
        keep = pd.Series([(m, None if pd.isna(n) else int(n)) in ran
                          for m, n in zip(size["model"], size["N_KC"], strict=True)])
        if i > 0:
            keep &= size["model"].str.startswith("FlyHash")
        else:
            keep |= size["model"].eq("PerfectMemory") & ("PerfectMemory" in encoders)
        sizes.append(size[keep.to_numpy()])
        ops.append(op[keep.to_numpy()])
    order = {"FlyHash": 0, "LSH": 1, "PerfectMemory": 2}
    size = pd.concat(sizes, ignore_index=True)
    op = pd.concat(ops, ignore_index=True)
    rank = size["model"].map(lambda m: order.get(m.split(" ")[0], 3))
    size = size.assign(_r=rank).sort_values("_r", kind="stable").drop(columns="_r")
    op = op.assign(_r=op["model"].map(lambda m: order.get(m.split(" ")[0], 3))).sort_values(
        "_r", kind="stable").drop(columns="_r")
    if not set(df["readout"].dropna()) & set(MBON_READOUTS):
        size = size.drop(columns="MBON bits")
    kappa_text = ", ".join(f"{k:g}" for k in kappas)
    return size.reset_index(drop=True), op.reset_index(drop=True), kappa_text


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


def suite_section(df) -> tuple[dict[str, tuple], list[str]]:
    """A suite's figure and tables (mbnav.analysis.suite) as markdown lines, if ``df`` spans
    two or more instances; else ({}, []). With perfect memory run 10 times or more on each
    instance, the pooled tables keep the valid instances only."""
    from mbnav.analysis import suite as su

    if not su.is_suite(df):
        return {}, []
    d = su.with_instance(df)
    lines = [f"## The suite: {d['instance'].nunique()} instances", ""]
    try:
        valid = su.validity(d)
    except ValueError:             # no perfect memory here: every instance counts
        valid = None
    if valid is not None and valid["n"].min() >= 10:
        lines += ["An instance is valid when perfect memory succeeds in at least 9 of 10 "
                  "trials (mbnav.analysis.suite.validity).", "",
                  to_markdown(su.valid_fraction(valid)), ""]
        d = su.restrict_to_valid(d, valid)
        lines += [f"The tables and the figure below keep the {d['instance'].nunique()} valid "
                  "instances.", ""]
    if d.empty:
        return {}, lines
    lines += ["Success pooled over instances, with a 95% interval from a bootstrap over "
              "instances, and the quartiles of the per-instance rates:", "",
              to_markdown(su.pooled(d)), ""]
    if "model" in d and (d["model"] == su.REFERENCE).any() and d["model"].nunique() > 1:
        lines += ["Each cell against perfect memory, instance by instance (mean difference "
                  "of the rates, its bootstrap interval, instances ahead / behind / level):", "",
                  to_markdown(su.paired_with_reference(d)), ""]
        if "encoder.n_kc" in d and d["encoder.n_kc"].nunique() > 1:
            lines += ["Each instance's difficulty: perfect memory's rate and the smallest N_KC "
                      "at which each hash model reaches 90% there:", "",
                      to_markdown(su.difficulty(d)), ""]
    figs = {}
    if "encoder.n_kc" in d and d["encoder.n_kc"].nunique() > 1:
        figs["suite_success_vs_nkc.png"] = (
            su.plot_pooled(d), "success pooled over the suite's instances against N_KC, one "
            "panel per world (bands: 95% bootstrap intervals over instances)")
    return figs, lines


def _markdown(results: Path, df, captions: dict[str, str], cmd: str, capacity,
              ladder_lines: list[str] = (), suite_lines: list[str] = ()) -> str:
    lines = [f"# mbnav results: {results}", "",
             f"{len(df)} trials in {df['run_dir'].nunique()} run folder(s) of "
             f"{where_label(df) or 'an unnamed world'}. "
             f"Regenerate this page and its figures with: `{cmd}`", "",
             "## Success per configuration (95% Wilson intervals)", "",
             to_markdown(config_table(df)), ""]
    if "fig4a_success_vs_nkc.png" not in captions:
        lines += ["No model here was run at two or more N_KC, so there is no curve of success "
                  "against N_KC (Fig. 4A, 4B): the table above is the result.", ""]
    paired = paired_table(df)
    if paired is not None:
        lines += ["## Each configuration against perfect memory, trial by trial", "",
                  "Trial i of every cell starts from the same pose, so each cell pairs up with "
                  "perfect memory's: how many pairs both succeed, only one of them, and McNemar's "
                  "exact p on the pairs where they differ (mbnav.analysis.paired_success).", "",
                  to_markdown(paired), ""]
    size, ops, kappas = theory_tables(df)
    where = "N_PN = 726" + (f", κ = {kappas}" if kappas else "")
    lines += [f"## Table 1 — model sizes in bits (mbnav.theory, {where})", "",
              "The encoders, κ and N_KC of these results.", "",
              to_markdown(size), "",
              f"## Table 2 — operations per view and per stored item (mbnav.theory, {where})", "",
              to_markdown(ops), ""]
    if capacity is not None:
        cols = ["kappa", "n_kc", "m", "predicted", "predicted_fixed_k", "control",
                "random_views", "random", "route"]
        lines += ["## MBON false familiarity: formula vs measured", "",
                  to_markdown(capacity[cols]), ""]
    lines += [*ladder_lines, *suite_lines, "## Figures", ""]
    for name, caption in captions.items():
        lines += [f"### {name}", "", f"![{caption}]({name})", "",
                  f"{caption}. Regenerate: `{cmd}`", ""]
    return "\n".join(lines)


def write_report(results_dir: str | Path, out: str | Path | None = None,
                 n_per_group: int = 10, capacity: bool = True,
                 frame: str = "world", df=None) -> list[Path]:
    """Write the figures and ``summary.md`` for ``results_dir``; return the paths written.

    ``df``: the results already loaded (``mbnav.analysis.load_results(results_dir)``). Every
    figure and the page are made in memory first; then each file is written atomically."""
    results = Path(results_dir)
    df = an.load_results(results) if df is None else df
    out = Path(out) if out is not None else results / "report"
    ladder_figs, ladder_lines = ladder_section(df)
    noise_figs, noise_lines = noise_section(df)
    base = noise_baseline(df) if noise_figs else df   # a noise ladder: its baseline cells
    if ladder_figs:             # the paper's figures at the knob's lowest level, not pooled
        lowest = df[ladder.KNOB].min()
        base = df[df[ladder.KNOB] == lowest]
    figs = {**paper_figures(base, n_per_group, frame), **memory_figures(base)}
    if ladder_figs:
        figs = {k: (f, f"{c} ({ladder.KNOB} = {lowest:g})") for k, (f, c) in figs.items()}
        figs.update(ladder_figs)
    suite_figs, suite_lines = suite_section(df)
    figs.update(suite_figs)
    figs.update(noise_figs)
    suite_lines = [*suite_lines, *noise_lines]
    table = None
    if capacity:
        cap, table = capacity_figure(results, mbon_kappas(df))
        figs.update(cap)
    captions = {name: caption for name, (_, caption) in figs.items()}
    cmd = "python -m mbnav.report " + shlex.quote(str(results))
    if out != results / "report":
        cmd += " --out " + shlex.quote(str(out))
    if not capacity:
        cmd += " --no-capacity"
    if n_per_group != 10:
        cmd += f" --n-per-group {n_per_group}"
    if frame != "world":
        cmd += f" --frame {frame}"
    page = _markdown(results, df, captions, cmd, table, ladder_lines, suite_lines)
    out.mkdir(parents=True, exist_ok=True)
    for name in ["summary.md", *captions]:
        if (out / name).is_dir() or ((out / name).exists() and not (out / name).is_file()):
            raise fail("--out", out, f"a folder where {name} can be written ({name} in it is "
                       "not a regular file)", as_typed=True)
    for name, (fig, _) in figs.items():
        save_figure(fig, out / name, dpi=130)
    atomic_write_bytes(out / "summary.md", page.encode())
    return [out / "summary.md", *(out / n for n in captions)]


def check_out(folder: str | Path, option: str = "--out") -> Path:
    """``folder`` if it is a folder this process can write in, or one it can create (nothing is
    created here); else the one-line ValueError ``--out=<folder> is invalid: must be a folder that
    can be written (<reason>)``."""
    def bad(reason: str) -> ValueError:
        return fail(option, folder, f"a folder that can be written ({reason})", as_typed=True)

    if not str(folder).strip():
        raise bad("empty name")
    p = Path(folder)
    if p.is_symlink() and not p.exists():
        raise bad("a link to nothing")
    probe = p
    while not probe.exists():
        if probe.is_symlink():
            raise bad(f"{probe} is a link to nothing")
        if probe == probe.parent:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise bad(os.strerror(errno.ENOTDIR) if probe != p else "it is a file, not a folder")
    try:   # the real test where it matters (os.access says yes to root): a file made and removed
        with tempfile.NamedTemporaryFile(dir=probe, prefix=".write_test.", suffix=".tmp"):
            pass
    except OSError as err:
        raise bad(err.strerror or str(err)) from None
    return p


def check_results_dir(folder: str | Path) -> Path:
    """``folder`` if it is an existing folder, else a one-line ValueError (``RESULTS_DIR=...``)."""
    p = Path(folder)
    if not str(folder).strip():
        raise fail("RESULTS_DIR", repr(str(folder)), "a folder that exists", as_typed=True)
    if not p.exists():
        raise fail("RESULTS_DIR", folder, "a folder that exists", as_typed=True)
    if not p.is_dir():
        raise fail("RESULTS_DIR", folder, "a folder (it is a file)", as_typed=True)
    return p


def check_results(folder: str | Path):
    """The trials below ``folder`` (:func:`mbnav.analysis.load_results`), or a one-line
    ValueError ``RESULTS_DIR=<folder> is invalid: must be ...``."""
    p = check_results_dir(folder)
    try:
        return an.load_results(p)
    except (ValueError, OSError, zipfile.BadZipFile, KeyError) as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise fail("RESULTS_DIR", folder, "a run or multirun folder written by mbnav.run, "
                   f"with {TABLE_FILE} or {TRIALS_DIR}/*.json ({reason})", as_typed=True) from None


def check_n_per_group(text: str) -> int:
    """``--n-per-group`` as an integer >= 1 (as typed: ``3``, not ``3.0``, ``nan`` or ``0``)."""
    try:
        n = int(str(text).strip())
    except ValueError:
        n = None
    if n is None or n < 1:
        raise fail("--n-per-group", text, "an integer >= 1", as_typed=True)
    return n


def _unreadable(folder, err: BaseException) -> ValueError:
    """A file below RESULTS_DIR that could not be read, as the one-line error."""
    reason = (str(err).splitlines() or [""])[0] or type(err).__name__
    return fail("RESULTS_DIR", folder, f"a run or multirun folder whose files can be read "
                f"({type(err).__name__}: {reason})", as_typed=True)


def parser() -> Parser:
    """The argument parser of ``mbnav-report`` (``--version``, one-line errors)."""
    p = Parser(prog=PROG, description="Figures and a markdown summary of mbnav results: those "
               "the results can fill, each written atomically.")
    p.add_argument("results_dir", metavar="RESULTS_DIR",
                   help="a run folder or a multirun folder written by mbnav.run (it must exist "
                   f"and hold {TABLE_FILE} or {TRIALS_DIR}/*.json)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output folder, created if missing; it must be a folder that can be "
                   "written (default RESULTS_DIR/report)")
    p.add_argument("--n-per-group", default="10", metavar="N",
                   help="trajectories drawn per N_KC panel of Fig. 3A: an integer >= 1 "
                   "(default 10)")
    p.add_argument("--no-capacity", action="store_true",
                   help="skip the MBON false-familiar measurement (the one part that builds "
                   "models; it runs only for results with a FlyHash MBON)")
    p.add_argument("--frame", default="world", metavar="FRAME",
                   help="map frame: world (x, y), or paper: (y, -x) as the paper's Fig. 3 "
                   "(default world)")
    return p


def main(argv: list[str] | None = None) -> int:
    """``mbnav-report``: check every option, then write the report; 0, or 2 with one line."""
    p = parser()
    a = p.parse_args(argv)
    out = a.out
    try:
        n_per_group = check_n_per_group(a.n_per_group)
        if a.frame not in FRAMES:
            raise fail("--frame", a.frame, f"one of {', '.join(FRAMES)}", as_typed=True)
        check_results_dir(a.results_dir)
        out = check_out(a.out if a.out is not None else Path(a.results_dir) / "report")
        df = check_results(a.results_dir)
        try:
            paths = write_report(a.results_dir, a.out, n_per_group,
                                 capacity=not a.no_capacity, frame=a.frame, df=df)
        except ValueError as e:
            if str(e).startswith("--out="):
                raise
            raise _unreadable(a.results_dir, e) from None
        except OSError as e:
            if e.filename is not None and Path(e.filename).resolve().is_relative_to(
                    Path(out).resolve()):
                raise fail("--out", out, f"a folder that can be written ({e.strerror or e})",
                           as_typed=True) from None
            raise _unreadable(a.results_dir, e) from None
        except (zipfile.BadZipFile, EOFError, KeyError) as e:
            raise _unreadable(a.results_dir, e) from None
    except ValueError as e:
        print(f"{PROG}: error: {str(e).splitlines()[0]}", file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
