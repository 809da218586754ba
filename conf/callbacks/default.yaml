# Lightning callbacks of every stage; the curriculum fills in dirpath/patience per stage and adds
# the stop rule a stage asks for (early_stopping or sustained).
model_checkpoint:        # <run dir>/checkpoints/<i>_<stage>/{last.ckpt, best.ckpt}
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  filename: best
  monitor: val/acc
  mode: max
  save_top_k: 1
  save_last: true
  every_n_epochs: 1
  enable_version_counter: false
lr_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
early_stopping:          # used by stages with stop: early_stopping (patience from the stage)
  _target_: lightning.pytorch.callbacks.EarlyStopping
  monitor: val/acc
  mode: max
  min_delta: 0.0
sustained:               # used by stages with stop: sustained (threshold/patience from the stage)
  _target_: axionml.training.callbacks.SustainedThresholdStopping
  monitor: val/acc
