# @package _global_
# Ablation variant: no autoencoder stages; the supervised curriculum from random weights.
stage:
  run: [medium, low, extremely_low]
