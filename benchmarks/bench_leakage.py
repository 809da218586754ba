"""Leakage: how much of an injected signal reaches the *noise* curves of its block through the timing fit.

For each (level, ``injection.per``, SNR) the blocks of one tier are simulated twice with the same noise
— as planned and with every label 0 — and the label-0 curves' whitened residuals are differenced
(:func:`axionml.data.blocks.leakage`).  Reported per row (one JSON line each, a table on stderr): the
rms and the largest |Δx| over the noise curves and channels (σ units), and how many noise curves
share a block with a signal (rows also carry ``section``/``name``/``value``/``unit``/``note`` for
``benchmarks/run_all.py``; ``--json`` drops the table).  With ``injection.per=pulsar`` no noise curve shares a timing
fit with a
signal, so the leak is exactly 0; with ``per=epoch`` (the paper's setup) it is not.

Default: 100 channels (the smoke grid), 16-epoch blocks, one 192-curve tier at matched SNR 8–10 and
at matched SNR 60 (the issue's example), the ``analytic`` level (its linear timing fit) and the
``toa`` level with the PINT fast path.  Bounded by ``--budget`` (s, default 180).

Usage::

    .venv/bin/python benchmarks/bench_leakage.py [--budget 180]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

LEVELS = {"analytic": [], "toa": ["simulator=toa", "denoise.fast_path=true"]}
GRID = ["observation.channels_per_tile=5", "observation.epochs_per_block=16", "data=matched",
        "data.n_per_tier=192", "data.n_workers=1"]


def measure(level: str, per: str, snr: tuple[float, float]) -> dict:
    from omegaconf import OmegaConf

    from axionml.config import compose_config
    from axionml.data.blocks import leakage
    from axionml.data.build import _block_seed, _cached_context, relevant_config
    from axionml.data.plan import make_plan

    cfg = compose_config([*GRID, *LEVELS[level], f"injection.per={per}"])
    cfg.data.tiers = OmegaConf.create({"high": [float(snr[0]), float(snr[1])]})
    ctx = _cached_context(json.dumps(relevant_config(cfg), sort_keys=True, default=str))
    plan = make_plan(ctx.spec, ctx.injection, "high", 0)
    t0 = time.perf_counter()
    diffs, shared = [], 0
    for b in range(plan.n_blocks):
        rows = plan.rows(b)
        diffs.append(leakage(ctx, rows, _block_seed(0, "high", b)))
        if rows["label"].any():
            shared += int(np.sum(rows["label"] == 0))
    d = np.concatenate(diffs)
    return {"bench": "leakage", "level": level, "injection_per": per, "snr_matched": list(snr),
            "n_noise_curves": int(d.shape[0]), "noise_curves_sharing_a_fit_with_a_signal": shared,
            "rms_leak_sigma": float(np.sqrt(np.mean(d**2))), "max_leak_sigma": float(np.max(np.abs(d))),
            "wall_s": time.perf_counter() - t0, "load": os.getloadavg()[0]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=180.0)
    parser.add_argument("--json", action="store_true", help="JSON rows only (no table on stderr); "
                        "rows carry section/name/value/unit/note for benchmarks/run_all.py")
    args = parser.parse_args(argv)
    deadline = time.monotonic() + args.budget
    rows = []
    for level in LEVELS:
        for snr in ((8.0, 10.0), (59.0, 61.0)):
            for per in ("pulsar", "epoch"):
                if time.monotonic() > deadline:
                    row = {"bench": "leakage", "level": level, "injection_per": per, "snr_matched": list(snr),
                           "skipped": "over the --budget"}
                else:
                    row = measure(level, per, snr)
                row.update({"section": "leakage", "name": f"{level}, injection.per={per}, matched SNR "
                            f"{snr[0]:g}-{snr[1]:g}", "value": float(row.get("rms_leak_sigma", float("nan"))),
                            "unit": "rms Δx/σ",
                            "note": row.get("skipped", f"{row.get('noise_curves_sharing_a_fit_with_a_signal')}"
                                                       f" of {row.get('n_noise_curves')} noise curves share a fit")})
                rows.append(row)
                print(json.dumps(row), flush=True)
    if args.json:
        return 0
    print(f"{'level':<10}{'per':<8}{'matched SNR':>12}{'noise curves':>14}{'sharing':>9}{'rms Δx/σ':>10}{'max':>8}",
          file=sys.stderr)
    for r in rows:
        if "skipped" in r:
            continue
        lo, hi = r['snr_matched']
        print(f"{r['level']:<10}{r['injection_per']:<8}{f'{lo:g}–{hi:g}':>12}{r['n_noise_curves']:>14}"
              f"{r['noise_curves_sharing_a_fit_with_a_signal']:>9}{r['rms_leak_sigma']:>10.4f}{r['max_leak_sigma']:>8.3f}",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
