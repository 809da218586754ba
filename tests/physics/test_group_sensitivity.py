"""The sensitivity scan with the group delay: the candidate shortcut is exact, the optical depth at the boundary."""

import numpy as np
import pytest

from axionml.physics import ChannelGrid, PhysicsSettings, SensitivityStudy, max_delay_over_band
from axionml.physics.group_sensitivity import max_optical_depth_over_band
from axionml.physics.sensitivity import Scenario

GRID = ChannelGrid(1e9, 2e9, 1e6)
MASSES = np.concatenate([np.geomspace(1e-7, 1e-3, 7), np.geomspace(8.5e-6, 1.6e-5, 23)])


@pytest.mark.parametrize("alignment", ["worst", "grid"])
def test_group_candidates_equal_the_full_scan(alignment):
    physics = PhysicsSettings()
    scan = max_delay_over_band(MASSES, GRID, physics, alignment=alignment, method="scan", chunk_channels=300)
    fast = max_delay_over_band(MASSES, GRID, physics, alignment=alignment, method="candidates")
    np.testing.assert_allclose(fast, scan, rtol=1e-12)


def test_group_reaches_lower_couplings_than_the_paper_at_the_resonance_and_the_same_far_away():
    study = SensitivityStudy(scenarios=[Scenario("current", 1e-8, 1e9, 2e9, 1e6)], method="candidates")
    group, = study.run(PhysicsSettings(), MASSES)
    paper, = study.run(PhysicsSettings(delay="paper"), MASSES)
    ratio = group.inv_fa_min_gev / paper.inv_fa_min_gev
    resonant = (MASSES > 8.4e-6) & (MASSES < 1.6e-5)
    assert np.all(ratio[resonant] < 0.5)
    assert np.all(np.abs(ratio[MASSES < 1e-6] - 1) < 0.05)


def test_optical_depth_at_the_boundary_grows_as_the_coupling_squared():
    physics = PhysicsSettings()
    m = np.array([1.1e-5])
    one = max_optical_depth_over_band(m, GRID, physics, 1e-3)
    assert max_optical_depth_over_band(m, GRID, physics, 2e-3) == pytest.approx(4 * one, rel=1e-12, abs=0)
    assert max_optical_depth_over_band(np.array([1e-3]), GRID, physics, 1e-3) < 1e-300   # line far outside the band
