# @package _global_
# Label efficiency: supervised on every tier at once from random weights, with 1% of the labels
# (a stratified seeded subset; each epoch still takes as many steps as with all of them).
stage:
  run: [mixed]
  protocol:
    mixed:
      label_fraction: 0.01
