# Data-parallel over all local GPUs.  find_unused_parameters: each mode trains only one of the two
# heads (classifier head or reconstruction decoder), so the other's parameters receive no gradient.
defaults:
  - cpu
  - _self_
torch_threads: null
accelerator: gpu
devices: auto
strategy: ddp_find_unused_parameters_true
precision: bf16-mixed
sync_batchnorm: true
