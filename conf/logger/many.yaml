# TensorBoard and CSV at once (add wandb/mlflow nodes the same way); each writes under the run folder.
_target_: axionml.training.loggers.several
_recursive_: false
tensorboard:
  _target_: lightning.pytorch.loggers.TensorBoardLogger
  name: tensorboard
  version: ""
  default_hp_metric: false
csv:
  _target_: lightning.pytorch.loggers.CSVLogger
  name: csv
  version: ""
