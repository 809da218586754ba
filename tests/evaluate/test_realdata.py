"""Real known-null curves: epoch binning on synthetic TOAs (fast) and PINT's B1855+09 example (slow)."""

from __future__ import annotations

import numpy as np
import pytest

from axionml.evaluate.realdata import RealDataSpec, bin_epochs, whiteness
from axionml.exceptions import ConfigError, DataFileError


def test_bin_epochs_weighted_means_offsets_and_imputation():
    spec = RealDataSpec(first_centre_hz=1.0e9, channel_width_hz=1.0e7, n_chan=4, min_coverage=0.7)
    # epoch A (MJD 100): channels 0..3, channel 1 twice (weights 1 and 3); epoch B (MJD 200): channels 0,1,2
    # epoch C (MJD 300): only channel 0 -> dropped (coverage 1/4 < 0.7)
    freq = np.array([1.0e9, 1.01e9, 1.0101e9, 1.02e9, 1.03e9, 1.0e9, 1.01e9, 1.02e9, 1.0e9])
    mjd = np.array([100.0, 100.01, 100.02, 100.03, 100.04, 200.0, 200.01, 200.02, 300.0])
    sigma = np.array([1.0, 1.0, 1 / np.sqrt(3), 1.0, 1.0, 2.0, 2.0, 2.0, 1.0]) * 1e-6
    offset_a, offset_b = 5e-6, -3e-6  # achromatic per-epoch offsets (clock/ephemeris) must vanish
    resid = np.array([1.0, 2.0, 6.0, 0.0, -1.0, 1.0, -1.0, 0.0, 9.0]) * 1e-6
    resid[:5] += offset_a
    resid[5:8] += offset_b
    x, sig, epochs, n_imputed = bin_epochs(resid, sigma, freq, mjd, spec)
    assert x.shape == (2, 4) and n_imputed == 1 and np.allclose(epochs, [100.02, 200.01])
    # epoch A channel 1: weighted mean (2*1 + 6*3)/4 = 5, sigma 1/sqrt(1+3) = 0.5
    assert sig[0, 1] == pytest.approx(0.5e-6)
    means_a = np.array([1.0, 5.0, 0.0, -1.0])
    weights_a = np.array([1.0, 4.0, 1.0, 1.0])
    centred = means_a - np.sum(weights_a * means_a) / weights_a.sum()
    assert np.allclose(x[0], centred / np.array([1.0, 0.5, 1.0, 1.0]), atol=1e-5)
    # epoch B: channel 3 missing -> x = 0, sigma = that channel's median over covered epochs (1e-6)
    assert x[1, 3] == 0.0 and sig[1, 3] == pytest.approx(1e-6)
    assert np.allclose(x[1, :3], np.array([1.0, -1.0, 0.0]) / 2.0, atol=1e-5)


def test_spec_validation_and_grid_overrides():
    with pytest.raises(ConfigError):
        RealDataSpec(n_chan=1)
    with pytest.raises(ConfigError):
        RealDataSpec(min_coverage=0.0)
    spec = RealDataSpec()
    assert spec.freqs_hz[0] == pytest.approx(1.162e9) and spec.freqs_hz[-1] == pytest.approx(1.7495e9)
    from axionml.simulate.observation import Observation

    kwargs = {o.split("=")[0].split(".")[1]: float(o.split("=")[1]) for o in spec.observation_overrides()}
    kwargs["channels_per_tile"] = int(kwargs["channels_per_tile"])
    assert np.allclose(Observation(**kwargs).freqs_hz, spec.freqs_hz, rtol=0, atol=1.0)
    with pytest.raises(DataFileError):
        RealDataSpec(par="/nonexistent.par").paths()


def test_whiteness_of_white_noise():
    w = whiteness(np.random.default_rng(0).normal(size=(200, 48)))
    assert abs(w["var"] - 1) < 0.05 and abs(w["lag1_corr"]) < 0.03 and w["ks_pvalue_vs_normal"] > 1e-3


@pytest.mark.slow
def test_b1855_known_null_curves():
    from axionml.evaluate.realdata import build_real_curves

    curves = build_real_curves(RealDataSpec())
    assert len(curves) >= 20 and curves.n_chan == 48
    assert np.all(curves.label == 0) and np.all(np.isfinite(curves.x))
    w = whiteness(curves.x)
    assert 0.5 < w["var"] < 2.0
