"""Property-based tests of the group delay: finite, quadratic in the coupling, zero at ν1, over valid inputs."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from axionml.physics.delay import axion_delay

PROPERTY_SETTINGS = settings(max_examples=60, deadline=None, derandomize=True, database=None)


def log_uniform(low: float, high: float):
    return st.floats(np.log10(low), np.log10(high)).map(lambda e: float(10.0**e))


@PROPERTY_SETTINGS
@given(st.lists(log_uniform(1e7, 1e12), min_size=1, max_size=16).map(np.array), log_uniform(1e-12, 1e-2),
       log_uniform(1e-20, 1.0), log_uniform(1e7, 1e11), st.sampled_from(["physical", "paper"]),
       st.sampled_from([None, 1e-4, 1e-2]), st.floats(0.0, 3e-3), st.floats(-3e-3, 3e-3),
       st.sampled_from(["flat", "raised_cosine"]))
def test_group_delay_is_finite_and_scales_with_the_coupling(freqs, m, inv_fa, ref, convention, rel_width, sigma,
                                                            beta0, bandpass):
    width = None if rel_width is None else rel_width * float(min(freqs.min(), ref))
    if bandpass == "raised_cosine" and (sigma == 0 or width is None):
        bandpass = "flat"
    kw = {"ref_freq_hz": ref, "convention": convention, "channel_width_hz": width, "sigma_beta": sigma,
          "beta0": beta0, "bandpass": bandpass}
    if sigma == 0:   # the unsmeared pole: keep the channels and points off it
        nu_line = m / (2 * (1 - beta0) * (6.62607015e-34 / 1.602176634e-19 if convention == "physical"
                                           else 6.62607015e-34 / 1.602176634e-19 / (2 * np.pi)))
        half = 0.5 * (width or 0.0) + 1e-6 * nu_line
        if np.any(np.abs(np.append(freqs, ref) - nu_line) <= half):
            return
    dt = axion_delay(freqs, m, inv_fa, **kw)
    assert dt.shape == freqs.shape and np.all(np.isfinite(dt))
    assert np.allclose(axion_delay(freqs, m, 2 * inv_fa, **kw), 4 * dt, rtol=1e-12, atol=0)
    assert axion_delay(np.array([ref]), m, inv_fa, **kw)[0] == 0.0
