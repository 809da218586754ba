# TensorBoard: one version folder per curriculum stage under <run dir>/tensorboard/
# (save_dir and version are filled in by axionml.training.curriculum).
_target_: lightning.pytorch.loggers.TensorBoardLogger
name: tensorboard
default_hp_metric: false
