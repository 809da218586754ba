# TensorBoard: one run for the whole curriculum in <run dir>/tensorboard/ (save_dir filled in by
# axionml.training.run); the stage is the logged scalar `stage`.
_target_: lightning.pytorch.loggers.TensorBoardLogger
name: tensorboard
version: ""
default_hp_metric: false
