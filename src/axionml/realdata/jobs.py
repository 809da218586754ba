"""Run the per-pulsar work of ``axionml realdata`` on several local processes.

A pulsar timing array is dozens of independent pieces of work: reading every par/tim pair with PINT
(:func:`load_pair`) and, per pulsar and backend, the whole analysis with its limits
(:func:`analyse_job`).  Both run through the project's :class:`~axionml.data.executor.LocalExecutor`
(joblib's process pool; ``realdata.n_workers`` processes, 1 = in this process).

Results never depend on the number of workers: job ``i`` draws from its own random stream,
``numpy.random.SeedSequence(realdata.seed).spawn(n_jobs)[i]`` (:func:`job_seeds`), whichever process
runs it.  Bad input (:class:`~axionml.exceptions.ConfigError`, :class:`~axionml.exceptions.DataFileError`)
comes back as a value (:class:`Failed`), so the caller decides whether it stops the run or is listed
as skipped; any other exception is a bug and propagates.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from axionml.exceptions import ConfigError, DataFileError


@dataclass
class Failed:
    """A job refused by bad input: the error, carried back from the worker."""

    error: ConfigError | DataFileError


def job_seeds(seed: int, n_jobs: int) -> list[np.random.SeedSequence]:
    """One independent random stream per job (the same for any number of workers)."""
    return np.random.SeedSequence(int(seed)).spawn(int(n_jobs))


def run_all(fn: Callable[[Any], Any], items: Sequence[Any], n_workers: int | None) -> list[Any]:
    """``[fn(item) for item in items]`` on ``n_workers`` local processes (``None``: every core), in order."""
    from axionml.data.executor import LocalExecutor

    items = list(items)
    with LocalExecutor(n_workers=n_workers) as executor:
        out: list[Any] = [None] * len(items)
        for i, value in executor.map(fn, items):
            out[i] = value
    return out


def load_pair(pair: tuple[Any, Any]):
    """``load_timing_data(par, tim)``, or :class:`Failed` with its DataFileError."""
    from axionml.realdata.backends import check_pair_text
    from axionml.realdata.toas import load_timing_data

    try:
        check_pair_text(*pair)          # wideband TOAs are refused before PINT reads them
        return load_timing_data(*pair)
    except (ConfigError, DataFileError) as err:
        return Failed(err)


def analyse_job(item: tuple[Any, Any, Any, np.random.SeedSequence, bool]):
    """``(result, limits)`` of one pulsar/backend: :func:`~axionml.realdata.pipeline.analyse`, then (when
    ``with_limits``) :func:`~axionml.realdata.pipeline.pulsar_limits` without a network; or :class:`Failed`.

    ``item`` is ``(timing_data, settings, physics, seed_sequence, with_limits)``.  The random stream
    of the limits continues the analysis' stream, as in one process.
    """
    from axionml.realdata.pipeline import analyse, pulsar_limits

    data, settings, physics, seed, with_limits = item
    rng = np.random.default_rng(seed)
    try:
        result = analyse(data, settings, physics, rng)
        limits = pulsar_limits(result, settings, physics, rng) if with_limits else None
    except (ConfigError, DataFileError) as err:
        return Failed(err)
    return result, limits, rng
