"""World fitness check: is a world fit for visual route following, across seeds, routes and metrics?

For every world seed × route the check trains once along the route and then runs, from the same
noisy start poses (trial t uses the same start-pose noise under every controller):

============================  ==========================================================  ======
controller                    model                                                       target
============================  ==========================================================  ======
``pm_euclidean``              perfect memory, stored views, Euclidean distance            ≥ 95 %
``pm_l1``                     perfect memory, L1 distance                                 (none)
``pm_cosine``                 perfect memory, cosine distance 1 − x·m / (|x||m|)          ≥ 90 %
``blind``                     perfect memory, Euclidean, steering gain α = 0              ≤ 10 %
``flyhash``                   FlyHash κ = 0.5, N_KC = 16000, stored hashes, Hamming       ≥ 80 %
============================  ==========================================================  ======

FlyHash trials also differ in the random PN→KC matrix W (seed = trial). The rotational-familiarity
diagnostic rotates the camera in place at a few poses of the training path between two
stored views (so the minimum is not trivially a stored view) and records the novelty of the
*middle* field and the steering signal for each model. A world is fit when the novelty has one
clear minimum at offset 0 under every metric. Four numbers summarise it per model:

* ``rf_error_deg`` — median over poses of |argmin_offset novelty(offset)| (0 is ideal);
* ``rf_depth`` — median over poses of (mean novelty over |offset| ≥ 45° − novelty(0)) / mean
  novelty over |offset| ≥ 45° (1 = a deep, sharp minimum; ≤ 0 = no minimum at the route heading).
* ``rf_restoring`` — fraction of (pose, 0 < |offset| ≤ 45°) where the steering signal
  (d_L − d_R)/(d_L + d_R) turns the robot back toward the route heading (1 ideal, 0.5 chance).
* ``rf_slope`` — median slope (per rad) of that signal for |offset| ≤ 20°: how hard the law
  steers back (see ``signal_slope``; a small slope makes the robot overshoot turns).

``turn_gain`` evaluates the law along the whole training path (heading exact, between
views): the least-squares ratio of the ω it commands there to the ω that retraces the route at
the test speed, over the turning parts (``route_steering``, ``turn_gain``). Near 1 the law turns
where the route turns; well below 1 the robot must lag behind the route heading to turn at all,
which in a doorway means touching a jamb. The figure ``steering_s<seed>_<route>.png`` plots
both along the route.

Per cell and controller the tables also give the median ``coverage`` (fraction of the route
followed while within 0.5 m of it), the fraction of trials that ``collided`` with anything
(a trial runs for the route length, so a robot that reached the end may still bump into
something there) and the bodies most often touched first (``first_contacts``).

``success_rate`` uses ``success_radius`` (default 2 m, the experiment's); ``within_1m`` is the
stricter fraction of final distances under 1 m.

Routes (``mbnav.nav.routes.resolve_route``, the route registry): scripted ``mbnav.nav.ROUTES``
names, planned ``mbnav.nav.routes.WAYPOINT_ROUTES`` names, a world's trails (default second
route: the scripted ``dining_sofa``), or waypoints ``"x,y;x,y;..."`` planned on each world.

Trial noise, speeds, gain and snapshot interval are the app's (conf/config.yaml under
conf/experiment/world_fitness.yaml: 5 cm and exactly 2° of start noise, no ω noise).

Command (``mbnav.cli.fitness``; quick look: ``--trials 3 --world-seeds 0 1``; a 30 s trial
takes ~3 s per worker)::

    python -m mbnav.fitness --world-seeds 0 1 2 3 4 --routes paper dining_sofa \
        --trials 10 --out DIR

prints the grid (successes and median final distance per seed × route × controller) and the
per-controller table, and writes into DIR ``cells.csv`` (one row per seed × route × controller),
``trials.csv``, ``summary.csv``, ``summary.md`` and, per seed × route, the figures
``views_s<seed>_<route>.png`` (renders and 33×33 views along the route),
``familiarity_s<seed>_<route>.png`` (novelty and steering signal vs heading, per metric) and
``trajectories_s<seed>_<route>.png`` (every trial on the map, per controller) and
``steering_s<seed>_<route>.png`` (on-route ω commanded vs needed, per model). The folder
resumes: ``fitness.json`` (its parameters; a folder of others is refused) and
``cells/s<seed>_<route>.pkl`` (each finished cell), so a rerun computes only the missing cells.
"""
from __future__ import annotations

from mbnav.fitness.cells import (
    CONTROLLERS,
    EXPERIMENT,
    METRICS,
    OFFSETS_DEG,
    flyhash,
    learned,
    model_config,
    perfect_memory,
    read_cell,
    run_cell,
)
from mbnav.fitness.check import check_routes, fitness
from mbnav.fitness.figures import (
    plot_familiarity,
    plot_steering,
    plot_trajectories,
    plot_views,
    save_figures,
)
from mbnav.fitness.scores import (
    between_snapshots,
    familiarity_scores,
    pose_indices,
    route_steering,
    signal_score,
    signal_slope,
    turn_gain,
)
from mbnav.fitness.tables import (
    CELL_COLUMNS,
    TARGETS,
    cell_table,
    format_cells,
    format_summary,
    merge_counts,
    summary_table,
)

__all__ = [
    "CELL_COLUMNS", "CONTROLLERS", "EXPERIMENT", "METRICS", "OFFSETS_DEG", "TARGETS",
    "between_snapshots", "cell_table", "check_routes", "familiarity_scores", "fitness", "flyhash",
    "format_cells", "format_summary", "learned", "merge_counts", "model_config", "perfect_memory",
    "plot_familiarity", "plot_steering", "plot_trajectories", "plot_views", "pose_indices",
    "read_cell", "route_steering", "run_cell", "save_figures",
    "signal_score", "signal_slope", "summary_table", "turn_gain",
]
