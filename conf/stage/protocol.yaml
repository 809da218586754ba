# @package _global_
# The paper's multi-stage training protocol (paper §3, DESIGN §6): every stage's settings.
# Each entry of stage.protocol is one stage; stage.run lists the stages a run trains, in order.
# Every file of this group extends this one (stage=curriculum: all stages in one process;
# stage=medium etc.: one stage, starting from init_ckpt).  It sets no init_ckpt so that the single
# stages can require one (a `???` cannot override a value in a merge).
#   stop: none | sustained (val/acc >= threshold for `patience` consecutive epochs) | early_stopping
#   lr_end: null = constant lr; otherwise cosine annealing lr -> lr_end over max_epochs
ckpt_path: null      # resume a killed run: a checkpoint written by train.py (last.ckpt or stage_end.ckpt)
stage:
  name: curriculum
  run: [pretrain, high, medium, low, extremely_low]
  monitor: val/acc   # the metric the stop rules watch and train() returns
  datamodule:
    _target_: axionml.data.datamodule.CurveDataModule
    batch_size: 64
    num_workers: 0
    pin_memory: null    # page-locked batches for GPU copies; null = when CUDA is available
    val_fraction: 0.2   # used only if a set carries no train/validation split
  protocol:
    pretrain:        # 1,000 pure-noise / noiseless-signal pairs, until val acc = 100% for 5 epochs
      data: pretrain
      mode: autoencoder
      optimizer: adam
      lr: 1.0e-3
      lr_end: null
      weight_decay: 0.0
      max_epochs: 100
      stop: sustained
      threshold: 1.0
      patience: 5
    high:            # unsupervised fine-tuning, early stop after 5 epochs without improvement
      data: high
      mode: autoencoder
      optimizer: adam
      lr: 1.0e-3
      lr_end: null
      weight_decay: 0.0
      max_epochs: 100
      stop: early_stopping
      threshold: null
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
      threshold: null
      patience: null
    low:
      data: low
      mode: supervised
      optimizer: adamw
      lr: 1.0e-4
      lr_end: null
      weight_decay: 1.0e-4
      max_epochs: 50
      stop: none
      threshold: null
      patience: null
    extremely_low:
      data: extremely_low
      mode: supervised
      optimizer: adamw
      lr: 1.0e-4
      lr_end: null
      weight_decay: 1.0e-4
      max_epochs: 50
      stop: none
      threshold: null
      patience: null
