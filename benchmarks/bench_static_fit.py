"""Static-signal likelihood: time of one backend grid's fit (and of its sign-flip nulls), old vs new code.

One synthetic grid of the 9-year array's size (default 20 pulsars × 30 epochs × 60 channels, 56 limit
masses; white noise, a per-channel pattern per pulsar, the per-epoch offset/DM/FD terms projected) is
turned into :class:`~axionml.realdata.likelihood.PulsarTerms` and fitted by
:func:`~axionml.realdata.likelihood.fit_static` with the profiled pattern width, with and without the
per-pulsar pattern, plus ``--n-null`` sign-flip nulls (:func:`~axionml.realdata.likelihood.flip_null`).
Each measurement runs in its own process, importing ``axionml`` from ``--src`` (default: this tree's ``src``;
``--old /work/main/src`` adds the same measurements with that tree, the code before the eigenbasis
marginalisation), single-threaded, bounded by ``--budget`` s per measurement (a run past it is reported
as ``null`` with ``"timed_out": true``).  One JSON line per measurement (``--json``: no table).

Usage::

    .venv/bin/python benchmarks/bench_static_fit.py [--old /work/main/src] [--n-pulsars 20] [--budget 300] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent / "src"

CHILD = r"""
import json, sys, time
import numpy as np
import scipy.optimize  # noqa: F401 - imported before the clock starts (both trees import it on first use)
from axionml.realdata.halo import LineOfSight
from axionml.realdata.likelihood import fit_static, flip_null, pulsar_terms
try:
    from axionml.denoise.epoch_projection import Nuisance
except ImportError:                     # a tree from before the projection moved into the core
    from axionml.realdata.nuisance import Nuisance

n_psr, n_epochs, n_chan, n_masses, pulsar_pattern, n_null = json.loads(sys.argv[1])
rng = np.random.default_rng(0)
freqs = 1.15e9 + 12.5e6 * np.arange(n_chan)
pulsars = []
for p in range(n_psr):
    los = LineOfSight(psr=f"P{p}", distance_m=3e19, distance_source="synthetic", ra_deg=0.0, dec_deg=0.0,
                      l_deg=0.0, b_deg=0.0, column_ratio=1.0, beta0=0.0, profile="uniform")
    mask = rng.random((n_epochs, n_chan)) > 0.1
    sigma = rng.uniform(0.5e-6, 2e-6, (n_epochs, n_chan))
    resid = np.where(mask, sigma * rng.standard_normal(sigma.shape) + rng.normal(0, 0.2e-6, n_chan), 0.0)
    nu = freqs[None, None, :] / 1e9
    centre = 1.15 + 0.0125 * n_chan * rng.random((1, n_masses, 1))
    templates = np.broadcast_to(1e-6 / (nu - centre + 0.003), (n_epochs, n_masses, n_chan))
    pulsars.append(pulsar_terms(f"P{p}", los, Nuisance(("offset", "dm", "fd")), freqs, resid, sigma, mask, templates))
start = time.perf_counter()
fit = fit_static(pulsars, bool(pulsar_pattern), width_fit="profile")
fit_s = time.perf_counter() - start
start = time.perf_counter()
if n_null:
    flip_null(pulsars, n_null, np.random.default_rng(1), bool(pulsar_pattern), "profile")
null_s = time.perf_counter() - start
print(json.dumps({"fit_s": fit_s, "null_s_each": null_s / max(1, n_null),
                  "sigma_pattern_us": fit.sigma_pattern_us, "sigma_pulsar_pattern_us": fit.sigma_pulsar_pattern_us,
                  "a_sigma_median": float(np.median(fit.a_sigma)), "a_hat_first": float(fit.a_hat[0])}))
"""


def measure(src: str, args, pulsar_pattern: bool, n_null: int) -> dict:
    env = {**os.environ, "PYTHONPATH": src, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    spec = json.dumps([args.n_pulsars, args.n_epochs, args.n_chan, args.n_masses, pulsar_pattern, n_null])
    model = "pulsar_pattern" if pulsar_pattern else "shared"
    row = {"section": "realdata", "name": f"static_fit_{model}", "src": src, "pulsar_pattern": pulsar_pattern,
           "n_pulsars": args.n_pulsars, "n_epochs": args.n_epochs, "n_chan": args.n_chan, "n_masses": args.n_masses,
           "n_null": n_null, "unit": "s",
           "note": f"one grid's static fit, {args.n_pulsars} pulsars x {args.n_chan} channels, pulsar_pattern="
                   f"{str(pulsar_pattern).lower()}, {'this tree' if src == str(HERE) else src}"}
    start = time.perf_counter()
    try:
        out = subprocess.run([sys.executable, "-c", CHILD, spec], env=env, capture_output=True, text=True,
                             timeout=args.budget, check=True)
    except subprocess.TimeoutExpired:
        return {**row, "value": None, "timed_out": True, "wall_s": time.perf_counter() - start,
                "note": f"past the {args.budget:.0f} s budget"}
    except subprocess.CalledProcessError as err:
        return {**row, "value": None, "error": err.stderr.strip().splitlines()[-1:]}
    result = json.loads(out.stdout.strip().splitlines()[-1])
    return {**row, **result, "value": result["fit_s"], "timed_out": False, "wall_s": time.perf_counter() - start}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--src", default=str(HERE))
    parser.add_argument("--old", default=None, help="a second source tree to time (the code before)")
    parser.add_argument("--n-pulsars", type=int, default=20)
    parser.add_argument("--n-epochs", type=int, default=30)
    parser.add_argument("--n-chan", type=int, default=60)
    parser.add_argument("--n-masses", type=int, default=56)
    parser.add_argument("--n-null", type=int, default=5)
    parser.add_argument("--budget", type=float, default=300.0, help="seconds per measurement")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = []
    for src in [args.src] + ([args.old] if args.old else []):
        for pulsar_pattern in (False, True):
            rows.append(measure(src, args, pulsar_pattern, args.n_null))
            print(json.dumps(rows[-1]), flush=True)
    if not args.json:
        print(f"{'src':<40} {'pulsar_pattern':>14} {'fit s':>10} {'null s each':>12}", file=sys.stderr)
        for r in rows:
            fit = "timeout" if r.get("timed_out") else f"{r['value']:.3f}" if r["value"] is not None else "error"
            null = f"{r['null_s_each']:.3f}" if r.get("null_s_each") is not None else "-"
            print(f"{r['src']:<40} {str(r['pulsar_pattern']):>14} {fit:>10} {null:>12}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
