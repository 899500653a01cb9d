# Scanning (mbnav.nav.scanning): every `every` control periods render `samples` headings over
# +-arc_deg/2 at the robot's position, and turn toward the most familiar by the next scan
# (samples extra renders a scan). Keys = ScanSteering's arguments.
defaults:
  - /schema_steering_scan@_here_
  - _self_

_target_: mbnav.nav.ScanSteering
every: 5         # control periods between scans
arc_deg: 60.0    # degrees scanned, centred on the heading
samples: 7       # headings rendered a scan
