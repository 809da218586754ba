# @package _global_
# The paper's multi-stage training protocol (paper §3, DESIGN §6/§9), trained in ONE Trainer.fit by
# the Curriculum callback.  This node builds axionml.training.protocol.Protocol (validated once):
# stage.run lists the stages a run trains, in order; stage.protocol.<name> holds every stage's settings.
# Every file of this group extends this one (stage=curriculum: all stages; stage=medium etc.: one
# stage, starting from init_ckpt).  It sets no init_ckpt so that the single stages can require one.
#   data:  a set (pretrain | <tier>) or a list of them (mixed)
#   stop:  none | sustained (monitor at/past threshold for `patience` epochs in a row)
#          | early_stopping (no improvement > min_delta for `patience` epochs); always max_epochs
#   lr_end: null = constant lr; otherwise cosine annealing lr -> lr_end over max_epochs
#   label_fraction: share of the training labels a stage uses (label-efficiency ablation)
# At a stage's end its best weights (by `monitor`) are restored before the next stage starts.
ckpt_path: null      # resume a killed run: <run>/checkpoints/last.ckpt (or a stage_end.ckpt)
stage:
  _target_: axionml.training.protocol.Protocol
  name: curriculum
  run: [pretrain, high, medium, low, extremely_low]
  target_fpr: 0.05           # operating threshold: calibrated on validation noise curves for this FPR
  n_clusters: 2              # K-Means clusters of the autoencoder read-out
  readout_max_curves: 2000   # training curves whose latents the read-out is fitted on, each epoch
  protocol:
    pretrain:        # 1,000 pure-noise / noiseless-signal pairs, until val acc = 100% for 5 epochs
      data: pretrain
      mode: autoencoder
      optimizer: adam
      lr: 1.0e-3
      max_epochs: 100
      stop: sustained
      threshold: 1.0
      patience: 5
    high:            # unsupervised fine-tuning, early stop after 5 epochs without improvement
      data: high
      mode: autoencoder
      optimizer: adam
      lr: 1.0e-3
      max_epochs: 100
      stop: early_stopping
      patience: 5
    medium:          # supervised, 50 epochs, lr annealed 1e-3 -> 3e-4
      data: medium
      mode: supervised
      optimizer: adamw
      lr: 1.0e-3
      lr_end: 3.0e-4
      weight_decay: 1.0e-4
      max_epochs: 50
      stop: none
    low:
      data: low
      mode: supervised
      optimizer: adamw
      lr: 1.0e-4
      weight_decay: 1.0e-4
      max_epochs: 50
      stop: none
    extremely_low:
      data: extremely_low
      mode: supervised
      optimizer: adamw
      lr: 1.0e-4
      weight_decay: 1.0e-4
      max_epochs: 50
      stop: none
    mixed:           # not in the paper: supervised on every tier at once (the no-curriculum ablation)
      data: [high, medium, low, extremely_low]
      mode: supervised
      optimizer: adamw
      lr: 1.0e-3
      lr_end: 1.0e-4
      weight_decay: 1.0e-4
      max_epochs: 50
      stop: none
