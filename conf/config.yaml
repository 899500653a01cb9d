# mbnav experiment: a mushroom body (encoder + readout) learns the views along one route in one
# world, then steers the robot in `trials` closed-loop trials from noisy start poses.
#   python -m mbnav.run encoder=flyhash                  # ~1 min, prints a table
#   python -m mbnav.run encoder=lsh encoder.n_kc=4000 trials=100
#   python -m mbnav.run -m experiment=paper_fig3         # the paper's grid (joblib, all cores)
# Values live here; mbnav/config/schema.py holds only the types, mbnav/config/rules.py (FENCE) the ranges, checked
# with the relations between keys by mbnav.config.validation.validate before anything is built.
defaults:
  - schema
  - _self_
  - encoder: flyhash
  - steering: lateral          # before readout: readout=mbon_scan overrides it with scan
  - readout: memory
  - route: paper               # before world: a world may name its own default route
  - world: apartment_textured
  - suite: null               # the instances of experiment=suite (conf/suite/)
  - experiment: null
  - override hydra/launcher: joblib
  - override hydra/sweeper: grids

seed: 0          # trial i: encoder seed = seed + i, noise from np.random.default_rng([seed, i])
trials: 20       # trials 0 .. trials-1; a rerun into the same folder skips those already done
threads: 1       # torch intra-op threads per job (1: jobs run side by side)
figures: true    # write trajectories.png and final_positions.png (mbnav.analysis)
frame: world     # figures in the world frame (x, y), or "paper": (y, -x), as the paper's figures
cache_dir: outputs/.cache   # training views (keyed by world, route, camera); relative = to the
                            # folder the command was started in; null = no cache
fresh: false     # true: move the run folder's earlier trials and files into previous/<UTC time>/
                 # first (nothing is deleted); a folder holding another config's trials is refused

robot:           # Freight base (mbnav.sim.Simulation arguments)
  wheel_radius: 0.0613
  axle_track: 0.372
  base_radius: 0.28
camera:          # mbnav.sim.Simulation arguments
  render_size: 48
  fov_deg: 90.0
  camera_height: 0.6
physics:         # mbnav.sim.Simulation arguments
  physics_dt: 0.008333333333333333   # 1/120 s
  control_dt: 0.1
vision:          # mbnav.nav.Vision arguments: 33x33 grey, 7x7 blur, three 22-column fields
  size: 33
  blur: 7
  field_width: 22
  left: 0
  middle: 5
  right: 11
  interpolation: area    # cv2.resize to 33x33: area (block mean) or linear (the authors' bilinear)
trial:
  v_train: null          # m/s while learning; null = the route's own speed (paper: 0.348 m/s,
                         # 4.35 m in 12.5 s, 25 views; see mbnav/nav/route.py); geometry is kept
  v_test: null           # m/s in the trials; null = 0.4 * v_train (the paper's slower test)
  duration: null         # s; null = route length / v_test
  success_radius: 2.0    # m; success = final distance to the route end below this (paper: 2 m)
  snapshot_interval: 0.5 # s between learned views
noise:           # mbnav.nav.Noise arguments; small but nonzero, so perfect-memory trials differ
  start_pose: 0.05       # m, sd of the start position along x and along y
  start_heading: 0.035   # rad (2 deg), sd of the start heading
  motor: 0.02            # rad/s, sd added to each period's omega (~6% of the route's turn rate)
  image: 0.0             # grey levels, sd added to each rendered pixel
  # physical: the wheels (each period, after omega's noise; mbnav.nav.noise)
  wheel: 0.0             # rad/s, sd added to each wheel's speed, independently per period
  wheel_gain: 0.0        # sd g: each wheel's speed x (1 + N(0, g)), independently per period
  wheel_bias: 0.0        # b, signed, whole trial: left wheel x (1 - b/2), right x (1 + b/2)
  # visual: the test's renders differ from training's (training views keep today's light)
  light_angle: 0.0       # degrees the directional light turns about z at test (CCW+)
  ambient: 0.0           # added to the ambient light coefficient (0.85) at test: [-0.85, 1.15]
  camera_height: 0.0     # m added to camera.camera_height at test (the sum in (0, 3])
  # neural: test views only (training is taught clean views)
  pn: 0.0                # grey levels, sd added to each PN (uint8 grey pixel), rounded, clipped
  kc_swap: 0.0           # fraction f: round(f * active KCs) of each code swapped for inactive
                         # ones (FlyHash, LSH; a non-binary encoder refuses f > 0)

hydra:
  job:
    chdir: false
    config:
      override_dirname:
        exclude_keys: ${mbnav.neutral_keys:}   # experiment + mbnav.results.NEUTRAL_KEYS
  run:
    dir: outputs/runs/${mbnav.rundir:${hydra.runtime.choices.experiment},${hydra.job.override_dirname}}
  sweep:
    dir: outputs/multirun/${mbnav.dirname:${hydra.runtime.choices.experiment},sweep}
    subdir: ${mbnav.dirname:${hydra.job.override_dirname}}
  callbacks:
    check_first:           # a single run's config is refused before Hydra makes its folder
      _target_: mbnav.cli.run.CheckFirst
    sweep_table:           # after -m: one success table over the sweep folder (and failed jobs)
      _target_: mbnav.cli.run.SweepTable
  help:
    app_name: mbnav.run
    header: |
      mbnav.run: a mushroom body learns a route's views, then steers the robot in closed-loop trials.
        python -m mbnav.run encoder=flyhash                        # ~1 min: table + outputs/runs/...
        python -m mbnav.run encoder=lsh encoder.n_kc=4000 trials=100
        python -m mbnav.run readout=mbon | encoder=perfect | steering.alpha=0 (blind)
        python -m mbnav.run -m experiment=paper_fig3 [hydra/launcher=submitit_slurm]
      Rerunning a command resumes its folder; HYDRA_FULL_ERROR=1 shows tracebacks.
    footer: |
      Keys: encoder.n_kc encoder.kappa encoder.fan_in readout.learning_rate steering.alpha
      trial.v_train trial.v_test trial.success_radius trials seed world.seed
      noise.start_pose noise.start_heading noise.motor noise.image noise.wheel noise.wheel_gain
      noise.wheel_bias noise.light_angle noise.ambient noise.camera_height noise.pn noise.kc_swap
      (see conf/).
