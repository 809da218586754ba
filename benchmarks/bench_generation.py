"""Curve generation throughput per simulator level on each executor: 1 and 2 local workers, 2-worker Dask.

    .venv/bin/python benchmarks/bench_generation.py [--levels analytic toa waterfall] [--json]

For each level, each executor builds one tier set end to end (plan → inject → simulate → denoise →
whiten, :func:`axionml.data.build.build_curve_set`, no file written) after a warm-up build of a
pre-training set of two blocks on the same executor (worker start, imports, the PINT model and the linear
GLS operator of each worker are built there, not in the timed build).  Executors:
``local`` with ``data.n_workers=1`` (in this process) and ``=2`` (joblib processes), and ``dask``
(a ``LocalCluster`` of 2 single-threaded worker processes).  ``toa`` and ``waterfall`` use the
linear-GLS fast path (``denoise.fast_path=true``).  The grid is 20 tiles × ``--channels-per-tile``
(8 → 160 channels by default, so that the three levels fit in about three minutes; the toa and
waterfall sets are sized so that each timed build lasts seconds, not the ~0.2 s in which start-up
overheads would decide the scaling ratios).

Prints a table, or with ``--json`` one JSON row per measurement for ``benchmarks/run_all.py``.
Wall-clock time (the executors are about parallel wall time); no tracing.  Targets on 2 cores:
local 1 → 2 workers ≥ 1.8× at toa and waterfall; Dask within 15% of local at 2 workers.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

#: level -> (overrides, curves per tier set, epochs per block)
LEVELS = {
    "analytic": (["simulator=analytic"], 20_000, 256),
    "toa": (["simulator=toa", "denoise.fast_path=true"], 4_096, 32),
    "waterfall": (["simulator=waterfall", "denoise.fast_path=true"], 32, 4),
}
EXECUTORS = (("local", 1), ("local", 2), ("dask", 2))


def measure(level: str, executor_name: str, workers: int, channels_per_tile: int, scale: float) -> dict:
    """Curves/s of one timed tier-set build (after a warm-up build on the same executor)."""
    from axionml.config import compose_config
    from axionml.data.build import build_curve_set
    from axionml.data.executor import executor_from_config

    overrides, n_curves, block = LEVELS[level]
    n_curves = max(4 * block, int(round(n_curves * scale / (2 * block))) * 2 * block)   # same on every executor
    cfg = compose_config([*overrides, f"observation.channels_per_tile={channels_per_tile}",
                          f"paths.data_dir={tempfile.gettempdir()}/axionml-bench", f"data.n_per_tier={n_curves}",
                          f"data.epochs_per_block={block}", f"data.n_pretrain_pairs={block}",
                          f"data.n_workers={workers}", f"executor={executor_name}"])
    with executor_from_config(cfg) as executor:
        t0 = time.perf_counter()
        build_curve_set(cfg, "pretrain", executor)        # warm-up: two blocks, one per worker
        warm = time.perf_counter() - t0
        t0 = time.perf_counter()
        curves = build_curve_set(cfg, "high", executor)
        wall = time.perf_counter() - t0
    return {"section": "generation", "level": level, "executor": executor_name, "workers": workers,
            "name": f"{level}, {executor_name} x{workers}", "value": len(curves) / wall, "unit": "curves/s",
            "note": f"{len(curves)} curves x {curves.n_chan} ch in {wall:.2f} s (warm-up {warm:.1f} s)"}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--levels", nargs="+", choices=list(LEVELS), default=list(LEVELS))
    parser.add_argument("--channels-per-tile", type=int, default=8)
    parser.add_argument("--scale", type=float, default=1.0, help="multiply the set sizes (0.25 = a quick run)")
    parser.add_argument("--json", action="store_true", help="one JSON row per measurement (for run_all.py)")
    args = parser.parse_args(argv)
    os.environ.setdefault("MPLBACKEND", "Agg")
    rows = []
    if not args.json:
        print(f"curve generation, 20 x {args.channels_per_tile} channels, {os.cpu_count()} cores, "
              f"load average {os.getloadavg()[0]:.1f}")
        print(f"{'level, executor':<28} {'curves/s':>10}  notes")
    for level in args.levels:
        for name, workers in EXECUTORS:
            row = measure(level, name, workers, args.channels_per_tile, args.scale)
            rows.append(row)
            print(json.dumps(row) if args.json else f"{row['name']:<28} {row['value']:10.1f}  {row['note']}",
                  flush=True)
    if not args.json:
        for level in args.levels:
            rate = {(r["executor"], r["workers"]): r["value"] for r in rows if r["level"] == level}
            print(f"{level}: 1 -> 2 workers {rate[('local', 2)] / rate[('local', 1)]:.2f}x, "
                  f"dask / local at 2 workers {rate[('dask', 2)] / rate[('local', 2)]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
