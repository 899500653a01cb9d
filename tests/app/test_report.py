"""``python -m mbnav.report`` on a real tiny multirun: it writes every figure and summary.md."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import TINY_COMMON, TINY_GRID

from mbnav import report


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


def test_summary_tables_and_commands(written, tiny_results):
    out, paths = written
    md = (out / "summary.md").read_text()
    cmd = f"python -m mbnav.report {tiny_results} --out {out}"
    figures = [p.name for p in paths if p.suffix == ".png"]
    for name in figures:                      # each figure shown, with its command beside it
        assert f"]({name})" in md
        block = md.split(f"### {name}")[1].split("###")[0]
        assert f"Regenerate: `{cmd}`" in block
    success = md.split("## Success per configuration")[1].split("##")[0]
    rows = [ln for ln in success.splitlines() if ln.startswith("| ") and "model" not in ln]
    assert len(rows) == len(TINY_GRID)
    assert any("FlyHash κ=0.1 + MBON" in r and "| 300 |" in r for r in rows)
    paired = md.split("## Each configuration against perfect memory")[1].split("\n## ")[0]
    assert len([ln for ln in paired.splitlines() if ln.startswith("| FlyHash")
                or ln.startswith("| LSH")]) == len(TINY_GRID) - 1
    assert "Table 1" in md and "| 23,232,000 |" in md        # 726 · 32,000 bits of binary W
    assert re.search(r"\| PerfectMemory \| – \| 0 \| 0 \| 0 \| 0 \| 727 \| 1451 \|", md)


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
    assert bad.stderr.strip().startswith("error: path=") and bad.stderr.count("\n") == 1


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
    assert {"fig4a_success_vs_nkc.png", "summary.md"} <= {p.name for p in paths}
    md = (sweep / "report" / "summary.md").read_text()
    assert "| LSH |" in md and "| FlyHash κ=0.1 |" in md


def test_report_of_a_ladder_sweep_adds_its_figure_and_tables(tmp_path):
    """Real runs at two levels of noise.image: the report adds ladder.png and both tables, and
    draws the paper's figures at the lowest level only."""
    from hydra import compose, initialize_config_dir

    from mbnav.run import CONF_DIR, run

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
    section = md.split("## Difficulty ladder: noise.image = 0, 128")[1].split("## Figures")[0]
    lsh = next(ln for ln in section.splitlines() if ln.startswith("| LSH | 300 |"))
    assert re.fullmatch(r"\| LSH \| 300 \| [0-2]/2 \(\d+\.\d\d m\) \| [0-2]/2 \(\d+\.\d\d m\) \|",
                        lsh)
    assert "Where success falls to 50%" in section and "N_KC = 300" in section
    paired = md.split("## Each configuration against perfect memory")[1].split("\n## ")[0]
    rows = [ln for ln in paired.splitlines() if ln.startswith("| LSH |")]
    assert len(rows) == 2 and all("| 2 |" in r for r in rows)   # one per level, 2 pairs each
    assert "success rate vs N_KC, 95% Wilson intervals (noise.image = 0)" in md
