# Lightning callbacks of a training run besides the Curriculum (which writes each stage's best.ckpt
# and stage_end.ckpt and applies the stage-local stop rules).
model_checkpoint:        # <run dir>/checkpoints/last.ckpt at the end of every epoch (resume from it)
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  filename: last
  monitor: null
  save_top_k: 1
  every_n_epochs: 1
  save_on_train_epoch_end: true   # after the curriculum's end-of-epoch decisions
  enable_version_counter: false
lr_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
