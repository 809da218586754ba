# Optuna search over the medium stage (hydra-optuna-sweeper; pip install -e '.[sweep]'):
#   python train.py -m hydra/sweeper=optuna_medium stage=medium init_ckpt=<run>/checkpoints/1_high/stage_end.ckpt
# Each trial trains the stage from the same checkpoint; train() returns the stage's final val/acc.
defaults:
  - optuna
  - _self_
direction: maximize
study_name: axionml_medium
storage: null
n_trials: 12
n_jobs: 1
sampler:
  _target_: optuna.samplers.TPESampler
  seed: 0
  n_startup_trials: 4
params:
  model.dropout: interval(0.2, 0.6)
  stage.protocol.medium.lr: tag(log, interval(3.0e-4, 3.0e-3))
  stage.protocol.medium.lr_end: tag(log, interval(1.0e-4, 1.0e-3))
  datamodule.batch_size: choice(32, 64, 128)
