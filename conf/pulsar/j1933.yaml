# PSR J1933−6211 (paper §3).  flux_mjy / spectral_index are this project's assumptions (2.3 mJy at
# 1.4 GHz, α = −1.6, typical of millisecond pulsars); the paper gives only P and DM.
_target_: axionml.simulate.pulsar.Pulsar
name: J1933-6211
period_s: 3.543e-3
dm_pc_cm3: 11.520
flux_mjy: 2.3
ref_freq_hz: 1.4e9
spectral_index: -1.6
profile: gaussian          # gaussian | psrsigsim:J1713+0747 | /path/to/profile.npy
duty_cycle: 0.05           # Gaussian FWHM as a fraction of the period
peak_phase: 0.5
ra: "19:33:32.4267"
dec: "-62:11:46.876"
pepoch_mjd: 55000.0
f1_hz_s: 0.0
