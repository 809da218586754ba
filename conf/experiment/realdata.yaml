# @package _global_
# A network matched to ONE REAL data set: the whole curriculum on curves simulated on the
# real data set's channel grid, with its fitted noise (per-channel sigma with EFAC/EQUAD, Student-t
# tails), its epochs' masks and its per-epoch nuisance projection (simulator=realgrid, reading the
# <PSR>_<backend>.noise.json file `axionml realdata` writes), persistent signals per simulated pulsar
# (injection.per=pulsar) in the matched-SNR tiers, and the mask as the network's second input channel.
#   axionml realdata realdata.grid.flag_value=L-wide_PUPPI   # the hand-set grid below: data/real/*.noise.json
#   python train.py experiment=realdata    # this file: ~10 minutes on 2 shared CPU cores
#   axionml realdata ckpt=outputs/<run>/checkpoints/final.ckpt
# For any other par/tim, `axionml realdata-train par=... tim=...` fits the noise model and sets the
# grid (observation.*) and simulator.noise_model below from it.  GPU-sized: experiment=realdata_paper.
defaults:
  - override /model: tiny
  - override /data: matched
  - override /simulator: realgrid
  - override /stage: curriculum
  - override /trainer: cpu
  - _self_

observation:                  # = realdata.grid of conf/realdata/default.yaml: 50 channels of 12.5 MHz,
  band_low_hz: 1.14325e+9     #   centres 1149.5 ... 1762.0 MHz (one channel per tile)
  band_high_hz: 1.76825e+9
  tile_width_hz: 1.25e+7
  channels_per_tile: 1
  epochs_per_block: 16        # one simulated pulsar = 16 epochs, each with a real epoch's mask and sigma

model:
  in_channels: 2              # the whitened curve and its 0/1 channel mask

data:
  n_per_tier: 4000            # per tier set, half with a signal; 80/20 split by simulated pulsar
  n_test_per_tier: 1000
  n_pretrain_pairs: 1000

datamodule:
  batch_size: 64

stage:
  protocol:
    pretrain:
      max_epochs: 10
      patience: 3
    high:
      max_epochs: 6
      patience: 2
    medium:
      max_epochs: 8
    low:
      max_epochs: 4
    extremely_low:
      max_epochs: 4
    mixed:
      max_epochs: 4

trainer:
  log_every_n_steps: 5
