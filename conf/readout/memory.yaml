# Stored memory: every training view's code is kept; novelty = distance to the nearest one
# (metric auto: Hamming for binary hashes, Euclidean for pixels). Keys = StoredMemory's arguments.
# codec: none keeps hashes as packed bits; exact_k / golomb / index_list keep each one losslessly
# compressed (mbnav.models.codecs; same novelties, measured in trials.csv memory_bits_compressed).
defaults:
  - /schema_readout_memory@_here_
  - _self_

_target_: mbnav.models.StoredMemory
metric: auto
codec: none
