"""One receiver/backend of one pulsar, from par/tim to whitened curves, verdict numbers and limits.

:func:`analyse` runs, in order: PINT residuals (:mod:`~axionml.realdata.toas`) → epochs and masks
(:mod:`~axionml.realdata.epochs`) → outlier epochs dropped (:mod:`~axionml.realdata.robust`) → the noise model fitted to
them (:mod:`~axionml.realdata.noise`) →
whitened real curves and simulated nulls on the same masks and σ → the peak search and the optimal
detector on both, before (the simulation's white-noise assumption) and after (the fitted model) →
the cross-fitted scores (:mod:`~axionml.realdata.crossfit`: each epoch scored with a model and threshold
fitted without it; the verdict and the per-epoch limits use them) → the per-epoch and persistent limits
on 1/f_a (:mod:`~axionml.realdata.limits`) in both conventions.
Everything it returns is plain arrays and dicts; :mod:`axionml.realdata.outputs` writes them.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from axionml.data.injection import SignalModel
from axionml.denoise.epoch_projection import Nuisance
from axionml.evaluate.metrics import clopper_pearson, threshold_at_fpr
from axionml.evaluate.scoring import whiteness
from axionml.physics.constants import KPC_M
from axionml.physics.delay import mass_for_resonance_ev, resonance_frequency_hz
from axionml.realdata.binning import epoch_curves
from axionml.realdata.crossfit import CrossFit, cross_fit
from axionml.realdata.detect import ProjectedOptimalDetector, masked_peak_score, peak_score_threshold
from axionml.realdata.distance import pulsar_distance
from axionml.realdata.epochs import EpochCurves, select_toas
from axionml.realdata.limits import per_epoch_limit, stacked_amplitude, upper_limit
from axionml.realdata.noise import FittedNoise, NoiseSettings, fit_noise
from axionml.realdata.robust import drop_outlier_epochs, whiteness_gate
from axionml.realdata.settings import RealDataSettings
from axionml.realdata.toas import TimingData

log = logging.getLogger(__name__)

#: Conventions every limit is computed in (DESIGN §2).
CONVENTIONS = ("physical", "paper")


@dataclass
class Detectors:
    """The two reference detectors on one grid, with their thresholds."""

    optimal: ProjectedOptimalDetector
    prior_snr: tuple[float, float]
    peak_threshold: float

    def scores(self, x: np.ndarray, mask: np.ndarray, scale_s: np.ndarray,
               groups: np.ndarray | None = None) -> dict[str, np.ndarray]:
        return {"peak": masked_peak_score(x, mask),
                "optimal": self.optimal.score(x, mask, scale_s, *self.prior_snr, groups=groups)}


@dataclass
class PulsarResult:
    """What :func:`analyse` found for one pulsar/backend (fields documented where they are filled)."""

    psr: str
    flag_value: str
    distance_m: float
    distance_source: str
    curves: EpochCurves
    noise: FittedNoise
    x: np.ndarray
    scale_s: np.ndarray
    scores: dict[str, np.ndarray]
    thresholds: dict[str, float]
    null_scores: dict[str, np.ndarray]
    summary: dict[str, object] = field(default_factory=dict)
    limits: list[dict[str, object]] = field(default_factory=list)
    x_unsubtracted: np.ndarray | None = None
    #: K-fold scores and thresholds (:mod:`axionml.realdata.crossfit`): what the verdict and per-epoch limits use
    crossfit: CrossFit | None = None
    #: the :class:`~axionml.physics.PhysicsSettings` of this pulsar's templates (its own line of sight)
    physics: Any = None
    #: the pulsar's :class:`~axionml.realdata.distance.Distance` (source, uncertainty)
    distance: Any = None


@dataclass
class ModelCheck:
    """A noise model checked on the real epochs (:func:`_model_check`): ``summary`` (what the summary JSON
    reports: the model, whiteness of real and simulated curves, FPR tables) and the arrays behind it —
    the whitened real curves ``x`` and their noise scale ``scale_s`` (s), per detector the real ``scores``,
    the simulated-null ``null_scores`` and the ``thresholds`` set on those nulls for the target FPR."""

    summary: dict[str, object]
    x: np.ndarray
    scale_s: np.ndarray
    scores: dict[str, np.ndarray]
    null_scores: dict[str, np.ndarray]
    thresholds: dict[str, float]


@dataclass
class NetworkResult:
    """The network's verdict on one pulsar/backend (``axionml realdata ckpt=...``): per real epoch its
    ``scores``, the operating ``threshold`` (and where it came from), the real positive count beside the
    simulated-null FPR at that threshold (95% Clopper–Pearson intervals), and the threshold set on those nulls
    for ``realdata.target_fpr``.  :meth:`summary` is the summary JSON's ``network`` entry (all but the scores)."""

    scores: np.ndarray
    threshold: float
    threshold_source: str
    positive: int
    n_epochs: int
    positive_fraction: float
    positive_fraction_95ci: tuple[float, float]
    null_fpr: float
    null_fpr_95ci: tuple[float, float]
    n_null: int
    null_source: str
    threshold_set_on_these_nulls: float
    threshold_set_on_these_nulls_target_fpr: float
    positive_fraction_at_that_threshold: float
    input: str

    def summary(self) -> dict[str, object]:
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "scores"}


def bank_templates(physics, freqs_hz: np.ndarray, offsets_per_channel: int, margin: float = 2.0,
                   first_offset: float = 0.5):
    """``(masses_ev, templates_s)``: ``offsets_per_channel`` resonances per channel, the first ``first_offset``
    of a cell above the allowed range's lower edge (0.5: a midpoint grid), and their delays (s, 1/f_a = 1 GeV⁻¹).

    The range starts on a channel edge, so an odd count with ``first_offset=0.5`` puts resonances on channel
    centres, where the ``abs``/``sample`` delay is infinite: the limits use ``first_offset=0.25``.
    """
    model = SignalModel(physics, freqs_hz, np.ones(freqs_hz.size), edge_margin_channels=margin)
    lo, hi = model.resonance_range_hz()
    n = max(1, int(round((hi - lo) / model.channel_width_hz * offsets_per_channel)))
    nu = lo + (np.arange(n) + first_offset) * (hi - lo) / n
    masses = np.asarray(mass_for_resonance_ev(nu, physics.convention), dtype=float)
    return masses, model.template_s(masses)


def fpr_table(real: dict[str, np.ndarray], null: dict[str, np.ndarray], thresholds: dict[str, float]) -> dict:
    """Per detector: real positive fraction (with its 95% interval) and simulated-null FPR at one threshold,
    and the KS p-value of the real scores against the simulated-null scores."""
    from scipy.stats import ks_2samp

    table = {}
    for name, threshold in thresholds.items():
        k, n = int(np.sum(real[name] > threshold)), int(real[name].size)
        table[name] = {"threshold": float(threshold), "real_positive": k, "n_real": n, "real_fpr": k / n,
                       "real_fpr_95ci": clopper_pearson(k, n), "sim_null_fpr": float(np.mean(null[name] > threshold)),
                       "ks_pvalue_real_vs_sim": float(ks_2samp(real[name], null[name]).pvalue)}
    return table


def _model_check(curves: EpochCurves, noise: FittedNoise, detectors: Detectors, n_sim: int,
                 rng: np.random.Generator, target_fpr: float, white_thresholds: dict[str, float]) -> ModelCheck:
    x, scale = noise.whiten(curves)
    real = detectors.scores(x, curves.mask, scale)
    sim = noise.simulate(curves, n_sim, rng)
    null = detectors.scores(sim["x"], sim["mask"], sim["scale_s"], sim["epoch"])
    calibrated = {name: threshold_at_fpr(s, target_fpr) for name, s in null.items()}
    summary = {"noise_model": noise.summary(), "whiteness_real": whiteness(x, curves.mask),
               "whiteness_sim": whiteness(sim["x"], sim["mask"]),
               "at_white_noise_thresholds": fpr_table(real, null, white_thresholds),
               "at_thresholds_set_on_this_models_nulls": fpr_table(real, null, calibrated)}
    return ModelCheck(summary=summary, x=x, scale_s=scale, scores=real, null_scores=null, thresholds=calibrated)


def analyse(data: TimingData, settings: RealDataSettings, physics, rng: np.random.Generator) -> PulsarResult:
    """The whole single-backend analysis of the module docstring."""
    grid = settings.grid
    select = select_toas(data.flag_values(grid.flag), grid)
    curves, ecorr = epoch_curves(data, select, grid, settings.nuisance, settings.ecorr)   # realdata.ecorr
    n_binned = curves.n_epochs
    curves, outliers = drop_outlier_epochs(curves, settings.nuisance, settings.noise, settings.check, grid.min_epochs)
    distance = pulsar_distance(data, settings.distance_model)       # axionml.realdata.distance
    distance_m, distance_source = distance.distance_m, f"{distance.source}: {distance.detail}"
    masses, templates = bank_templates(physics, curves.freqs_hz, settings.bank_offsets_per_channel)
    detectors = Detectors(ProjectedOptimalDetector(settings.nuisance, curves.freqs_hz, templates, "matched"),
                          settings.prior_snr, peak_score_threshold(settings.target_fpr))
    # before: what the simulation assumes (offset removed, white Gaussian noise with the par's σ)
    naive = FittedNoise(Nuisance(("offset",)), curves.freqs_hz, np.zeros(grid.n_chan),
                        settings=NoiseSettings(pattern=False, floor=False, tails=False))
    naive_det = replace(detectors, optimal=ProjectedOptimalDetector(naive.nuisance, curves.freqs_hz, templates))
    white = naive.simulate(curves, settings.n_sim, rng)
    white_thr = {"peak": detectors.peak_threshold,
                 "optimal": threshold_at_fpr(naive_det.scores(white["x"], white["mask"], white["scale_s"],
                                                              white["epoch"])["optimal"], settings.target_fpr)}
    before = _model_check(curves, naive, naive_det, settings.n_sim, rng, settings.target_fpr, white_thr)
    noise = fit_noise(curves, settings.nuisance, settings.noise)
    white = FittedNoise(settings.nuisance, curves.freqs_hz, np.zeros(grid.n_chan),
                        settings=NoiseSettings(pattern=False, floor=False, tails=False)
                        ).simulate(curves, settings.n_sim, rng)
    white_thr_after = {"peak": detectors.peak_threshold,
                       "optimal": threshold_at_fpr(detectors.scores(white["x"], white["mask"], white["scale_s"],
                                                                    white["epoch"])["optimal"], settings.target_fpr)}
    after = _model_check(curves, noise, detectors, settings.n_sim, rng, settings.target_fpr, white_thr_after)
    result = PulsarResult(psr=data.psr, flag_value=grid.flag_value, distance_m=distance_m,
                          distance_source=distance_source, curves=curves, noise=noise, x=after.x,
                          scale_s=after.scale_s, scores=after.scores, null_scores=after.null_scores,
                          thresholds=after.thresholds, physics=physics, distance=distance)
    result.x_unsubtracted = noise.whiten(curves, subtract_pattern=False)[0]
    result.summary = {
        "psr": data.psr, "backend": grid.flag_value, "n_toa_selected": int(select.sum()),
        "n_epochs": curves.n_epochs, "n_epochs_binned": n_binned, "outlier_epochs": outliers, "n_chan": grid.n_chan,
        "grid_mhz": [float(curves.freqs_hz[0] / 1e6), float(curves.freqs_hz[-1] / 1e6), grid.channel_width_hz / 1e6],
        "channels_per_epoch": {"min": int(curves.mask.sum(1).min()), "median": float(np.median(curves.mask.sum(1))),
                               "max": int(curves.mask.sum(1).max())},
        "masked_fraction": curves.masked_fraction, "distance_kpc": distance_m / KPC_M,
        "distance_source": distance_source, "optimal_prior": f"matched SNR uniform in {list(settings.prior_snr)}, "
        f"{settings.bank_offsets_per_channel} masses per channel, {physics.convention} convention",
        "before_simulation_assumption": before.summary, "after_fitted_noise_model": after.summary,
    }
    result.summary["ecorr"] = ecorr
    result.summary["distance"] = distance.summary()
    result.crossfit = cross_fit(curves, settings, detectors.optimal, rng)
    result.summary["cross_fitted_verdict"] = result.crossfit.verdict()
    result.summary["whiteness_gate"] = whiteness_gate(result.summary, settings.check) or "pass"
    return result


def pulsar_limits(result: PulsarResult, settings: RealDataSettings, physics, rng: np.random.Generator,
                  network_score=None) -> list[dict[str, object]]:
    """Per-epoch and persistent 95% limits on 1/f_a per mass, in both conventions (rows for the CSV).

    ``network_score(sim) -> (n,)``, if given, adds the network's per-epoch limit beside the optimal detector's.
    """
    limits = settings.limits
    curves, noise = result.curves, result.noise
    rows = []
    for convention in CONVENTIONS:
        phys = replace(physics, convention=convention, distance_m=result.distance_m)
        masses, templates = bank_templates(phys, curves.freqs_hz, limits.masses_per_channel, first_offset=0.25)
        det = ProjectedOptimalDetector(settings.nuisance, curves.freqs_hz,
                                       bank_templates(phys, curves.freqs_hz, settings.bank_offsets_per_channel)[1])
        stacked = upper_limit(stacked_amplitude(settings.nuisance, curves.freqs_hz, templates,
                                                result.x_unsubtracted, result.scale_s, curves.mask))
        scorers = {"optimal": (lambda sim, det=det: det.score(sim["x"], sim["mask"], sim["scale_s"],
                                                              *settings.prior_snr, groups=sim["epoch"]),
                               result.thresholds["optimal"])}
        if network_score is not None:
            scorers["network"] = network_score
        for i, (m, t) in enumerate(zip(masses, templates)):
            row = {"psr": result.psr, "backend": result.flag_value, "convention": convention, "m_a_ev": float(m),
                   "resonance_hz": float(resonance_frequency_hz(m, convention)),
                   "distance_kpc": result.distance_m / KPC_M,
                   "persistent_a_hat": float(stacked["a_hat"][i]), "persistent_a_sigma": float(stacked["a_sigma"][i]),
                   "persistent_significance": float(stacked["significance"][i]),
                   "persistent_inv_fa_95_gev": float(stacked["inv_fa_95_gev"][i])}
            for name, (score_fn, threshold) in (scorers.items() if limits.per_epoch else ()):
                sim_fn = lambda signal, noise_rng: noise.simulate(curves, limits.n_sim, noise_rng, signal)  # noqa: E731
                guess = 5.0 * stacked["a_sigma"][i] * np.sqrt(curves.n_epochs)   # ~ SNR 5 in one epoch
                lim = per_epoch_limit(sim_fn, score_fn, threshold, t, limits.n_sim, rng, limits.efficiency, guess)
                row[f"per_epoch_{name}_inv_fa_95_gev"] = lim["inv_fa_95_gev"]
                row[f"per_epoch_{name}_peak_delay_95_s"] = lim["peak_delay_95_s"]
            if limits.per_epoch and result.crossfit is not None:
                row.update(cross_fitted_limits(result.crossfit, det, settings, t, rng,
                                               5.0 * stacked["a_sigma"][i] * np.sqrt(curves.n_epochs)))
            rows.append(row)
        log.info("%s %s: limits at %d masses (%s convention)", result.psr, result.flag_value, len(masses), convention)
    return rows


def cross_fitted_limits(crossfit: CrossFit, detector, settings: RealDataSettings, template_s: np.ndarray,
                        rng: np.random.Generator, guess: float) -> dict[str, float]:
    """Per-epoch limits of one mass at the cross-fitted thresholds (signal epochs simulated from each fold's model
    on its held-out epochs):

    * ``per_epoch_crossfit_efficiency95_inv_fa_gev`` — the amplitude detected in ``realdata.limits.efficiency``
      of the epochs: an *efficiency*, not a confidence level;
    * ``per_epoch_count_cl95_inv_fa_gev`` — a count-based 95% confidence level: the amplitude whose per-epoch
      detection probability ``ε(a)`` reaches the one-sided 95% Clopper–Pearson upper bound ``p*`` of the
      observed ``k/n`` positives (then ``P(K ≤ k | n, ε(a)) ≤ 5%``); NaN when ``p*`` is below the simulated-null
      rate (the count is below what noise alone gives: no amplitude is excluded by it).
    """
    from scipy.stats import beta

    limits = settings.limits

    def sim_fn(signal, noise_rng):
        return {"margin": crossfit.simulate_margins(
            detector, settings.prior_snr, np.asarray(signal)[0], limits.n_sim, noise_rng)}

    def score_fn(sim):
        return sim["margin"]

    eff = per_epoch_limit(sim_fn, score_fn, 0.0, template_s, limits.n_sim, rng, limits.efficiency, guess)
    k, n = int(crossfit.positive.sum()), int(crossfit.score.size)
    p_star = float(beta.ppf(0.95, k + 1, n - k)) if k < n else 1.0
    null_rate = crossfit.null_positive / max(crossfit.n_null, 1)
    count = float("nan")
    if null_rate < p_star < 1.0:
        count = per_epoch_limit(sim_fn, score_fn, 0.0, template_s, limits.n_sim, rng, p_star, guess)["inv_fa_95_gev"]
    return {"per_epoch_crossfit_efficiency95_inv_fa_gev": eff["inv_fa_95_gev"],
            "per_epoch_count_cl95_inv_fa_gev": count, "per_epoch_count_cl95_target_efficiency": p_star}
