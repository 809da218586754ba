# Fidelity level `waterfall` (DESIGN §5): PsrSigSim fold-mode filterbanks per 50 MHz tile, ISM
# dispersion, GBT radiometer noise calibrated to the radiometer equation, red noise as a common
# per-epoch shift, extra per-channel (axion) delay; every channel timed by template fitting.
# Its default denoiser is the PINT red-noise GLS fit.
defaults:
  - /denoise@_global_.denoise: pint_gls
_target_: axionml.simulate.waterfall.WaterfallSimulator
observation: ${observation}
pulsar: ${pulsar}
noise: ${noise}
fft_friendly_bins: true    # fold into the largest 7-smooth bin count <= P·f_s (8x faster FFTs); false: floor(P·f_s)
radiometer_draw: gaussian  # gaussian (one vectorised draw per epoch) | psrsigsim (its per-tile χ² draw, rescaled)
