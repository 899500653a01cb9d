"""A run folder belongs to one config: another config is refused in one line before anything is
computed, folders of earlier versions resume when their keys plus today's defaults equal the
request, ``fresh=true`` moves the earlier files aside, and odd files are refused first."""

from __future__ import annotations

import json
import os
import shutil
import signal
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from filelock import Timeout
from hydra import compose, initialize_config_dir

from mbnav import run_folder as rf
from mbnav.experiment import CONF_DIR, config_defaults, run
from mbnav.io import atomic_write_json

BASE = ["route=living", "encoder.n_kc=300", "figures=false", "trial.duration=0.5"]
REFUSED = (r"^hydra\.run\.dir=\S+ is invalid: it holds trials run with {}, not {}; rerun with "
           r"fresh=true to move them aside, or use another folder$")


def make(*overrides, cache):
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose("config", overrides=[*BASE, f"cache_dir={cache}", *overrides])


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("views")


def snapshot(run_dir: Path) -> dict[str, bytes]:
    """Every file below ``run_dir`` (``.lock`` aside) and its bytes."""
    return {str(p.relative_to(run_dir)): p.read_bytes() for p in sorted(run_dir.rglob("*"))
            if p.is_file() and p.name != rf.LOCK_FILE}


def drop_key(path: Path, key: str, inside: str | None = None) -> None:
    """Rewrite a JSON file without ``key`` (as an earlier version wrote it)."""
    data = json.loads(path.read_text())
    (data[inside] if inside else data).pop(key)
    atomic_write_json(path, data)


def flip_a_data_byte(npz: Path) -> None:
    """Flip one byte in the middle of the compressed data of the ``.npz``'s largest member."""
    with zipfile.ZipFile(npz) as z:
        info = max(z.infolist(), key=lambda i: i.compress_size)
    data = bytearray(npz.read_bytes())
    name_len, extra_len = struct.unpack("<HH", data[info.header_offset + 26:
                                                     info.header_offset + 30])
    at = info.header_offset + 30 + name_len + extra_len + info.compress_size // 2
    data[at] ^= 0xFF
    npz.write_bytes(bytes(data))


def test_a_copied_folder_rerun_with_another_config_is_refused_and_left_as_it_was(
        tmp_path, cache):
    first = tmp_path / "memory"
    run(make("trials=3", cache=cache), first)
    copy = tmp_path / "copy"
    shutil.copytree(first, copy)
    before = snapshot(copy)
    assert json.loads((copy / rf.CONFIG_FILE).read_text())["params"]["readout._target_"] == \
        "mbnav.models.StoredMemory"
    with pytest.raises(ValueError, match=REFUSED.format("encoder.n_kc=300", "500")):
        run(make("trials=2", "encoder.n_kc=500", "readout=mbon", cache=cache), copy)
    with pytest.raises(ValueError, match=REFUSED.format(
            r"readout._target_=mbnav.models.StoredMemory", "mbnav.models.MBON")):
        run(make("trials=2", "readout=mbon", cache=cache), copy)
    assert snapshot(copy) == before                         # trials.csv, trials/, all untouched
    assert len(pd.read_csv(copy / rf.TABLE_FILE)) == 3


def test_trials_of_one_exact_signs_are_not_taken_for_the_other(tmp_path, cache):
    run_dir = tmp_path / "lsh"
    out = run(make("encoder=lsh", "encoder.exact_signs=false", "trials=2", cache=cache), run_dir)
    assert out["summary"]["params"]["encoder.exact_signs"] is False
    before = snapshot(run_dir)
    with pytest.raises(ValueError, match=REFUSED.format("encoder.exact_signs=false", "true")):
        run(make("encoder=lsh", "trials=2", cache=cache), run_dir)
    assert snapshot(run_dir) == before
    other = run(make("encoder=lsh", "trials=1", cache=cache), tmp_path / "default")
    assert other["summary"]["params"]["encoder.exact_signs"] is True   # the default is kept too
    assert json.loads((tmp_path / "default" / rf.SUMMARY_FILE).read_text())["params"][
        "encoder.exact_signs"] is True


def test_a_folder_of_an_earlier_version_resumes_at_todays_defaults_only(tmp_path, cache):
    """Made before encoder.exact_signs and config.json existed: no config.json, rows without the
    key. Such an LSH folder ran with the float32 signs: it resumes as encoder.exact_signs=false
    (and gets its config.json), not at today's default (true); otherwise it is refused."""
    run_dir = tmp_path / "old"
    old = ("encoder=lsh", "encoder.exact_signs=false")
    run(make(*old, "trials=2", cache=cache), run_dir)
    store = rf.RunFolder(run_dir).trials()

    def age():
        (run_dir / rf.CONFIG_FILE).unlink(missing_ok=True)
        for i in (0, 1):
            if "encoder.exact_signs" in json.loads(store.paths(i)[0].read_text()):
                drop_key(store.paths(i)[0], "encoder.exact_signs")

    age()
    again = run(make(*old, "trials=2", cache=cache), run_dir)
    assert again["computed"] == []
    assert rf.RunFolder(run_dir).read_config()["encoder.exact_signs"] is False
    assert list(pd.read_csv(run_dir / rf.TABLE_FILE)["encoder.exact_signs"]) == [False, False]

    age()
    before = snapshot(run_dir)
    with pytest.raises(ValueError, match=REFUSED.format("encoder.exact_signs=false", "true")):
        run(make("encoder=lsh", "trials=2", cache=cache), run_dir)
    with pytest.raises(ValueError, match=REFUSED.format("encoder.n_kc=300", "500")):
        run(make(*old, "encoder.n_kc=500", "trials=2", cache=cache), run_dir)
    assert snapshot(run_dir) == before
    assert not (run_dir / rf.CONFIG_FILE).exists()

    # a config.json of this version, written before a key was added: the same rule
    run(make(*old, "trials=2", cache=cache), run_dir)
    drop_key(run_dir / rf.CONFIG_FILE, "encoder.exact_signs", inside="params")
    assert run(make(*old, "trials=3", cache=cache), run_dir)["computed"] == [2]
    drop_key(run_dir / rf.CONFIG_FILE, "encoder.exact_signs", inside="params")
    with pytest.raises(ValueError, match=REFUSED.format("encoder.exact_signs=false", "true")):
        run(make("encoder=lsh", "trials=3", cache=cache), run_dir)


def test_todays_defaults_follow_the_chosen_options(cache):
    assert config_defaults(make("encoder=lsh", cache=cache))["encoder.exact_signs"] is True
    d = config_defaults(make("readout=mbon", "world=apartment", cache=cache))
    assert d["readout.learning_rate"] == 1.0 and d["world.name"] == "apartment"
    assert "readout.n_kc" not in d and d["fresh"] is False      # ??? (set at run time): no default


def test_fresh_moves_the_earlier_trials_aside_and_deletes_nothing(tmp_path, cache):
    run_dir = tmp_path / "run"
    run(make("trials=2", cache=cache), run_dir)
    before = snapshot(run_dir)
    out = run(make("trials=2", "encoder.n_kc=400", "fresh=true", cache=cache), run_dir)
    assert out["computed"] == [0, 1]
    (moved,) = (run_dir / rf.PREVIOUS_DIR).iterdir()
    assert snapshot(moved) == before                            # every earlier file, as it was
    assert rf.RunFolder(run_dir).read_config()["encoder.n_kc"] == 400
    assert list(pd.read_csv(run_dir / rf.TABLE_FILE)["encoder.n_kc"]) == [400, 400]
    # fresh is neutral: the same config again with fresh=false resumes
    assert run(make("trials=2", "encoder.n_kc=400", cache=cache), run_dir)["computed"] == []
    run(make("trials=1", "encoder.n_kc=400", "fresh=true", cache=cache), run_dir)
    assert len(list((run_dir / rf.PREVIOUS_DIR).iterdir())) == 2   # a second, separate folder


def test_a_corrupt_trial_file_is_still_recomputed_with_its_name(tmp_path, cache, caplog):
    run_dir = tmp_path / "run"
    first = run(make("trials=4", cache=cache), run_dir)
    store = rf.RunFolder(run_dir).trials()
    (j0, _), (j1, _), (_, n2), (j3, _) = (store.paths(i) for i in range(4))
    j0.write_text(j0.read_text()[:40])                                   # truncated JSON
    j1.write_text(j1.read_text().replace('"final_distance": ', '"final_distance": NaN, "x": '))
    flip_a_data_byte(n2)
    j3.write_text("{}")                                                  # not a row
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    stale = store.dir / f".000003.npz.{dead}.abcd0123.tmp"
    stale.write_bytes(b"partial")
    caplog.clear()
    again = run(make("trials=4", cache=cache), run_dir)
    said = [r.getMessage() for r in caplog.records if "will be recomputed" in r.getMessage()]
    assert again["computed"] == [0, 1, 2, 3] and not stale.exists()
    assert any(f"removed {stale}, a temporary file left by a killed writer" in r.getMessage()
               for r in caplog.records)
    for i, name in enumerate(("000000.json", "000001.json", "000002.npz", "000003.json")):
        assert any(m.startswith(f"trial {i} will be recomputed: ") and name in m
                   for m in said), said
    timing = "time_per_step_s"
    assert [{k: v for k, v in r.items() if k != timing} for r in again["rows"]] == \
        [{k: v for k, v in r.items() if k != timing} for r in first["rows"]]


ODD = {
    "trials is a file": lambda d: (d / "trials").write_text("x"),
    "trials.csv is a folder": lambda d: (d / "trials.csv").mkdir(),
    ".lock is a folder": lambda d: (d / ".lock").mkdir(),
    "config.json is a folder": lambda d: (d / "config.json").mkdir(),
    "config.json is not a recorded config": lambda d: (d / "config.json").write_text("{garb"),
    "config.json is not a recorded config (no 'params'": lambda d: (d / "config.json")
    .write_text("[1, 2]"),
    "summary.json is a folder": lambda d: (d / "summary.json").mkdir(),
}


@pytest.mark.parametrize("said", list(ODD))
def test_odd_files_are_refused_in_one_line_before_any_trial(tmp_path, cache, said):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    ODD[said](run_dir)
    with pytest.raises(ValueError) as err:
        run(make("trials=1", cache=cache), run_dir)
    text = str(err.value)
    assert "\n" not in text and text.startswith(f"hydra.run.dir={run_dir} is invalid: its ")
    assert said.split(" (")[0] in text and ("(no 'params'" in text) == ("params" in said), text
    assert not (run_dir / rf.WORLD_FILE).exists()                  # nothing was driven
    assert not list(run_dir.glob("trials/*.json"))


_HOLD = """
import sys, time
from mbnav.run_folder import RunLock
with RunLock(sys.argv[1]):
    print("held", flush=True)
    time.sleep(60)
"""


def test_the_lock_goes_with_a_killed_holder(tmp_path, caplog):
    proc = subprocess.Popen([sys.executable, "-c", _HOLD, str(tmp_path)],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "held"
        lock = rf.RunLock(tmp_path)
        with pytest.raises(Timeout):                          # held: a second one waits
            lock._lock.acquire(timeout=0.2)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        caplog.clear()
        with lock:                                            # free again at once
            pass
        assert not any("in use" in r.getMessage() for r in caplog.records)
    finally:
        proc.kill()
        proc.wait()


@pytest.mark.slow
def test_the_cli_prints_the_refusal_as_one_line_and_keeps_hydras_record(tmp_path, cache):
    """Through ``python -m mbnav.run``: the refusal is one line (exit 2) and Hydra's record of
    the command that ran the trials is put back; fresh=true moves it aside with them."""
    run_dir = tmp_path / "run"
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}

    def cli(*overrides):
        args = [sys.executable, "-m", "mbnav.run", *BASE, "trials=1", f"cache_dir={cache}",
                f"hydra.run.dir={run_dir}", *overrides]
        return subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=300)

    assert cli().returncode == 0
    record = {f.name: f.read_bytes() for f in (run_dir / ".hydra").glob("*.yaml")}
    table = (run_dir / rf.TABLE_FILE).read_bytes()
    p = cli("readout=mbon")
    assert p.returncode == 2, p.stderr[-2000:]
    (line,) = [x for x in p.stderr.splitlines() if x.strip()]
    assert line.startswith(f"mbnav.run: error: hydra.run.dir={run_dir} is invalid: it holds "
                           "trials run with readout._target_=mbnav.models.StoredMemory, not "
                           "mbnav.models.MBON; rerun with fresh=true"), line
    assert {f.name: f.read_bytes() for f in (run_dir / ".hydra").glob("*.yaml")} == record
    assert (run_dir / rf.TABLE_FILE).read_bytes() == table
    assert cli("readout=mbon", "fresh=true").returncode == 0
    (moved,) = (run_dir / rf.PREVIOUS_DIR).iterdir()
    assert (moved / rf.TABLE_FILE).read_bytes() == table
    assert {f.name: f.read_bytes() for f in (moved / ".hydra").glob("*.yaml")} == record
    assert "readout=mbon" in (run_dir / ".hydra" / "accepted" / "overrides.yaml").read_text()


def test_claim_refuses_a_recorded_config_only_while_it_has_trials(tmp_path):
    old = {"seed": 0, "encoder.n_kc": 300, "encoder.seed": 0, "trials": 5}
    folder = rf.RunFolder(tmp_path)
    folder.write_config(old)
    assert folder.read_config() == {"seed": 0, "encoder.n_kc": 300}   # trial-defining only
    new = {**old, "encoder.n_kc": 400, "trials": 9}
    assert folder.claim(new) == {"seed": 0, "encoder.n_kc": 300}     # no trials: taken
    assert folder.claim({**old, "trials": 9, "threads": 4, "fresh": True}) is not None
    folder.trials().write(0, {"seed": 0, "success": True, "final_distance": 1.0},
                          {"x": np.arange(2.0)})
    with pytest.raises(ValueError, match=REFUSED.format("encoder.n_kc=300", "400")):
        folder.claim(new)
    with pytest.raises(ValueError, match=REFUSED.format(r"world.name=\(unset\)", "tussocks")):
        folder.claim({**old, "world.name": "tussocks"})             # no default known
    folder.claim({**old, "world.name": "tussocks"}, default={"world.name": "tussocks"}.get)
