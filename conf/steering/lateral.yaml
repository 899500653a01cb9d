# Lateral steering: omega = alpha (d_R - d_L) / (|d_L| + |d_R|), toward the more familiar eye
# (mbnav.nav.steering). alpha=0 is the blind control. Keys = LateralSteering's arguments.
defaults:
  - /schema_steering_lateral@_here_
  - _self_

_target_: mbnav.nav.LateralSteering
alpha: 3.97    # rad/s; the paper's alpha = 1 (one angular action unit, mbnav/nav/route.py)
