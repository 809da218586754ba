"""Benchmark the timing fit: PINT's downhill GLS fit, PINT's dense linear operator, the structured one.

One block of ``--epochs`` (default 16) × 640 channels: the radiometer σ of PSR J1933−6211 at GBT,
power-law red noise TNREDAMP = −13, TNREDGAM = 3, 30 harmonics, white noise, PINT's k_DM.  Each part
runs in its own subprocess (its own peak RSS from ``ru_maxrss``, no tracing) and prints one JSON line
(with ``section``/``name``/``value``/``unit``/``note`` for ``benchmarks/run_all.py``); a table goes to
stderr (not with ``--json``).  Parts:

``full``        PINT fit with TNREDAMP/TNREDGAM free (bounded noise fit): TOAs + downhill GLS + subtract.
``fixed``       PINT fit with the hyperparameters fixed, beside the two linear operators on the same
                block: PINT's dense ``LinearGlsOperator`` (the old fast path: its build is PINT's TOAs
                and design matrix) and the structured numpy operator (the fast path now); their
                max |difference| from PINT's residuals.
``structured``  the structured operator per block (build + apply, the block's own σ) over
                ``--realisations`` blocks, and its per-block hyperparameter refit.

``--budget`` (s, default 180) bounds the script; parts that would start after it are skipped.  At
``--epochs 64`` the PINT parts take minutes (the issue's 64 × 640 numbers).

Usage::

    .venv/bin/python benchmarks/bench_denoise.py [--epochs 16] [--realisations 50] [--budget 180]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

AMP, GAM, N_HARM = -13.0, 3.0, 30


def make_block(n_epochs: int, seed: int, realisations: int = 1):
    """A 640-channel block (PINT's k_DM) and ``realisations`` noise draws of its delays."""
    from axionml.physics import PINT_DISPERSION_CONSTANT_S_HZ2
    from axionml.simulate.base import TimingBlock
    from axionml.simulate.observation import Observation
    from axionml.simulate.pulsar import Pulsar
    from axionml.simulate.radiometer import toa_sigma_s
    from axionml.simulate.rednoise import PowerLawRedNoise

    obs, psr = Observation(), Pulsar()
    freqs = np.asarray(obs.freqs_hz, dtype=float)
    epochs = psr.pepoch_mjd + obs.epoch_spacing_days * np.arange(n_epochs)
    sigma = np.broadcast_to(np.asarray(toa_sigma_s(obs, psr), dtype=float), (n_epochs, freqs.size)).copy()
    rng = np.random.default_rng(seed)
    noise = PowerLawRedNoise(AMP, GAM, N_HARM)
    dispersion = PINT_DISPERSION_CONSTANT_S_HZ2 * psr.dm_pc_cm3 / freqs**2
    delays = np.stack([dispersion + noise.sample(epochs, rng)[:, None] + sigma * rng.standard_normal(sigma.shape)
                       for _ in range(realisations)])
    block = TimingBlock(freqs, epochs, delays[0], sigma, psr.dm_pc_cm3, truth={"dispersion_constant": "pint"})
    return block, delays, psr


def _clock():
    return time.perf_counter(), time.process_time()


def _since(start) -> tuple[float, float]:
    return time.perf_counter() - start[0], time.process_time() - start[1]


def part_full(args) -> dict:
    from axionml.denoise.pint_gls import PintGlsDenoiser

    block, _, psr = make_block(args.epochs, args.seed)
    start = _clock()
    fit = PintGlsDenoiser(red_noise_log10_amplitude=-14.0, red_noise_spectral_index=2.0).fit(block, psr)
    wall, cpu = _since(start)
    return {"step": "PINT fit, red-noise hyperparameters free", "wall_s": wall, "cpu_s": cpu,
            "TNREDAMP": fit.fitted["TNREDAMP"], "TNREDGAM": fit.fitted["TNREDGAM"],
            "converged": fit.fitted["converged"], "z_std": float((fit.residual_s / block.sigma_s).std())}


def part_fixed(args) -> dict:
    from axionml.denoise.linear_fit import LinearFitDenoiser
    from axionml.denoise.pint_gls import PintGlsDenoiser

    block, _, psr = make_block(args.epochs, args.seed)
    pint = PintGlsDenoiser(fit_noise=False, red_noise_log10_amplitude=AMP, red_noise_spectral_index=GAM)
    start = _clock()
    fit = pint.fit(block, psr)
    fixed_wall, fixed_cpu = _since(start)
    start = _clock()
    dense = pint.linear_operator(block, psr)
    build_wall, build_cpu = _since(start)
    start = _clock()
    dense_residual = dense.apply(block.delay_s)
    dense_apply, _ = _since(start)
    start = _clock()
    structured = LinearFitDenoiser(red_noise_log10_amplitude=AMP, red_noise_spectral_index=GAM).denoise(block, psr)
    structured_wall, structured_cpu = _since(start)
    scale = float(np.max(np.abs(fit.residual_s)))
    return {"step": "PINT fit, hyperparameters fixed; both linear operators on the same block",
            "wall_s": fixed_wall, "cpu_s": fixed_cpu,
            "dense_build_wall_s": build_wall, "dense_build_cpu_s": build_cpu, "dense_apply_s": dense_apply,
            "structured_build_apply_wall_s": structured_wall, "structured_build_apply_cpu_s": structured_cpu,
            "dense_max_abs_diff_s": float(np.max(np.abs(dense_residual - fit.residual_s))),
            "structured_max_abs_diff_s": float(np.max(np.abs(structured.residual_s - fit.residual_s))),
            "structured_rel_diff": float(np.max(np.abs(structured.residual_s - fit.residual_s)) / scale),
            "sigma_median_s": float(np.median(block.sigma_s))}


def part_structured(args) -> dict:
    from axionml.denoise.linear_fit import LinearFitDenoiser
    from axionml.simulate.base import TimingBlock

    block, delays, psr = make_block(args.epochs, args.seed, args.realisations)
    fixed = LinearFitDenoiser(red_noise_log10_amplitude=AMP, red_noise_spectral_index=GAM)
    refit = LinearFitDenoiser(fit_noise=True, red_noise_log10_amplitude=-14.0, red_noise_spectral_index=2.0)
    blocks = [TimingBlock(block.freqs_hz, block.epochs_mjd, d, block.sigma_s, block.dm_pc_cm3, truth=block.truth)
              for d in delays]
    fixed.denoise(blocks[0], psr)      # the first block builds the operator (kept per epoch set)
    start = _clock()
    for b in blocks:
        fixed.denoise(b, psr)
    wall, cpu = _since(start)
    start = _clock()
    hyper = np.array([[refit.denoise(b, psr).fitted[k] for k in ("TNREDAMP", "TNREDGAM")] for b in blocks[:10]])
    refit_wall, refit_cpu = _since(start)
    return {"step": "structured operator per block (fixed hyperparameters) and with the refit",
            "realisations": len(blocks), "wall_s": wall, "cpu_s": cpu, "per_block_s": wall / len(blocks),
            "refit_per_block_s": refit_wall / 10, "refit_cpu_per_block_s": refit_cpu / 10,
            "refit_amp_mean": float(hyper[:, 0].mean()), "refit_amp_std": float(hyper[:, 0].std()),
            "refit_gam_mean": float(hyper[:, 1].mean()), "refit_gam_std": float(hyper[:, 1].std())}


PARTS = {"full": part_full, "fixed": part_fixed, "structured": part_structured}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--epochs", type=int, default=16)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--realisations", type=int, default=50)
    parser.add_argument("--budget", type=float, default=180.0)
    parser.add_argument("--json", action="store_true", help="JSON rows only (no table on stderr); "
                        "rows carry section/name/value/unit/note for benchmarks/run_all.py")
    parser.add_argument("--part", choices=sorted(PARTS), default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.part is not None:
        import pint.logging

        pint.logging.setup(level="ERROR")
        row = PARTS[args.part](args)
        row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
        print(json.dumps(row))
        return 0
    deadline = time.monotonic() + args.budget
    rows = []
    for name in ("structured", "fixed", "full"):     # cheapest first: a tight budget keeps the fast path
        base = {"bench": "denoise", "part": name, "epochs": args.epochs, "n_chan": 640,
                "load_before": os.getloadavg()}
        remaining = deadline - time.monotonic()
        if remaining < 5:
            row = {**base, "skipped": "over the --budget"}
        else:
            cmd = [sys.executable, __file__, "--part", name, "--epochs", str(args.epochs), "--seed", str(args.seed),
                   "--realisations", str(args.realisations)]
            try:
                out = subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=remaining).stdout
                row = {**base, **json.loads(out.strip().splitlines()[-1]), "load_after": os.getloadavg()}
            except subprocess.TimeoutExpired:
                row = {**base, "skipped": f"killed at the --budget after {remaining:.0f} s"}
        row.update({"section": "denoise", "name": f"{name}: {row.get('step', 'skipped')}",
                    "value": float(row.get("per_block_s", row.get("wall_s", float("nan")))), "unit": "s",
                    "note": f"{args.epochs} x 640 TOAs" + (f", {row['skipped']}" if "skipped" in row else "")})
        rows.append(row)
        print(json.dumps(row), flush=True)
    if args.json:
        return 0
    print(f"# timing fit, {args.epochs} epochs x 640 channels, load {os.getloadavg()[0]:.1f}", file=sys.stderr)
    for r in rows:
        if "skipped" in r:
            print(f"{r['part']:<11} skipped: {r['skipped']}", file=sys.stderr)
            continue
        extra = ""
        if r["part"] == "fixed":
            extra = (f"; dense operator build {r['dense_build_wall_s']:.1f} s "
                     f"(max|Δ| {r['dense_max_abs_diff_s']:.2g} s),"
                     f" structured build+apply {r['structured_build_apply_wall_s'] * 1e3:.1f} ms"
                     f" (max|Δ| {r['structured_max_abs_diff_s']:.2g} s)")
        elif r["part"] == "structured":
            extra = (f"; {r['per_block_s'] * 1e3:.1f} ms/block, refit {r['refit_per_block_s'] * 1e3:.0f} ms/block "
                     f"(TNREDAMP {r['refit_amp_mean']:.2f}±{r['refit_amp_std']:.2f}, "
                     f"TNREDGAM {r['refit_gam_mean']:.2f}±{r['refit_gam_std']:.2f})")
        print(f"{r['part']:<11} wall {r['wall_s']:8.2f} s  cpu {r['cpu_s']:8.2f} s  "
              f"peak RSS {r['peak_rss_mb']:6.0f} MB{extra}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
