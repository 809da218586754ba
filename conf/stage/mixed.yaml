# @package _global_
# Supervised training on every tier at once, from random weights (no pre-training, no curriculum).
defaults:
  - protocol
  - _self_
init_ckpt: null      # optional: weights to start from
stage:
  name: mixed
  run: [mixed]
