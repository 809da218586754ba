# @package _global_
# The paper's run (§3): 640 channels (1-2 GHz, 20 tiles x 32), the full attention-InceptionTime,
# the paper's SNR tiers and set sizes, and the protocol's epochs (conf/stage/protocol.yaml).
# For a GPU (trainer=gpu, bf16) or a long CPU job:  python train.py experiment=paper trainer=gpu
# The noise level is the root config's simulator (analytic); simulator=toa or simulator=waterfall
# builds the sets through PINT's red-noise fit instead (hours of simulation; see DESIGN §5).
defaults:
  - override /model: attention_inception
  - override /data: paper
  - override /stage: curriculum
  - _self_

observation:
  channels_per_tile: 32       # 640 channels

data:
  n_per_tier: 10000
  n_test_per_tier: 2000
  n_pretrain_pairs: 1000

datamodule:
  batch_size: 128           # per GPU (per rank under trainer=ddp)
  num_workers: 2            # persistent loader processes feeding the GPU from the in-memory set (more on big hosts)
  pin_memory: null          # page-locked batches when CUDA is available
# GPU-ready: trainer=gpu (bf16) or trainer=ddp; add trainer.compile=true for long runs.
# benchmarks/gpu_check.sh runs this model through a reduced curriculum on one GPU.
