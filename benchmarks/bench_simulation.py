"""Throughput of the simulation fidelity levels on the default 640-channel grid (issue 3, DESIGN §5).

Prints one table: curves per second end to end (injection → simulate → denoise → whiten, as
``ensure_curve_set`` does it) for

* ``analytic`` + theory subtraction, 1 and 2 worker processes (target ≥ 10,000 curves/s);
* ``toa`` + PINT GLS, full PINT fit per block, and with the linear-GLS fast path
  (``denoise.fast_path=true``, hyperparameters refit per block; target ≥ 200 curves/s);
* ``waterfall``: one 20-tile epoch (simulate + time 640 channels), wall time and peak traced memory
  (target ≥ 1 epoch/s per core);
* one PINT fit of a 64-epoch × 640-channel block (red-noise hyperparameters free): wall time and
  peak traced memory.

Usage: ``.venv/bin/python benchmarks/bench_simulation.py [--quick]`` (``--quick``: smaller sizes).
Peak memory is :mod:`tracemalloc`'s peak of Python/NumPy allocations during the measured call.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import tracemalloc

import numpy as np


def _cfg(*overrides: str):
    from axionml.config import compose_config

    return compose_config(["paths.data_dir=/tmp/axionml-bench", *overrides])


def _timed(fn, *args, trace: bool = False):
    if trace:
        tracemalloc.start()
    t0 = time.perf_counter()
    out = fn(*args)
    wall = time.perf_counter() - t0
    peak = 0
    if trace:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return out, wall, peak


def bench_analytic(n: int, workers: int) -> tuple[str, float, str]:
    from axionml.data.build import build_curve_set

    cfg = _cfg(f"data.n_per_tier={n}", f"data.n_workers={workers}")
    build_curve_set(_cfg("data.n_per_tier=128", f"data.n_workers={workers}"), "high")   # warm-up
    cs, wall, _ = _timed(build_curve_set, cfg, "high")
    return f"analytic + theory, {workers} worker(s)", len(cs) / wall, f"{len(cs)} curves in {wall:.2f} s"


def bench_toa(n_blocks: int, fast: bool) -> tuple[str, float, str]:
    from axionml.data.build import build_context, relevant_config, simulate_rows, make_plan

    cfg = _cfg("simulator=toa", f"denoise.fast_path={'true' if fast else 'false'}")
    ctx = build_context(relevant_config(cfg))
    plan = make_plan(ctx.spec, "high", 0)
    size = ctx.spec.epochs_per_block
    rows = lambda b: {k: getattr(plan, k)[b * size:(b + 1) * size] for k in ("label", "snr_low", "snr_high", "noiseless")}
    if fast:   # the operator is built once per grid/epochs/σ: not part of the per-block cost
        _, setup, _ = _timed(simulate_rows, ctx, rows(0), np.random.SeedSequence(99))
    t0 = time.perf_counter()
    for b in range(n_blocks):
        simulate_rows(ctx, rows(b), np.random.SeedSequence(b))
    wall = time.perf_counter() - t0
    note = f"{n_blocks} block(s) of {size}x{ctx.signal.n_chan} in {wall:.1f} s"
    if fast:
        note += f" (+ {setup:.1f} s first block incl. operator build)"
    label = "toa + PINT GLS, " + ("linear fast path" if fast else "full PINT fit")
    return label, n_blocks * size / wall, note


def bench_waterfall_epoch() -> tuple[str, float, str, float]:
    from hydra.utils import instantiate

    cfg = _cfg("simulator=waterfall")
    sim = instantiate(cfg.simulator)
    n_chan = sim.observation.n_chan
    sim.simulate_block(np.zeros((1, n_chan)), np.random.default_rng(0))      # warm-up (template, imports)
    _, wall, peak = _timed(sim.simulate_block, np.zeros((1, n_chan)), np.random.default_rng(1), trace=True)
    return "waterfall, one 20-tile epoch (simulate + time)", 1.0 / wall, f"{wall:.2f} s/epoch", peak


def bench_pint_fit() -> tuple[str, float, str, float]:
    from axionml.data.build import build_context, relevant_config

    cfg = _cfg("simulator=toa")
    ctx = build_context(relevant_config(cfg))
    n_epochs = 64
    block = ctx.simulator.simulate_block(np.zeros((n_epochs, ctx.signal.n_chan)), np.random.default_rng(2))
    den, wall, peak = _timed(ctx.denoiser.denoise, block, ctx.pulsar, trace=True)
    fitted = den.fitted
    note = (f"{wall:.1f} s; TNREDAMP {fitted.get('TNREDAMP', float('nan')):.2f} (true {block.truth['TNREDAMP']:.2f}), "
            f"TNREDGAM {fitted.get('TNREDGAM', float('nan')):.2f} (true {block.truth['TNREDGAM']:.2f})")
    return f"PINT downhill GLS fit, {n_epochs} x {ctx.signal.n_chan} TOAs", n_epochs / wall, note, peak


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run of the script)")
    parser.add_argument("--skip-pint", action="store_true", help="skip the PINT and waterfall measurements")
    args = parser.parse_args(argv)
    os.environ.setdefault("MPLBACKEND", "Agg")
    n_analytic = 4096 if args.quick else 40_000
    print(f"Simulation throughput, 640 channels, {os.cpu_count()} cores ({sys.platform}); "
          f"load average {os.getloadavg()[0]:.1f}")
    print(f"{'level':<52} {'curves/s':>10} {'peak MB':>8}  notes", flush=True)

    def show(label, rate, note, peak=None):
        mem = f"{peak / 2**20:8.0f}" if peak else f"{'-':>8}"
        print(f"{label:<52} {rate:10.1f} {mem}  {note}", flush=True)

    for workers in (1, 2):
        show(*bench_analytic(n_analytic, workers))
    if not args.skip_pint:
        show(*bench_toa(2 if args.quick else 8, fast=True))
        show(*bench_toa(1, fast=False))
        show(*bench_waterfall_epoch())
        show(*bench_pint_fit())
    return 0


if __name__ == "__main__":
    sys.exit(main())
