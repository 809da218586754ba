# @package _global_
# The GPU-sized variant of experiment=realdata: the full attention-InceptionTime, the paper's set sizes
# and the protocol's epochs (conf/stage/protocol.yaml) on the real data set's grid, noise and masks.
#   python train.py experiment=realdata_paper trainer=gpu
# (not sized for a CPU: 10,000 curves per tier and up to 100 + 100 + 50 + 50 + 50 epochs).
defaults:
  - realdata
  - override /model: attention_inception
  - _self_

model:
  in_channels: 2
  latent_dim: 16              # 50 channels -> 16 numbers
  latent_pool: 8
  kernel_sizes: [25, 13, 7]  # 50 channels: the paper's 39 would span most of the band

data:
  n_per_tier: 10000
  n_test_per_tier: 2000
  n_pretrain_pairs: 1000

datamodule:
  batch_size: 128
  num_workers: 2
  pin_memory: null

stage:
  protocol:                   # the protocol's own epochs and stop rules
    pretrain:
      max_epochs: 100
      patience: 5
    high:
      max_epochs: 100
      patience: 5
    medium:
      max_epochs: 50
    low:
      max_epochs: 50
    extremely_low:
      max_epochs: 50
    mixed:
      max_epochs: 50

trainer:
  log_every_n_steps: 10
