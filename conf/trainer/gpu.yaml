# One GPU with bf16 mixed precision.
defaults:
  - cpu
  - _self_
torch_threads: null
accelerator: gpu
devices: 1
precision: bf16-mixed
deterministic: false       # some CUDA kernels (adaptive pooling backward) have no deterministic version
compile: false            # true: torch.compile the network (pays over a long curriculum, not a smoke run)
compile_mode: null        # torch.compile mode: null | reduce-overhead | max-autotune
