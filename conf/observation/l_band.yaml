# 1–2 GHz from 20 tiles of 50 MHz × 32 channels (640 channels of 1.5625 MHz), 1 MHz sampling, GBT.
_target_: axionml.simulate.observation.Observation
band_low_hz: 1.0e9
band_high_hz: 2.0e9
tile_width_hz: 50.0e6
channels_per_tile: 32
sample_rate_hz: 1.0e6
t_obs_s: 600.0             # one epoch's integration
telescope: GBT
aperture_m: 100.0
area_m2: 5500.0            # effective area: G = A/(2 k_B) ≈ 2.0 K/Jy (GBT)
system_temp_k: 35.0        # L-band receiver + sky
n_pol: 2
epoch_spacing_days: 14.0
epochs_per_block: 64       # epochs per red-noise realisation / PINT fit
intra_channel_smearing: true   # pulse smeared by 2 k_DM DM Δν/ν³ in each channel (enters the TOA σ)
