"""``python -m mbnav.run``: the experiment command, a thin Hydra entry point over
:func:`mbnav.experiment.run`.

    python -m mbnav.run encoder=flyhash                   # default experiment, about a minute
    python -m mbnav.run encoder=lsh encoder.n_kc=4000 trials=100
    python -m mbnav.run readout=mbon steering.alpha=0     # blind control
    python -m mbnav.run -m experiment=paper_fig3          # the paper's grid on joblib
    python -m mbnav.run -m experiment=smoke hydra/launcher=submitit_slurm   # on a cluster

:func:`main` is the Hydra entry point; :func:`cli` turns bad input into one line on stderr and
an interrupt into one line and the signal's exit status. The callbacks :class:`CheckFirst` and
:class:`SweepTable` are named in conf/config.yaml.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig
from tqdm import tqdm

from mbnav import results as res
from mbnav.cli.workers import exit_with_parent, mark_launcher, stop_descendants
from mbnav.config.errors import is_bad_input, one_line
from mbnav.experiment import CONF_DIR, check_first, run
from mbnav.experiment import build as _build
from mbnav.run_folder import RunFolder

log = logging.getLogger(__name__)


def _title(run_dir: Path) -> str:
    try:
        choices = HydraConfig.get().runtime.choices
        name = f"encoder={choices.encoder} readout={choices.readout}"
    except ValueError:
        name = "mbnav run"
    return f"{name}  →  {run_dir}"


#: Keys that tell the rows of a sweep's table apart when they vary (the controls' conditions).
_TABLE_KEYS = ("readout.learning_rate", "route.name", "route.train_name", "steering.alpha")
#: Config groups whose other keys also tell rows apart when they vary within a sweep (InfoMax's
#: readout.n_hidden, a noise ladder's level, a suite's world and route seeds).
_TABLE_GROUPS = ("readout.", "noise.", "world.", "route.", "steering.", "trial.", "camera.")
#: Columns that vary from trial to trial, or follow from another key, and never tell runs apart.
_PER_TRIAL = ("encoder.seed", "readout.seed", "readout.n_kc", "route.length")


def table_keys(df) -> list[str]:
    """The columns a sweep's success table groups by: the model, N_KC, and every config key
    that varies across the sweep and splits its rows further (per-trial seeds, derived values
    and keys that follow from those before them left out)."""
    by = [c for c in ("model", "encoder.n_kc") if c in df.columns]
    varying = [c for c in df.columns
               if (c in _TABLE_KEYS or c.startswith(_TABLE_GROUPS)) and c not in by
               and c not in _PER_TRIAL and not c.endswith("._target_")]

    def groups(keys):
        return len(df.groupby(keys, dropna=False)) if keys else 1

    for c in varying:
        if groups(by + [c]) > groups(by):
            by.append(c)
    return by

#: What this process is computing, for the line an interrupt prints: the run folder (or the
#: sweep folder, whose run folders are its subfolders) and the trials asked for in all.
_PLAN: dict[str, Any] = {}
#: Jobs of this process's sweep that failed: (their overrides, one line), for the sweep's table.
SWEEP_FAILURES: list[tuple[list[str], str]] = []


def plan(folder: Path, trials: int, sweep: bool = False) -> None:
    """Record what this process computes (:data:`_PLAN`): ``trials`` trials in ``folder``."""
    _PLAN.update(folder=Path(folder), trials=int(trials), sweep=sweep)


def saved_trials() -> tuple[int, int]:
    """(trials saved in the planned folder, trials planned); (0, 0) before a plan."""
    if not _PLAN:
        return 0, 0
    return RunFolder(_PLAN["folder"]).count_saved(below=_PLAN["sweep"]), _PLAN["trials"]


def interrupted_line() -> str:
    done, total = saved_trials()
    if total == 0:
        return "interrupted before any trial started"
    return f"interrupted; {done} of {total} trials saved, rerun to resume"
class CheckFirst(Callback):
    """Hydra callback (``hydra.callbacks`` in conf/config.yaml): :func:`check_first` on a single
    run's config before Hydra makes its folder, so a refused run leaves no folder behind (a
    sweep's jobs are checked by the ``grids`` sweeper before any starts). Hydra turns an
    exception of a callback into a warning, so the refusal is printed here and ends the
    process (SystemExit 2); with HYDRA_FULL_ERROR=1 the check is left to :func:`run`."""

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        if _build.RAW_ERRORS:
            return
        try:
            check_first(config, "run.dir")
        except ValueError as err:
            if not is_bad_input(err):
                raise
            print(f"mbnav.run: error: {one_line(err)}", file=sys.stderr)
            raise SystemExit(2) from None


class SweepTable(Callback):
    """Hydra callback (``hydra.callbacks`` in conf/config.yaml): after a multirun, print one
    success table over every run folder in ``hydra.sweep.dir`` (mbnav.analysis), then one line
    for each job that failed (:data:`SWEEP_FAILURES`)."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from mbnav.analysis import load_results, success_table

        sweep = Path(config.hydra.sweep.dir)
        lines = []
        try:
            df = load_results(sweep)
        except ValueError:       # nothing finished
            df = None
        if df is not None:
            table = success_table(df, by=table_keys(df))
            if "encoder.n_kc" in table:       # NaN for perfect memory made it float
                table["encoder.n_kc"] = table["encoder.n_kc"].astype("Int64")
            lines.append(f"\n{len(table)} configurations, {len(df)} trials in {sweep}:\n"
                         + table.to_string(index=False, float_format=lambda x: f"{x:.3g}"))
        if SWEEP_FAILURES:
            lines.append(f"{len(SWEEP_FAILURES)} job(s) failed:")
            lines += [f"  FAILED {' '.join(o)}: {msg}" for o, msg in SWEEP_FAILURES]
        if lines:
            print("\n".join(lines), flush=True)


def _to_log_file(text: str) -> None:
    """``text`` into the job's log file (Hydra's ``<job>.log``, e.g. run.log) only: the console
    has it already."""
    record = log.makeRecord(log.name, logging.INFO, __file__, 0, text, None, None)
    for handler in logging.getLogger().handlers:
        if isinstance(handler, logging.FileHandler):
            handler.handle(record)


def _drop_if_fresh(folder: Path) -> None:
    """Remove a run folder that holds only what Hydra wrote before the run was refused."""
    import shutil

    try:
        entries = {p.name for p in folder.iterdir()}
        log_file = folder / "run.log"
        if entries <= {".hydra", "run.log"} and (not log_file.exists()
                                                  or log_file.stat().st_size == 0):
            shutil.rmtree(folder)
    except OSError:
        pass


@hydra.main(config_path=CONF_DIR, config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> dict:
    """Hydra entry point: :func:`run` on the composed config, then the summary table."""
    worker = exit_with_parent()
    hc = HydraConfig.get()
    multirun = hc.mode == RunMode.MULTIRUN
    logging.captureWarnings(True)            # warnings into run.log too
    if not multirun:
        plan(Path(hc.runtime.output_dir), cfg.trials)
    try:
        out = run(cfg)
    except KeyboardInterrupt:
        if worker:               # a sweep's job in its own process: the launcher says it
            os._exit(130)
        raise
    except ValueError as err:
        if _build.RAW_ERRORS or not is_bad_input(err) or multirun:
            raise                                   # a bug, or multirun: the sweep reports it
        _drop_if_fresh(Path(hc.runtime.output_dir))
        print(f"mbnav.run: error: {one_line(err)}", file=sys.stderr)   # one line, no traceback
        raise SystemExit(2) from None
    text = res.format_summary(out["summary"], _title(out["run_dir"]))
    print(text, flush=True)
    _to_log_file("\n" + text)
    return out["summary"]




class Interrupted(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C's KeyboardInterrupt so that both end the same way."""

    signum = signal.SIGTERM


def _on_sigterm(signum, frame) -> None:
    raise Interrupted()


def _close_progress_bars() -> None:
    for bar in list(getattr(tqdm, "_instances", ())):
        try:
            bar.close()
        except Exception:   # a bar half torn down by the interrupt
            pass


_TRACKER_WARNING = "ignore:resource_tracker:UserWarning"


def cli(argv: list[str] | None = None) -> int:
    """``python -m mbnav.run`` with bad input reported as one line (HYDRA_FULL_ERROR=1: raw),
    Ctrl-C (or SIGTERM) as one line and exit status 130 (143), a failed sweep job as one line
    in the sweep's table and exit status 1."""
    _build.RAW_ERRORS = os.environ.get("HYDRA_FULL_ERROR") == "1"   # the user wants tracebacks
    os.environ["HYDRA_FULL_ERROR"] = "1"       # Hydra re-raises; we print the short form
    mark_launcher()
    if argv is not None:
        sys.argv = [sys.argv[0], *argv]
    if "--version" in sys.argv[1:]:
        from mbnav import __version__

        print(f"mbnav {__version__}", flush=True)      # then Hydra prints its own and exits
    _PLAN.clear()
    SWEEP_FAILURES.clear()
    # The resource tracker that joblib's loky starts (a process of its own, with this process's
    # -W options) warns about the semaphores of workers killed by an interrupt, then removes
    # them: the warning says nothing the interrupt line does not.
    if _TRACKER_WARNING not in sys.warnoptions:
        sys.warnoptions.append(_TRACKER_WARNING)
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        main()
    except KeyboardInterrupt as err:
        if _build.RAW_ERRORS:
            raise
        if argv is None:     # the command itself: what is on disk now is all that is saved
            stop_descendants()
        _close_progress_bars()
        sys.stdout.flush()
        lead = "\n" if _PLAN.get("sweep") else ""    # the jobs' progress bars end in no newline
        print(f"{lead}mbnav.run: {interrupted_line()}", file=sys.stderr, flush=True)
        _to_log_file(interrupted_line())
        code = 128 + int(getattr(err, "signum", signal.SIGINT))
        if argv is None:      # the command itself: end now. Tearing down what the interrupted
            logging.shutdown()   # launcher holds (submitit's job objects, torch) can take
            os._exit(code)       # seconds; its workers are gone, every file is whole
        return code
    except Exception as err:
        if _build.RAW_ERRORS or not is_bad_input(err):
            raise
        print(f"mbnav.run: error: {one_line(err, sys.argv[1:])}", file=sys.stderr)
        return 2
    finally:
        signal.signal(signal.SIGTERM, previous)
    return 1 if SWEEP_FAILURES else 0


# In a sweep's job process (joblib, submitit), watch the launcher from the moment the job's
# function is unpickled, not only once its config is composed.
exit_with_parent()
