# @package _global_
# Smoke experiment (what `make demo` runs): the WHOLE curriculum on a small grid with the tiny model,
# analytic white noise (simulator=analytic, whose default denoiser is `linear_fit`: the linear timing
# fit, the same projection as PINT's fit at the toa/waterfall levels) and the `matched` SNR tiers (DESIGN §4), so every stage is learnable in minutes on a
# 2-core CPU.  python train.py experiment=smoke
defaults:
  - override /model: tiny
  - override /data: matched
  - override /simulator: analytic
  - override /stage: curriculum
  - override /trainer: cpu
  - _self_

observation:
  channels_per_tile: 5        # 20 tiles x 5 = 100 channels over 1-2 GHz
  epochs_per_block: 16        # one simulated pulsar = 16 epochs: a 2,000-curve tier holds 63 signal pulsars

data:
  n_per_tier: 2000            # per tier set, half with a signal; 80/20 split
  n_test_per_tier: 500
  n_pretrain_pairs: 1000      # the paper's 1,000 pairs

datamodule:
  batch_size: 64

stage:
  protocol:
    pretrain:
      max_epochs: 10
      patience: 3             # paper: 5 consecutive epochs at 100%
    high:
      max_epochs: 6
      patience: 2             # paper: 5
    medium:
      max_epochs: 8           # paper: 50 (lr annealed 1e-3 -> 3e-4 over the stage)
    low:
      max_epochs: 4           # paper: 50
    extremely_low:
      max_epochs: 4           # paper: 50
    mixed:
      max_epochs: 4           # the no-curriculum ablation: 400 steps on 6,400 curves, as medium + low + extremely_low

trainer:
  log_every_n_steps: 5
