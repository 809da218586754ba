"""The tables of docs/group_delay.md: sensitivity boundary group vs paper, optical depth (a measurement, not a speed
claim).

    PYTHONPATH=src OMP_NUM_THREADS=1 python benchmarks/group_delay_tables.py
"""

from __future__ import annotations

import numpy as np

from axionml.physics import PhysicsSettings, Scenario, SensitivityStudy
from axionml.physics.group_sensitivity import max_optical_depth_over_band
from axionml.physics.units import energy_per_hz_ev_s

SCENARIOS = [Scenario("1e-8 s, 1-2 GHz", 1e-8, 1e9, 2e9, 1e5), Scenario("1e-19 s, 1-116 GHz", 1e-19, 1e9, 1.16e11, 1e5)]


def boundary_table() -> None:
    print("| convention | scenario | min 1/f_a group [GeV^-1] | min 1/f_a paper [GeV^-1] | factor paper/group at the "
          "resonance | group/paper over resonant masses (min-max) | optical depth at group boundary (median, max) "
          "| optical depth at paper boundary (median) |")
    print("|---|---|---|---|---|---|---|---|")
    for convention in ("physical", "paper"):
        slope = energy_per_hz_ev_s(convention)
        for sc in SCENARIOS:
            study = SensitivityStudy(scenarios=[sc], m_a_min_ev=2 * sc.band_low_hz * slope * 1.02,
                                     m_a_max_ev=2 * sc.band_high_hz * slope * 0.98, n_masses=200, method="candidates")
            (g,) = study.run(PhysicsSettings(convention=convention))
            (p,) = study.run(PhysicsSettings(convention=convention, delay="paper"))
            ratio = g.inv_fa_min_gev / p.inv_fa_min_gev
            print(f"| {convention} | {sc.name} | {g.inv_fa_min_gev.min():.4g} | {p.inv_fa_min_gev.min():.4g} | "
                  f"{p.inv_fa_min_gev.min() / g.inv_fa_min_gev.min():.3g} | {ratio.min():.3g}-{ratio.max():.3g} | "
                  f"{np.median(g.optical_depth_at_boundary):.3g}, {g.optical_depth_at_boundary.max():.3g} | "
                  f"{np.median(p.optical_depth_at_boundary):.3g} |")


def optical_depth_at_one_microsecond() -> None:
    """The coupling whose largest channel delay (640 channels of 1.5625 MHz) is 1 µs, and the line's optical depth."""
    from axionml.data.injection import SignalModel
    from axionml.physics.sensitivity import ChannelGrid
    from axionml.simulate.observation import Observation

    obs = Observation()
    physics = PhysicsSettings()
    model = SignalModel(physics, obs.freqs_hz, np.ones(obs.n_chan))
    masses = model.sample_mass_ev(200, np.random.default_rng(0))
    peak = np.max(np.abs(model.template_s(masses)), axis=1)          # at 1/f_a = 1 GeV^-1
    inv_fa = np.sqrt(1e-6 / peak)
    grid = ChannelGrid(obs.freqs_hz[0] - model.channel_width_hz / 2, obs.freqs_hz[-1] + model.channel_width_hz / 2,
                       model.channel_width_hz)
    tau = max_optical_depth_over_band(masses, grid, physics, inv_fa)
    print(f"\n1 µs largest channel delay on 640 x 1.5625 MHz: 1/f_a {np.median(inv_fa):.3g} GeV^-1 (median), "
          f"optical depth median {np.median(tau):.3g}, range {tau.min():.3g}-{tau.max():.3g} e-folds")


if __name__ == "__main__":
    boundary_table()
    optical_depth_at_one_microsecond()
