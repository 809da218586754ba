# The (m_a, 1/f_a) sensitivity figure of the paper (§4): probeable regions and published bounds.
# The physics (convention, rho, D, nu_1, velocity) comes from the physics group; the figure draws the group
# delay and the paper's delay side by side.
_target_: axionml.physics.SensitivityStudy
_convert_: all
m_a_min_ev: 1.0e-11
m_a_max_ev: 10.0
n_masses: 200                # log-spaced masses
inv_fa_min_gev: 1.0e-18
inv_fa_max_gev: 1.0        # up to 1 GeV^-1 so the 1-2 GHz reach (~1e-3) and its optically thick region show
n_inv_fa: 181                # log-spaced 1/f_a for the time delay matrix (10 per decade)
# worst: shift the grid (< half a channel) so the resonance takes its least favourable position
#        (midway between channel centres for 'sample', on a centre for 'average'): a guaranteed reach;
# grid:  the literal channel centres nu_lo + (k + 1/2) * resolution (spiky in m_a).
alignment: worst
chunk_channels: 4096         # channels per chunk of the band scan (memory ~ n_masses * chunk * 8 B * few)
# scan: every channel of the band, chunk by chunk | candidates: only the band ends and the channels
# around the resonance (exact, as the response is monotonic on each side of it; much faster; the group
# delay's candidates cover the whole velocity-smeared line)
method: candidates
scenarios:
  current:                   # pink: SKA-like TOA precision over the L band
    name: current
    dt_min_s: 1.0e-8
    band_low_hz: 1.0e+9
    band_high_hz: 2.0e+9
    resolution_hz: 1.0e+5
    color: pink
    label: "$\\Delta t_{\\min}=10^{-8}$ s, 1–2 GHz"
  future:                    # red: optical-clock precision over a 115 GHz band (QTT), from nu_1 = 1 GHz
    name: future
    dt_min_s: 1.0e-19
    band_low_hz: 1.0e+9
    band_high_hz: 1.16e+11
    resolution_hz: 1.0e+5
    color: red
    label: "$\\Delta t_{\\min}=10^{-19}$ s, 1–116 GHz"
# AxionLimits files (shipped with axionml, or read from paths.limits_dir); fill 'above' the curve or a closed 'polygon'.
# Drawn in this order (white dwarfs first: their white fill would hide the solar core).
bounds:
# Exclusions are filled, one distinct colour each; the scenarios' projected reach is drawn as outlines.
  - {file: WhiteDwarfs.txt, label: White dwarfs, facecolor: lightsteelblue, edgecolor: black, fill: above}
  - {file: SolarCore.txt, label: Solar core, facecolor: grey, edgecolor: none, fill: above}
  - {file: NeutronStarCooling.txt, label: NS cooling, facecolor: cyan, edgecolor: none, fill: polygon}
  - {file: NeutronStarCooling_Kumamoto.txt, label: NS cooling (Kumamoto+), facecolor: gold, edgecolor: none, fill: polygon}
  - {file: SN1987A.txt, label: SN1987A, facecolor: lightgreen, edgecolor: none, fill: above}
  - {file: PlanckBAO.txt, label: Planck+BAO, facecolor: darkgreen, edgecolor: none, fill: above}
# 95% limits on 1/f_a from real data, drawn beside the bounds: limits CSV files written by `axionml realdata`
# (<PSR>_<backend>.limits.csv or combined.limits.csv), rows of the figure's physics.convention only.
overlays: []
