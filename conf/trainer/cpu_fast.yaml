# The measured-fastest CPU recipe for the paper network (docs/performance.md):
#   python train.py experiment=paper trainer=cpu_fast
# bf16 autocast where the CPU computes bf16 natively (avx512_bf16 / amx_bf16 in /proc/cpuinfo), fp32
# otherwise: 1.4x the fp32 rate of the paper network on an AVX512-BF16 CPU (0.65 of the fp32 matmul
# rate); the tiny smoke model gains nothing from it, so trainer=cpu stays fp32.  train.py applies the
# allocator setting (axionml.launch) under every trainer.
defaults:
  - cpu
  - _self_
precision: auto            # bf16-mixed with native bf16, else 32-true (axionml.training.trainer.auto_precision)
