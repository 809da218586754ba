# build-data on a Slurm cluster: dask-jobqueue submits Dask workers as batch jobs
# (pip install -e '.[dask]'; run build-data on a login node, or in a job of its own).
#   axionml build-data executor=slurm executor.n_workers=32 executor.cluster.queue=compute \
#       executor.cluster.account=myproject simulator=toa
# PBS/SGE/LSF: the same with executor.cluster._target_=dask_jobqueue.PBSCluster (SGECluster, LSFCluster).
# Every job runs `python -m distributed.cli.dask_worker`, so the workers need axionml installed in the
# environment that job_script_prologue activates.
defaults:
  - dask
  - _self_
n_workers: 8              # Dask workers to request: cluster.scale(n_workers)
wait_timeout_s: 1800      # the first job may wait in the queue
cluster:
  _target_: dask_jobqueue.SLURMCluster
  _partial_: true         # built when build-data starts, not when the config is read
  cores: 1                # per job: one single-threaded worker per job
  processes: 1
  memory: 4GB             # PINT's GLS fit of a 64 x 640 block peaks at ~0.6 GB
  walltime: "04:00:00"
  queue: null             # Slurm partition
  account: null
  job_extra_directives: []      # e.g. ["--qos=normal"]
  job_script_prologue: []       # e.g. ["source /path/to/axionml/.venv/bin/activate"]
  log_directory: null
