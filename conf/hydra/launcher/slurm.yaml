# Sweeps on a Slurm cluster: every job of `python train.py -m ...` is one Slurm job (array), submitted by
# submitit (hydra-submitit-launcher; pip install -e '.[sweep]').  Run the sweep from a login node:
#   python train.py -m hydra/launcher=slurm hydra.launcher.partition=gpu trainer=gpu experiment=paper \
#       model.dropout=0.3,0.5
#   python train.py -m hydra/launcher=slurm hydra/sweeper=optuna_medium hydra.sweeper.n_jobs=8 stage=medium ...
# Multi-GPU jobs (DDP): one task per GPU, Lightning reads the ranks from Slurm's environment:
#   trainer=ddp trainer.devices=4 trainer.num_nodes=2 hydra.launcher.tasks_per_node=4 \
#   hydra.launcher.gpus_per_node=4 hydra.launcher.nodes=2
# Job logs and pickles: <sweep dir>/.submitit/<job id>/.  Local parallel sweeps: hydra/launcher=joblib.
defaults:
  - submitit_slurm
  - _self_
timeout_min: 720          # the paper's curriculum takes ~2 h on one GPU; more on CPUs
cpus_per_task: 8          # data-loader workers + simulation threads
gpus_per_node: 1
tasks_per_node: 1         # = trainer.devices for DDP
nodes: 1                  # = trainer.num_nodes for DDP
mem_gb: 32
partition: null           # your cluster's partition, e.g. gpu
account: null
array_parallelism: 16     # jobs of the array running at once
setup: []                 # shell lines before the job, e.g. ["source /path/to/axionml/.venv/bin/activate"]
