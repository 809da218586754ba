"""Shared pieces of the evaluation: the signal model of a curve set, its template bank, fresh
white-noise draws from the analytic simulation level, and the three detectors' scores.

Fresh draws (efficiency curve, ensembles) follow the ``analytic`` level with persistent signals:
``x = P_⊥ s/σ + n``, ``n ~ N(0, I)``, with the signal ``s`` from :class:`axionml.data.injection.SignalModel`
(mass uniform in channel position, scaled to the requested SNR) and ``P_⊥`` the projection of the
test set's timing fit (:attr:`axionml.data.curves.CurveSet.nuisance_basis`: what the fit removes
from a persistent signal).  The optimal detector's templates are projected the same way, so its
likelihood is exact for the sets marked so (``attrs["optimal_likelihood"]``) and the bound stays a
bound; for other sets these are the white-noise approximation, and outputs say so.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING

import numpy as np

from axionml.data.curves import check_same_grid
from axionml.data.injection import SignalModel
from axionml.evaluate.baselines import OptimalDetector, TemplateBank, likelihood_kind, unit_snr_shapes
from axionml.exceptions import ConfigError, DataFileError, require_int

if TYPE_CHECKING:  # pragma: no cover
    from axionml.data.curves import CurveSet
    from axionml.physics import PhysicsSettings

log = logging.getLogger(__name__)


def shared_sigma_s(curves: CurveSet) -> tuple[np.ndarray, bool]:
    """The set's per-channel σ (n_chan,) in s, and whether it is the same for every curve.

    When σ differs between curves (a per-curve fit), the median over curves is returned and the
    optimal detector's shared template bank becomes an approximation (reported as such).
    """
    sigma = np.asarray(curves.sigma_s, dtype=np.float64)
    if sigma.ndim == 2:
        if not np.allclose(sigma, sigma[:1], rtol=1e-9, atol=0):
            log.warning("sigma_s differs between curves; the optimal detector uses the median per channel")
            return np.median(sigma, axis=0), False
        sigma = sigma[0]
    return sigma, True


def signal_model_for(physics: PhysicsSettings, curves: CurveSet, edge_margin_channels: float) -> SignalModel:
    """The :class:`SignalModel` on ``curves``' grid and σ.

    Parameters
    ----------
    physics
        Delay conventions; must be the convention and delay (group | paper) the set was built with
        (``ConfigError`` otherwise).
    curves
        The curve set (its ``freqs_hz``, ``sigma_s`` and ``convention`` attribute are used).
    edge_margin_channels
        Resonances are kept this many channels inside the band edges (``data.edge_margin_channels``).
    """
    set_convention = curves.attrs.get("convention")
    if set_convention is not None and str(set_convention) != str(physics.convention):
        raise ConfigError("physics.convention", f"{physics.convention!r} but the curve set used {set_convention!r}",
                          f"physics.convention={set_convention}")
    # sets written before the group delay carry no 'delay' attribute: they were built with the paper's
    set_delay = str(curves.attrs.get("delay", "paper"))
    delay = str(getattr(physics, "delay_model", "paper"))
    if set_delay != delay:
        raise ConfigError("physics.delay", f"{delay!r} but the curve set was built with {set_delay!r}",
                          f"physics.delay={set_delay} (the optimal detector's bank must use the set's delay)")
    sigma, _ = shared_sigma_s(curves)
    return SignalModel(physics=physics, freqs_hz=curves.freqs_hz, sigma_s=sigma,
                       edge_margin_channels=float(edge_margin_channels), nuisance_basis=curves.nuisance_basis)


def n_bank_positions(model: SignalModel, offsets_per_channel: int) -> int:
    """Number of bank masses: ``offsets_per_channel`` per channel over the allowed resonance range."""
    require_int("evaluate.optimal.offsets_per_channel", offsets_per_channel, ge=1)
    lo, hi = model.resonance_range_hz()
    return max(1, int(round((hi - lo) / model.channel_width_hz * offsets_per_channel)))


def build_bank(model: SignalModel, snr_definition: str, offsets_per_channel: int) -> TemplateBank:
    """Template bank for the prior "mass uniform in channel position": a midpoint grid of
    ``offsets_per_channel`` masses per channel (even counts never put a resonance on a channel centre),
    with the group delay also the line at each channel edge (:meth:`SignalModel.edge_mass_grid_ev`),
    whitened by the model's σ and scaled to unit SNR on ``snr_definition``."""
    masses = model.mass_grid_ev(n_bank_positions(model, offsets_per_channel))
    # group delay: plus the line at every channel edge ± 0.25σ steps, where the template changes fastest
    masses = np.concatenate([masses, model.edge_mass_grid_ev()])
    white = model.template_s(masses) / model.sigma_s[None, :]
    # unit SNR on the injected signal (the prior's amplitude), then what the timing fit leaves of it
    return TemplateBank(model.project(unit_snr_shapes(white, snr_definition)), masses, snr_definition)


def fitting_factor(bank: TemplateBank, model: SignalModel, n: int, rng: np.random.Generator) -> dict[str, float]:
    """How well the discrete bank covers the continuous prior: for ``n`` masses drawn from the prior,
    the best normalised overlap ``max_m ⟨u, u_m⟩ / (‖u‖‖u_m‖)`` (1 = a bank template matches exactly)."""
    masses = model.sample_mass_ev(n, rng)
    white = model.project(model.template_s(masses) / model.sigma_s[None, :])
    white /= np.linalg.norm(white, axis=1, keepdims=True)
    unit = bank.shapes / np.sqrt(bank.norms2)[:, None]
    best = np.max(white @ unit.T, axis=1)
    return {"fitting_factor_mean": float(best.mean()), "fitting_factor_min": float(best.min())}


def draw_white_curves(model: SignalModel, n: int, snr: float, snr_definition: str, rng: np.random.Generator,
                      m_a_ev: float | None = None) -> np.ndarray:
    """``n`` analytic-level curves ``x = P_⊥ s/σ + n`` (float32), ``s`` at SNR ``snr`` (0 = pure noise).

    The mass is drawn from the prior per curve, or fixed at ``m_a_ev`` (one pulsar's epochs).
    """
    noise = rng.standard_normal((int(n), model.n_chan))
    if snr > 0:
        masses = model.sample_mass_ev(n, rng) if m_a_ev is None else np.full(int(n), float(m_a_ev))
        signal, _ = model.scale_to_snr(model.template_s(masses), snr, snr_definition)
        noise += model.project(signal / model.sigma_s[None, :])
    elif snr < 0:
        raise ConfigError("snr", f"got {snr!r}", ">= 0")
    return noise.astype(np.float32)


def optimal_detector(model: SignalModel, snr_definition: str, offsets_per_channel: int,
                     curves: CurveSet | None = None) -> OptimalDetector:
    """The Bayes-optimal detector on ``model``'s grid; its ``kind`` names the likelihood's exactness.

    ``offsets_per_channel`` bank masses per channel (:func:`build_bank`).  ``curves`` is the set it will score (its
    ``simulator``/``denoise`` attrs decide the kind); ``None``
    means fresh analytic-level draws (:func:`draw_white_curves`), for which it is exact.
    """
    kind = "exact"
    if curves is not None:
        kind = likelihood_kind(curves.attrs)
        if not shared_sigma_s(curves)[1]:
            kind = "white-noise approximation"
    return OptimalDetector(build_bank(model, snr_definition, offsets_per_channel), kind=kind)


def whiteness(x: np.ndarray, mask: np.ndarray | None = None) -> dict[str, float]:
    """How far whitened curves ``x`` (n, n_chan) are from unit white noise, on the channels ``mask`` (n, n_chan)
    says have data (all, for ``None``): variance, lag-1 channel correlation (adjacent channels that
    both have data, about zero: ``Σ x_k x_{k+1} / N_pairs / mean(x²)``), excess kurtosis, the KS p-value
    against N(0, 1) and the largest ``|x|``."""
    from scipy.stats import kstest, kurtosis

    x = np.asarray(x, dtype=np.float64)
    mask = np.ones(x.shape, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    v = x[mask]
    if v.size == 0:
        return dict.fromkeys(("var", "lag1_corr", "excess_kurtosis", "ks_pvalue_vs_normal", "max_abs"),
                             float("nan"))
    both = mask[:, 1:] & mask[:, :-1]
    lag1 = float(np.sum((x[:, 1:] * x[:, :-1])[both]) / max(1, both.sum()) / np.mean(v**2))
    return {"var": float(np.var(v)), "lag1_corr": lag1,
            "excess_kurtosis": float(kurtosis(v)), "ks_pvalue_vs_normal": float(kstest(v, "norm").pvalue),
            "max_abs": float(np.max(np.abs(v)))}


def null_whiteness(x_null: np.ndarray) -> dict[str, float]:
    """Check the label-0 curves are unit white noise: mean, variance, lag-1 channel correlation (:func:`whiteness`)."""
    x = np.asarray(x_null, dtype=np.float64)
    stats = whiteness(x)
    return {"null_mean": float(x.mean()) if x.size else float("nan"), "null_var": stats["var"],
            "null_lag1_corr": stats["lag1_corr"]}


def network_scores(module, x: np.ndarray, source: str = "x", mask: np.ndarray | None = None) -> np.ndarray:
    """The network's P(signal) (n,) for curves ``x`` (n, n_chan), via ``module.predict_proba``.

    ``mask`` (n, n_chan): True where a channel has data (a set's ``mask``; ``None`` for curves drawn
    without one, every channel has data); a two-channel model gets it as its second input, a
    one-channel model sees the masked channels as 0.

    Non-finite scores are blamed on whichever is at fault: the curves ``source`` when the same
    weights score all-zero curves finitely (inputs far outside the whitened O(1) range), else the
    checkpoint (``ckpt``, e.g. NaN weights).
    """
    x = np.ascontiguousarray(x, dtype=np.float32)
    scores = np.asarray(module.predict_proba(x, mask), dtype=np.float64).ravel()
    if scores.shape != (x.shape[0],):
        raise ConfigError("ckpt", f"model returned {scores.shape} scores", f"({x.shape[0]},) probabilities")
    bad = ~np.isfinite(scores)
    if bad.any():
        zeros = np.asarray(module.predict_proba(np.zeros((1, x.shape[-1]), np.float32)), dtype=np.float64)
        if np.all(np.isfinite(zeros)):
            raise ConfigError(source, f"the network's score is NaN/inf for {int(bad.sum())} of {bad.size} curves, "
                              f"whose largest |x| is {float(np.max(np.abs(x[bad]))):.3g}",
                              "whitened curves x = residual/sigma (values of order 1)")
        raise ConfigError("ckpt", "the network's scores are NaN/inf even for all-zero curves (damaged weights?)",
                          "a checkpoint written by axionml training")
    return scores


def check_grid(model_freqs_hz: np.ndarray, file_freqs_hz: np.ndarray, source: str) -> None:
    """Raise ``DataFileError`` unless the file's channel grid equals the model's (both listed briefly)."""
    check_same_grid(f"{source}: freqs_hz", file_freqs_hz, model_freqs_hz, error=DataFileError,
                    allowed="curves on the channel grid the model was trained on")


#: The fixed threshold Table 1 also reports (the paper's argmax rule), labelled as such.
FIXED_THRESHOLD = 0.5


def operating_threshold(value: float | None, module, field: str = "evaluate.threshold") -> tuple[float, str]:
    """The network's decision threshold and where it comes from.

    ``value`` (a probability, already validated by the settings) when set; otherwise the operating
    point stored in the checkpoint (calibrated on validation noise curves for a target FPR at the
    end of training); a checkpoint without one (an intermediate stage) falls back to
    :data:`FIXED_THRESHOLD`, saying so.
    """
    if value is not None:
        return float(value), f"set by {field}"
    point = getattr(module, "operating_point", None)
    if point is None:
        log.warning("the checkpoint carries no calibrated operating point; using %g", FIXED_THRESHOLD)
        return FIXED_THRESHOLD, "fixed (the checkpoint carries no calibrated operating point)"
    return point.threshold, (f"calibrated for FPR {point.target_fpr:g} on {point.n_null} validation noise curves "
                             f"(binomial error {point.binomial_sigma():.2g})")


def tier_optimal_scores(detector: OptimalDetector, curves: CurveSet, mask: np.ndarray, low: float, high: float,
                        corr: np.ndarray) -> np.ndarray:
    """``log Λ`` of a tier's curves with the amplitude prior of *one epoch's* curve.

    The tier range ``[low, high)`` bounds the per-epoch SNR (``attrs["tier_snr"] == "epoch"``) or,
    for persistent signals with ``tier_snr == "block"``, the whole-block SNR, so a curve of a block of
    ``K`` epochs has per-epoch SNR in ``[low, high)/sqrt(K)`` (:mod:`axionml.data.plan`).
    """
    idx = np.flatnonzero(mask)
    if not (curves.attrs.get("tier_snr") == "block" and curves.attrs.get("injection_per") == "pulsar"
            and curves.block is not None):
        return detector.score(None, float(low), float(high), corr=corr[idx])
    epochs = np.bincount(curves.block)[curves.block[idx]]
    out = np.empty(idx.size)
    for k in np.unique(epochs):
        sel = epochs == k
        out[sel] = detector.score(None, float(low) / np.sqrt(k), float(high) / np.sqrt(k), corr=corr[idx[sel]])
    return out
