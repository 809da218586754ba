"""Epoch cutting and masks, the nuisance projection, the fitted noise model and the masked detectors."""

from __future__ import annotations

import numpy as np
import pytest

from axionml.denoise.epoch_projection import Nuisance
from axionml.exceptions import ConfigError, DataFileError
from axionml.realdata.detect import ProjectedOptimalDetector, masked_peak_score, peak_score_threshold
from axionml.realdata.epochs import EpochCurves, EpochGrid, bin_epochs, cluster_epochs, select_toas
from axionml.realdata.noise import FittedNoise, NoiseSettings, fit_noise


def test_bin_epochs_weighted_means_and_masks():
    grid = EpochGrid(first_centre_hz=1.0e9, channel_width_hz=1.0e7, n_chan=4, min_coverage=0.7, min_epochs=1)
    # epoch A (MJD 100): channels 0..3, channel 1 twice (weights 1 and 3); epoch B: channels 0,1,2 (3 masked)
    # epoch C: only channel 0 -> dropped (coverage 1/4 < 0.7); a TOA outside the grid is ignored
    freq = np.array([1.0e9, 1.01e9, 1.0101e9, 1.02e9, 1.03e9, 1.0e9, 1.01e9, 1.02e9, 1.0e9, 2.0e9])
    mjd = np.array([100.0, 100.01, 100.02, 100.03, 100.04, 200.0, 200.01, 200.02, 300.0, 100.05])
    sigma = np.array([1.0, 1.0, 1 / np.sqrt(3), 1.0, 1.0, 2.0, 2.0, 2.0, 1.0, 1.0]) * 1e-6
    resid = np.array([1.0, 2.0, 6.0, 0.0, -1.0, 1.0, -1.0, 0.0, 9.0, 99.0]) * 1e-6
    c = bin_epochs(resid, sigma, freq, mjd, grid)
    assert c.n_epochs == 2 and np.allclose(c.mjd, [100.02, 200.01])   # off-grid TOA not counted
    assert c.mask.tolist() == [[True] * 4, [True, True, True, False]]
    assert c.resid_s[0, 1] == pytest.approx(5e-6) and c.sigma_s[0, 1] == pytest.approx(0.5e-6)
    assert c.n_toa[0].tolist() == [1, 2, 1, 1]
    assert c.resid_s[1, 3] == 0.0 and c.sigma_s[1, 3] == pytest.approx(1e-6)   # placeholder: channel median
    assert c.masked_fraction == pytest.approx(1 / 8)


def test_epochs_are_pints_clusters_a_gap_of_at_least_epoch_gap_days_in_days():
    mjd = np.array([300.0, 100.0, 100.25, 100.75, 101.0, 200.0])     # any order; ids chronological
    assert cluster_epochs(mjd, 0.5).tolist() == [3, 0, 0, 1, 1, 2]   # a gap of exactly 0.5 d starts an epoch
    assert cluster_epochs(mjd, 0.51).tolist() == [2, 0, 0, 0, 0, 1]
    assert cluster_epochs(mjd, 2 / 24).tolist() == [5, 0, 1, 2, 3, 4]     # in days: PINT's default 2 h
    assert cluster_epochs(np.zeros(0), 0.5).size == 0


def test_the_b1855_epochs_are_those_of_pints_get_clusters():
    """On every backend of B1855+09, TOAs.get_clusters (0.5 d) gives the epochs bin_epochs cuts; the old rule
    (a gap longer than 0.5 d) gives the same ones: no two TOAs of a backend are exactly 0.5 d apart."""
    import astropy.units as u
    from astropy.utils import iers
    from pint.toa import TOAs

    from axionml.realdata.backendkey import backend_keys
    from axionml.realdata.toas import example_paths

    with iers.conf.set_temp("auto_download", False):
        toas = TOAs(str(example_paths()[1]))
    keys = np.asarray(backend_keys([dict(f) for f in toas.table["flags"]], "auto"))
    mjd = toas.get_mjds().value
    counts = {}
    for key in sorted(set(keys.tolist())):
        sel = keys == key
        pint_ids = np.asarray(toas[sel].get_clusters(gap_limit=0.5 * u.d))
        assert np.array_equal(pint_ids, cluster_epochs(mjd[sel], 0.5)), key
        order = np.sort(mjd[sel])
        assert np.array_equal(np.sort(pint_ids), np.concatenate([[0], np.cumsum(np.diff(order) > 0.5)])), key
        counts[key] = int(pint_ids.max()) + 1
        grid = EpochGrid(flag_value=key, first_centre_hz=float(toas.get_freqs().to_value("Hz")[sel].min()),
                         channel_width_hz=1e6, n_chan=4000, min_coverage=1e-6, min_epochs=1)
        binned = bin_epochs(np.zeros(sel.sum()), np.ones(sel.sum()), toas.get_freqs().to_value("Hz")[sel],
                            mjd[sel], grid)
        assert np.allclose(binned.mjd, [mjd[sel][pint_ids == c].mean() for c in range(counts[key])])
    assert counts == {"430_ASP": 54, "430_PUPPI": 22, "L-wide_ASP": 53, "L-wide_PUPPI": 32}


def test_grid_errors_no_toa_in_band_and_too_few_epochs():
    grid = EpochGrid(first_centre_hz=1.0e9, channel_width_hz=1.0e7, n_chan=4, min_epochs=3)
    f, m, s, r = np.full(8, 1.0e9), np.repeat([1.0, 2.0], 4), np.full(8, 1e-6), np.zeros(8)
    f[1::4], f[2::4], f[3::4] = 1.01e9, 1.02e9, 1.03e9
    with pytest.raises(DataFileError, match="fewer than min_epochs=3"):
        bin_epochs(r, s, f, m, grid)
    with pytest.raises(DataFileError, match="no selected TOA lies on the grid"):
        bin_epochs(r, s, f + 1e9, m, grid)
    with pytest.raises(ConfigError, match="flag_value"):
        select_toas(np.array(["L", "S"]), EpochGrid(flag_value="X"))
    with pytest.raises(ConfigError):
        EpochGrid(n_chan=2)
    with pytest.raises(ConfigError):
        Nuisance(terms=("dm",))


def synthetic_curves(rng, n_epochs=200, n_chan=40, pattern_s=None, dof=np.inf, efac=1.0, drop=0.1):
    """Epochs with an offset, a DM term, an optional persistent pattern and Student-t noise; random masks."""
    freqs = 1.2e9 + 1.25e7 * np.arange(n_chan)
    sigma = rng.uniform(0.5, 2.0, size=(n_epochs, 1)) * np.ones((1, n_chan)) * 1e-6
    mask = rng.random((n_epochs, n_chan)) > drop
    noise = rng.standard_normal((n_epochs, n_chan)) if not np.isfinite(dof) else \
        rng.standard_t(dof, (n_epochs, n_chan)) * np.sqrt((dof - 2) / dof)
    r = (efac * sigma * noise + rng.normal(0, 5e-6, (n_epochs, 1))
         + rng.normal(0, 1e-6, (n_epochs, 1)) * (freqs / 1.4e9) ** -2)
    if pattern_s is not None:
        r = r + pattern_s[None]
    return EpochCurves(freqs, np.where(mask, r, 0.0), sigma, mask, mask.astype(int), np.arange(n_epochs) * 10.0)


def test_projection_makes_unit_variance_and_removes_nuisance():
    rng = np.random.default_rng(0)
    c = synthetic_curves(rng)
    noise = FittedNoise(Nuisance(), c.freqs_hz, np.zeros(c.freqs_hz.size), settings=NoiseSettings(False, False, False))
    x, _ = noise.whiten(c)
    assert np.all(x[~c.mask] == 0.0)
    v = x[c.mask]
    assert abs(v.var() - 1.0) < 0.03 and abs(v.mean()) < 0.03   # offsets of 5 µs and DM terms gone


def test_fit_recovers_pattern_efac_and_tails_and_simulated_nulls_match():
    rng = np.random.default_rng(1)
    n_chan = 40
    pattern = np.zeros(n_chan)
    pattern[[10, 11, 25]] = [1.5e-6, -1.5e-6, 2.0e-6]
    c = synthetic_curves(rng, n_epochs=300, pattern_s=pattern, dof=6.0, efac=1.2)
    noise = fit_noise(c, Nuisance(), NoiseSettings())
    assert noise.efac == pytest.approx(1.2, rel=0.08)
    assert 4.0 < noise.dof < 10.0
    assert np.corrcoef(noise.pattern_s, pattern)[0, 1] > 0.95
    x, scale = noise.whiten(c)
    assert abs(x[c.mask].var() - 1.0) < 0.05
    sim = noise.simulate(c, 3000, rng)
    assert np.array_equal(sim["mask"], c.mask[sim["epoch"]])
    assert abs(sim["x"][sim["mask"]].var() - 1.0) < 0.05
    # the peak search's FPR at the white threshold is the same on real and simulated nulls (tails included)
    thr = peak_score_threshold(0.05)
    real_fpr = np.mean(masked_peak_score(x, c.mask) > thr)
    sim_fpr = np.mean(masked_peak_score(sim["x"], sim["mask"]) > thr)
    assert sim_fpr > 0.08            # the t tails raise it above the Gaussian 5%
    assert abs(real_fpr - sim_fpr) < 3 * np.sqrt(sim_fpr * (1 - sim_fpr) / c.n_epochs)
    # without the model the pattern makes the real FPR far higher than the white-noise assumption
    naive = FittedNoise(Nuisance(), c.freqs_hz, np.zeros(n_chan), settings=NoiseSettings(False, False, False))
    assert np.mean(masked_peak_score(naive.whiten(c)[0], c.mask) > thr) > real_fpr


def test_masked_peak_score_is_calibrated_for_every_channel_count():
    rng = np.random.default_rng(2)
    x = rng.standard_normal((20000, 30))
    mask = np.ones_like(x, dtype=bool)
    mask[::2, 20:] = False
    x[~mask] = 0.0
    s = masked_peak_score(x, mask)
    thr = peak_score_threshold(0.05)
    assert abs(np.mean(s[::2] > thr) - 0.05) < 0.01 and abs(np.mean(s[1::2] > thr) - 0.05) < 0.01


def test_the_masked_peak_threshold_is_the_peak_searchs_white_noise_threshold():
    """A peak at evaluate's white-noise threshold for n observed channels scores exactly realdata's threshold."""
    from axionml.evaluate.baselines import peak_threshold_white

    for n_obs, fpr in ((50, 0.05), (37, 0.01), (8, 0.2)):
        x = np.zeros((1, 50))
        x[0, 3] = peak_threshold_white(n_obs, fpr)
        mask = np.zeros((1, 50), dtype=bool)
        mask[0, :n_obs] = True
        assert masked_peak_score(x, mask)[0] == pytest.approx(peak_score_threshold(fpr), rel=1e-9)


def test_projected_optimal_detector_ignores_masked_channels_and_nuisance():
    rng = np.random.default_rng(3)
    freqs = 1.2e9 + 1.25e7 * np.arange(20)
    templates = np.zeros((20, 20))
    templates[np.arange(20), np.arange(20)] = 1e-6
    det = ProjectedOptimalDetector(Nuisance(("offset",)), freqs, templates, "matched")
    x = rng.standard_normal((4, 20))
    mask = np.ones((4, 20), dtype=bool)
    mask[:, 5] = False
    x[:, 5] = 0.0
    scale = np.full((4, 20), 1e-6)
    base = det.score(x, mask, scale, 2.0, 6.0)
    poked = x.copy()
    poked[:, 5] = 0.0
    assert np.allclose(det.score(poked, mask, scale, 2.0, 6.0), base)
    loud = x.copy()
    loud[:, 12] += 6.0
    assert np.all(det.score(loud, mask, scale, 2.0, 6.0) > base)
