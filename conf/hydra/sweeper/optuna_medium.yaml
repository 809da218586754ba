# Optuna search over the medium stage (hydra-optuna-sweeper; pip install -e '.[sweep]'):
#   axionml train -m hydra/sweeper=optuna_medium stage=medium init_ckpt=<run>/checkpoints/1_high/stage_end.ckpt
# Each trial trains the stage from the same checkpoint; train() returns the stage's final val/acc.
# Trials run one batch of n_jobs at a time on the launcher:
#   hydra/launcher=joblib hydra.sweeper.n_jobs=2        two trials at once on this machine
#   hydra/launcher=slurm hydra.sweeper.n_jobs=16        sixteen Slurm jobs at once (conf/hydra/launcher/slurm.yaml)
# storage stays null (the study lives in the sweep's process): the sweeper's optuna 2.10 cannot open an
# RDB storage with SQLAlchemy 2, which the rest of the environment needs.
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
  datamodule.batch_size: choice(32, 64, 128)
# stage.protocol.medium.lr in [3e-4, 3e-3] and lr_end = lr x ratio, ratio in [0.1, 1] (both log-uniform):
# lr_end never exceeds lr, which independent intervals allowed (axionml/training/search_space.py).
custom_search_space: axionml.training.search_space.medium_lr_schedule
