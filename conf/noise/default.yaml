# Radiometer (thermal white) noise + intrinsic achromatic red timing noise (PINT PLRedNoise convention).
# log10 A = -13, γ = 3, 30 harmonics: over a 64-epoch block (14-day cadence, T ≈ 2.4 yr) the red
# noise has rms ≈ 0.8 µs per epoch, ~4× the epoch-averaged radiometer error (≈ 0.2 µs from 640
# channels of ≈ 5 µs each), so it is clearly visible yet well constrained by a GLS fit; γ = 3 is a
# typical spin-noise index (Shannon & Cordes 2010) and keeps most power in the lowest harmonics.
_target_: axionml.simulate.rednoise.NoiseModel
radiometer: true
radiometer_scale: 1.0      # multiplier of the radiometer-equation noise (>= 0)
red_noise: true
log10_amplitude: -13.0     # TNREDAMP
spectral_index: 3.0        # TNREDGAM
n_harmonics: 30            # TNREDC
