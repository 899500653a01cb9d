"""Bad input for ``mbnav-report``, case by case: every option and every path it reads or writes.

Each case runs the real ``mbnav.report.main`` on a real run folder (the session's tiny results) or
on a broken copy of it. A rejected case must exit with status 2 and exactly one line on stderr,
``mbnav-report: error: <name>=<value> is invalid: must be ...``, naming the option; nothing is
written. An accepted case (a huge ``--n-per-group``, a link to a results folder or to an output
folder) must exit 0 and write its summary.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mbnav.cli import report

RUN = "1"       # FlyHash κ = 0.1, 300 KCs, stored memory: one configuration, quick to report


def _call(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        rc = report.main(argv)
    except SystemExit as stop:          # argparse's own exits (--version, its usage errors)
        rc = stop.code
    out, err = capsys.readouterr()
    return rc, out, err


def _reject(argv, capsys, starts: str, contains: str = "") -> str:
    rc, out, err = _call(argv, capsys)
    assert rc == 2, (argv, rc, out, err)
    assert err.count("\n") == 1 and err.endswith("\n"), err        # one line, no traceback
    assert err.startswith(f"mbnav-report: error: {starts}"), err
    assert "Traceback" not in err and contains in err, err
    return err


@pytest.fixture()
def run_copy(tiny_results, tmp_path) -> Path:
    """A private copy of one real run folder, to break."""
    dst = tmp_path / "run"
    shutil.copytree(tiny_results / RUN, dst, ignore=shutil.ignore_patterns("report", "*.png"))
    return dst


# --- numeric and choice options: NaN, inf, 0, negative, fractional, wrong type -------------------
@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "0", "-1", "-0", "1.5", "3.0", "1e3",
                                   "abc", "", "0x10", "True", "1_0x"])
def test_n_per_group_rejects(value, tiny_results, tmp_path, capsys):
    _reject([str(tiny_results / RUN), "--out", str(tmp_path / "o"), "--n-per-group", value],
            capsys, f"--n-per-group={value} is invalid: must be an integer >= 1")
    assert not (tmp_path / "o").exists()                # checked before any work


@pytest.mark.parametrize("value", ["north", "", "PAPER", "1", "nan"])
def test_frame_rejects(value, tiny_results, tmp_path, capsys):
    _reject([str(tiny_results / RUN), "--out", str(tmp_path / "o"), "--frame", value], capsys,
            f"--frame={value} is invalid: must be one of world, paper")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("argv", [[], ["--out"], ["a", "b"], ["a", "--bogus"],
                                  ["a", "--n-per-group"], ["a", "--no-capacity=1"]])
def test_usage_errors_are_one_line(argv, capsys):
    _reject(argv, capsys, "")


def test_version(capsys):
    rc, out, err = _call(["--version"], capsys)
    assert rc == 0 and out.startswith("mbnav ") and out.count("\n") == 1 and not err


# --- RESULTS_DIR: every odd kind of path ---------------------------------------------------------
def test_results_dir_rejects_odd_paths(tmp_path, capsys):
    cases = {}
    cases["missing"] = tmp_path / "missing"
    (tmp_path / "file.csv").write_text("a,b\n1,2\n")
    cases["file"] = tmp_path / "file.csv"
    os.mkfifo(tmp_path / "fifo")
    cases["fifo"] = tmp_path / "fifo"
    cases["device"] = Path("/dev/null")
    (tmp_path / "empty").mkdir()
    cases["empty folder"] = tmp_path / "empty"
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("no trials here\n")
    cases["folder without results"] = tmp_path / "other"
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    cases["dangling link"] = tmp_path / "dangling"
    expected = {"missing": "a folder that exists", "dangling link": "a folder that exists",
                "file": "a folder (it is a file)", "fifo": "a folder (it is a file)",
                "device": "a folder (it is a file)"}
    for name, path in cases.items():
        err = _reject([str(path), "--out", str(tmp_path / "o")], capsys,
                      f"RESULTS_DIR={path} is invalid: must be ",
                      expected.get(name, "a run or multirun folder written by mbnav.run"))
        assert name and err
    _reject([""], capsys, "RESULTS_DIR='' is invalid: must be a folder that exists")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("broken", ["trials.csv garbage", "trials.csv empty", "trials.csv binary"])
def test_results_dir_with_a_broken_trial_table(broken, run_copy, tmp_path, capsys):
    table = run_copy / "trials.csv"
    if broken == "trials.csv garbage":
        table.write_text('"unclosed,quote\n1,2,3\n')
    elif broken == "trials.csv empty":
        table.write_text("")
    else:
        table.write_bytes(bytes(range(256)) * 8)
    shutil.rmtree(run_copy / "trials")             # no per-trial JSON to fall back on
    _reject([str(run_copy), "--out", str(tmp_path / "o"), "--no-capacity"], capsys,
            f"RESULTS_DIR={run_copy} is invalid: must be a run or multirun folder")


@pytest.mark.parametrize("broken", ["trial npz", "world json", "world json empty"])
def test_results_dir_with_a_broken_file_inside(broken, run_copy, tmp_path, capsys):
    """A run whose table reads but whose trial arrays or world do not: one line naming the
    results folder and the failure, no traceback, nothing written."""
    target = {"trial npz": run_copy / "trials" / "000000.npz",
              "world json": run_copy / "world.json",
              "world json empty": run_copy / "world.json"}[broken]
    assert target.is_file()
    target.write_bytes(b"" if broken.endswith("empty") else b"not what it claims to be")
    _reject([str(run_copy), "--out", str(tmp_path / "o"), "--no-capacity"], capsys,
            f"RESULTS_DIR={run_copy} is invalid: must be a run or multirun folder")
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_results_dir_with_a_broken_training_drive_still_reports(run_copy, tmp_path, capsys):
    """training.npz unreadable: the maps are drawn without the training route, as for a run that
    kept none (it is optional); everything else is written."""
    (run_copy / "training.npz").write_bytes(b"not an npz")
    rc, out, err = _call([str(run_copy), "--out", str(tmp_path / "o"), "--no-capacity"], capsys)
    assert rc == 0, err
    assert (tmp_path / "o" / "fig3a_trajectories_flyhash_kappa0.1.png").is_file()


# --- --out: every odd kind of path ---------------------------------------------------------------
def test_out_rejects_odd_paths(tiny_results, tmp_path, capsys):
    run = str(tiny_results / RUN)
    (tmp_path / "file").write_text("x")
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    cases = {
        tmp_path / "file" / "x": "a folder that can be written (Not a directory)",
        tmp_path / "file" / "x" / "y": "a folder that can be written (Not a directory)",
        tmp_path / "file": "a folder that can be written (it is a file, not a folder)",
        tmp_path / "fifo": "a folder that can be written (it is a file, not a folder)",
        Path("/dev/null"): "a folder that can be written (it is a file, not a folder)",
        tmp_path / "dangling": "a folder that can be written (a link to nothing)",
        tmp_path / "dangling" / "x": "a folder that can be written (",
    }
    for path, allowed in cases.items():
        _reject([run, "--out", str(path)], capsys, f"--out={path} is invalid: must be {allowed}")
    _reject([run, "--out", ""], capsys, "--out= is invalid: must be a folder that can be written")
    _reject([run, "--out", "/proc/version/x"], capsys, "--out=/proc/version/x is invalid: must "
            "be a folder that can be written (Not a directory)")
    assert not (tmp_path / "nowhere").exists()


def test_out_default_under_a_read_only_results_folder(tmp_path, capsys):
    """RESULTS_DIR/report where RESULTS_DIR is a file: the results are named, not --out."""
    (tmp_path / "results.txt").write_text("x")
    _reject([str(tmp_path / "results.txt")], capsys,
            f"RESULTS_DIR={tmp_path / 'results.txt'} is invalid: must be a folder (it is a file)")


@pytest.mark.parametrize("name", ["summary.md", "fig3a_trajectories_flyhash_kappa0.1.png"])
def test_out_holding_a_folder_where_a_file_goes(name, tiny_results, tmp_path, capsys):
    out = tmp_path / "o"
    (out / name).mkdir(parents=True)
    _reject([str(tiny_results / RUN), "--out", str(out), "--no-capacity"], capsys,
            f"--out={out} is invalid: must be a folder where {name} can be written")
    assert sorted(p.name for p in out.iterdir()) == [name]           # nothing half-written


# --- accepted: odd but valid --------------------------------------------------------------------
def test_accepted_odd_but_valid_input(tiny_results, tmp_path, capsys):
    """A huge --n-per-group (every trial drawn), RESULTS_DIR and --out given as links, a leading
    plus sign: all run and write the same files."""
    (tmp_path / "results-link").symlink_to(tiny_results / RUN)
    (tmp_path / "real-out").mkdir()
    (tmp_path / "out-link").symlink_to(tmp_path / "real-out")
    rc, out, err = _call([str(tmp_path / "results-link"), "--out", str(tmp_path / "out-link"),
                          "--n-per-group", "99999999999999999999", "--no-capacity"], capsys)
    assert rc == 0, err
    written = sorted(p.name for p in (tmp_path / "real-out").iterdir())
    assert written == ["fig3a_trajectories_flyhash_kappa0.1.png",
                       "fig3b_final_positions_flyhash_kappa0.1.png", "summary.md"]
    page = (tmp_path / "real-out" / "summary.md").read_text()
    assert "--n-per-group 99999999999999999999" in page
    assert not [p for p in (tmp_path / "real-out").iterdir() if p.name.startswith(".")]
    rc, out, err = _call([str(tiny_results / RUN), "--out", str(tmp_path / "new" / "deep"),
                          "--n-per-group", "+2", "--frame", "paper", "--no-capacity"], capsys)
    assert rc == 0, err
    assert (tmp_path / "new" / "deep" / "summary.md").is_file()


def test_console_script_name_in_a_real_process(tiny_results, tmp_path):
    """Through ``python -m mbnav.report``: the same one line, with the program's name."""
    (tmp_path / "file").write_text("x")
    bad = subprocess.run([sys.executable, "-m", "mbnav.report", str(tiny_results / RUN),
                          "--out", str(tmp_path / "file" / "x")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2
    assert bad.stderr == (f"mbnav-report: error: --out={tmp_path / 'file' / 'x'} is invalid: "
                          "must be a folder that can be written (Not a directory)\n")
