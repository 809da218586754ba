# build-data's chunks of blocks on a Dask cluster (pip install -e '.[dask]').
#   axionml build-data executor=dask                                  # LocalCluster, one worker per core
#   axionml build-data executor=dask executor.address=tcp://host:8786 # a running scheduler
# A scheduler of your own: `dask scheduler` on one node, `dask worker tcp://host:8786 --nthreads 1` on
# each worker node (with axionml installed in the same environment); executor=slurm starts one via
# dask-jobqueue.  Same HDF5 arrays as executor=local for the same seed.
_target_: axionml.data.executor.DaskExecutor
address: null             # tcp://host:port of a running scheduler; null = start a cluster here
n_workers: ${data.n_workers}   # LocalCluster workers (null = one per core), or workers to request from `cluster`
threads_per_worker: 1     # the simulation holds the GIL: scale with processes, not threads
processes: true           # LocalCluster workers as processes (false = threads of this process)
retries: 2                # resubmissions of a failed chunk / reschedules of a chunk whose worker died
cluster: null             # a Dask cluster class to start (see executor=slurm)
wait_timeout_s: 120       # seconds to wait for the first worker
dashboard_address: null   # e.g. ":8787" to watch the LocalCluster's dashboard; null = off
