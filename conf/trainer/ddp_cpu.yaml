# DDP over CPU processes (gloo): what the tests and benchmarks run on a CPU-only machine.
#   python train.py trainer=ddp_cpu trainer.devices=2
defaults:
  - ddp
  - _self_
accelerator: cpu
devices: 2
precision: 32-true
torch_threads: 1          # one intra-op thread per rank: the ranks share the cores
sync_batchnorm: false     # SyncBatchNorm is CUDA-only; each rank normalises its own batch
