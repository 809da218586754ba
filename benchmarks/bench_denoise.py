"""Benchmark the PINT denoiser: one full fit vs the linear GLS operator (64 epochs × 640 channels).

Usage::

    .venv/bin/python benchmarks/bench_denoise.py [--epochs 64] [--seed 0] [--realisations 100]

Each part runs in its own subprocess so that its peak resident memory (``ru_maxrss``) is its own.
The block is the default configuration: the 640-channel L-band grid, the radiometer σ of PSR
J1933−6211 at GBT (:func:`axionml.simulate.radiometer.toa_sigma_s`), power-law red noise with
``conf/noise/default.yaml``'s TNREDAMP = −13, TNREDGAM = 3, 30 harmonics, white noise, PINT's
dispersion constant.  Parts:

- ``full``: :meth:`PintGlsDenoiser.fit` — TOAs, downhill GLS with TNREDAMP/TNREDGAM free, subtraction;
- ``linear``: build the operator at the injected hyperparameters, apply it to ``--realisations``
  blocks, plus the fast path's per-block hyperparameter refit;
- ``compare``: a full PINT fit with the hyperparameters fixed vs the operator on the same block
  (max |difference|, relative to max |residual|).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np

AMP, GAM, N_HARM = -13.0, 3.0, 30


def make_block(n_epochs: int, seed: int, realisations: int = 1):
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
    return TimingBlock(freqs, epochs, delays[0], sigma, psr.dm_pc_cm3), delays, psr


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def part_full(args) -> dict:
    from axionml.denoise.pint_gls import PintGlsDenoiser

    block, _, psr = make_block(args.epochs, args.seed)
    base = _peak_mb()
    t0, c0 = time.perf_counter(), time.process_time()
    fit = PintGlsDenoiser(red_noise_log10_amplitude=-14.0, red_noise_spectral_index=2.0).fit(block, psr)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    z = fit.residual_s / block.sigma_s
    return {"wall_s": wall, "cpu_s": cpu, "peak_mb": _peak_mb(), "start_mb": base, "TNREDAMP": fit.fitted["TNREDAMP"],
            "TNREDGAM": fit.fitted["TNREDGAM"], "converged": fit.fitted["converged"], "z_std": float(z.std()),
            "sigma_median_s": float(np.median(block.sigma_s))}


def part_linear(args) -> dict:
    from axionml.denoise.pint_gls import PintGlsDenoiser

    block, delays, psr = make_block(args.epochs, args.seed, args.realisations)
    denoiser = PintGlsDenoiser(fit_noise=False, red_noise_log10_amplitude=AMP, red_noise_spectral_index=GAM)
    t0, c0 = time.perf_counter(), time.process_time()
    op = denoiser.linear_operator(block, psr)
    build, build_cpu = time.perf_counter() - t0, time.process_time() - c0
    t0, c0 = time.perf_counter(), time.process_time()
    residuals = op.apply(delays)
    apply, apply_cpu = time.perf_counter() - t0, time.process_time() - c0
    t0 = time.perf_counter()
    hyper = np.array([op.fit_hyperparameters(d, start=(-14.0, 2.0)) for d in delays[:10]])
    refit = (time.perf_counter() - t0) / 10
    return {"build_s": build, "build_cpu_s": build_cpu, "apply_s": apply, "apply_cpu_s": apply_cpu, "per_realisation_s": apply / len(delays), "refit_s": refit,
            "peak_mb": _peak_mb(), "fast_amp_mean": float(hyper[:, 0].mean()), "fast_amp_std": float(hyper[:, 0].std()),
            "fast_gam_mean": float(hyper[:, 1].mean()), "fast_gam_std": float(hyper[:, 1].std()),
            "z_std": float((residuals / block.sigma_s).std())}


def part_compare(args) -> dict:
    from pint.residuals import Residuals
    from astropy import units as u

    from axionml.denoise.pint_gls import PintGlsDenoiser

    block, _, psr = make_block(args.epochs, args.seed)
    denoiser = PintGlsDenoiser(fit_noise=False, red_noise_log10_amplitude=AMP, red_noise_spectral_index=GAM)
    t0, c0 = time.perf_counter(), time.process_time()
    fit = denoiser.fit(block, psr)
    fixed, fixed_cpu = time.perf_counter() - t0, time.process_time() - c0
    op = denoiser.linear_operator(block, psr)
    linear = op.apply(block.delay_s)
    prefit = Residuals(fit.toas, fit.reference_model, subtract_mean=False).time_resids.to_value(u.s)
    algebra = op.apply(prefit.reshape(block.delay_s.shape) + op.model_delay_s)
    scale = np.max(np.abs(fit.residual_s))
    return {"fixed_fit_s": fixed, "fixed_fit_cpu_s": fixed_cpu, "fixed_peak_mb": _peak_mb(), "max_abs_diff_s": float(np.max(np.abs(linear - fit.residual_s))),
            "max_rel_diff": float(np.max(np.abs(linear - fit.residual_s)) / scale),
            "algebra_rel_diff": float(np.max(np.abs(algebra - fit.residual_s)) / scale)}


PARTS = {"full": part_full, "linear": part_linear, "compare": part_compare}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--epochs", type=int, default=64)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--realisations", type=int, default=100)
    parser.add_argument("--part", choices=sorted(PARTS), default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.part is not None:
        import pint.logging

        pint.logging.setup(level="ERROR")
        print(json.dumps(PARTS[args.part](args)))
        return
    results = {}
    for name in ("full", "linear", "compare"):
        cmd = [sys.executable, __file__, "--part", name, "--epochs", str(args.epochs), "--seed", str(args.seed),
               "--realisations", str(args.realisations)]
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.strip().splitlines()[-1]
        results[name] = json.loads(out)
    f, lin, c = results["full"], results["linear"], results["compare"]
    n_toa = args.epochs * 640
    print(f"PINT denoise benchmark: {args.epochs} epochs x 640 channels = {n_toa} TOAs, "
          f"injected TNREDAMP={AMP}, TNREDGAM={GAM}, median sigma={f['sigma_median_s']:.3g} s")
    print(f"{'step':<58}{'wall (s)':>10}{'cpu (s)':>10}{'peak RSS (MB)':>15}")
    print(f"{'full PINT fit, red-noise params free (TOAs+fit+subtract)':<58}{f['wall_s']:>10.2f}{f['cpu_s']:>10.2f}"
          f"{f['peak_mb']:>15.0f}")
    print(f"{'full PINT fit, red-noise params fixed':<58}{c['fixed_fit_s']:>10.2f}{c['fixed_fit_cpu_s']:>10.2f}"
          f"{c['fixed_peak_mb']:>15.0f}")
    print(f"{'linear operator: build once (PINT TOAs + design matrix)':<58}{lin['build_s']:>10.2f}"
          f"{lin['build_cpu_s']:>10.2f}{lin['peak_mb']:>15.0f}")
    print(f"{f'linear operator: apply to {args.realisations} realisations':<58}{lin['apply_s']:>10.3f}"
          f"{lin['apply_cpu_s']:>10.3f}{'(same run)':>15}")
    print(f"{'  per realisation':<58}{lin['per_realisation_s']:>10.5f}")
    print(f"{'fast-path hyperparameter refit, per block':<58}{lin['refit_s']:>10.3f}")
    print(f"(peak RSS of a part includes its {f['start_mb']:.0f} MB of imports and simulated input)")
    print(f"recovered (full PINT fit): TNREDAMP={f['TNREDAMP']:.3f} TNREDGAM={f['TNREDGAM']:.3f} "
          f"converged={f['converged']}; residual/sigma std={f['z_std']:.3f}")
    print(f"fast path over 10 realisations: TNREDAMP={lin['fast_amp_mean']:.3f}±{lin['fast_amp_std']:.3f} "
          f"TNREDGAM={lin['fast_gam_mean']:.3f}±{lin['fast_gam_std']:.3f}")
    print(f"linear vs full fit (fixed hyperparameters): max|diff|={c['max_abs_diff_s']:.3g} s, "
          f"relative {c['max_rel_diff']:.3g}; on PINT's own pre-fit residuals relative {c['algebra_rel_diff']:.3g}")


if __name__ == "__main__":
    main()
