# Axion/plasma delay physics (DESIGN §2); every value is one override away, e.g.
#   physics.delay=paper  physics.convention=paper  physics.shape=signed  physics.channel_response=average
_target_: axionml.physics.PhysicsSettings
delay: group                # group: channel-mean group delay of the velocity-smeared line (what a channel measures)
                            # | paper: the paper's Δt = P·[R(E) − R(E1)] with shape and channel_response below
convention: physical        # physical: E = h·nu | paper: E = hbar·nu ("1 GHz ~ 6.58e-7 eV", the paper's figures)
shape: abs                  # paper delay: abs: 1/|4E^2 - m_a^2| (paper) | signed: 1/(4E^2 - m_a^2) (principal value)
channel_response: sample    # paper delay: sample: value at channel centre | average: mean over the channel width
rho_gev_cm3: 0.38           # local dark-matter density [GeV cm^-3]
distance_m: 2.64e+20        # line-of-sight distance D [m]
ref_freq_hz: 1.0e+9         # reference frequency nu_1 [Hz] (group: a channel of the same width and bandpass)
bandpass: flat              # group delay channel response: flat | raised_cosine (edges roll off over bandpass_rolloff)
bandpass_rolloff: 0.25      # raised_cosine: fraction of the channel width over which each edge falls 1 -> 0
velocity:                   # group delay: axion velocities (standard halo model)
  sigma_km_s: 156.0         # 1-D velocity dispersion [km/s]; 0: unsmeared line (infinite at the resonance)
  solar_km_s: [11.1, 232.24, 7.25]   # Sun's velocity through the halo, Galactic (U, V, W) [km/s]
  ra: "19:33:32.4267"       # line of sight for simulations (ICRS; J1933-6211, the simulated pulsar)
  dec: "-62:11:46.876"
  annual: false             # add the Earth's barycentric velocity per TOA (real data with TOA epochs)
