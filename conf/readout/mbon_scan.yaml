# One MBON, steering by scanning: every `every` periods render `samples` headings over +-arc_deg/2
# and turn toward the most familiar by the next scan (samples extra renders per scan).
_target_: mbnav.models.ScanningMBON
n_kc: ???
learning_rate: 1.0
every: 5
arc_deg: 60.0
samples: 7
