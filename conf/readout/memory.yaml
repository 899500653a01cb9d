# Stored memory: every training view's code is kept; novelty = distance to the nearest one
# (metric auto: Hamming for binary hashes, Euclidean for pixels). Keys = StoredMemory's arguments.
defaults:
  - /schema_readout_memory@_here_
  - _self_

_target_: mbnav.models.StoredMemory
metric: auto
