# Data-parallel over all local GPUs.  find_unused_parameters: each stage trains only some parts of
# the network (supervised: encoder + head; autoencoder: encoder + latent + decoder), so the others
# receive no gradient.
defaults:
  - cpu
  - _self_
torch_threads: null
accelerator: gpu
devices: auto
strategy: ddp_find_unused_parameters_true
precision: bf16-mixed
deterministic: false       # some CUDA kernels (adaptive pooling backward) have no deterministic version
sync_batchnorm: true
