"""Real epoch curves beside simulated nulls and signals on the same grid, and the fitted persistent pattern."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from axionml.figures.style import new_figure, save_figure

#: Curves drawn per panel.
N_SHOWN = 4
#: Matched SNR of the simulated signal curves drawn (per epoch, before the nuisance fit).
SIGNAL_SNR = 8.0


def draw_curves(result, path: Path, template_s: np.ndarray, seed: int = 0) -> Path:
    """Four panels: real whitened epochs, simulated nulls and simulated signal epochs (``template_s``, (n_chan,) s,
    scaled to matched SNR 8) from the fitted noise model on the same masks, and the persistent pattern (µs)."""
    rng = np.random.default_rng(seed)
    curves, noise = result.curves, result.noise
    freqs_mhz = curves.freqs_hz / 1e6
    null = noise.simulate(curves, N_SHOWN, rng)
    template = np.asarray(template_s, dtype=np.float64)
    epochs = rng.integers(0, curves.n_epochs, size=N_SHOWN)
    scale = noise.scale_s(curves.sigma_s[epochs])
    unit = np.sqrt(np.sum(np.where(curves.mask[epochs], (template[None] / scale) ** 2, 0.0), axis=1))
    signal = SIGNAL_SNR * template[None] / unit[:, None]
    sig = noise.simulate(curves, N_SHOWN, rng, signal)
    fig = new_figure(10.0, 7.5)
    axes = fig.subplots(2, 2, sharex=True)
    panels = [(axes[0, 0], result.x[:N_SHOWN], curves.mask[:N_SHOWN],
               f"real epochs ({result.psr} {result.flag_value})"),
              (axes[0, 1], null["x"], null["mask"], "simulated nulls (fitted noise model, real masks)"),
              (axes[1, 0], sig["x"], sig["mask"], f"simulated signal, matched SNR {SIGNAL_SNR:g}")]
    for ax, x, mask, title in panels:
        for i in range(x.shape[0]):
            shown = np.where(mask[i], x[i], np.nan) + 5.0 * i
            ax.plot(freqs_mhz, shown, "-", lw=0.9, marker=".", ms=3)
            ax.plot(freqs_mhz[~mask[i]], np.full((~mask[i]).sum(), 5.0 * i), "x", color="0.5", ms=4)
        ax.set_title(title, fontsize=9)
        ax.set_ylabel("whitened residual x (+5 per curve)")
    ax = axes[1, 1]
    err = np.sqrt(noise.pattern_var_s2) * 1e6 if noise.pattern_var_s2 is not None else None
    ax.errorbar(freqs_mhz, noise.pattern_s * 1e6, yerr=err, fmt="o", ms=3, lw=0.8)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_title("fitted persistent per-channel pattern p_k (masked x: no data)", fontsize=9)
    ax.set_ylabel("p_k [µs]")
    for ax in axes[1]:
        ax.set_xlabel("channel centre frequency [MHz]")
    fig.tight_layout()
    return save_figure(fig, Path(path).parent, Path(path).name,
                       metadata={"Description": f"{result.psr} {result.flag_value}: real vs simulated curves"})
