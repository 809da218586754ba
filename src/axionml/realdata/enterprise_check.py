"""enterprise as the yardstick: the same persistent axion signal in the field's standard TOA-level likelihood.

For one pulsar and backend, :func:`compare` runs axionml's analysis (:func:`~axionml.realdata.pipeline.analyse`
and the persistent limits of :func:`~axionml.realdata.pipeline.pulsar_limits`) and builds, with
``enterprise-pulsar`` (the ``pta`` extra, ``make pta``), the TOA-level model of the same TOAs:

* white noise at the par's values, per backend (enterprise's ``by_backend`` selection): ``MeasurementNoise``
  (EFAC, T2EQUAD) and ``EcorrKernelNoise`` (ECORR) — the noise dictionary of :mod:`axionml.realdata.noisedict`;
* the par's power-law red noise (``FourierBasisGP``, the par's number of components) when it has one;
* the timing model marginalised (``TimingModel``, SVD-stabilised design matrix of every fitted parameter,
  DMX included);
* per-epoch achromatic offsets marginalised (a ``BasisGP`` on the epochs of axionml's rule, a gap of
  ``realdata.grid.epoch_gap_days``, prior σ = ``EPOCH_OFFSET_PRIOR_S``): the residuals are computed
  offline (no clock corrections, analytic ephemeris, :mod:`axionml.realdata.toas`), whose errors are
  achromatic per epoch — axionml removes them with its per-epoch offset, so the yardstick does too;
* the axion delay of :mod:`axionml.physics` as a deterministic signal ``a · t(ν)`` with ``a = (1/f_a)²``
  [GeV⁻²]: each TOA of the backend gets the template of the grid channel axionml bins it into (the
  same delay, channel-mean group delay or the paper's, at the same distance), other TOAs none.

With all noise fixed the log-likelihood is exactly quadratic in ``a``: three evaluations give ``â`` and
``σ_â`` (the profile likelihood), hence the same two 95% upper limits as axionml's — the power-constrained
``max(â, 0) + 1.645 σ`` and the uniform-prior (``a ≥ 0``) Bayesian one.  PINT stays offline: the pulsar is
handed to enterprise as a PINT model and TOAs built here (``Pulsar(model, toas, planets=False)``).

Run: ``python -m axionml.realdata.enterprise_check [PSR ...] [--no-epoch-offsets]`` (NANOGrav 9-year files
from enterprise's data folder; B1855+09 from PINT's examples by default) writes ``outputs/enterprise_check.json``.
"""

from __future__ import annotations

import json
import logging
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from axionml.exceptions import ConfigError
from axionml.physics.constants import KPC_M

log = logging.getLogger(__name__)

#: Prior standard deviation of the per-epoch offsets marginalised in the enterprise model (s): far above
#: the offline residuals' achromatic errors, so the offsets are effectively free, as in axionml.
EPOCH_OFFSET_PRIOR_S = 1e-4
#: One-sided 95% Gaussian quantile (axionml's power-constrained limit).
Z95 = 1.6448536269514722


def require_enterprise() -> None:
    """ConfigError naming the fix when enterprise (or its scikit-sparse) cannot be imported."""
    try:
        import enterprise.signals.signal_base  # noqa: F401
    except ImportError as err:
        raise ConfigError("enterprise", f"cannot import enterprise ({err})",
                          "make pta (after apt-get install libsuitesparse-dev)") from err


def offline_model_and_toas(par: Path, tim: Path):
    """PINT model and TOAs read as :func:`~axionml.realdata.toas.load_timing_data` reads them (offline)."""
    from astropy.utils import iers
    from pint.toa import TOAs

    from axionml.realdata.toas import load_model

    model = load_model(Path(par))
    if "AbsPhase" in model.components:
        model.remove_component("AbsPhase")
    with iers.conf.set_temp("auto_download", False):
        toas = TOAs(str(tim))
        toas.clock_corr_info.update({"include_bipm": False, "bipm_version": "BIPM2019", "include_gps": False})
        toas.compute_TDBs(method="default", ephem="builtin")
        toas.compute_posvels(ephem="builtin", planets=False)
    return model, toas


def enterprise_pulsar(par: Path, tim: Path):
    """An enterprise ``PintPulsar`` from the offline PINT model and TOAs."""
    require_enterprise()
    from astropy.utils import iers
    from enterprise.pulsar import Pulsar

    model, toas = offline_model_and_toas(par, tim)
    with iers.conf.set_temp("auto_download", False):
        return Pulsar(model, toas, planets=False)


def toa_templates(psr, grid, templates_s: np.ndarray) -> np.ndarray:
    """(n_m, n_toa) delay of every TOA of ``psr`` (enterprise's order): the template of the ``grid`` channel
    its frequency falls in for TOAs of the grid's backend, 0 for the others."""
    from axionml.realdata.backends import backend_keys

    flags = [{k: str(v[i]) for k, v in psr.flags.items()} for i in range(len(psr.toas))]
    on_backend = backend_keys(flags, grid.flag) == grid.flag_value
    chan = np.rint((np.asarray(psr.freqs, dtype=np.float64) * 1e6 - grid.first_centre_hz) / grid.channel_width_hz)
    inside = on_backend & (chan >= 0) & (chan < grid.n_chan)
    out = np.zeros((templates_s.shape[0], len(psr.toas)))
    out[:, inside] = templates_s[:, chan[inside].astype(np.int64)]
    return out


def epoch_quantisation(toas_s: np.ndarray, gap_days: float) -> np.ndarray:
    """(n_toa, n_epochs) 0/1 matrix of axionml's epochs (:func:`~axionml.realdata.epochs.cluster_epochs`)."""
    from axionml.realdata.epochs import cluster_epochs

    epoch = cluster_epochs(np.asarray(toas_s) / 86400.0, gap_days)
    return (epoch[:, None] == np.arange(int(epoch.max()) + 1)[None, :]).astype(np.float64)


def build_pta(psr, noisedict: dict[str, float], template_toa_s: np.ndarray, gap_days: float,
              red_components: int = 30, epoch_offsets: bool = True):
    """The enterprise PTA object of the module docstring for one template; returns ``(pta, amplitude name)``."""
    from enterprise.signals import (
        deterministic_signals,
        gp_signals,
        parameter,
        selections,
        signal_base,
        utils,
        white_signals,
    )

    by_backend = selections.Selection(selections.by_backend)
    model = white_signals.MeasurementNoise(efac=parameter.Constant(), log10_t2equad=parameter.Constant(),
                                           selection=by_backend)
    if any(k.endswith("_log10_ecorr") for k in noisedict):
        model += white_signals.EcorrKernelNoise(log10_ecorr=parameter.Constant(), selection=by_backend)
    if f"{psr.name}_red_noise_log10_A" in noisedict:
        model += gp_signals.FourierBasisGP(utils.powerlaw(log10_A=parameter.Constant(), gamma=parameter.Constant()),
                                           components=int(red_components))
    model += gp_signals.TimingModel(use_svd=True)

    @signal_base.function
    def epoch_basis(toas):
        return epoch_quantisation(toas, gap_days), np.zeros(1)

    @signal_base.function
    def epoch_prior(weights, sigma_s=EPOCH_OFFSET_PRIOR_S):
        return np.full(epoch_quantisation(psr.toas, gap_days).shape[1], float(sigma_s) ** 2)

    if epoch_offsets:
        model += gp_signals.BasisGP(epoch_prior(), epoch_basis(), name="epoch_offset")
    template = np.asarray(template_toa_s, dtype=np.float64)

    @signal_base.function
    def axion_delay(toas, a=0.0):
        return a * template

    model += deterministic_signals.Deterministic(axion_delay(a=parameter.Uniform(-1e6, 1e6)), name="axion")
    pta = signal_base.PTA([model(psr)])
    pta.set_default_params(dict(noisedict))
    missing = [par.name for sc in pta._signalcollections for sig in sc._signals for par in sig._params.values()
               if isinstance(par, parameter.ConstantParameter) and par.value is None]
    if missing:
        raise ConfigError("noisedict", f"no value for {missing[:3]}", "a par with every backend's EFAC/EQUAD/ECORR")
    name = next(p for p in pta.param_names if p.endswith("axion_a"))
    return pta, name


def profile_amplitude(pta, name: str, scale: float) -> tuple[float, float]:
    """``(â, σ_â)`` of the quadratic log-likelihood in the amplitude (three evaluations ``scale`` apart)."""
    values = [float(pta.get_lnlikelihood({name: a})) for a in (-scale, 0.0, scale)]
    curvature = (values[2] - 2.0 * values[1] + values[0]) / scale**2
    if not (math.isfinite(curvature) and curvature < 0):
        raise ConfigError("enterprise", f"log-likelihood not concave in {name} ({values})", "a finite quadratic")
    slope = (values[2] - values[0]) / (2.0 * scale)
    sigma = 1.0 / math.sqrt(-curvature)
    return slope * sigma**2, sigma


def compare(par: Path, tim: Path, backend: str | None = None, physics=None, settings=None,
            positions=(0.25, 0.5, 0.75), epoch_offsets: bool = True) -> list[dict[str, object]]:
    """Rows (one per mass): axionml's and enterprise's ``â``, ``σ_â`` and both 95% limits on 1/f_a for the
    backend (default: the pulsar's backend with the most TOAs) at the masses at ``positions`` of its band
    (``epoch_offsets=False``: the enterprise model without the per-epoch offsets, to show what they do)."""
    from axionml.physics import PhysicsSettings
    from axionml.realdata.combine import three_masses
    from axionml.realdata.distance import marginalised_upper_limit
    from axionml.realdata.epochs import EpochGrid
    from axionml.realdata.grids import backend_grids
    from axionml.realdata.noisedict import enterprise_noise_dict
    from axionml.realdata.pipeline import analyse, bank_templates, pulsar_limits
    from axionml.realdata.settings import LimitSettings, RealDataSettings
    from axionml.realdata.toas import load_timing_data

    require_enterprise()
    physics = physics or PhysicsSettings()
    settings = settings or RealDataSettings(grid=EpochGrid(flag="auto", flag_value="auto", min_epochs=4), n_sim=200,
                                            limits=LimitSettings(per_epoch=False))
    data = load_timing_data(Path(par), Path(tim))
    grids, _ = backend_grids([data], settings.grid)
    keys = data.flag_values(settings.grid.flag)
    backend = backend or max(sorted(grids), key=lambda b: int(np.sum(keys == b)))
    grid = grids[backend]
    job = replace(settings, grid=grid, limits=replace(settings.limits, report_positions=tuple(positions)))
    rng = np.random.default_rng(settings.seed)
    result = analyse(data, job, physics, rng)
    rows = [r for r in three_masses(pulsar_limits(result, job, physics, rng), job.limits.report_positions)
            if r["convention"] == "physical"]
    phys = replace(physics, convention="physical", distance_m=result.distance_m)
    masses = np.array([r["m_a_ev"] for r in rows])
    all_masses, all_templates = bank_templates(phys, result.curves.freqs_hz, job.limits.masses_per_channel,
                                               first_offset=0.25)
    templates = np.stack([all_templates[int(np.argmin(np.abs(all_masses - m)))] for m in masses])
    psr = enterprise_pulsar(Path(par), Path(tim))
    noisedict = enterprise_noise_dict(psr.name, data.white_noise)
    red = next((int(w.get("n_components", 30)) for w in data.white_noise if w["kind"] == "red_noise"), 30)
    per_toa = toa_templates(psr, grid, templates)
    out = []
    for row, template in zip(rows, per_toa):
        pta, name = build_pta(psr, noisedict, template, grid.epoch_gap_days, red, epoch_offsets)
        a_hat, a_sigma = profile_amplitude(pta, name, float(row["persistent_a_sigma"]))
        ent_pc = math.sqrt(max(a_hat, 0.0) + Z95 * a_sigma)
        ent_bayes = math.sqrt(marginalised_upper_limit(a_hat, a_sigma, np.ones(1), np.ones(1)))
        ax_bayes = math.sqrt(marginalised_upper_limit(float(row["persistent_a_hat"]), float(row["persistent_a_sigma"]),
                                                      np.ones(1), np.ones(1)))
        out.append({"psr": data.psr, "backend": backend, "m_a_ev": float(row["m_a_ev"]),
                    "resonance_mhz": float(row["resonance_hz"]) / 1e6,
                    "distance_kpc": result.distance_m / KPC_M,
                    "distance_source": result.distance_source, "delay": getattr(physics, "delay_model", "paper"),
                    "enterprise_epoch_offsets": bool(epoch_offsets),
                    "n_toa_with_signal": int(np.count_nonzero(template)), "n_epochs_axionml": result.curves.n_epochs,
                    "axionml_a_hat": float(row["persistent_a_hat"]),
                    "axionml_a_sigma": float(row["persistent_a_sigma"]),
                    "enterprise_a_hat": a_hat, "enterprise_a_sigma": a_sigma,
                    "axionml_inv_fa_95_gev": float(row["persistent_inv_fa_95_gev"]), "enterprise_inv_fa_95_gev": ent_pc,
                    "axionml_inv_fa_95_gev_uniform_prior": ax_bayes,
                    "enterprise_inv_fa_95_gev_uniform_prior": ent_bayes,
                    "limit_ratio_axionml_over_enterprise": float(row["persistent_inv_fa_95_gev"]) / ent_pc,
                    "sigma_ratio_axionml_over_enterprise": float(row["persistent_a_sigma"]) / a_sigma})
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m axionml.realdata.enterprise_check [PSR ...]``: the comparison table, printed and written."""
    from axionml.realdata.toas import example_paths, ng9_folder

    logging.basicConfig(level=logging.INFO, format="%(message)s")
    logging.getLogger("enterprise").setLevel(logging.WARNING)
    names = list(argv if argv is not None else sys.argv[1:])
    offsets = "--no-epoch-offsets" not in names
    names = [n for n in names if not n.startswith("--")] or ["B1855+09"]
    rows = []
    for name in names:
        if name == "B1855+09":
            par, tim = example_paths()
        else:
            folder = ng9_folder()
            par, tim = folder / f"{name}_NANOGrav_9yv1.gls.par", folder / f"{name}_NANOGrav_9yv1.tim"
        for row in compare(par, tim, epoch_offsets=offsets):
            rows.append(row)
            log.info("%s %s %.0f MHz: axionml 1/f_a < %.3g (a = %.3g ± %.3g), enterprise < %.3g (a = %.3g ± %.3g); "
                     "ratio %.3f", row["psr"], row["backend"], row["resonance_mhz"], row["axionml_inv_fa_95_gev"],
                     row["axionml_a_hat"], row["axionml_a_sigma"], row["enterprise_inv_fa_95_gev"],
                     row["enterprise_a_hat"], row["enterprise_a_sigma"], row["limit_ratio_axionml_over_enterprise"])
    out = Path("outputs") / ("enterprise_check.json" if offsets else "enterprise_check_no_epoch_offsets.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=1))
    log.info("written %s", out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
