"""Bad input at every option and every path that ``mbnav-replay`` and ``mbnav-fitness`` read or
write: NaN, ±inf, 0, negative, huge, wrong types, odd file types, corrupt files. Each case is
either refused with one line ``<prog>: error: <option>=<value> is invalid: ...`` (exit status 2,
no usage block, no traceback) naming the option or the file, or it is a valid value and runs
correctly (the ``RUNS`` cases, checked by their output).

The refusals run in-process (they stop before any frame or cell); a few run through the console
scripts in a subprocess, so that the program names, ``--version`` and the exit status are the
installed ones.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from mbnav.cli import diagnose, replay
from mbnav.cli import fitness as fitness_cli

BIN = Path(sys.executable).parent

# -- mbnav-replay: options ---------------------------------------------------------------------
# (extra arguments after RUN_DIR, the text the one line must hold). {run}: a run folder.
NUMBERS = ("nan", "inf", "-inf", "0", "-1", "1e300", "abc", "1.5", "")
REPLAY_OPTIONS = {
    # option: {value: expected text, or None for "runs correctly"}
    "--trial": {"nan": "--trial=nan is invalid: must be an integer",
                "inf": "--trial=inf is invalid: must be an integer",
                "-inf": "--trial=-inf is invalid: must be an integer",
                "0": None,
                "-1": "--trial=-1 is invalid: must be an integer in [0, 999999]",
                "1e300": "--trial=1e300 is invalid: must be an integer",
                "99999999": "--trial=99999999 is invalid: must be an integer in [0, 999999]",
                "7": "--trial=7 is invalid: must be a trial on disk",
                "abc": "--trial=abc is invalid: must be an integer",
                "1.5": "--trial=1.5 is invalid: must be an integer",
                "": "--trial= is invalid: must be an integer"},
    "--every": {"nan": "--every=nan is invalid: must be an integer",
                "inf": "--every=inf is invalid: must be an integer",
                "-inf": "--every=-inf is invalid: must be an integer",
                "0": "--every=0 is invalid: must be an integer in [1, 100000]",
                "-1": "--every=-1 is invalid: must be an integer in [1, 100000]",
                "1e300": "--every=1e300 is invalid: must be an integer",
                "1000000000": "--every=1000000000 is invalid: must be an integer in [1, 100000]",
                "100000": None,
                "abc": "--every=abc is invalid: must be an integer",
                "1.5": "--every=1.5 is invalid: must be an integer",
                "": "--every= is invalid: must be an integer"},
    "--fps": {"nan": "--fps=nan is invalid: must be a finite number in [0.1, 120]",
              "inf": "--fps=inf is invalid: must be a finite number in [0.1, 120]",
              "-inf": "--fps=-inf is invalid: must be a finite number in [0.1, 120]",
              "0": "--fps=0.0 is invalid: must be a finite number in [0.1, 120]",
              "-1": "--fps=-1.0 is invalid: must be a finite number in [0.1, 120]",
              "1e6": "--fps=1000000.0 is invalid: must be a finite number in [0.1, 120]",
              "1e-9": "--fps=1e-09 is invalid: must be a finite number in [0.1, 120]",
              "1e300": "--fps=1e+300 is invalid: must be a finite number in [0.1, 120]",
              "0.1": None, "120": None, "2.5": None,
              "abc": "--fps=abc is invalid: must be a number",
              "": "--fps= is invalid: must be a number"},
}
REPLAY_CASES = [(opt, v, want) for opt, vals in REPLAY_OPTIONS.items()
                for v, want in vals.items()]


def one_line(capsys, prog: str, call) -> str:
    """Run ``call``; it must exit 2 and print one line ``<prog>: error: ...``; return it."""
    with pytest.raises(SystemExit) as exc:
        call()
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert exc.value.code == 2, cap
    assert len(err) == 1 and err[0].startswith(f"{prog}: error: "), cap.err
    assert "Traceback" not in cap.err and "usage:" not in cap.err
    return err[0]


@pytest.mark.parametrize(("option", "value", "want"), REPLAY_CASES,
                         ids=[f"{o}={v}" for o, v, _ in REPLAY_CASES])
def test_replay_option(tiny_results, tmp_path, capsys, option, value, want):
    run = tiny_results / "0"
    args = {"--trial": "0", "--every": "1000", "--fps": "10"}
    args[option] = value
    out = tmp_path / "o.mp4"
    argv = [str(run), *(x for kv in args.items() for x in kv), "--out", str(out)]
    if want is None:                       # a valid edge value: a playable file
        assert replay.main(argv) == 0
        frames = len(range(0, len(replay.load_trial(run, int(args["--trial"]))[1]["d_left"]),
                           int(args["--every"])))
        assert f"({frames} frames)" in capsys.readouterr().out
        from test_replay import ffmpeg_probe

        codec, count, _ = ffmpeg_probe(out)
        assert codec == "h264" and count == frames
        return
    assert want in one_line(capsys, "mbnav-replay", lambda: replay.main(argv))
    assert not out.exists()


# -- mbnav-replay: paths written ---------------------------------------------------------------
def _out_cases(tmp: Path) -> dict[str, tuple[str, str | None]]:
    (tmp / "folder.mp4").mkdir()
    (tmp / "afile").write_text("x")
    (tmp / "old.png").write_bytes(b"not a png, replaced")
    (tmp / "null.mp4").symlink_to("/dev/null")
    return {   # name: (--out, expected text or None)
        "avi": ("x.avi", "--out=x.avi is invalid: must be a file name ending in .mp4, .gif, .png"),
        "no suffix": (str(tmp / "video"), "must be a file name ending in"),
        "only a suffix": (".mp4", "--out=.mp4 is invalid: must be a file name ending in"),
        "empty": ("", "--out= is invalid: must be a file name ending in"),
        "a folder": (str(tmp / "folder.mp4"), "is invalid: must be a file, not a folder"),
        "under a file": (str(tmp / "afile" / "x.mp4"),
                         f"is invalid: must be a file in a folder that exists or can be created "
                         f"({tmp / 'afile'} is not a folder)"),
        "read-only fs": ("/proc/x.gif", "--out=/proc/x.gif is invalid: must be a file in a "
                                        "folder that can be written (/proc: "),
        "device": (str(tmp / "null.mp4"), "is invalid: must be a regular file"),
        "dev null": ("/dev/null", "--out=/dev/null is invalid: must be a file name ending in"),
        "new folders": (str(tmp / "a" / "b" / "t.gif"), None),
        "replace a file": (str(tmp / "old.png"), None),
        "upper-case suffix": (str(tmp / "T.MP4"), None),
    }


OUT_NAMES = [
    "avi", "no suffix", "only a suffix", "empty", "a folder", "under a file", "read-only fs",
    "device", "dev null", "new folders", "replace a file", "upper-case suffix"]


@pytest.mark.parametrize("name", OUT_NAMES)
def test_replay_out(tiny_results, tmp_path, capsys, name):
    out, want = _out_cases(tmp_path)[name]
    argv = [str(tiny_results / "0"), "--trial", "1", "--every", "1000", "--out", out]
    if want is None:
        assert replay.main(argv) == 0
        data, kind = Path(out).read_bytes(), Path(out).suffix.lower()
        magic = {".gif": data[:4] == b"GIF8", ".png": data[:4] == b"\x89PNG",
                 ".mp4": data[4:8] == b"ftyp"}
        assert magic[kind], data[:16]
        assert not list(Path(out).parent.glob(".*.tmp"))
        return
    assert want in one_line(capsys, "mbnav-replay", lambda: replay.main(argv))


# -- mbnav-replay: paths read ------------------------------------------------------------------
def _truncate(p: Path) -> None:
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _npz(p: Path, **change) -> None:
    with np.load(p) as z:
        a = {k: z[k] for k in z.files}
    for k, v in change.items():
        if v is None:
            del a[k]
        else:
            a[k] = v
    np.savez(p, **a)


TJ, TN = "trials/000001.json", "trials/000001.npz"
DAMAGE = {   # name: (what to do to a copy of the run folder, expected text)
    "trial json truncated": (lambda r: _truncate(r / TJ), f"file='{{run}}/{TJ}' is invalid: "
                             "must be a trial's parameters in whole, strict JSON (JSONDecodeError"),
    "trial json binary": (lambda r: (r / TJ).write_bytes(b"\xff\xfe\x00garbage"),
                          f"file='{{run}}/{TJ}' is invalid: must be a trial's parameters in whole"),
    "trial json NaN": (lambda r: (r / TJ).write_text('{"world.name": NaN}'),
                       f"file='{{run}}/{TJ}' is invalid: must be a trial's parameters in whole, "
                       "strict JSON (ValueError: NaN is not strict JSON)"),
    "trial json a list": (lambda r: (r / TJ).write_text("[1, 2]"),
                          f"file='{{run}}/{TJ}' is invalid: must be a trial's parameters: a JSON "
                          "object, not list"),
    "trial json no world": (lambda r: (r / TJ).write_text('{"seed": 0}'),
                            f"file='{{run}}/{TJ}' is invalid: must be a trial's parameters, with "
                            "world.name, world.seed"),
    "trial json unknown world": (
        lambda r: (r / TJ).write_text(
            (r / TJ).read_text().replace('"world.name": "apartment_textured"',
                                         '"world.name": "moon"')),
        f"file='{{run}}/{TJ}' is invalid: must be a trial's parameters, with world.name one of"),
    "trial json a folder": (lambda r: ((r / TJ).unlink(), (r / TJ).mkdir()),
                            "--trial=1 is invalid: must be a trial on disk"),
    "trial npz missing": (lambda r: (r / TN).unlink(),
                          "--trial=1 is invalid: must be a trial on disk"),
    "trial npz truncated": (lambda r: _truncate(r / TN),
                            f"file='{{run}}/{TN}' is invalid: must be a whole .npz, it is corrupt"),
    "trial npz text": (lambda r: (r / TN).write_text("hello"),
                       f"file='{{run}}/{TN}' is invalid: must be a whole .npz, it is corrupt"),
    "trial npz flipped byte": (
        lambda r: (r / TN).write_bytes(_flip(r / TN)),
        f"file='{{run}}/{TN}' is invalid: must be a whole .npz, it is corrupt"),
    "trial npz no theta": (lambda r: _npz(r / TN, theta=None),
                           f"file='{{run}}/{TN}' is invalid: must be a trial's arrays, with theta"),
    "trial npz lengths": (lambda r: _npz(r / TN, x=np.zeros(3)),
                          f"file='{{run}}/{TN}' is invalid: must be a trial's arrays: t, x, y, "
                          "theta of one length K + 1"),
    "trial npz NaN pose": (lambda r: _npz(r / TN, x=np.full(len(np.load(r / TN)["x"]), np.nan)),
                           f"file='{{run}}/{TN}' is invalid: must be a trial's arrays, with "
                           "finite numbers in x"),
    "trial npz strings": (lambda r: _npz(r / TN, omega=np.array(["a"] * len(
        np.load(r / TN)["omega"]))), "with finite numbers in omega"),
    "world json truncated": (lambda r: _truncate(r / "world.json"),
                             "file='{run}/world.json' is invalid: must be the run's world in "
                             "whole, strict JSON"),
    "world json empty object": (lambda r: (r / "world.json").write_text("{}"),
                                "file='{run}/world.json' is invalid: must be a world written by "
                                "mbnav.run (ValueError: world bounds=None is invalid"),
    "world json missing": (lambda r: (r / "world.json").unlink(),
                           "RUN_DIR='{run}' is invalid: must be a run folder written by mbnav.run "
                           "(it has no trials/ or world.json"),
    "training npz missing": (lambda r: (r / "training.npz").unlink(),
                             "RUN_DIR='{run}' is invalid: must be a run folder written by "
                             "mbnav.run (it has no training.npz)"),
    "training npz truncated": (lambda r: _truncate(r / "training.npz"),
                               "file='{run}/training.npz' is invalid: must be a whole .npz"),
    "trials is a file": (lambda r: (shutil.rmtree(r / "trials"), (r / "trials").write_text("")),
                         "RUN_DIR='{run}' is invalid: must be a run folder written by mbnav.run "
                         "(it has no trials/"),
}


def _flip(p: Path) -> bytes:
    """The file with one byte of its first member's compressed data flipped (CRC fails)."""
    data = bytearray(p.read_bytes())
    with zipfile.ZipFile(p) as z:
        info = z.infolist()[0]
    at = info.header_offset + 30 + len(info.filename) + len(info.extra) + info.compress_size // 2
    data[at] ^= 0xFF
    return bytes(data)


@pytest.mark.parametrize("name", list(DAMAGE))
def test_replay_damaged_run(tiny_results, tmp_path, capsys, name):
    run = tmp_path / "run"
    shutil.copytree(tiny_results / "0", run, ignore=shutil.ignore_patterns("*.png", "replay"))
    damage, want = DAMAGE[name]
    damage(run)
    argv = [str(run), "--trial", "1", "--every", "1000", "--out", str(tmp_path / "x.png")]
    assert want.format(run=run) in one_line(capsys, "mbnav-replay", lambda: replay.main(argv))
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("kind", ["missing", "a file", "a multirun", "empty folder", "empty arg"])
def test_replay_run_dir(tiny_results, tmp_path, capsys, kind):
    (tmp_path / "f").write_text("x")
    (tmp_path / "e").mkdir()
    run = {"missing": tmp_path / "nope", "a file": tmp_path / "f", "a multirun": tiny_results,
           "empty folder": tmp_path / "e", "empty arg": ""}[kind]
    why = {"missing": "(no such folder)", "a file": "(it is not a folder)"}.get(
        kind, "(it has no trials/ or world.json")
    if kind == "empty arg":
        why = "(it has no trials/ or world.json"        # '' is the current folder
    line = one_line(capsys, "mbnav-replay",
                    lambda: replay.main([str(run), "--trial", "0", "--out",
                                         str(tmp_path / "x.png")]))
    assert f"RUN_DIR={str(run)!r} is invalid: must be a run folder written by mbnav.run {why}" \
        in line


@pytest.mark.parametrize(("argv", "want"), [
    ([], "--trial=(missing) is invalid: must be given"),
    (["--trial"], "--trial=(nothing) is invalid: must be followed by one argument"),
    (["--trial", "0", "--bogus", "1"], "--bogus 1 is invalid: must be an option of mbnav-replay"),
])
def test_replay_argparse_errors_are_one_line(tiny_results, capsys, argv, want):
    line = one_line(capsys, "mbnav-replay", lambda: replay.main([str(tiny_results / "0"), *argv]))
    assert want in line


# -- mbnav-fitness: every option ---------------------------------------------------------------
FITNESS_BAD = {   # option: {value: expected text}; every one refused before any cell runs
    "--world-seeds": {"nan": "must be an integer", "inf": "must be an integer",
                      "-1": "--world-seeds=-1 is invalid: must be an integer in [0, 4294967295]",
                      "1e300": "must be an integer",
                      "99999999999": "--world-seeds=99999999999 is invalid: must be an integer in",
                      "abc": "--world-seeds=abc is invalid: must be an integer", "1.5":
                      "--world-seeds=1.5 is invalid: must be an integer"},
    "--trials": {"nan": "--trials=nan is invalid: must be an integer",
                 "inf": "--trials=inf is invalid: must be an integer",
                 "0": "--trials=0 is invalid: must be an integer in [1, 100000]",
                 "-1": "--trials=-1 is invalid: must be an integer in [1, 100000]",
                 "1000000": "--trials=1000000 is invalid: must be an integer in [1, 100000]",
                 "abc": "--trials=abc is invalid: must be an integer",
                 "2.5": "--trials=2.5 is invalid: must be an integer"},
    "--alpha": {"nan": "--alpha=nan is invalid: must be a finite number in [0, 100]",
                "inf": "--alpha=inf is invalid", "-inf": "--alpha=-inf is invalid",
                "-1": "--alpha=-1.0 is invalid: must be a finite number in [0, 100]",
                "1e300": "--alpha=1e+300 is invalid", "abc": "--alpha=abc is invalid: must be "
                                                              "a number"},
    "--v-test": {"nan": "--v-test=nan is invalid: must be a finite number in (0, 2] (m/s)",
                 "inf": "--v-test=inf is invalid", "-inf": "--v-test=-inf is invalid",
                 "0": "--v-test=0.0 is invalid: must be a finite number in (0, 2]",
                 "-1": "--v-test=-1.0 is invalid", "1e300": "--v-test=1e+300 is invalid",
                 "abc": "--v-test=abc is invalid: must be a number"},
    "--success-radius": {"nan": "--success-radius=nan is invalid: must be a finite number in "
                                "(0, 10] (m)",
                         "inf": "--success-radius=inf is invalid", "0": "--success-radius=0.0 "
                                                                         "is invalid",
                         "-1": "--success-radius=-1.0 is invalid",
                         "1e300": "--success-radius=1e+300 is invalid",
                         "abc": "--success-radius=abc is invalid: must be a number"},
    "--familiarity-poses": {"nan": "--familiarity-poses=nan is invalid: must be an integer",
                            "-1": "--familiarity-poses=-1 is invalid: must be an integer in "
                                  "[0, 1000]",
                            "100000": "--familiarity-poses=100000 is invalid",
                            "abc": "--familiarity-poses=abc is invalid: must be an integer"},
    "--n-kc": {"nan": "--n-kc=nan is invalid: must be an integer",
               "0": "--n-kc=0 is invalid: must be an integer in [1, 2147483647]",
               "1": "at --n-kc=1, --n-kc >= 2", "-1": "--n-kc=-1 is invalid",
               "2000000000": "--n-kc=2000000000 is invalid: must be small enough for memory",
               "99999999999": "--n-kc=99999999999 is invalid: must be an integer in",
               "abc": "--n-kc=abc is invalid: must be an integer"},
    "--kappa": {"nan": "--kappa=nan is invalid: must be a finite number in (0, 1)",
                "inf": "--kappa=inf is invalid", "0": "--kappa=0.0 is invalid",
                "1": "--kappa=1.0 is invalid", "-1": "--kappa=-1.0 is invalid",
                "1e-9": "--kappa=1e-09 is invalid: must be such that 1 <= k",
                "abc": "--kappa=abc is invalid: must be a number"},
    "--workers": {"nan": "--workers=nan is invalid: must be an integer",
                  "0": "--workers=0 is invalid: must be an integer in [1, 1024]",
                  "-1": "--workers=-1 is invalid", "100000": "--workers=100000 is invalid",
                  "abc": "--workers=abc is invalid: must be an integer"},
    "--seed": {"nan": "--seed=nan is invalid: must be an integer",
               "-1": "--seed=-1 is invalid: must be an integer in [0, 4294967295]",
               "99999999999": "--seed=99999999999 is invalid",
               "abc": "--seed=abc is invalid: must be an integer"},
    "--world": {"moon": "--world=moon is invalid: must be one of ['apartment', ",
                "": "--world= is invalid: must be one of", "nan": "--world=nan is invalid"},
    "--controllers": {"pm_foo": "--controllers=pm_foo is invalid: must be one of 'pm_euclidean'",
                      "": "--controllers= is invalid: must be one of"},
    "--routes": {"nowhere": "--routes=nowhere is invalid: must be a scripted route (dining_sofa",
                 "": "--routes= is invalid: must be a scripted route (",
                 "nan,nan;1,1": "--routes=nan,nan;1,1 is invalid: waypoints[0]=(nan, nan): must "
                                "be finite",
                 "inf,0;1,1": "--routes=inf,0;1,1 is invalid: waypoints[0]=(inf, 0): must be "
                              "finite",
                 "1e300,0;0,0": "--routes=1e300,0;0,0 is invalid: waypoints[0]=(1e+300, 0): "
                                "outside the world",
                 "0,0;0,0": "--routes=0,0;0,0 is invalid: waypoints[1]=(0, 0): must differ",
                 "a,b;c,d": "--routes=a,b;c,d is invalid: must be a route name or 'x,y;x,y;...'"},
}
START_NOISE_BAD = {   # --start-noise METRES DEGREES
    ("nan", "2"): "--start-noise=nan is invalid: must be a finite number in [0, 1] (m)",
    ("inf", "2"): "--start-noise=inf is invalid", ("-1", "2"): "--start-noise=-1.0 is invalid",
    ("5", "2"): "--start-noise=5.0 is invalid: must be a finite number in [0, 1] (m)",
    ("0.05", "nan"): "--start-noise=nan is invalid: must be a finite number in [0, 180] (degrees)",
    ("0.05", "-inf"): "--start-noise=-inf is invalid", ("0.05", "-1"): "--start-noise=-1.0 is",
    ("0.05", "1e300"): "--start-noise=1e+300 is invalid", ("abc", "2"): "--start-noise=abc is "
                                                                        "invalid: must be a number",
}


def _out_bad(tmp: Path) -> dict[str, str]:
    (tmp / "afile").write_text("x")
    return {str(tmp / "afile"): f"--out={tmp / 'afile'} is invalid: must be a folder (it is a "
                                "file)",
            str(tmp / "afile" / "x"): f"--out={tmp / 'afile' / 'x'} is invalid: must be a folder "
                                      f"that exists or can be created ({tmp / 'afile'} is not a "
                                      "folder)",
            "/etc/passwd/x": "--out=/etc/passwd/x is invalid: must be a folder that exists or "
                             "can be created (/etc/passwd is not a folder)",
            "/proc/fitness": "--out=/proc/fitness is invalid: must be a folder that can be "
                             "written (/proc: ",
            "": "--out='' is invalid: must be a folder name"}


FITNESS_CASES = [(opt, (v,), want) for opt, vals in FITNESS_BAD.items()
                 for v, want in vals.items()]
FITNESS_CASES += [("--start-noise", v, want) for v, want in START_NOISE_BAD.items()]
FITNESS_CASES += [("--out", (k,), None) for k in range(5)]   # filled from _out_bad(tmp_path)


@pytest.mark.parametrize(("option", "values", "want"), FITNESS_CASES,
                         ids=[f"{o}={'_'.join(map(str, v))}" for o, v, _ in FITNESS_CASES])
def test_fitness_option(tmp_path, capsys, option, values, want):
    """Each refused in one line before any cell runs: a bad --out costs no computation."""
    if option == "--out":
        values, want = list(_out_bad(tmp_path).items())[values[0]]
        values = (values,)
    base = {"--world-seeds": ["0"], "--routes": ["paper"], "--trials": ["1"],
            "--controllers": ["blind"], "--familiarity-poses": ["0"], "--workers": ["1"]}
    if option in ("--n-kc", "--kappa"):
        base["--controllers"] = ["flyhash"]            # their checks concern FlyHash
    base[option] = list(values)
    argv = [x for k, v in base.items() for x in (k, *v)]
    t0 = time.perf_counter()
    line = one_line(capsys, "python -m mbnav.fitness", lambda: fitness_cli.main(argv))
    assert want in line, line
    assert time.perf_counter() - t0 < 30                    # refused at once, not after cells
    if option == "--out":
        assert not Path(values[0]).is_dir() or values[0] == ""


def test_fitness_valid_edge_values_run(tmp_path, capsys):
    """The edge values that are valid run correctly: --alpha 0 (the blind control),
    --familiarity-poses 0 (no diagnostic), --start-noise 0 0 (exact start), --seed 0 and
    --world-seeds 0, into a folder that does not exist yet."""
    out = tmp_path / "new" / "fit"
    cells = fitness_cli.main(["--world-seeds", "0", "--routes", "paper", "--trials", "1",
                              "--controllers", "pm_euclidean", "--alpha", "0",
                              "--familiarity-poses", "0", "--start-noise", "0", "0", "--seed",
                              "0", "--workers", "1", "--v-test", "2", "--out", str(out)])
    assert list(cells.controller) == ["pm_euclidean"] and int(cells.trials[0]) == 1
    assert math.isnan(cells.rf_error_deg[0])             # no familiarity poses: no diagnostic
    for name in ("cells.csv", "trials.csv", "summary.csv", "summary.md"):
        assert (out / name).stat().st_size > 50
    assert not list(out.glob(".*.tmp"))
    assert "pm_euclidean" in capsys.readouterr().out


# -- help, names and versions ------------------------------------------------------------------
@pytest.mark.parametrize("make", [replay._parser, fitness_cli.parser, None],
                         ids=["replay", "fitness", "diagnose"])
def test_every_option_has_help(make, capsys):
    if make is None:
        with pytest.raises(SystemExit):
            diagnose.main(["--help"])
        text = capsys.readouterr().out
        opts = ["--world-seed", "--route", "--every", "--models", "--out", "--version"]
        assert all(o in text for o in opts)
        return
    ap = make()
    for action in ap._actions:
        assert action.help and len(action.help) > 10, action.option_strings


def test_diagnose_table_by_to_markdown():
    """The same cells as the hand-written table: signed signals to 2 places, a percentage."""
    text = diagnose.format_table([("perfect", -0.123, 0.456, 0.8333), ("lsh_16000", 0.02, -0.5,
                                                                        0.5)])
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in text.splitlines()]
    assert rows[0] == list(diagnose.HEADER) and set("".join(rows[1])) <= set("-: ")
    assert rows[2:] == [["perfect", "-0.12", "+0.46", "83%"], ["lsh_16000", "+0.02", "-0.50",
                                                                "50%"]]


def _script(name: str, *args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / name), *args], capture_output=True, text=True, timeout=120,
                          cwd=cwd)


def test_console_scripts(tiny_results, tmp_path):
    """The installed scripts: their own names, --version, one-line errors, exit status 2."""
    from importlib.metadata import version

    for name in ("mbnav-replay", "mbnav-fitness"):
        r = _script(name, "--version")
        assert r.returncode == 0 and r.stdout.strip() == f"mbnav {version('mbnav')}"
        assert r.stderr == ""
    run = str(tiny_results / "0")
    for name, args, want in [
        ("mbnav-replay", [run, "--trial", "0", "--fps", "inf", "--out", "x.mp4"],
         "mbnav-replay: error: --fps=inf is invalid: must be a finite number in [0.1, 120]"),
        ("mbnav-replay", [run, "--trial", "0", "--out", "/etc/passwd/x.mp4"],
         "mbnav-replay: error: --out=/etc/passwd/x.mp4 is invalid: must be a file in a folder"),
        ("mbnav-fitness", ["--trials", "nan"],
         "mbnav-fitness: error: --trials=nan is invalid: must be an integer"),
        ("mbnav-fitness", ["--world-seeds", "0", "--routes", "paper", "--out", "/etc/passwd/x"],
         "mbnav-fitness: error: --out=/etc/passwd/x is invalid: must be a folder that exists"),
    ]:
        r = _script(name, *args, cwd=tmp_path)
        assert r.returncode == 2 and r.stdout == "", (args, r)
        assert r.stderr.strip().splitlines() == [r.stderr.strip()], r.stderr
        assert r.stderr.startswith(want), r.stderr
    assert not (tmp_path / "x.mp4").exists()
    r = _script("mbnav-fitness", "--help")
    assert r.returncode == 0 and r.stdout.startswith("usage: mbnav-fitness ")


def test_diagnose_version(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as exc:
        diagnose.main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"mbnav {version('mbnav')}"
