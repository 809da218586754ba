# One GPU with bf16 mixed precision.
defaults:
  - cpu
  - _self_
torch_threads: null
accelerator: gpu
devices: 1
precision: bf16-mixed
