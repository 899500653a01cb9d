"""hydra/launcher=slurm: its config (fast), and a sweep on a real SLURM controller on this machine
(slow): one node (localhost), its own munged, slurmctld and slurmd, started from a temporary
folder and stopped at the end.

The slow test installs Debian's ``slurm-wlm`` and ``munge`` with apt-get when they are missing,
so it needs root and apt-get; where it cannot set up the cluster (not root, no apt-get, the
install fails, a daemon does not start) it skips, with the reason and the logs' tail. Once the
node is idle, a failure is a failure.

The sweep is ``hydra/launcher=slurm`` (conf/hydra/launcher/slurm.yaml): two jobs of one SLURM
job array, two trials each. Its rows and trajectories must equal those of the same sweep on the
joblib launcher, and a rerun with one more trial must resume each job's folder on the cluster.
Everything the daemons use (config, munge key and socket, state, spool, logs) lives in the
temporary folder and is reached through ``SLURM_CONF``; nothing is written to /etc/slurm, and a
munged or slurmd the machine already runs is left alone (other socket, other ports).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

PACKAGES = ["slurm-wlm", "munge"]
DAEMONS = ["munged", "slurmctld", "slurmd"]
SBIN = Path("/usr/sbin")
PARTITION = "mbnav"
# Tiny sweep: the living-room route, 2 s trials (20 control steps), two hash lengths.
SWEEP = ["route=living", "figures=false", "trial.duration=2", "encoder.n_kc=300,400"]
TIMING = ["time_per_step_s"]          # the only columns that differ between machines and runs
# sbatch forwards the caller's environment: strip what a surrounding SLURM job would set.
FOREIGN = ("SLURM_", "SBATCH_", "SALLOC_", "SRUN_")


def _tail(path: Path, n: int = 15) -> str:
    if not path.is_file():
        return f"{path.name}: missing"
    lines = path.read_text(errors="replace").splitlines()[-n:]
    return f"{path.name}: " + " | ".join(lines)


def _install() -> None:
    """apt-get install the packages unless their daemons are already there; skip on failure."""
    if all((SBIN / d).is_file() for d in DAEMONS) and shutil.which("sbatch", path="/usr/bin"):
        return
    if shutil.which("apt-get") is None:
        pytest.skip("SLURM is not installed and there is no apt-get to install it")
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    install = ["apt-get", "install", "-y", "-q", "-o", "DPkg::Lock::Timeout=300", *PACKAGES]
    p = subprocess.run(install, env=env, capture_output=True, text=True, timeout=900)
    if p.returncode != 0:                      # a fresh machine may have no package lists yet
        subprocess.run(["apt-get", "update", "-q", "-o", "DPkg::Lock::Timeout=300"], env=env,
                       capture_output=True, timeout=600)
        p = subprocess.run(install, env=env, capture_output=True, text=True, timeout=900)
    if p.returncode != 0:
        pytest.skip(f"apt-get install {' '.join(PACKAGES)} failed: "
                    + " | ".join((p.stdout + p.stderr).splitlines()[-8:]))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _node_line() -> str:
    """This machine as slurmd -C sees it, named localhost, with 90% of its memory (a node that
    reports less memory than slurm.conf says is drained)."""
    p = subprocess.run([SBIN / "slurmd", "-C"], capture_output=True, text=True, timeout=60)
    line = next((x for x in p.stdout.splitlines() if x.startswith("NodeName=")), None)
    if p.returncode != 0 or line is None:
        pytest.skip(f"slurmd -C failed: {(p.stdout + p.stderr).strip()[-500:]}")
    mem = int(re.search(r"RealMemory=(\d+)", line).group(1))
    line = re.sub(r"^NodeName=\S+", "NodeName=localhost NodeAddr=127.0.0.1", line)
    return re.sub(r"RealMemory=\d+", f"RealMemory={int(0.9 * mem)}", line)


def _slurm_conf(root: Path, sock: Path) -> str:
    return f"""\
ClusterName=mbnavtest
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# cred_expire: also how long a requeued job waits before it starts again (default 120 s)
AuthInfo=socket={sock},cred_expire=10
SlurmctldPort={_free_port()}
SlurmdPort={_free_port()}
StateSaveLocation={root / "state"}
SlurmdSpoolDir={root / "spool"}
SlurmctldPidFile={root / "slurmctld.pid"}
SlurmdPidFile={root / "slurmd.pid"}
SlurmctldLogFile={root / "log" / "slurmctld.log"}
SlurmdLogFile={root / "log" / "slurmd.log"}
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
ReturnToService=2
{_node_line()} State=UNKNOWN
PartitionName={PARTITION} Nodes=localhost Default=YES MaxTime=INFINITE State=UP
"""


def _wait(what, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if what():
            return True
        time.sleep(0.5)
    return False


def _ok(cmd, env) -> bool:
    return subprocess.run(cmd, env=env, capture_output=True, timeout=30).returncode == 0


def _node_state(env) -> str:
    p = subprocess.run(["sinfo", "-h", "-N", "-n", "localhost", "-o", "%T"], env=env,
                       capture_output=True, text=True, timeout=30)
    return p.stdout.strip()


def _stop(procs: list[subprocess.Popen]) -> None:
    for proc in reversed(procs):                     # slurmd, slurmctld, then munged
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)


def test_slurm_launcher_config_composes():
    """hydra/launcher=slurm: submitit's SLURM launcher with mbnav's defaults, one core a thread."""
    from omegaconf import OmegaConf

    cfg = _compose(["hydra/launcher=slurm", "threads=3", "hydra.launcher.partition=cpu"])
    launcher = OmegaConf.to_container(cfg.hydra.launcher, resolve=True)
    assert launcher["_target_"].endswith("submitit_launcher.SlurmLauncher")
    assert launcher["cpus_per_task"] == 3 and launcher["partition"] == "cpu"
    assert (launcher["mem_gb"], launcher["timeout_min"], launcher["array_parallelism"]) == \
           (2, 120, 64)
    assert launcher["account"] is None and launcher["max_num_timeout"] == 3


def _compose(overrides):
    from hydra import compose, initialize_config_dir

    from mbnav.experiment import CONF_DIR

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose("config", overrides=overrides, return_hydra_config=True)


BAD_LAUNCHER = [
    ("timeout_min=0", "must be an integer >= 1"),
    ("cpus_per_task=0", "must be null or an integer >= 1"),
    ("mem_gb=-2", "must be null or an integer >= 1"),
    ("array_parallelism=0", "must be an integer >= 1"),
    ("max_num_timeout=-1", "must be an integer >= 0"),
    ("nodes=0", "must be an integer >= 1"),
]


@pytest.mark.parametrize("setting,allowed", BAD_LAUNCHER, ids=[b for b, _ in BAD_LAUNCHER])
def test_bad_slurm_settings_are_refused_before_submitting(setting, allowed):
    from hydra_plugins.mbnav_sweeper import check_launcher

    cfg = _compose(["hydra/launcher=slurm", f"hydra.launcher.{setting}"])
    with pytest.raises(ValueError) as err:
        check_launcher(cfg)
    assert str(err.value) == f"hydra.launcher.{setting} is invalid: {allowed}"
    check_launcher(_compose(["hydra/launcher=slurm", "hydra.launcher.mem_gb=null",
                             "hydra.launcher.max_num_timeout=0"]))            # allowed
    for defaults in ("submitit_slurm", "submitit_local"):
        check_launcher(_compose([f"hydra/launcher={defaults}"]))


def test_a_bad_slurm_setting_is_one_line_and_nothing_is_submitted(tmp_path):
    sweep = tmp_path / "sweep"
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    p = subprocess.run([sys.executable, "-m", "mbnav.run", "-m", "hydra/launcher=slurm",
                        "hydra.launcher.mem_gb=0", "encoder.n_kc=300,400", "trials=1",
                        f"hydra.sweep.dir={sweep}"], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=120)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2 and lines == ["mbnav.run: error: hydra.launcher.mem_gb=0 is "
                                           "invalid: must be null or an integer >= 1"], \
        (p.stdout + p.stderr)[-3000:]
    assert not sweep.exists()


@pytest.fixture(scope="module")
def slurm():
    """A one-node SLURM cluster on localhost; yields the environment its clients need."""
    if sys.platform != "linux":
        pytest.skip("the SLURM test runs on Linux only")
    if os.geteuid() != 0:
        pytest.skip("the SLURM test needs root (apt-get install, daemons as SlurmUser=root)")
    _install()
    # A short path: the munge socket must fit a Unix socket's 108 bytes.
    root = Path(tempfile.mkdtemp(prefix="mbnav-slurm-"))
    root.chmod(0o755)                  # munged wants its socket's folders open to every user
    for d in ("munge", "state", "spool", "log"):
        (root / d).mkdir(mode=0o755)
    key, sock = root / "munge" / "munge.key", root / "munge" / "munge.socket"
    key.write_bytes(os.urandom(1024))
    key.chmod(0o400)
    conf = root / "slurm.conf"
    conf.write_text(_slurm_conf(root, sock))
    env = {k: v for k, v in os.environ.items() if not k.startswith(FOREIGN)}
    env["SLURM_CONF"] = str(conf)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    log = root / "log"             # munged -F logs to its stdout (munged.out)

    def start(cmd, name):
        out = open(log / f"{name}.out", "w")
        try:
            return subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT)
        finally:
            out.close()

    def give_up(why: str):
        def seen(f: Path) -> bool:
            return f.is_file() and f.stat().st_size > 0

        files = [log / "munged.out"] + [log / f"{d}.log" if seen(log / f"{d}.log")
                                        else log / f"{d}.out" for d in DAEMONS[1:]]
        tails = " || ".join(_tail(f, 6) for f in files if seen(f))     # before they stop
        pytest.skip(f"{why}; {tails}")

    procs: list[subprocess.Popen] = []
    t0 = time.monotonic()
    try:
        procs.append(start([SBIN / "munged", "-F", "--force", f"--socket={sock}",
                            f"--key-file={key}", f"--log-file={log / 'munged.log'}",
                            f"--pid-file={root / 'munge' / 'munged.pid'}",
                            f"--seed-file={root / 'munge' / 'munged.seed'}"], "munged"))
        if not _wait(lambda: _ok(["munge", "-S", str(sock), "-n"], env), 30):
            give_up("munged did not start")
        procs.append(start([SBIN / "slurmctld", "-D", "-i", "-f", str(conf)], "slurmctld"))
        if not _wait(lambda: _ok(["scontrol", "ping"], env), 60):
            give_up("slurmctld did not answer scontrol ping")
        procs.append(start([SBIN / "slurmd", "-D", "-N", "localhost", "-f", str(conf)],
                           "slurmd"))
        # idle, or a state it will not leave (inval: slurm.conf does not fit the machine)
        if not _wait(lambda: _node_state(env).startswith(("idle", "inval")), 90) \
                or _node_state(env) != "idle":
            give_up(f"the node is not idle (sinfo: {_node_state(env)!r})")
        print(f"one-node SLURM up in {time.monotonic() - t0:.1f} s: {conf}")
        yield env
        subprocess.run(["scancel", "--user=root"], env=env, capture_output=True, timeout=30)
        _wait(lambda: not subprocess.run(["squeue", "-h"], env=env, capture_output=True,
                                         text=True, timeout=30).stdout.strip(), 30)
    finally:                        # on a skip or an error too: nothing is left running
        _stop(procs)
        shutil.rmtree(root, ignore_errors=True)


def _multirun(args, cwd, env, timeout=600):
    env = {k: v for k, v in env.items() if k != "HYDRA_FULL_ERROR"}
    p = subprocess.run([sys.executable, "-m", "mbnav.run", "-m", *args], cwd=cwd, env=env,
                       capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, (p.stdout + p.stderr)[-3000:]
    return p


def _runs(sweep: Path) -> list[Path]:
    return sorted(d for d in sweep.iterdir() if d.is_dir() and not d.name.startswith("."))


def _tasks(sweep: Path) -> list[str]:
    return sorted(d.name for d in (sweep / ".submitit").iterdir()
                  if d.is_dir() and re.fullmatch(r"\d+_\d+", d.name))


def _assert_same_results(a: Path, b: Path) -> None:
    """Every row (trials.csv, trials/*.json) and every trajectory (trials/*.npz) of sweep ``a``
    equals that of sweep ``b``, but for the timing, the training-view cache's folder and
    ``trials`` (a row records the trial count of the command that ran it: 2 for the rows a
    resumed run kept)."""
    assert [r.name for r in _runs(a)] == [r.name for r in _runs(b)]
    skip = [*TIMING, "cache_dir", "trials"]
    for ra, rb in zip(_runs(a), _runs(b), strict=True):
        pd.testing.assert_frame_equal(pd.read_csv(ra / "trials.csv").drop(columns=skip),
                                      pd.read_csv(rb / "trials.csv").drop(columns=skip))
        rows = sorted((ra / "trials").glob("*.json"))
        assert [f.name for f in rows] == [f.name for f in sorted((rb / "trials").glob("*.json"))]
        for f in rows:
            ja, jb = (json.loads((r / "trials" / f.name).read_text()) for r in (ra, rb))
            assert {k: v for k, v in ja.items() if k not in skip} == \
                   {k: v for k, v in jb.items() if k not in skip}, f"{ra.name}/{f.name}"
            with np.load(f.with_suffix(".npz")) as za, \
                    np.load(rb / "trials" / f.with_suffix(".npz").name) as zb:
                assert sorted(za.files) == sorted(zb.files)
                for k in za.files:
                    np.testing.assert_array_equal(za[k], zb[k], err_msg=f"{ra.name}/{f.name} {k}")


@pytest.mark.slow
def test_sweep_on_slurm_equals_joblib_and_resumes(slurm, tmp_path):
    env = slurm
    on_slurm, on_joblib = tmp_path / "slurm", tmp_path / "joblib"
    cluster = ["hydra/launcher=slurm", f"hydra.launcher.partition={PARTITION}",
               "hydra.launcher.timeout_min=10"]

    t0 = time.monotonic()
    p = _multirun([*cluster, *SWEEP, "trials=2", f"cache_dir={tmp_path / 'cache_slurm'}",
                   f"hydra.sweep.dir={on_slurm}"], tmp_path, env)
    t_slurm = time.monotonic() - t0
    out = p.stdout + p.stderr
    assert "Submitit 'slurm' sweep output dir" in out
    assert "2 configurations, 4 trials in" in p.stdout

    # The two jobs ran as the two tasks of one SLURM job array, on this controller
    # (.submitit/<array> holds the submission, .submitit/<array>_<task> each task's logs).
    tasks = _tasks(on_slurm)
    assert len(tasks) == 2 and re.fullmatch(r"(\d+)_0 \1_1", " ".join(tasks)), tasks
    for task in tasks:
        log = (on_slurm / ".submitit" / task / f"{task}_0_log.out").read_text()
        assert f"JobEnvironment(job_id={task}," in log and "Job completed successfully" in log
    ctld = Path(env["SLURM_CONF"]).parent / "log" / "slurmctld.log"
    for task in tasks:
        assert re.search(rf"_job_complete: JobId={task}\(\d+\) WEXITSTATUS 0\n",
                         ctld.read_text()), _tail(ctld, 30)
    for run in _runs(on_slurm):
        hydra = (run / ".hydra" / "hydra.yaml").read_text()
        assert "SlurmLauncher" in hydra and f"partition: {PARTITION}" in hydra

    t0 = time.monotonic()
    _multirun([*SWEEP, "trials=3", f"cache_dir={tmp_path / 'cache_joblib'}",
               f"hydra.sweep.dir={on_joblib}"], tmp_path, env)
    t_joblib = time.monotonic() - t0

    # One more trial on the cluster: each job resumes its folder and runs trial 2 only.
    t0 = time.monotonic()
    _multirun([*cluster, *SWEEP, "trials=3", f"cache_dir={tmp_path / 'cache_slurm'}",
               f"hydra.sweep.dir={on_slurm}"], tmp_path, env)
    t_resume = time.monotonic() - t0
    for run in _runs(on_slurm):
        assert "2 of 3 trials already done" in (run / "run.log").read_text(), run.name
    assert len(_tasks(on_slurm)) == 4                     # a second array of two tasks
    _assert_same_results(on_slurm, on_joblib)
    print(f"slurm sweep {t_slurm:.1f} s, joblib {t_joblib:.1f} s, slurm resume {t_resume:.1f} s")


@pytest.mark.slow
def test_a_timed_out_job_is_requeued_and_resumes(slurm, tmp_path):
    """SIGUSR2 to the running job, the signal SLURM sends signal_delay_s before its time limit:
    submitit takes it as a timeout (it does for any job of 10 minutes or less), requeues the job
    (max_num_timeout=3 in slurm.yaml), and the requeued job skips the trials it had finished."""
    env = {k: v for k, v in slurm.items() if k != "HYDRA_FULL_ERROR"}
    sweep = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "mbnav.run", "-m", "hydra/launcher=slurm",
           f"hydra.launcher.partition={PARTITION}", "hydra.launcher.timeout_min=10",
           "route=living", "figures=false", "trial.duration=3", "encoder.n_kc=300", "trials=40",
           f"cache_dir={tmp_path / 'cache'}", f"hydra.sweep.dir={sweep}"]
    t0 = time.monotonic()
    with open(tmp_path / "sweep.log", "w") as out:
        proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=out, stderr=subprocess.STDOUT)
    try:
        first = sweep / "encoder.n_kc=300,route=living,trial.duration=3" / "trials" / "000000.json"
        assert _wait(lambda: first.is_file() or proc.poll() is not None, 300), "no trial in 300 s"
        assert proc.poll() is None, _tail(tmp_path / "sweep.log", 30)
        jobs = subprocess.run(["squeue", "-h", "-o", "%i"], env=env, capture_output=True,
                              text=True, timeout=30).stdout.split()
        assert len(jobs) == 1, jobs
        subprocess.run(["scancel", "--signal=USR2", jobs[0]], env=env, check=True, timeout=30)
        assert proc.wait(timeout=400) == 0, _tail(tmp_path / "sweep.log", 30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    wall = time.monotonic() - t0
    run = _runs(sweep)[0]
    done = re.search(r"resuming .*: (\d+) of 40 trials already done", (run / "run.log").read_text())
    assert done and 1 <= int(done.group(1)) < 40, (run / "run.log").read_text()[-2000:]
    log = (sweep / ".submitit" / jobs[0] / f"{jobs[0]}_0_log.out").read_text()
    assert "this job is timed-out" in log, log[-2000:]
    assert f"Requeued job {jobs[0]} (2 remaining timeouts)" in log, log[-2000:]
    assert "Job completed successfully" in log
    ctld = Path(env["SLURM_CONF"]).parent / "log" / "slurmctld.log"
    assert f"Requeuing JobId={jobs[0]}" in ctld.read_text(), _tail(ctld, 30)
    table = pd.read_csv(run / "trials.csv")
    assert list(table["trial"]) == list(range(40))
    print(f"requeued after trial {int(done.group(1)) - 1}; sweep {wall:.1f} s")
