"""``axionml figure snr``: the paper's two-panel y1 − y / y0 − y comparison (paper §3, Fig. "SNR").

For each of the paper's examples, (1/f_a, m_a) = (1e-10 GeV⁻¹, 1.3e-6 eV) and (1e-10 GeV⁻¹,
1.7e-6 eV), one block is simulated twice with the configured fidelity level and denoiser, with the
same random stream: once with the axion delay injected (``y1``) and once without (``y0``); the
figure shows epoch 0 of ``y1 − y`` ("1") and ``y0 − y`` ("0") in µs against frequency, the
noise-free injected delay on a second axis, and both SNRs (DESIGN §4) of that delay.

The examples only make sense in the paper's ħν mapping (their resonances, 0.988 GHz and 1.291 GHz,
are near or inside 1–2 GHz only there), so ``axionml figure snr`` forces ``physics.convention=paper`` and
the plot says so.  At 1/f_a = 1e-10 GeV⁻¹ the injected delay is of order 1e-26 s, about twenty orders
of magnitude below the radiometer σ of a GBT epoch (µs) and below the float64 resolution (~1e-17 s) of
the ~50 ms dispersion delay it rides on, so the "1" and "0" curves coincide: the figure shows what
the paper's parameters give with this noise model, and the text box gives the SNRs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from axionml.exceptions import ConfigError
from axionml.figures.style import new_figure, save_figure

#: The paper's examples, (1/f_a in GeV⁻¹, m_a in eV), left and right panel.
PAPER_EXAMPLES: tuple[tuple[float, float], ...] = ((1e-10, 1.3e-6), (1e-10, 1.7e-6))
#: Seed offset of the figure's noise realisation (added to ``cfg.seed``).
FIGURE_SEED_KEY = 20_250


def simulate_example(ctx, inv_fa_gev: float, m_a_ev: float, seed: int) -> dict[str, np.ndarray]:
    """``y1 − y``, ``y0 − y`` (epoch 0, s), the injected delay ``s`` (s) and its SNRs for one example."""
    freqs = ctx.signal.freqs_hz
    signal = np.asarray(ctx.signal.physics.delay(freqs, m_a_ev, inv_fa_gev,
                                                 channel_width_hz=ctx.signal.channel_width_hz), dtype=float)
    n_epochs = 2 if not ctx.simulator.needs_denoise else max(2, int(ctx.spec.epochs_per_block))
    curves = {}
    for name, injected in (("y1", np.tile(signal, (n_epochs, 1))), ("y0", np.zeros((n_epochs, freqs.size)))):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(FIGURE_SEED_KEY,)))
        block = ctx.simulator.simulate_block(injected, rng)
        curves[name] = np.asarray(ctx.denoiser.denoise(block, ctx.pulsar).residual_s, dtype=float)[0]
    return {"freqs_hz": freqs, "y1_minus_y_s": curves["y1"], "y0_minus_y_s": curves["y0"], "signal_s": signal,
            "snr_peak": float(ctx.signal.snr_peak(signal)), "snr_matched": float(ctx.signal.snr_matched(signal)),
            "resonance_hz": float(ctx.signal.physics.resonance_frequency_hz(m_a_ev))}


def make_figure(ctx, seed: int):
    """The two-panel figure (matplotlib Figure).

    Parameters
    ----------
    ctx
        The simulation context of :func:`axionml.data.build.build_context` (simulator, denoiser,
        pulsar, signal model), built in the paper convention.
    seed
        Seed of the noise realisation.
    """
    if ctx.signal.convention != "paper":
        raise ConfigError("physics.convention", f"got {ctx.signal.convention!r}", "'paper' (the snr figure's examples)")
    fig = new_figure(12.0, 4.6)
    axes = fig.subplots(1, len(PAPER_EXAMPLES), sharey=True)
    sigma_med_us = float(np.median(ctx.signal.sigma_s)) * 1e6
    for ax, (inv_fa, m_a) in zip(np.atleast_1d(axes), PAPER_EXAMPLES):
        ex = simulate_example(ctx, inv_fa, m_a, seed)
        f_ghz = ex["freqs_hz"] / 1e9
        ax.plot(f_ghz, ex["y1_minus_y_s"] * 1e6, ".", ms=2.5, color="tab:red", label="1: $y_1 - y$")
        ax.plot(f_ghz, ex["y0_minus_y_s"] * 1e6, ".", ms=2.5, color="tab:blue", alpha=0.6, label="0: $y_0 - y$")
        ax.set_xlabel("frequency $\\nu$ [GHz]")
        ax.set_title(f"$(f_a^{{-1}}, m_a)$ = ({_sci(inv_fa)} GeV$^{{-1}}$, {_sci(m_a)} eV)", fontsize=10)
        twin = ax.twinx()
        twin.plot(f_ghz, ex["signal_s"], "-", lw=1.0, color="k", label="injected $\\Delta t_a$ (right axis)")
        twin.set_ylabel("injected axion delay $\\Delta t_a$ [s]")
        res_ghz = ex["resonance_hz"] / 1e9
        where = "inside" if f_ghz[0] <= res_ghz <= f_ghz[-1] else "outside"
        same = np.max(np.abs(ex["y1_minus_y_s"] - ex["y0_minus_y_s"])) < 1e-3 * sigma_med_us * 1e-6
        note = "\n1 and 0 coincide: $\\Delta t_a \\ll \\sigma$" if same else ""
        ax.text(0.02, 0.97, f"peak SNR = {ex['snr_peak']:.2e}\nmatched SNR = {ex['snr_matched']:.2e}\n"
                f"resonance {res_ghz:.4f} GHz ({where} the band){note}", transform=ax.transAxes, fontsize=8,
                va="top", bbox={"boxstyle": "round", "fc": "white", "alpha": 0.85})
        handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize=8,
                  markerscale=3, frameon=False)
    np.atleast_1d(axes)[0].set_ylabel("residual delay [µs]")
    fig.suptitle(f"Axion signal vs. noise — physics.convention=paper (forced, E = ħν); simulator "
                 f"{ctx.simulator.name}, denoise {type(ctx.denoiser).__name__}, median σ = {sigma_med_us:.2f} µs",
                 fontsize=10)
    return fig


def _sci(value: float) -> str:
    """``1.3e-06`` → ``$1.3\\times10^{-6}$`` (``1e-10`` → ``$10^{-10}$``)."""
    mantissa, exponent = f"{value:.1e}".split("e")
    power = f"10^{{{int(exponent)}}}"
    return f"${power}$" if mantissa == "1.0" else f"${mantissa}\\times{power}$"


def plot_snr(ctx, seed: int, folder: str | Path) -> Path:
    """Write ``<folder>/snr.png`` (:func:`make_figure`) and return its path."""
    return save_figure(make_figure(ctx, seed), folder, "snr")
