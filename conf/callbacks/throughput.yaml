# Training throughput in TensorBoard: train/samples_per_sec, train/batches_per_sec and train/flops_per_sec
# (FLOPs per sample counted once per stage mode: FlopCounterMode + the BLSTM by hand; the paper network
# on 640 channels costs 2.12 GFLOP per sample forward + backward).  Compare train/flops_per_sec with
# the machine's matmul rate (benchmarks/bench_cpu_recipe.py).  Added to the others:
#   python train.py experiment=paper callbacks=[default,throughput]
throughput:
  _target_: axionml.training.throughput.CountedThroughputMonitor
  window_size: 20          # batches the rolling rates average over
