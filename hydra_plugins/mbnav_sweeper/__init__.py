"""A Hydra sweeper for a *union* of grids (``hydra/sweeper=grids``, set in ``conf/config.yaml``).

Hydra's basic sweeper runs the cartesian product of its sweeps. The paper's Fig. 3 grid is not
one product: FlyHash has κ, LSH has no κ, perfect memory has no n_kc. ``GridsSweeper`` takes a
list ``grids`` of ``{key: sweep}`` mappings, expands each one like the basic sweeper, and
concatenates the jobs::

    hydra.sweeper.grids:
      - {encoder: flyhash, encoder.kappa: "0.05,0.1", encoder.n_kc: "250,500"}   # 4 jobs
      - {encoder: perfect}                                                     # 1 job

Overrides from the command line (and ``hydra.sweeper.params``) of a key that some grid names
replace it in those grids only (``encoder.n_kc=1000`` narrows the FlyHash and LSH grids and
leaves perfect memory alone); overrides of other keys (``trials=20``) join every grid.
With ``grids`` empty it expands like the basic sweeper. Before launching, every job's config
is composed and range-checked (:func:`mbnav.config.validate`), so a bad value in one job stops
the sweep before any job runs.

Hydra's plugin scan re-executes the modules it finds, ``basic_sweeper`` included, so import this
class only after ``hydra.core.plugins.Plugins.instance()`` has run (Hydra does so itself).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override


class GridsSweeper(BasicSweeper):
    """Basic sweeper over the concatenation of several cartesian grids.

    Hydra finds it by scanning its plugin namespace, ``hydra_plugins``, where this package lives
    (the layout of Hydra's own launcher plugins).
    """

    def __init__(self, max_batch_size: int | None = None,
                 params: Mapping[str, str] | None = None,
                 grids: Sequence[Mapping[str, object]] | None = None) -> None:
        super().__init__(max_batch_size=max_batch_size, params=dict(params or {}))
        self.grids = [dict(g) for g in (grids or [])]

    def split_arguments(self, overrides: list[Override],
                        max_batch_size: int | None) -> list[list[list[str]]]:
        """Jobs of every grid (each merged with ``overrides``), deduplicated, in batches."""
        if not self.grids:
            return BasicSweeper.split_arguments(overrides, max_batch_size)
        parser = OverridesParser.create()
        given = {o.get_key_element(): o for o in overrides}
        named = {str(k) for grid in self.grids for k in grid}
        jobs: list[list[str]] = []
        seen: set[tuple[str, ...]] = set()
        for grid in self.grids:
            own = parser.parse_overrides([f"{k}={_sweep_string(v)}" for k, v in grid.items()])
            merged = {o.get_key_element(): o for o in own}
            merged.update({k: o for k, o in given.items() if k in merged or k not in named})
            for batch in BasicSweeper.split_arguments(list(merged.values()), None):
                for job in batch:
                    if tuple(job) not in seen:
                        seen.add(tuple(job))
                        jobs.append(job)
        if max_batch_size is None:
            return [jobs]
        return list(BasicSweeper.split_overrides_to_chunks(jobs, max_batch_size))

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        """Compose every job of ``batch`` and check its ranges before any job starts."""
        from mbnav.config import validate

        for overrides in batch:
            validate(self.hydra_context.config_loader.load_sweep_config(
                master_config=self.config, sweep_overrides=list(overrides)))


def _sweep_string(value: object) -> str:
    """A grid value as override text: lists become ``a,b,c``; scalars stay as written."""
    if isinstance(value, (list, tuple)) or type(value).__name__ == "ListConfig":
        return ",".join(str(v) for v in value)
    return str(value)
