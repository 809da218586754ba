"""Thinning the peak figure's curves to its pixel columns: same points and values as the full grid."""

from dataclasses import replace

import numpy as np
import pytest

from axionml.figures.decimate import evaluate_where_drawn, m4_indices, pixel_columns
from axionml.figures.peak import PeakFigure
from axionml.physics import PhysicsSettings, plasma_delay


def test_m4_keeps_first_last_min_and_max_of_every_column():
    x = np.arange(1, 1001, dtype=float)
    y = np.sin(x / 7.0)
    keep = m4_indices(x, y, columns=10)
    assert keep[0] == 0 and keep[-1] == 999 and np.all(np.diff(keep) > 0)
    for c in range(10):
        block = slice(100 * c, 100 * (c + 1))
        kept = keep[(keep >= 100 * c) & (keep < 100 * (c + 1))]
        assert y[kept].min() == y[block].min() and y[kept].max() == y[block].max()
        assert 100 * c in kept and 100 * c + 99 in kept
    assert len(keep) <= 40


@pytest.mark.parametrize("physics", [PhysicsSettings(), PhysicsSettings(delay_model="paper"),
                                     PhysicsSettings(convention="paper")])
def test_peak_curves_evaluated_where_drawn_equal_the_thinned_full_grid(physics):
    settings = PeakFigure(resolution_hz=2e6)     # 50k points: the same code path, a twentieth of the work
    freqs = settings.grid().centres_hz()
    columns = pixel_columns(11.0, 150)
    width = settings.resolution_hz if (physics.is_group or physics.channel_response == "average") else None
    curves = [lambda f: physics.delay(f, settings.m_a_ev, 1.0, channel_width_hz=width),
              lambda f: replace(physics, delay_model="paper").delay(f, settings.m_a_ev, 1.0, channel_width_hz=width),
              lambda f: plasma_delay(f, 11.52, ref_freq_hz=physics.ref_freq_hz)]
    for curve in curves:
        full = np.abs(curve(freqs))
        expected = m4_indices(freqs, full, columns, log_x=True)
        keep, values = evaluate_where_drawn(freqs, lambda f, curve=curve: np.abs(curve(f)), columns,
                                            log_x=True)
        np.testing.assert_array_equal(keep, expected)
        np.testing.assert_array_equal(values, full[expected])
        assert values.max() == full.max() and values[values > 0].min() == full[full > 0].min()


def test_a_narrow_feature_between_column_edges_is_found_when_the_coarse_curve_turns():
    x = np.linspace(1.0, 2.0, 100_001)
    bump = lambda v: 1.0 / (1e-8 + (v - 1.5) ** 2)   # noqa: E731  (narrower than a column)
    keep, values = evaluate_where_drawn(x, bump, columns=100)
    assert values.max() == bump(x).max()
