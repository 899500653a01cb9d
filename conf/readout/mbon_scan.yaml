# The scanning MBON: a plain MBON (as readout=mbon) with steering=scan, i.e. every 5 periods
# render 7 headings over +-30 deg and turn toward the most familiar (conf/steering/scan.yaml).
# readout=mbon_scan is the same run as readout=mbon steering=scan; steering.every=... etc. set
# the scan (a steering= on the command line wins over this file's choice).
defaults:
  - /schema_readout_mbon@_here_
  - override /steering@_global_.steering: scan   # the top-level steering group
  - _self_

_target_: mbnav.models.MBON
n_kc: ???
learning_rate: 1.0
weight_bits: null   # binary weights at learning_rate 1
