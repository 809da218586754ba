"""Outlier epochs and the whiteness gate (axionml.realdata.robust); per-job random streams (axionml.realdata.jobs)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_pta import synthetic_pulsar

from axionml.denoise.epoch_projection import Nuisance
from axionml.exceptions import ConfigError, DataFileError
from axionml.physics import PhysicsSettings
from axionml.realdata.epochs import EpochCurves, EpochGrid
from axionml.realdata.robust import NoiseCheck, drop_outlier_epochs, null_drop_probability, whiteness_gate
from axionml.realdata.settings import LimitSettings, RealDataSettings

pytestmark = pytest.mark.filterwarnings("ignore")


def white_curves(n_epochs: int = 30, n_chan: int = 12, seed: int = 0) -> EpochCurves:
    rng = np.random.default_rng(seed)
    sigma = np.full((n_epochs, n_chan), 1e-6)
    return EpochCurves(np.linspace(1.4e9, 1.51e9, n_chan), rng.normal(0, 1e-6, (n_epochs, n_chan)), sigma,
                       np.ones((n_epochs, n_chan), dtype=bool), np.ones((n_epochs, n_chan), dtype=int),
                       55000.0 + 10.0 * np.arange(n_epochs))


def test_an_epoch_with_an_extreme_channel_is_dropped_and_reported():
    curves = white_curves()
    curves.resid_s[7, 3] += 300e-6                      # one channel 300 sigma out (J1918-0642-like)
    kept, report = drop_outlier_epochs(curves, Nuisance(), RealDataSettings().noise, NoiseCheck(), min_epochs=4)
    assert kept.n_epochs == 29 and report["n_dropped"] == 1 and report["dropped_mjd"] == [55070.0]
    assert report["dropped_max_abs_x"][0] > 10 and 55070.0 not in kept.mjd   # (the first fit absorbs part of it)
    assert report["null_drop_probability"] < 1e-3       # clean epochs are (almost) never dropped
    clean, report = drop_outlier_epochs(white_curves(seed=1), Nuisance(), RealDataSettings().noise, NoiseCheck(), 4)
    assert clean.n_epochs == 30 and report["n_dropped"] == 0
    off, report = drop_outlier_epochs(curves, Nuisance(), RealDataSettings().noise,
                                      NoiseCheck(outlier_sigma=None), 4)
    assert off.n_epochs == 30 and report["rule"] == "off"
    with pytest.raises(DataFileError, match="min_epochs"):
        drop_outlier_epochs(curves, Nuisance(), RealDataSettings().noise, NoiseCheck(), min_epochs=30)


def test_null_drop_probability_matches_a_simulation():
    rng = np.random.default_rng(2)
    dof, n = 5.0, 20
    draws = rng.standard_t(dof, (200000, n)) * np.sqrt((dof - 2) / dof)
    observed = np.mean(np.abs(draws).max(1) > 6.0)
    assert null_drop_probability(dof, 6.0, n) == pytest.approx(observed, rel=0.15)
    assert null_drop_probability(np.inf, 10.0, 50) < 1e-20


@pytest.mark.parametrize("key, value", [("outlier_sigma", 1.0), ("outlier_sigma", "x"), ("max_rounds", 0),
                                        ("max_var_ratio", 1.0), ("min_dof", 2.0)])
def test_bad_check_settings(key, value):
    with pytest.raises(ConfigError, match=f"realdata.check.{key}"):
        RealDataSettings(check={key: value})


def test_the_whiteness_gate_keeps_a_non_white_analysis_out_of_the_combined_verdict():
    from axionml.realdata.combine import combined_limits, combined_summary, split_by_whiteness
    from axionml.realdata.grids import backend_grids
    from axionml.realdata.pipeline import analyse

    rng = np.random.default_rng(4)
    data = [synthetic_pulsar("A", 10.0, 24, rng), synthetic_pulsar("B", 30.0, 24, rng)]
    bad = data[1].resid_s.copy()
    bad[3] += 500e-6                                    # one extreme TOA in pulsar B, backend L
    data[1] = replace(data[1], resid_s=bad)
    base = RealDataSettings(grid=EpochGrid(flag_value="auto", min_epochs=3), n_sim=100, bank_offsets_per_channel=2,
                            limits=LimitSettings(per_epoch=False))
    grids, _ = backend_grids(data, base.grid)
    physics = PhysicsSettings(distance_m=3e19)
    for check, n_excluded in ((NoiseCheck(outlier_sigma=None), 1), (NoiseCheck(), 0)):
        settings = replace(base, check=check)
        results = [analyse(d, replace(settings, grid=g), physics, rng) for d in data for g in grids.values()]
        white, excluded = split_by_whiteness(results, check)
        assert len(excluded) == n_excluded and len(white) == 4 - n_excluded
        b_l = next(r for r in results if r.psr == "B" and r.flag_value == "L")
        if n_excluded:              # without the outlier rule: far from white, out of the verdict, said why
            assert excluded[0]["psr"] == "B" and excluded[0]["backend"] == "L" and "dof" in excluded[0]["reason"]
            assert b_l.summary["whiteness_gate"] == excluded[0]["reason"] == whiteness_gate(b_l.summary, check)
        else:                       # with it: the epoch is dropped and reported, the analysis is white
            assert b_l.summary["outlier_epochs"]["n_dropped"] == 1 and b_l.curves.n_epochs == 23
            assert b_l.summary["whiteness_gate"] == "pass"
        rows = combined_limits(white, settings, physics)
        summary = combined_summary(white, rows, [], settings, 1000, excluded)
        assert summary["n_analyses"] == 4 - n_excluded and summary["excluded_from_verdict"] == excluded
        assert summary["pooled_verdict"]["optimal"]["n_epochs"] == sum(r.curves.n_epochs for r in white)
        assert {r["n_pulsars"] for r in rows if r["backend"] == "L"} == {2 - n_excluded}
        assert {r["n_pulsars"] for r in rows if r["backend"] == "S"} == {2}


def test_the_gate_reads_variance_and_tails():
    def summary(var, dof):
        return {"after_fitted_noise_model": {"whiteness_real": {"var": var, "max_abs": 9.0},
                                             "noise_model": {"student_t_dof": dof}}}

    check = NoiseCheck()
    assert whiteness_gate(summary(1.05, 7.7), check) is None and whiteness_gate(summary(0.9, None), check) is None
    assert "variance 284" in whiteness_gate(summary(284.1, 6.3), check)      # J1918-0642 820 MHz before
    assert "variance 0.5" in whiteness_gate(summary(0.5, None), check)
    assert "dof 2.2" in whiteness_gate(summary(1.0, 2.2), check)


def test_jobs_get_their_own_streams_whatever_runs_them():
    from axionml.realdata.jobs import Failed, analyse_job, job_seeds, run_all

    rng = np.random.default_rng(5)
    data = synthetic_pulsar("A", 10.0, 6, rng)
    settings = RealDataSettings(grid=EpochGrid(flag_value="L", first_centre_hz=1.4e9, channel_width_hz=1e7, n_chan=6,
                                               min_epochs=3), n_sim=100, bank_offsets_per_channel=2,
                                limits=LimitSettings(per_epoch=False))
    physics = PhysicsSettings(distance_m=3e19)
    bad = replace(settings, grid=replace(settings.grid, flag_value="X"))       # no TOA on it: refused, not raised
    items = [(data, s, physics, seed, True) for s, seed in zip((settings, bad, settings), job_seeds(0, 3))]
    first, failed, third = run_all(analyse_job, items, n_workers=1)
    assert isinstance(failed, Failed) and "X" in str(failed.error)
    again = run_all(analyse_job, items[:1], n_workers=1)[0]
    np.testing.assert_array_equal(first[0].null_scores["optimal"], again[0].null_scores["optimal"])
    assert not np.array_equal(first[0].null_scores["optimal"], third[0].null_scores["optimal"])   # own streams
    assert first[1] and first[1][0]["psr"] == "A"                     # limits computed in the job


@pytest.mark.slow
def test_two_worker_processes_give_the_same_numbers_as_one():
    from axionml.realdata.jobs import analyse_job, job_seeds, run_all

    rng = np.random.default_rng(6)
    data = [synthetic_pulsar(name, 10.0, 6, rng) for name in "AB"]
    settings = RealDataSettings(grid=EpochGrid(flag_value="L", first_centre_hz=1.4e9, channel_width_hz=1e7, n_chan=6,
                                               min_epochs=3), n_sim=100, bank_offsets_per_channel=2,
                                limits=LimitSettings(per_epoch=False))
    items = [(d, settings, PhysicsSettings(distance_m=3e19), s, True) for d, s in zip(data, job_seeds(1, 2))]
    one, two = run_all(analyse_job, items, n_workers=1), run_all(analyse_job, items, n_workers=2)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a[0].scores["optimal"], b[0].scores["optimal"])
        assert a[1] == b[1]
