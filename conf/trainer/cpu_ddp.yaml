# The paper network on a machine with two free cores (docs/performance.md, "Training on a CPU"):
#   python train.py experiment=paper trainer=cpu_ddp datamodule.batch_size=64
# 2 gloo processes of one torch thread each (trainer=ddp_cpu) with trainer=cpu_fast's precision (bf16 where
# the CPU computes it natively).  Measured on 2 cores: 2 processes cost about the CPU per sample of one
# (0.94-1.01x), while 2 torch threads in one process cost 3x more and ran 3-4x slower under load; the wall
# gain is the second core's free share (1.2-1.3x with it busy, 2.1x with it free).  Batch size is per rank:
# datamodule.batch_size=64 keeps the paper's batch of 128.  trainer=cpu (the tests) stays one process.
defaults:
  - ddp_cpu
  - _self_
precision: auto            # bf16-mixed with native bf16, else 32-true (axionml.training.trainer.auto_precision)
