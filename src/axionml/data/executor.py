"""Where ``build-data`` runs its chunks of blocks: this machine's cores, or a Dask cluster.

The ``executor`` config group (``conf/executor/``) picks one:

``executor=local`` (default) → :class:`LocalExecutor`
    joblib's process pool on this machine (``data.n_workers`` processes; 1 = in this process).
``executor=dask`` → :class:`DaskExecutor`
    a ``dask.distributed`` client: a ``LocalCluster`` on this machine by default, the scheduler at
    ``executor.address=tcp://host:8786`` when given, or any Dask cluster class built from
    ``executor.cluster`` (``executor=slurm`` builds a ``dask_jobqueue.SLURMCluster``).

Both expose the same three operations, used by :func:`axionml.data.build.build_curve_set`:
``with executor:`` (start / stop, re-entrant), :meth:`~LocalExecutor.workers` (how many chunks
can run at once) and :meth:`~LocalExecutor.map` (run ``fn`` on every item, yield ``(index,
result)`` as results arrive, on the client).  A chunk's random stream depends only on the block
indices it holds, so the arrays — and the HDF5 file — are the same on every executor.

Failures (Dask): a chunk whose task raises is resubmitted up to ``retries`` times, and a chunk
whose worker dies (killed, out of memory, node lost) is rescheduled on another worker up to
``retries`` times (the scheduler's ``allowed-failures``; for a scheduler started elsewhere its own
setting applies).  Bad input — :class:`~axionml.exceptions.AxionMLError` raised by the simulation —
is never retried: it comes back to the client once, as the same named error.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from axionml.exceptions import AxionMLError, ConfigError

log = logging.getLogger(__name__)

#: Seconds a local process pool costs a set (spawn, imports, results pickled back), measured on the
#: 2-core reference machine (docs/performance.md); below it one process is faster.
POOL_START_S = 1.5

#: Extra to install for ``executor=dask``.
DASK_HINT = "pip install -e '.[dask]' (dask.distributed; dask-jobqueue for Slurm/PBS/SGE/LSF clusters)"


def _positive_int(field: str, value: Any, allow_none: bool = False) -> int | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(field, f"got {value!r}", "an integer >= 1" + (" or null" if allow_none else ""))
    return value


class _Refused:
    """A chunk that raised bad-input errors: carried back as a value so that Dask does not retry it."""

    def __init__(self, error: AxionMLError):
        self.error = error


def _guarded(fn: Callable[[Any], Any], item: Any) -> Any:
    """Worker side: ``fn(item)``, with :class:`AxionMLError` returned (not raised)."""
    try:
        return fn(item)
    except AxionMLError as err:
        return _Refused(err)


class _Reentrant:
    """``with executor:`` may nest; resources start on first use and stop when the outermost exits."""

    def __init__(self) -> None:
        self._depth = 0
        self._started = False

    def _start(self) -> None:
        """Acquire resources (override)."""

    def _stop(self) -> None:
        """Release resources (override)."""

    def _ensure_started(self) -> None:
        if self._depth == 0:
            raise RuntimeError(f"{type(self).__name__} used outside `with executor:`")
        if not self._started:
            self._start()
            self._started = True

    def __enter__(self):
        self._depth += 1
        return self

    def __exit__(self, *exc) -> None:
        self._depth -= 1
        if self._depth == 0 and self._started:
            self._started = False
            self._stop()


class LocalExecutor(_Reentrant):
    """This machine's cores through joblib (loky worker processes).

    Parameters
    ----------
    n_workers
        Worker processes; ``None`` = up to every core (``os.cpu_count()``), as many as the amount of
        work pays for (:meth:`map`); 1 runs in this process.
    """

    name = "local"
    #: Workers share this machine's files: the builder's shared ``x`` (:mod:`axionml.data.staging`) reaches them.
    shares_files = True

    def __init__(self, n_workers: int | None = None):
        super().__init__()
        self.n_workers = _positive_int("executor.n_workers", n_workers, allow_none=True)

    def workers(self) -> int:
        """Chunks that run at the same time."""
        return self.n_workers or os.cpu_count() or 1

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(i, fn(items[i]))`` in order of ``i``; ``fn`` must be picklable (module-level).

        With ``n_workers=None`` the worker count follows the amount of work: the first item (and,
        when that one says a pool pays, a second, warm one) runs here, timed, and the rest go to a process pool only if
        they would take longer in this
        process than a pool costs to start (:data:`POOL_START_S` per set: spawning, re-importing,
        pickling results back); a short set is faster in one process.
        """
        n_jobs = max(1, min(self.workers(), len(items)))
        start = 0
        if n_jobs > 1 and self.n_workers is None:
            # the first item pays this process's warm-up (lazy imports, caches): if it says "pool",
            # a second, warm item decides
            while start < min(2, len(items)):
                t0 = time.perf_counter()
                out = fn(items[start])
                remaining_s = (time.perf_counter() - t0) * (len(items) - start - 1)
                yield start, out
                start += 1
                if remaining_s * (1.0 - 1.0 / n_jobs) <= POOL_START_S:
                    n_jobs = 1
                    break
            log.debug("local executor: %.2f s of work left -> %d worker(s)", remaining_s, n_jobs)
        rest = items[start:]
        if n_jobs == 1:
            outputs = (fn(item) for item in rest)
        else:
            from joblib import Parallel, delayed

            outputs = Parallel(n_jobs=n_jobs, return_as="generator")(delayed(fn)(item) for item in rest)
        for offset, out in enumerate(outputs):
            yield start + offset, out


class DaskExecutor(_Reentrant):
    """A ``dask.distributed`` client: a ``LocalCluster``, a running scheduler, or a built cluster.

    Parameters
    ----------
    address
        ``tcp://host:port`` of a running scheduler (``dask scheduler`` + ``dask worker`` on the
        nodes); ``None`` = start a cluster here (``cluster``, else a ``LocalCluster``).
    n_workers
        Workers of the ``LocalCluster`` (``None`` = one per core), or workers (``cluster``) to
        request with ``cluster.scale(n_workers)``.
    threads_per_worker
        Threads of each ``LocalCluster`` worker (1: the simulation holds the GIL).
    processes
        ``LocalCluster`` workers as processes (True) or threads of this process (False).
    retries
        Resubmissions of a chunk that raised, and reschedules of a chunk whose worker died.
    cluster
        A callable returning a Dask cluster (Hydra ``_partial_: true`` node, e.g.
        ``dask_jobqueue.SLURMCluster``); called on start.
    wait_timeout_s
        Seconds to wait for the first worker (a batch queue may take a while).
    dashboard_address
        Where the ``LocalCluster`` serves its dashboard (``":8787"``); ``None`` = no dashboard.
    """

    name = "dask"

    def __init__(self, address: str | None = None, n_workers: int | None = None, threads_per_worker: int = 1,
                 processes: bool = True, retries: int = 2, cluster: Callable[[], Any] | None = None,
                 wait_timeout_s: float = 120.0, dashboard_address: str | None = None):
        super().__init__()
        if address is not None and (not isinstance(address, str) or "://" not in address):
            raise ConfigError("executor.address", f"got {address!r}", "a scheduler address like tcp://host:8786, "
                              "or null to start a LocalCluster")
        if address is not None and cluster is not None:
            raise ConfigError("executor.cluster", "given together with executor.address",
                              "one of them (null the other)")
        if cluster is not None and not callable(cluster):
            raise ConfigError("executor.cluster", f"got {type(cluster).__name__}",
                              "a cluster node with _target_ and _partial_: true")
        self.n_workers = _positive_int("executor.n_workers", n_workers, allow_none=True)
        self.threads_per_worker = _positive_int("executor.threads_per_worker", threads_per_worker)
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise ConfigError("executor.retries", f"got {retries!r}", "an integer >= 0")
        if not isinstance(processes, bool):
            raise ConfigError("executor.processes", f"got {processes!r}", "true or false")
        if isinstance(wait_timeout_s, bool) or not isinstance(wait_timeout_s, (int, float)) or wait_timeout_s <= 0:
            raise ConfigError("executor.wait_timeout_s", f"got {wait_timeout_s!r}", "a number of seconds > 0")
        self.address, self.processes, self.retries = address, processes, retries
        self.cluster_factory, self.wait_timeout_s = cluster, float(wait_timeout_s)
        self.dashboard_address = dashboard_address
        self.client: Any = None
        self._cluster: Any = None

    @property
    def shares_files(self) -> bool:
        """True for a ``LocalCluster`` started here: its workers write the builder's shared ``x`` in place
        (:mod:`axionml.data.staging`); a scheduler elsewhere or a built cluster gets ``x`` sent back."""
        return self.address is None and self.cluster_factory is None

    # ------------------------------------------------------------------ lifecycle
    def _start(self) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError as err:
            raise ConfigError("executor", "dask is not installed", DASK_HINT) from err
        if self.address is not None:
            self.client = Client(self.address, timeout=self.wait_timeout_s)
        else:
            import dask

            # distributed sets MALLOC_TRIM_THRESHOLD_=65536 in the workers it spawns: glibc then returns
            # every freed block array to the kernel and faults it back in (3.2x slower chunks here);
            # the workers keep glibc's own dynamic threshold instead
            trim = dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None})
            if self.cluster_factory is not None:
                with trim:
                    self._cluster = self.cluster_factory()
                    self._cluster.scale(self.n_workers or 1)
            else:
                with trim:
                    self._cluster = LocalCluster(
                        n_workers=self.n_workers or os.cpu_count() or 1, threads_per_worker=self.threads_per_worker,
                        processes=self.processes, dashboard_address=self.dashboard_address,
                        host="127.0.0.1" if self.processes else None,   # threads talk in-process (inproc://)
                        scheduler_kwargs={"allowed_failures": self.retries,
                                          "dashboard": self.dashboard_address is not None,
                                          # the scheduler's HTTP routes on a free port, not on a busy :8787
                                          "dashboard_address": self.dashboard_address or "127.0.0.1:0"})
            self.client = Client(self._cluster)
        try:
            self.client.wait_for_workers(1, timeout=self.wait_timeout_s)
        except Exception:  # close what was started before reporting
            self._stop()
            raise
        log.info("dask: %d worker thread(s) at %s%s", self._threads(), self.client.scheduler.address,
                 f", dashboard {self.client.dashboard_link}" if self.dashboard_address else "")

    def _stop(self) -> None:
        if self.client is not None:
            self.client.close()
            self.client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    # ------------------------------------------------------------------ work
    def workers(self) -> int:
        """Worker threads the scheduler knows now (chunks that run at the same time)."""
        self._ensure_started()
        return self._threads()

    def _threads(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Submit every item; yield ``(i, fn(items[i]))`` in order of completion.

        Raises the chunk's own :class:`AxionMLError` (bad input, not retried), or Dask's error
        once a chunk has used up its retries (``KilledWorker`` for repeatedly lost workers).
        """
        from distributed import as_completed

        self._ensure_started()
        futures = [self.client.submit(_guarded, fn, item, pure=False, retries=self.retries) for item in items]
        index = {future.key: i for i, future in enumerate(futures)}
        try:
            for future in as_completed(futures):
                result = future.result()
                if isinstance(result, _Refused):
                    raise result.error
                yield index[future.key], result
                future.release()  # results are kept by the caller, not the cluster
        finally:
            self.client.cancel([f for f in futures if not f.done()])


def executor_from_config(cfg: Any) -> LocalExecutor | DaskExecutor:
    """The executor of ``cfg.executor``; without that group, a :class:`LocalExecutor` of ``data.n_workers``."""
    from omegaconf import OmegaConf

    from axionml.building import instantiate_checked

    node = OmegaConf.select(cfg, "executor", default=None)
    if node is None:
        return LocalExecutor(n_workers=OmegaConf.select(cfg, "data.n_workers", default=None))
    executor = instantiate_checked(node, "executor")
    for attr in ("workers", "map", "__enter__", "__exit__"):
        if not hasattr(executor, attr):
            raise ConfigError("executor._target_", f"{type(executor).__name__} has no {attr!r}",
                              "axionml.data.executor.LocalExecutor or DaskExecutor")
    return executor
