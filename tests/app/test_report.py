"""``python -m mbnav.report`` on a real tiny multirun: it writes every figure and summary.md."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import TINY_COMMON, TINY_GRID

from mbnav.cli import report


@pytest.fixture(scope="session")
def written(tiny_results, tmp_path_factory) -> tuple[Path, list[Path]]:
    out = tmp_path_factory.mktemp("report")
    return out, report.write_report(tiny_results, out)


def test_report_writes_every_figure(written):
    out, paths = written
    names = {p.name for p in paths}
    for expected in ("summary.md", "fig4a_success_vs_nkc.png", "fig4b_success_vs_item_bits.png",
                     "fig3a_trajectories_flyhash_kappa0.1.png", "fig3b_final_positions_lsh.png",
                     "success_vs_memory_bits.png", "memory_vs_mbon_success_vs_nkc.png",
                     "memory_vs_mbon_success_vs_memory_bits.png", "capacity_false_familiar.png"):
        assert expected in names
    for p in paths:
        assert p.is_file() and p.stat().st_size > 500
        if p.suffix == ".png":
            assert p.read_bytes()[:4] == b"\x89PNG"


def cells(line: str) -> list[str]:
    """The stripped cells of one markdown table row."""
    return [c.strip() for c in line.strip().strip("|").split("|")]


def section(md: str, heading: str) -> str:
    return md.split(heading)[1].split("\n## ")[0]


def test_summary_tables_and_commands(written, tiny_results):
    out, paths = written
    md = (out / "summary.md").read_text()
    cmd = f"python -m mbnav.report {tiny_results} --out {out}"
    figures = [p.name for p in paths if p.suffix == ".png"]
    for name in figures:                      # each figure shown, with its command beside it
        assert f"]({name})" in md
        block = md.split(f"### {name}")[1].split("###")[0]
        assert f"Regenerate: `{cmd}`" in block
    success = section(md, "## Success per configuration")
    rows = [cells(ln) for ln in success.splitlines() if ln.startswith("| ")][1:]
    assert len(rows) == len(TINY_GRID)
    assert any(r[0] == "FlyHash κ=0.1 + MBON" and "300" in r for r in rows)
    paired = section(md, "## Each configuration against perfect memory")
    assert len([ln for ln in paired.splitlines() if ln.startswith("| FlyHash")
                or ln.startswith("| LSH")]) == len(TINY_GRID) - 1
    # Table 1 and 2 for what ran: FlyHash κ = 0.1 at 300 and 1200 KCs, LSH at 300, perfect
    # memory; the MBON column since an MBON ran; no κ = 0.05 and no N_KC that was not run
    table1 = section(md, "## Table 1")
    assert "κ = 0.1)" in md.split("## Table 1")[1].splitlines()[0]
    t1 = [cells(ln) for ln in table1.splitlines() if ln.startswith("| ")]
    assert t1[0][-1] == "MBON bits"
    assert [r[:3] for r in t1[1:]] == [["FlyHash κ=0.1", "300", "217,800"],
                                       ["FlyHash κ=0.1", "1,200", "871,200"],   # 726 · 1200
                                       ["LSH", "300", "13,939,200"],            # 726 · 300 · 64
                                       ["PerfectMemory", "–", "0"]]
    assert "κ=0.05" not in table1
    t2 = [cells(ln) for ln in section(md, "## Table 2").splitlines() if ln.startswith("| ")]
    assert t2[-1] == ["PerfectMemory", "–", "0", "0", "0", "0", "727", "1,451", "–"]
    assert "## MBON false familiarity" in md


def test_report_of_one_configuration_draws_only_what_it_has(tiny_results, tmp_path):
    """One stored-memory FlyHash κ = 0.1 run at 300 KCs: maps and the success table; no curve of
    one point, no κ = 0.05 rows, no MBON column or capacity section."""
    run = tiny_results / "1"
    paths = report.write_report(run, tmp_path / "one", capacity=True)
    names = {p.name for p in paths}
    assert names == {"summary.md", "fig3a_trajectories_flyhash_kappa0.1.png",
                     "fig3b_final_positions_flyhash_kappa0.1.png"}
    md = (tmp_path / "one" / "summary.md").read_text()
    assert "no curve of success against N_KC" in md
    t1 = [cells(ln) for ln in section(md, "## Table 1").splitlines() if ln.startswith("| ")]
    assert "MBON bits" not in t1[0] and [r[:2] for r in t1[1:]] == [["FlyHash κ=0.1", "300"]]
    assert "κ=0.05" not in md and "MBON false familiarity" not in md
    rows = [cells(ln) for ln in section(md, "## Success per configuration").splitlines()
            if ln.startswith("| ")]
    assert len(rows) == 2 and rows[1][0] == "FlyHash κ=0.1"


def test_cli_runs_and_reports_errors(tiny_results, tmp_path):
    ok = subprocess.run([sys.executable, "-m", "mbnav.report", str(tiny_results / "0"),
                         "--out", str(tmp_path / "r"), "--no-capacity"],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "r" / "summary.md").is_file()
    assert "--no-capacity" in (tmp_path / "r" / "summary.md").read_text()
    assert not (tmp_path / "r" / "capacity_false_familiar.png").exists()
    bad = subprocess.run([sys.executable, "-m", "mbnav.report", str(tmp_path / "nothing")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2
    assert bad.stderr == (f"mbnav-report: error: RESULTS_DIR={tmp_path / 'nothing'} is invalid: "
                          "must be a folder that exists\n")
    version = subprocess.run([sys.executable, "-m", "mbnav.report", "--version"],
                             capture_output=True, text=True, timeout=60)
    assert version.returncode == 0 and re.fullmatch(r"mbnav \S+\n", version.stdout)
    helped = subprocess.run([sys.executable, "-m", "mbnav.report", "--help"],
                            capture_output=True, text=True, timeout=60)
    assert helped.stdout.startswith("usage: mbnav-report ")
    for action in report.parser()._actions:      # every option explains itself
        assert action.help and action.help != "==SUPPRESS==", action.dest


@pytest.mark.slow
def test_report_on_a_hydra_multirun_from_the_command_line(tmp_path):
    """End to end through the real CLI: ``mbnav.run -m experiment=smoke`` then the report."""
    sweep = tmp_path / "smoke"
    run = subprocess.run([sys.executable, "-m", "mbnav.run", "-m", "experiment=smoke", "trials=1",
                          f"hydra.sweep.dir={sweep}", f"cache_dir={tmp_path / 'cache'}",
                          "hydra.launcher.n_jobs=1"],
                         capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-2000:]
    assert (sweep / "multirun.yaml").is_file()
    paths = report.write_report(sweep, capacity=False)
    names = {p.name for p in paths}
    assert {"summary.md", "fig3a_trajectories_lsh.png", "success_vs_memory_bits.png"} <= names
    assert "fig4a_success_vs_nkc.png" not in names       # one N_KC per model: no curve to draw
    md = (sweep / "report" / "summary.md").read_text()
    assert "no curve of success against N_KC" in md
    names = [cells(ln)[0] for ln in md.splitlines() if ln.startswith("| ")]
    assert "LSH" in names and "FlyHash κ=0.1" in names


def test_report_of_a_ladder_sweep_adds_its_figure_and_tables(tmp_path):
    """Real runs at two levels of noise.image: the report adds ladder.png and both tables, and
    draws the paper's figures at the lowest level only."""
    from hydra import compose, initialize_config_dir

    from mbnav.experiment import CONF_DIR, run

    root = tmp_path / "ladder"
    grid = [(enc, level) for enc in (["encoder=lsh", "encoder.n_kc=300"], ["encoder=perfect"])
            for level in (0.0, 128.0)]
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        for i, (enc, level) in enumerate(grid):
            cfg = compose("config", overrides=[*enc, *TINY_COMMON, "trials=2",
                                               f"noise.image={level}", "figures=false",
                                               f"cache_dir={tmp_path / 'cache'}"])
            run(cfg, run_dir=root / str(i))
    paths = report.write_report(root, capacity=False)
    assert "ladder.png" in {p.name for p in paths}
    md = (root / "report" / "summary.md").read_text()
    ladder_part = md.split("## Difficulty ladder: noise.image = 0, 128")[1].split("## Figures")[0]
    lsh = next(cells(ln) for ln in ladder_part.splitlines() if cells(ln)[:2] == ["LSH", "300"])
    assert len(lsh) == 4 and all(re.fullmatch(r"[0-2]/2 \(\d+\.\d\d m\)", c) for c in lsh[2:])
    assert "Where success falls to 50%" in ladder_part and "N_KC = 300" in ladder_part
    paired = section(md, "## Each configuration against perfect memory")
    table = [cells(ln) for ln in paired.splitlines() if ln.startswith("| ")]
    rows = [r for r in table if r[0] == "LSH"]
    pairs = table[0].index("pairs")
    assert len(rows) == 2 and all(r[pairs] == "2" for r in rows)  # one per level, 2 pairs each
    assert "LSH: final positions of 4 trials (noise.image = 0)" in md   # LSH and perfect memory
    assert "fig4a_success_vs_nkc.png" not in {p.name for p in paths}    # one N_KC: no curve
