"""One block of a curve set: inject → simulate → timing fit → whiten (the builder's unit of work).

A block is one simulated pulsar (:mod:`axionml.data.plan`).  :func:`simulate_rows` draws its
signal — one (m_a, 1/f_a) for the whole block with ``injection.per=pulsar``, one per curve with
``per=epoch`` — injects it *before* the fit (DESIGN §4), simulates the block's epochs at the
configured fidelity level, denoises them with the configured timing fit, and whitens:

    x = (y_k − y) / σ,        template = s / σ,

with the *same* σ for both (the simulator's per-channel σ: the radiometer-equation σ times
``noise.radiometer_scale``; the waterfall level's measured σ weights its timing fit but does not
whiten, so the stored template is exactly the signal as it enters ``x``).

What the fit leaves of a persistent signal is ``P_⊥ s/σ``: the projection orthogonal to the fit's
chromatic directions (:meth:`BuildContext.nuisance_basis`, stored with the set for the optimal
detector).  A pre-training "noiseless signal" is exactly that, ``x = P_⊥ s/σ`` (no simulation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from omegaconf import OmegaConf

from axionml.building import instantiate_checked
from axionml.data.injection import SignalModel
from axionml.data.plan import InjectionSettings
from axionml.data.tiers import CurveSetSpec, load_spec
from axionml.exceptions import ConfigError, DataFileError


@dataclass
class BuildContext:
    """What one worker needs to simulate blocks (built once per process and config)."""

    spec: CurveSetSpec
    injection: InjectionSettings
    simulator: Any
    denoiser: Any
    pulsar: Any
    signal: SignalModel

    def nuisance_basis(self) -> np.ndarray:
        """Orthonormal rows ``(q, n_chan)``, in whitened channel space, of what the fit removes from a
        persistent signal (the denoiser's ``channel_basis`` divided by σ); ``(0, n_chan)`` for none."""
        raw = np.asarray(self.denoiser.channel_basis(self.signal.freqs_hz), dtype=float)
        if raw.shape[0] == 0:
            return np.zeros((0, self.signal.n_chan))
        q, _ = np.linalg.qr((raw / self.signal.sigma_s[None, :]).T)
        return q.T

    def project(self, white: np.ndarray) -> np.ndarray:
        """``P_⊥ white`` for whitened curves ``(n, n_chan)``: remove the :meth:`nuisance_basis` directions."""
        basis = self.nuisance_basis()
        return white - (white @ basis.T) @ basis


def _instantiate(group: str, node: Any) -> Any:
    return instantiate_checked(node, group)


def build_context(relevant: dict[str, Any]) -> BuildContext:
    """Instantiate physics, pulsar, observation, simulator, denoiser, injection and the signal model."""
    spec = load_spec(relevant["data"])
    physics = _instantiate("physics", OmegaConf.create(relevant["physics"]))
    pulsar = _instantiate("pulsar", OmegaConf.create(relevant["pulsar"]))
    observation = _instantiate("observation", OmegaConf.create(relevant["observation"]))
    simulator = _instantiate("simulator", OmegaConf.create(relevant["simulator"]))
    denoiser = _instantiate("denoise", OmegaConf.create(relevant["denoise"]))
    injection = _instantiate("injection", OmegaConf.create(relevant["injection"]))
    if not isinstance(injection, InjectionSettings):
        raise ConfigError("injection._target_", f"built {type(injection).__name__}",
                          "axionml.data.plan.InjectionSettings")
    for attr in ("simulate_block", "name", "needs_denoise", "sigma_s"):
        if not hasattr(simulator, attr):
            raise ConfigError("simulator._target_", f"{type(simulator).__name__} has no {attr!r}",
                              "a simulator with simulate_block(injected_delay_s, rng), name, needs_denoise, sigma_s")
    for attr in ("denoise", "removes_red_noise", "channel_basis"):
        if not hasattr(denoiser, attr):
            raise ConfigError("denoise._target_", f"{type(denoiser).__name__} has no {attr!r}",
                              "a denoiser with denoise(block, pulsar), removes_red_noise, channel_basis(freqs)")
    if simulator.needs_denoise and not denoiser.removes_red_noise:
        raise ConfigError("denoise", f"{type(denoiser).__name__} with simulator {simulator.name!r}, whose red "
                          "noise it would leave in the curves",
                          "denoise=pint_gls or denoise=linear_fit for the toa/waterfall levels")
    sigma = np.asarray(simulator.sigma_s, dtype=float)
    signal = SignalModel(physics, observation.freqs_hz, sigma, edge_margin_channels=spec.edge_margin_channels)
    return BuildContext(spec=spec, injection=injection, simulator=simulator, denoiser=denoiser, pulsar=pulsar,
                        signal=signal)


def _block_snr(snr_epoch: np.ndarray, n_epochs: int) -> np.ndarray:
    """Whole-block SNR of a persistent signal over ``n_epochs`` epochs of equal σ: ``sqrt(K)·ρ_e``."""
    return np.sqrt(float(n_epochs)) * snr_epoch


def expand_template(draws: np.ndarray, index: np.ndarray) -> np.ndarray:
    """The ``(n, n_chan)`` float32 templates of a compact block: row ``r`` is ``draws[index[r]]``, 0 where
    ``index[r] < 0`` (label 0)."""
    template = np.zeros((index.size, draws.shape[1]), dtype=np.float32)
    rows = np.flatnonzero(index >= 0)
    template[rows] = draws[index[rows]]
    return template


def simulate_rows(ctx: BuildContext, plan_rows: dict[str, np.ndarray], seed_seq: np.random.SeedSequence,
                  compact_template: bool = False) -> dict[str, np.ndarray]:
    """Simulate, denoise and whiten one block (the plan's rows of it); every per-curve output field.

    The signal draws and the simulation use two streams spawned from ``seed_seq``, so the noise of a
    block does not depend on what was injected into it (:func:`leakage` relies on that).
    ``compact_template``: instead of ``template`` return ``template_draws`` (one float32 row per signal
    draw: a single row for a persistent block) and ``template_index`` (each curve's draw, -1 for none),
    which :func:`expand_template` turns into the same ``template`` (what a worker sends back).
    """
    rng, noise_rng = (np.random.default_rng(np.random.SeedSequence(seed_seq.entropy,
                                                                   spawn_key=(*seed_seq.spawn_key, k)))
                      for k in (0, 1))   # not seed_seq.spawn(): that depends on how often it was called
    label, noiseless = plan_rows["label"], plan_rows["noiseless"]
    n, n_chan = label.size, ctx.signal.n_chan
    simulated = ~noiseless
    n_sim = int(simulated.sum())
    definition = ctx.spec.snr_definition
    sig_rows = np.flatnonzero(label == 1)
    signal = np.zeros((n, n_chan))
    fine = None    # (n, n_chan, n_fine) fine-frequency delays for a simulator that applies them itself
    sigma = ctx.signal.sigma_s
    template_draws = np.zeros((0, n_chan), dtype=np.float32)   # s/σ of each signal draw
    template_index = np.full(n, -1, dtype=np.int64)             # each curve's draw; -1: label 0
    out = {"snr_peak": np.zeros(n), "snr_matched": np.zeros(n), "snr_block": np.zeros(n),
           "m_a_ev": np.full(n, np.nan), "inv_fa_gev": np.full(n, np.nan)}
    if sig_rows.size:
        persistent = ctx.injection.persistent and not noiseless.any()
        draws = 1 if persistent else sig_rows.size
        target = rng.uniform(plan_rows["snr_low"][sig_rows[:draws]], plan_rows["snr_high"][sig_rows[:draws]])
        if persistent and ctx.injection.tier_snr == "block":
            target = target / np.sqrt(n_sim)          # ρ_e = ρ_B / sqrt(K)
        inj = ctx.signal.inject(draws, target, definition, rng)
        take = np.zeros(sig_rows.size, dtype=int) if persistent else np.arange(sig_rows.size)
        signal[sig_rows] = inj["signal_s"][take]
        n_fine = int(getattr(ctx.simulator, "fine_channels", 0) or 0)
        if n_fine and getattr(ctx.signal.physics, "is_group", False) and not noiseless.any():
            # the simulator delays each fine frequency itself; the channel mean must emerge from it
            unit = ctx.signal.fine_template_s(inj["m_a_ev"], n_fine)
            fine = np.zeros((n, n_chan, n_fine))
            fine[sig_rows] = (unit * (inj["inv_fa_gev"] ** 2)[:, None, None])[take]
        # one whitened row per draw, then repeated: the same numbers as whitening every row
        template_draws = (inj["signal_s"] / sigma[None, :]).astype(np.float32)
        template_index[sig_rows] = take
        for key in ("snr_peak", "snr_matched", "m_a_ev", "inv_fa_gev"):
            out[key][sig_rows] = inj[key][take]
        epoch_snr = out["snr_peak" if definition == "peak" else "snr_matched"][sig_rows]
        out["snr_block"][sig_rows] = _block_snr(epoch_snr, n_sim) if persistent else epoch_snr
    masked = bool(getattr(ctx.simulator, "draws_masks", False))   # real-grid level: real masks, per-epoch σ
    mask = np.ones((n, n_chan), dtype=bool) if masked else None
    x = np.empty((n, n_chan)) if (n_sim < n or masked) else None
    if n_sim:
        rows = signal if n_sim == n else signal[simulated]
        if fine is None:
            block = ctx.simulator.simulate_block(rows, noise_rng)
        else:
            block = ctx.simulator.simulate_block(rows, noise_rng, fine_delay_s=fine if n_sim == n else fine[simulated])
        denoised = ctx.denoiser.denoise(block, ctx.pulsar)
        residual = np.asarray(denoised.residual_s, dtype=float)
        if residual.shape != (n_sim, n_chan):
            raise DataFileError("denoise", f"returned residuals of shape {residual.shape}", f"({n_sim}, {n_chan})")
        if masked:
            x[simulated], mask[simulated] = _masked_white(ctx, denoised, (n_sim, n_chan))
        elif x is None:   # every row simulated (tier and test sets)
            x = residual / sigma[None, :]
        else:
            x[simulated] = residual / sigma[None, :]
    if noiseless.any():
        if masked:   # the noiseless signal on drawn real masks and σ, through the same per-epoch fit
            block = ctx.simulator.noiseless_block(signal[noiseless], noise_rng)
            x[noiseless], mask[noiseless] = _masked_white(ctx, ctx.denoiser.denoise(block, ctx.pulsar),
                                                          (int(noiseless.sum()), n_chan))
        else:
            x[noiseless] = ctx.project(signal[noiseless] / sigma[None, :])
    out["x"] = x.astype(np.float32)
    if not np.all(np.isfinite(out["x"])):
        raise DataFileError("x", f"the {ctx.simulator.name} simulation + denoise produced NaN/inf",
                            "finite residuals (check the noise and denoise settings)")
    if compact_template:
        out["template_draws"], out["template_index"] = template_draws, template_index
    else:
        out["template"] = expand_template(template_draws, template_index)
    if mask is not None:
        out["mask"] = mask
    return out


def _masked_white(ctx: BuildContext, denoised, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """``(x, mask)`` of a denoiser that whitens per epoch itself (``DenoisedBlock.white``/``mask``)."""
    white, mask = getattr(denoised, "white", None), getattr(denoised, "mask", None)
    if white is None or mask is None:
        raise ConfigError("denoise", f"{type(ctx.denoiser).__name__} with simulator {ctx.simulator.name!r}, which "
                          "draws real masks and per-epoch σ", f"denoise={ctx.simulator.name}")
    white, mask = np.asarray(white, dtype=float), np.asarray(mask, dtype=bool)
    if white.shape != shape or mask.shape != shape:
        raise DataFileError("denoise", f"returned curves of shape {white.shape}", f"{shape}")
    return np.where(mask, white, 0.0), mask


def leakage(ctx: BuildContext, plan_rows: dict[str, np.ndarray], seed_seq: np.random.SeedSequence) -> np.ndarray:
    """Signal that reaches the *noise* curves of a block through the shared timing fit, in units of σ.

    The block is simulated twice with the same noise — as planned and with every label set to 0 — and
    the label-0 curves' ``x`` are differenced: ``(n_label0, n_chan)``, exactly 0 when no signal shares
    their fit (``injection.per=pulsar``), non-zero when signal and noise epochs share one
    (``per=epoch``).
    """
    noise_rows = np.flatnonzero((plan_rows["label"] == 0) & ~plan_rows["noiseless"])
    planned = simulate_rows(ctx, plan_rows, seed_seq)["x"][noise_rows]
    silent = dict(plan_rows, label=np.zeros_like(plan_rows["label"]))
    return planned.astype(np.float64) - simulate_rows(ctx, silent, seed_seq)["x"][noise_rows]

