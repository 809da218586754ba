"""ECORR as a covariance within each binned epoch: the binned covariance, the decorrelation, the par's values."""

from __future__ import annotations

import numpy as np
import pytest
from realdata_helpers import PAR

from axionml.denoise.epoch_projection import Nuisance
from axionml.realdata.ecorr import _projected_precision, binned_ecorr_cov, decorrelate
from axionml.realdata.epochs import EpochCurves, EpochGrid, bin_epochs
from axionml.realdata.toas import load_timing_data

pytestmark = pytest.mark.filterwarnings("ignore")
FREQS = 1.4e9 + 1e7 * np.arange(6)


def two_subint_epoch(rng):
    """One epoch, two sub-integrations: the first covers channels 0-5, the second only 0-2."""
    chan = np.array([0, 1, 2, 3, 4, 5, 0, 1, 2])
    column = np.array([0] * 6 + [1] * 3)
    sigma = rng.uniform(0.5e-6, 1.5e-6, chan.size)
    return chan, column, sigma


def test_binned_covariance_is_the_average_of_the_toa_covariance():
    rng = np.random.default_rng(0)
    chan, column, sigma = two_subint_epoch(rng)
    ecorr = np.array([0.4e-6] * 6 + [0.7e-6] * 3)
    cov = binned_ecorr_cov(column, ecorr, sigma**-2, np.zeros(chan.size, dtype=int), chan, 1, 6)[0]
    average = np.zeros((6, chan.size))                       # binned = average @ toa residuals
    for k in range(6):
        w = np.where(chan == k, sigma**-2, 0.0)
        average[k] = w / w.sum()
    toa_cov = np.zeros((chan.size, chan.size))
    for j in (0, 1):
        u = (column == j).astype(float)
        toa_cov += ecorr[column == j][0] ** 2 * np.outer(u, u)
    assert np.allclose(cov, average @ toa_cov @ average.T, rtol=1e-12, atol=0)


def test_one_subint_over_every_channel_is_an_offset_and_changes_nothing():
    curves = EpochCurves(FREQS, np.random.default_rng(1).normal(0, 1e-6, (1, 6)), np.full((1, 6), 1e-6),
                         np.ones((1, 6), bool), np.ones((1, 6), int), np.array([55000.0]),
                         ecorr_cov_s2=np.full((1, 6, 6), (0.5e-6) ** 2))
    out, report = decorrelate(curves, Nuisance(("offset",)))
    assert np.allclose(out.resid_s, curves.resid_s, atol=1e-18)
    assert report["ecorr_variance_outside_nuisance_share"] == pytest.approx(0.0, abs=1e-12)


def test_decorrelated_residuals_have_the_gls_quadratic_form_and_unit_variance():
    rng = np.random.default_rng(2)
    chan, column, sigma = two_subint_epoch(rng)
    w = sigma**-2
    binned_sigma = np.array([np.sum(w[chan == k]) ** -0.5 for k in range(6)])
    v = binned_ecorr_cov(column, np.full(chan.size, 2e-6), w, np.zeros(chan.size, dtype=int), chan, 1, 6)[0]
    nuisance = Nuisance(("offset", "dm"))
    design = nuisance.design(FREQS)
    cov = np.diag(binned_sigma**2) + v
    draws = rng.multivariate_normal(np.zeros(6), cov, size=1500) + 3e-6 * rng.normal(size=(1500, 1))   # + offsets
    curves = EpochCurves(FREQS, draws, np.tile(binned_sigma, (1500, 1)), np.ones((1500, 6), bool),
                         np.ones((1500, 6), int), np.arange(1500.0), ecorr_cov_s2=np.repeat(v[None], 1500, axis=0))
    out, report = decorrelate(curves, nuisance)
    r_s, r_c = _projected_precision(np.diag(binned_sigma**2), design), _projected_precision(cov, design)
    q_new = np.einsum("ek,kl,el->e", out.resid_s, r_s, out.resid_s)
    q_gls = np.einsum("ek,kl,el->e", draws, r_c, draws)
    assert np.allclose(q_new, q_gls, rtol=1e-8)
    # chi2 with 6 - 2 dof under the right covariance; ignoring ECORR inflates it
    assert np.mean(q_new) == pytest.approx(4.0, rel=0.08)
    assert np.mean(np.einsum("ek,kl,el->e", draws, r_s, draws)) > 4.4
    assert report["epochs_with_ecorr"] == 1500 and 0 < report["ecorr_variance_outside_nuisance_share"] < 1


def test_par_ecorr_groups_each_subint_and_reaches_the_binned_epochs(write_pair):
    lines = ["FORMAT 1"]
    for e in range(3):
        for sub in range(2):                          # two sub-integrations, 100 s apart, 4 channels each
            mjd = 55000.0 + 10 * e + sub * 100 / 86400
            for k in range(4 if sub == 0 else 2):
                lines.append(f"t{e}{sub}{k} {1400 + 10 * k:.3f} {mjd:.15f}   1.000  ao  -f L")
    par, tim = write_pair(par=PAR + "ECORR -f L 0.5\nEFAC -f L 1.0\n", tim="\n".join(lines) + "\n")
    data = load_timing_data(par, tim)
    assert np.unique(data.ecorr_column).size == 6 and np.allclose(data.ecorr_s, 0.5e-6)
    assert {"kind": "ecorr", "flag": "f", "backend": "L", "value": pytest.approx(0.5e-6)} in data.white_noise
    grid = EpochGrid(flag_value="L", first_centre_hz=1.4e9, channel_width_hz=1e7, n_chan=4, min_epochs=2)
    curves = bin_epochs(data.resid_s, data.sigma_s, data.freq_hz, data.mjd, grid, data.ecorr_column, data.ecorr_s)
    assert curves.ecorr_cov_s2.shape == (3, 4, 4)
    # channels 0-1 average both sub-ints (A = 1/2 each), channels 2-3 only the first (A = 1)
    assert curves.ecorr_cov_s2[0, 0, 0] == pytest.approx(0.5 * (0.5e-6) ** 2)
    assert curves.ecorr_cov_s2[0, 0, 3] == pytest.approx(0.5 * (0.5e-6) ** 2)
    assert curves.ecorr_cov_s2[0, 3, 3] == pytest.approx((0.5e-6) ** 2)


def test_b1855_par_noise_in_enterprise_names():
    from axionml.realdata.ecorr import white_noise_per_backend
    from axionml.realdata.noisedict import enterprise_noise_dict
    from axionml.realdata.toas import example_paths, load_model

    noise = enterprise_noise_dict("B1855+09", white_noise_per_backend(load_model(example_paths()[0])))
    assert noise["B1855+09_L-wide_PUPPI_efac"] == pytest.approx(1.507)
    assert noise["B1855+09_L-wide_PUPPI_log10_t2equad"] == pytest.approx(np.log10(0.25518e-6))
    assert noise["B1855+09_L-wide_PUPPI_log10_ecorr"] == pytest.approx(np.log10(0.31843e-6))
    assert noise["B1855+09_red_noise_log10_A"] == pytest.approx(-14.2275, abs=1e-3)
    assert noise["B1855+09_red_noise_gamma"] == pytest.approx(4.91353)
    assert len([k for k in noise if k.endswith("_efac")]) == 4


def test_static_templates_are_decorrelated_exactly_as_the_residuals(write_pair):
    from dataclasses import replace

    from axionml.physics import PhysicsSettings
    from axionml.realdata.binning import epoch_curves
    from axionml.realdata.halo import LineOfSight
    from axionml.realdata.likelihood import static_template_s
    from axionml.realdata.static import binned_templates, limit_masses, toa_widths_hz

    lines = ["FORMAT 1"]
    for e in range(4):
        for sub in range(2):                          # sub-int 0 covers channels 0-5, sub-int 1 only 0-2
            mjd = 55000.0 + 10 * e + sub * 100 / 86400
            for k in range(6 if sub == 0 else 3):
                lines.append(f"t{e}{sub}{k} {1400 + 10 * k:.3f} {mjd:.15f}   {1.0 + 0.3 * k:.3f}  ao  -f L")
    par, tim = write_pair(par=PAR + "ECORR -f L 2.0\nEFAC -f L 1.0\n", tim="\n".join(lines) + "\n")
    data = load_timing_data(par, tim)
    grid = EpochGrid(flag_value="L", first_centre_hz=1.4e9, channel_width_hz=1e7, n_chan=6, min_epochs=2)
    nuisance = Nuisance(("offset", "dm"))
    select = data.flag_values(grid.flag) == "L"
    los = LineOfSight(psr=data.psr, distance_m=3e19, distance_source="test", ra_deg=0.0, dec_deg=0.0, l_deg=0.0,
                      b_deg=0.0, column_ratio=1.0, beta0=0.0, profile="uniform")
    physics = PhysicsSettings()
    mass = limit_masses(grid.freqs_hz)["physical"][:1]
    per_toa = static_template_s(physics, data.freq_hz[select], toa_widths_hz(data, select, grid), mass, los)[0]
    amp = 0.3e-6 / np.max(np.abs(per_toa))
    base, _ = epoch_curves(data, select, grid, nuisance)
    signal = np.zeros(data.resid_s.size)
    signal[select] = amp * per_toa
    injected, report = epoch_curves(replace(data, resid_s=data.resid_s + signal), select, grid, nuisance)
    assert report["applied"] and report["epochs_with_ecorr"] == 4
    exact = binned_templates(physics, data, grid, base.mjd, mass, los, ecorr_nuisance=nuisance)[:, 0]
    plain = binned_templates(physics, data, grid, base.mjd, mass, los)[:, 0]
    seen = (injected.resid_s - base.resid_s)[base.mask]                  # what the injected signal became
    np.testing.assert_allclose(seen, amp * exact[base.mask], rtol=1e-9, atol=1e-12 * np.max(np.abs(seen)))
    assert np.max(np.abs(seen - amp * plain[base.mask])) > 1e-3 * np.max(np.abs(seen))   # binned only: not so
