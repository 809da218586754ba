# @package _global_
# Ablation variant: the full curriculum (pretrain -> high -> medium -> low -> extremely_low).
stage:
  run: [pretrain, high, medium, low, extremely_low]
