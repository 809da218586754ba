# @package _global_
# Ablation variant: no curriculum; supervised on every tier at once from random weights
# (= the label-efficiency series' scratch run with 100% of the labels).
stage:
  run: [mixed]
