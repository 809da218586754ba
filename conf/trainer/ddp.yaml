# Distributed data parallel: `devices` processes on each of `num_nodes` machines, one model replica
# each; every rank trains on its own shard of the set (Lightning's DistributedSampler) and gradients,
# metrics (torchmetrics, sync_dist) and stop decisions are reduced across ranks.
#   one node, all GPUs:      python train.py trainer=ddp
#   two nodes x 4 GPUs:      trainer=ddp trainer.devices=4 trainer.num_nodes=2 (under Slurm: conf/hydra/launcher/slurm.yaml)
#   CPU processes (gloo):    trainer=ddp_cpu trainer.devices=2
# Under Slurm/torchrun Lightning reads the ranks from the environment; otherwise it starts the other
# ranks itself by re-running the command (`python train.py ...`).  Batch size is per rank:
# the effective batch is datamodule.batch_size x devices x num_nodes.
defaults:
  - gpu
  - _self_
accelerator: gpu
devices: auto
num_nodes: 1
precision: bf16-mixed
deterministic: false       # some CUDA kernels (adaptive pooling backward) have no deterministic version
sync_batchnorm: true
strategy:
  _target_: lightning.pytorch.strategies.DDPStrategy
  # each stage trains only some parts of the network (supervised: encoder + head; autoencoder:
  # encoder + latent + decoder), so the others get no gradient
  find_unused_parameters: true
  process_group_backend: null   # null = nccl on GPUs, gloo on CPUs
