# @package _global_
# Label efficiency: supervised on every tier at once from the pre-trained encoder (the full run's
# weights after its autoencoder stages, pretrain -> high), with 10% of the labels.  Needs the
# sweep's `full` run first (the sweep runs it first); elsewhere, set init_ckpt=<run>/checkpoints/1_high/stage_end.ckpt.
init_ckpt: ${hydra:sweep.dir}/full/checkpoints/1_high/stage_end.ckpt
stage:
  run: [mixed]
  protocol:
    mixed:
      label_fraction: 0.1
