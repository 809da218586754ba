"""Axion-signal injection: where the resonance goes and how large the injected delay is (DESIGN §4).

:class:`SignalModel` ties the physics (:class:`axionml.physics.PhysicsSettings`) to one channel grid
and its per-channel noise σ.  It draws axion masses whose resonance lies inside the band, at least
``edge_margin_channels`` channels from either edge, uniformly in channel position *including the
sub-channel offset* (uniform in resonance frequency), computes the delay template for
1/f_a = 1 GeV⁻¹ and rescales it to a target SNR, returning the coupling that produces it.

Because the delay is quadratic in the coupling (Δt ∝ g² ∝ (1/f_a)², DESIGN §2), a template
``s₁(ν)`` computed at 1/f_a = 1 GeV⁻¹ scales as ``s(ν) = (1/f_a)² · s₁(ν)``; the SNR is linear in
``s``, so scaling to a target SNR ρ is ``s = (ρ/ρ₁) s₁`` with ``1/f_a = sqrt(ρ/ρ₁)`` GeV⁻¹.

SNR definitions (DESIGN §4), for a signal ``s_k`` in channel ``k`` with noise ``σ_k``:

* ``peak``: ``max_k |s_k| / σ_k`` — the paper's "ratio between the signal peak and the background noise";
* ``matched``: ``sqrt(Σ_k (s_k/σ_k)²)`` — the optimal (matched-filter) SNR that bounds any detector.

The evaluation's Bayes-optimal detector reuses this class for its template bank
(:meth:`SignalModel.mass_grid_ev` + :meth:`SignalModel.template_s`; with the group delay also
:meth:`SignalModel.edge_mass_grid_ev`).  With ``physics.delay=group`` (default) a template is the
channel-mean group delay on this grid (:mod:`axionml.physics.group_delay`);
:meth:`SignalModel.fine_template_s` gives it per fine frequency for the waterfall level.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from axionml.exceptions import ConfigError, require_choice, require_int
from axionml.physics.delay import mass_for_resonance_ev, resonance_frequency_hz

#: Names of the SNR definitions.
SNR_DEFINITIONS = ("peak", "matched")


def snr_peak(signal_s: np.ndarray, sigma_s: np.ndarray) -> np.ndarray:
    """Peak SNR ``max_k |s_k|/σ_k`` over the last axis (DESIGN §4).

    Parameters
    ----------
    signal_s
        Noise-free signal delay in seconds, shape ``(..., n_chan)``.
    sigma_s
        Per-channel 1σ noise in seconds, broadcastable to ``signal_s``.
    """
    return np.max(np.abs(np.asarray(signal_s) / np.asarray(sigma_s)), axis=-1)


def snr_matched(signal_s: np.ndarray, sigma_s: np.ndarray) -> np.ndarray:
    """Matched-filter SNR ``sqrt(Σ_k (s_k/σ_k)²)`` over the last axis (DESIGN §4)."""
    return np.sqrt(np.sum((np.asarray(signal_s) / np.asarray(sigma_s)) ** 2, axis=-1))


def snr_function(definition: str) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """The SNR function for ``definition`` (``"peak"`` | ``"matched"``)."""
    require_choice("data.snr_definition", definition, SNR_DEFINITIONS)
    return snr_peak if definition == "peak" else snr_matched


@dataclass
class SignalModel:
    """The axion signal on one channel grid at one noise level.

    Parameters
    ----------
    physics
        Physics settings (``hydra.utils.instantiate(cfg.physics)``): convention, shape, channel
        response, ρ_a, D, ν₁; its ``delay(freqs_hz, m_a_ev, inv_fa_gev, channel_width_hz)`` gives Δt in s.
    freqs_hz
        Channel centre frequencies in Hz, shape ``(n_chan,)``, ascending and evenly spaced.
    sigma_s
        Per-channel 1σ timing noise in seconds, shape ``(n_chan,)`` (the radiometer σ).
    edge_margin_channels
        The resonance is kept at least this many channel widths inside either band edge.
    nuisance_basis
        Orthonormal rows ``(q, n_chan)`` in whitened channel space that the timing fit removes from a
        persistent signal (:attr:`axionml.data.curves.CurveSet.nuisance_basis`), or ``None``:
        :meth:`project` gives what a curve set's ``x`` carries of a whitened signal.
    """

    physics: object
    freqs_hz: np.ndarray
    sigma_s: np.ndarray
    edge_margin_channels: float = 2.0
    nuisance_basis: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.freqs_hz = np.asarray(self.freqs_hz, dtype=np.float64)
        self.sigma_s = np.asarray(self.sigma_s, dtype=np.float64)
        f = self.freqs_hz
        if f.ndim != 1 or f.size < 2 or not np.all(np.isfinite(f)) or np.any(np.diff(f) <= 0):
            raise ConfigError("freqs_hz", f"shape {f.shape}, not finite and strictly ascending",
                              "ascending channel centres in Hz, at least 2")
        widths = np.diff(f)
        if not np.allclose(widths, widths[0], rtol=1e-6, atol=0):
            raise ConfigError("freqs_hz", "channels are not evenly spaced", "a uniform channel grid")
        if self.sigma_s.shape != f.shape or not np.all(np.isfinite(self.sigma_s)) or np.any(self.sigma_s <= 0):
            raise ConfigError("sigma_s", f"shape {self.sigma_s.shape} or non-positive/non-finite values",
                              f"({f.size},) finite values > 0 s")
        margin = float(self.edge_margin_channels)
        if not (np.isfinite(margin) and margin >= 0 and 2 * margin < f.size):
            raise ConfigError("data.edge_margin_channels", f"got {self.edge_margin_channels!r}",
                              f"0 <= margin < {f.size / 2} (half the number of channels)")
        for attr in ("convention", "delay"):
            if not hasattr(self.physics, attr):
                raise ConfigError("physics", f"{type(self.physics).__name__} has no {attr!r}",
                                  "axionml.physics.PhysicsSettings")
        if self.nuisance_basis is not None:
            self.nuisance_basis = np.asarray(self.nuisance_basis, dtype=np.float64)
            if self.nuisance_basis.ndim != 2 or self.nuisance_basis.shape[1] != f.size:
                raise ConfigError("nuisance_basis", f"shape {self.nuisance_basis.shape}", f"(q, {f.size})")

    def project(self, white: np.ndarray) -> np.ndarray:
        """Whitened signals ``(..., n_chan)`` as the timing fit leaves them: ``P_⊥ white`` (unchanged without a
        basis)."""
        white = np.asarray(white, dtype=np.float64)
        basis = self.nuisance_basis
        if basis is None or basis.shape[0] == 0:
            return white
        return white - (white @ basis.T) @ basis

    # ------------------------------------------------------------------ grid
    @property
    def n_chan(self) -> int:
        return int(self.freqs_hz.size)

    @property
    def channel_width_hz(self) -> float:
        """Channel width in Hz (grid spacing)."""
        return float(self.freqs_hz[1] - self.freqs_hz[0])

    @property
    def convention(self) -> str:
        return str(self.physics.convention)

    def resonance_range_hz(self) -> tuple[float, float]:
        """Allowed resonance frequencies ``[ν_lo, ν_hi]`` in Hz: band edges moved in by the margin."""
        half = 0.5 * self.channel_width_hz
        inset = self.edge_margin_channels * self.channel_width_hz
        return float(self.freqs_hz[0] - half + inset), float(self.freqs_hz[-1] + half - inset)

    def mass_range_ev(self) -> tuple[float, float]:
        """Masses (eV) whose resonance lies inside :meth:`resonance_range_hz`, in this convention."""
        lo, hi = self.resonance_range_hz()
        m = np.asarray(mass_for_resonance_ev(np.array([lo, hi]), self.convention), dtype=float)
        return float(m.min()), float(m.max())

    def resonance_channel(self, m_a_ev: np.ndarray) -> np.ndarray:
        """Fractional channel position of the resonance (0 = centre of the first channel)."""
        nu = np.asarray(resonance_frequency_hz(np.asarray(m_a_ev, dtype=float), self.convention), dtype=float)
        return (nu - self.freqs_hz[0]) / self.channel_width_hz

    def sample_mass_ev(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` masses (eV) with the resonance uniform in frequency over :meth:`resonance_range_hz`.

        Uniform in frequency on an evenly spaced grid is uniform in channel position including the
        sub-channel offset (DESIGN §4).
        """
        lo, hi = self.resonance_range_hz()
        nu = rng.uniform(lo, hi, size=int(n))
        return np.asarray(mass_for_resonance_ev(nu, self.convention), dtype=float)

    def mass_grid_ev(self, n_positions: int) -> np.ndarray:
        """``n_positions`` masses (eV) whose resonances are evenly spaced over :meth:`resonance_range_hz`
        (a template bank; e.g. 8 positions per channel resolves the sub-channel offset)."""
        require_int("n_positions", n_positions, ge=1)
        lo, hi = self.resonance_range_hz()
        nu = lo + (np.arange(n_positions) + 0.5) * (hi - lo) / n_positions
        return np.asarray(mass_for_resonance_ev(nu, self.convention), dtype=float)

    def edge_mass_grid_ev(self, n_each_side: int = 4, step_sigma: float = 0.25) -> np.ndarray:
        """Extra bank masses (eV) for the group delay: the smeared line at every channel edge ± k·step·σ_β·ν.

        With ``physics.delay=group`` the template changes fastest while the velocity-smeared line
        (width σ_β·ν) crosses a channel edge; a grid uniform in channel position covers that poorly
        on wide channels (fitting factor min 0.73 with 64 masses per 10 MHz channel).  Empty for the
        paper's delay.  Only masses inside :meth:`resonance_range_hz` are returned.
        """
        if not getattr(self.physics, "is_group", False):
            return np.zeros(0)
        lo, hi = self.resonance_range_hz()
        edges = self.freqs_hz[0] - 0.5 * self.channel_width_hz + self.channel_width_hz * np.arange(self.n_chan + 1)
        steps = np.arange(-int(n_each_side), int(n_each_side) + 1) * float(step_sigma)
        line = edges[:, None] * (1 + steps[None, :] * self.physics.velocity.sigma_beta)
        nu_r = (line * (1 - self.physics.beta0())).ravel()    # the rest-frame resonance of a line seen there
        nu_r = nu_r[(nu_r > lo) & (nu_r < hi)]
        return np.asarray(mass_for_resonance_ev(nu_r, self.convention), dtype=float) if nu_r.size else np.zeros(0)

    # ------------------------------------------------------------------ templates
    def template_s(self, m_a_ev: np.ndarray | float) -> np.ndarray:
        """Axion delay Δt(ν_k) in seconds for 1/f_a = 1 GeV⁻¹, shape ``(n_m, n_chan)``.

        DESIGN §2: Δt(ν) = (D/c)·(3ρ_a g²/4)·[R(E(ν)) − R(E(ν₁))], g = α/(8π f_a), evaluated by
        ``physics.delay`` with this grid's channel width (used by the ``average`` channel response).
        """
        m = np.atleast_1d(np.asarray(m_a_ev, dtype=float))
        if m.ndim != 1 or not np.all(np.isfinite(m)) or np.any(m <= 0):
            raise ConfigError("m_a_ev", "non-finite, non-positive or not 1-D", "finite masses > 0 eV")
        delay = self.physics.delay(self.freqs_hz[None, :], m[:, None], 1.0,
                                   channel_width_hz=self.channel_width_hz)
        delay = np.asarray(delay, dtype=np.float64)
        if delay.shape != (m.size, self.n_chan) or not np.all(np.isfinite(delay)):
            raise ConfigError("physics", f"delay template of shape {delay.shape} or non-finite",
                              f"finite delays of shape ({m.size}, {self.n_chan})")
        return delay

    def fine_template_s(self, m_a_ev: np.ndarray | float, n_fine: int) -> np.ndarray:
        """Group delay of ``n_fine`` equal sub-channels of every channel, 1/f_a = 1 GeV⁻¹, ``(n_m, n_chan, n_fine)`` s.

        Each sub-channel's value is its own channel mean; they are offset so that their mean over a
        channel is exactly :meth:`template_s` (the reference ν1 term of the whole channel).  What a
        simulation that delays each fine frequency by its own amount needs (the waterfall level).
        """
        require_int("n_fine", n_fine, ge=1)
        if not getattr(self.physics, "is_group", False):
            raise ConfigError("physics.delay", f"{getattr(self.physics, 'delay_model', 'paper')!r} has no "
                              "structure inside a channel here", "physics.delay=group")
        m = np.atleast_1d(np.asarray(m_a_ev, dtype=float))
        sub = self.channel_width_hz / n_fine
        offsets = (np.arange(n_fine) + 0.5) * sub - 0.5 * self.channel_width_hz
        freqs = (self.freqs_hz[:, None] + offsets[None, :]).ravel()
        raw = np.asarray(self.physics.delay(freqs[None, :], m[:, None], 1.0, channel_width_hz=sub), dtype=np.float64)
        raw = raw.reshape(m.size, self.n_chan, n_fine)
        whole = self.template_s(m)
        # the sub-channel means average to the channel mean; only the reference term (a constant) differs
        shift = np.mean(whole - raw.mean(axis=2), axis=1)
        return raw + shift[:, None, None]

    def snr(self, signal_s: np.ndarray, definition: str) -> np.ndarray:
        """SNR of ``signal_s`` (s, ``(..., n_chan)``) against :attr:`sigma_s` by ``definition``."""
        return snr_function(definition)(signal_s, self.sigma_s)

    def snr_peak(self, signal_s: np.ndarray) -> np.ndarray:
        """Peak SNR ``max_k |s_k|/σ_k`` of ``signal_s`` (s) on this grid."""
        return snr_peak(signal_s, self.sigma_s)

    def snr_matched(self, signal_s: np.ndarray) -> np.ndarray:
        """Matched SNR ``sqrt(Σ_k (s_k/σ_k)²)`` of ``signal_s`` (s) on this grid."""
        return snr_matched(signal_s, self.sigma_s)

    def scale_to_snr(self, template_s: np.ndarray, snr: np.ndarray | float,
                     definition: str) -> tuple[np.ndarray, np.ndarray]:
        """Rescale 1/f_a = 1 GeV⁻¹ templates to target SNRs.

        Parameters
        ----------
        template_s
            Templates from :meth:`template_s`, shape ``(n, n_chan)`` (seconds).
        snr
            Target SNR per template, shape ``(n,)`` or scalar, > 0.
        definition
            ``"peak"`` or ``"matched"``.

        Returns
        -------
        signal_s : np.ndarray
            Scaled delays (s), shape ``(n, n_chan)``, whose SNR by ``definition`` equals ``snr``.
        inv_fa_gev : np.ndarray
            The coupling that produces them, ``sqrt(ρ/ρ₁)`` GeV⁻¹ since Δt ∝ (1/f_a)², shape ``(n,)``.
        """
        t = np.atleast_2d(np.asarray(template_s, dtype=np.float64))
        target = np.broadcast_to(np.asarray(snr, dtype=np.float64), (t.shape[0],))
        if not np.all(np.isfinite(target)) or np.any(target <= 0):
            raise ConfigError("snr", "non-finite or non-positive target SNR", "finite values > 0")
        unit_snr = self.snr(t, definition)
        if np.any(unit_snr <= 0) or not np.all(np.isfinite(unit_snr)):
            raise ConfigError("template_s", "a template with zero or non-finite SNR", "a non-zero finite template")
        scale = target / unit_snr
        return t * scale[:, None], np.sqrt(scale)

    def inject(self, n: int, snr: np.ndarray, definition: str,
               rng: np.random.Generator) -> dict[str, np.ndarray]:
        """Draw ``n`` masses and scale their templates to ``snr``; all injection parameters.

        Returns a dict with ``signal_s`` (n, n_chan) s, ``m_a_ev``, ``inv_fa_gev``, ``snr_peak``,
        ``snr_matched`` (each (n,)).
        """
        m = self.sample_mass_ev(n, rng)
        signal, inv_fa = self.scale_to_snr(self.template_s(m), snr, definition)
        return {"signal_s": signal, "m_a_ev": m, "inv_fa_gev": inv_fa,
                "snr_peak": self.snr_peak(signal), "snr_matched": self.snr_matched(signal)}
