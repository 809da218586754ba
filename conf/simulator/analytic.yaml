# Fidelity level `analytic` (DESIGN §5): Gaussian white residuals with the radiometer-equation
# per-channel σ, plus DM dispersion and the injected axion delay; no red noise (noise.red_noise is
# not used at this level).  Its default denoiser is the linear timing fit (the same projection as
# PINT's fit at the toa/waterfall levels); denoise=theory subtracts the theory without any fit.
defaults:
  - /denoise@_global_.denoise: linear_fit
_target_: axionml.simulate.surrogate.AnalyticSimulator
observation: ${observation}
pulsar: ${pulsar}
noise: ${noise}
