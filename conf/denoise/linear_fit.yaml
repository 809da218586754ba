# The timing fit as a linear GLS in numpy (axionml.denoise.linear_fit.LinearFitDenoiser), the
# analytic level's default: subtract k_DM·DM/ν², then remove the offset, the fitted spin/DM terms and
# the power-law red noise exactly as PINT's fit would (same columns, same prior), so the analytic level
# loses the same part of a signal as the toa/waterfall levels.  No PINT import.
_target_: axionml.denoise.linear_fit.LinearFitDenoiser
fit_params: [F0, DM]               # fitted besides the offset; any of F0 F1 DM
dmx: false                         # one DM offset per epoch (DMX); replaces DM (then fit_params=[F0])
fd_terms: 0                        # profile-evolution terms FD1..FDn, delay Σ FD_j ln(ν/1 GHz)^j
red_noise: true                    # fit the red-noise Fourier terms (their prior: the values below)
fit_noise: false                   # refit TNREDAMP/TNREDGAM per block (bounded); false = keep the values below
red_noise_log10_amplitude: ${noise.log10_amplitude}   # the prior the PINT levels fit
red_noise_spectral_index: ${noise.spectral_index}
red_noise_n_harmonics: ${noise.n_harmonics}
dispersion_constant: auto          # k_DM of the reference delay: auto (block.truth) | physical | pint
