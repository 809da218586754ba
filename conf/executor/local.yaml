# build-data's blocks on this machine: joblib worker processes (1 = in this process).
# The arrays never depend on the executor or the number of workers (per-block random streams).
_target_: axionml.data.executor.LocalExecutor
n_workers: ${data.n_workers}   # null = up to every core, chosen from the amount of work
