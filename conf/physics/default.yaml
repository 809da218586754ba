# Axion/plasma delay physics (DESIGN §2); every value is one override away, e.g.
#   physics.convention=paper  physics.shape=signed  physics.channel_response=average
_target_: axionml.physics.PhysicsSettings
convention: physical        # physical: E = h·nu | paper: E = hbar·nu ("1 GHz ~ 6.58e-7 eV", the paper's figures)
shape: abs                  # abs: 1/|4E^2 - m_a^2| (paper) | signed: 1/(4E^2 - m_a^2) (principal value)
channel_response: sample    # sample: value at channel centre | average: mean over the channel width
rho_gev_cm3: 0.38           # local dark-matter density [GeV cm^-3]
distance_m: 2.64e+20        # line-of-sight distance D [m]
ref_freq_hz: 1.0e+9         # reference frequency nu_1 [Hz]
