# Lightning's learning-rate monitor (tags lr-<Optimizer>); the module already logs `train/lr` every
# epoch, so this is not in the default set: callbacks=[default,lr_monitor] adds it.
lr_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
