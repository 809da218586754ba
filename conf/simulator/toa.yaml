# Fidelity level `toa` (DESIGN §5): per-channel TOAs with the radiometer-equation σ plus the
# intrinsic achromatic red timing noise of `noise`, skipping the waterfall; straight into PINT.
# Its default denoiser is the PINT red-noise GLS fit.
defaults:
  - /denoise@_global_.denoise: pint_gls
_target_: axionml.simulate.surrogate.ToaSimulator
observation: ${observation}
pulsar: ${pulsar}
noise: ${noise}
