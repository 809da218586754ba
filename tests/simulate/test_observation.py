"""The observing grid: 1–2 GHz from 20 tiles of 32 channels, and its validation."""

from __future__ import annotations

import numpy as np
import pytest

from axionml.exceptions import ConfigError
from axionml.simulate.observation import Observation


def test_default_grid_is_the_papers_640_channels():
    obs = Observation()
    freqs = obs.freqs_hz
    assert obs.n_tiles == 20 and obs.n_chan == 640
    assert obs.channel_width_hz == pytest.approx(1.5625e6)
    assert freqs[0] == pytest.approx(1e9 + 0.78125e6) and freqs[-1] == pytest.approx(2e9 - 0.78125e6)
    assert np.all(np.diff(freqs) > 0)


def test_tiles_must_divide_the_band():
    with pytest.raises(ConfigError, match="observation.tile_width_hz"):
        Observation(tile_width_hz=300e6)


@pytest.mark.parametrize("field", ["band_low_hz", "t_obs_s", "system_temp_k"])
def test_non_positive_values_name_the_field(field):
    with pytest.raises(ConfigError, match=f"observation.{field}"):
        Observation(**{field: -1.0})


def test_out_of_band_frequencies_are_refused():
    with pytest.raises(ConfigError, match="inject.freqs"):
        Observation().check_in_band("inject.freqs", np.array([0.5e9, 1.5e9]))


@pytest.mark.parametrize("field", ["band_low_hz", "n_pol", "channels_per_tile"])
def test_booleans_are_not_numbers(field):
    with pytest.raises(ConfigError, match=f"observation\\.{field}"):
        Observation(**{field: True})
