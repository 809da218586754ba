"""``axionml realdata``: bad input exits 2 with one line and writes nothing; a tiny run writes every output."""

from __future__ import annotations

import json

import numpy as np
import pytest
from realdata_helpers import PAR, tim_text

from axionml.cli import main

pytestmark = pytest.mark.filterwarnings("ignore")


def run_cli(tmp_path, capsys, *overrides):
    out = tmp_path / "out"
    status = main(["realdata", f"output={out}", f"paths.data_dir={tmp_path / 'data'}", *overrides])
    return status, out, capsys.readouterr()


@pytest.mark.parametrize("par, tim, match", [
    (PAR.replace("F0 100.0 1\n", ""), None, "F0"),
    (PAR, tim_text().replace("   1.000  ao", "   -1.0  ao", 1), "uncertainty"),
    (PAR, tim_text(n_epochs=1), "min_epochs"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, write_pair, par, tim, match):
    p, t = write_pair(par=par, tim=tim)
    status, out, cap = run_cli(tmp_path, capsys, f"par={p}", f"tim={t}", "realdata.grid.flag_value=L",
                               "realdata.grid.first_centre_hz=1.4e9", "realdata.grid.channel_width_hz=1e7",
                               "realdata.grid.n_chan=4", "realdata.grid.min_epochs=2")
    assert status == 2 and match in cap.err and len(cap.err.strip().splitlines()) == 1
    assert not out.exists()


def test_bad_settings_and_missing_files(tmp_path, capsys, write_pair):
    p, _ = write_pair()
    status, out, cap = run_cli(tmp_path, capsys, f"par={p}", f"tim={tmp_path / 'nope.tim'}")
    assert status == 2 and "no such file" in cap.err and not out.exists()
    status, out, cap = run_cli(tmp_path, capsys, "realdata.noise.tails=maybe")
    assert status == 2 and "realdata.noise.tails" in cap.err
    status, out, cap = run_cli(tmp_path, capsys, f"par={p}", f"tim={p.with_suffix('.tim')}",
                               "realdata.grid.flag_value=X",
                               "realdata.grid.first_centre_hz=1.4e9", "realdata.grid.channel_width_hz=1e7",
                               "realdata.grid.n_chan=4")
    assert status == 2 and "no TOA has backend key" in cap.err and "'X'" in cap.err and "-f" in cap.err
    assert "'L' (12 TOAs)" in cap.err and not out.exists()


def test_tiny_pair_end_to_end_with_a_hostile_pulsar_name(tmp_path, capsys, write_pair):
    skip = {1: 2, 3: 0}                       # two epochs miss one channel each -> masked, not imputed
    p, t = write_pair(par=PAR.replace("J1000+1000", "../../evil:name"),
                      tim=tim_text(n_epochs=6, freqs_mhz=tuple(1400.0 + 10.0 * k for k in range(8)), skip=skip))
    status, out, cap = run_cli(tmp_path, capsys, f"par={p}", f"tim={t}", "realdata.grid.flag_value=L",
                               "realdata.grid.first_centre_hz=1.4e9", "realdata.grid.channel_width_hz=1e7",
                               "realdata.grid.n_chan=8", "realdata.grid.min_coverage=0.8", "realdata.n_sim=200",
                               "realdata.limits.n_sim=40", "realdata.bank_offsets_per_channel=2",
                               "physics.distance_m=3e19", "realdata.likelihood.n_null=8")
    assert status == 0, cap.err
    files = sorted(f.name for f in out.iterdir() if f.suffix != ".pdf" and not f.name.startswith("static."))
    assert files[0] == "evil_name.noisedict.json"            # the par's noise in enterprise's names (none here)
    assert all(f.startswith("evil_name_L") for f in files[1:]) and len(files) == 8      # .limits.png included
    static = json.loads((out / "static.summary.json").read_text())      # the static likelihood of the backend grid
    assert static["headline_convention"] == "physical" and set(static["grids"]["L"]) == {"physical", "paper"}
    assert static["grids"]["L"]["physical"]["sign_flip_nulls"]["n"] > 0
    at_band = static["grids"]["L"]["physical"]["at_band_positions"][0]      # a DM distance: limit weaker marginalised
    assert at_band["static_inv_fa_95_gev_distance_marginalised"] > at_band["static_inv_fa_95_gev_fixed_distance"] > 0
    from axionml.data.curves import CurveSet

    curves = CurveSet.load(out / "evil_name_L.h5")
    assert (~curves.mask).sum() == 2 and np.all(curves.x[~curves.mask] == 0)
    summary = json.loads((out / "evil_name_L.summary.json").read_text())
    assert summary["n_epochs"] == 6 and summary["masked_fraction"] == pytest.approx(2 / 48)
    assert {"peak", "optimal"} <= set(summary["verdict"])
    assert len(summary["limits_at_three_masses"]) == 6      # three masses x two conventions
    rows = (out / "evil_name_L.limits.csv").read_text().splitlines()
    assert rows[0].startswith("psr,backend,convention,m_a_ev") and len(rows) > 2
    for column in ("per_epoch_crossfit_efficiency95_inv_fa_gev", "per_epoch_count_cl95_inv_fa_gev"):
        assert column in rows[0].split(",")                     # efficiency and count-based CL, labelled apart
    assert summary["verdict"]["optimal_cross_fitted"]["n"] == 6 and (out / "evil_name_L.limits.png").stat().st_size


@pytest.mark.slow
def test_b1855_defaults_end_to_end(tmp_path, capsys):
    status, out, cap = run_cli(tmp_path, capsys, "realdata.n_sim=1000", "realdata.limits.n_sim=100")
    assert status == 0, cap.err
    summary = json.loads((out / "B1855+09_L-wide_PUPPI.summary.json").read_text())
    assert summary["n_epochs"] >= 30 and summary["n_chan"] == 50 and summary["masked_fraction"] < 0.1
    after = summary["after_fitted_noise_model"]
    assert abs(after["whiteness_real"]["var"] - 1.0) < 0.05
    for det in ("peak", "optimal"):
        row = after["at_white_noise_thresholds"][det]
        low, high = row["real_fpr_95ci"]
        assert low <= row["sim_null_fpr"] <= high        # real nulls = simulated nulls within binomial error
        before = summary["before_simulation_assumption"]["at_white_noise_thresholds"][det]
        assert before["real_fpr_95ci"][0] > before["sim_null_fpr"]   # the white-noise assumption fails


@pytest.mark.slow
def test_tiny_pair_coverage_run_writes_the_injection_tables(tmp_path, capsys, write_pair):
    import csv

    p, t = write_pair(tim=tim_text(n_epochs=8, freqs_mhz=tuple(1400.0 + 10.0 * k for k in range(8))))
    status, out, cap = run_cli(tmp_path, capsys, f"par={p}", f"tim={t}", "realdata.grid.flag_value=L",
                               "realdata.grid.first_centre_hz=1.4e9", "realdata.grid.channel_width_hz=1e7",
                               "realdata.grid.n_chan=8", "realdata.n_sim=200", "realdata.limits.n_sim=40",
                               "realdata.bank_offsets_per_channel=2", "physics.distance_m=3e19",
                               "realdata.coverage.enabled=true", "realdata.coverage.n_realisations=3",
                               "realdata.coverage.amplitude_factors=[1.0,4.0]", "realdata.likelihood.n_null=5")
    assert status == 0, cap.err
    rows = list(csv.DictReader((out / "coverage.csv").open()))
    assert {float(r["amplitude_factor"]) for r in rows} == {1.0, 4.0}
    for r in rows:
        assert 0.0 <= float(r["coverage"]) <= 1.0 and 0.0 < float(r["epochs_kept_by_outlier_rule"]) <= 1.0
    selection = list(csv.DictReader((out / "per_epoch_selection.csv").open()))
    assert {r["every"] for r in selection} == {"1", "2"}
    summary = json.loads(next(out.glob("*_L.summary.json")).read_text())
    assert summary["verdict"]["optimal_cross_fitted"]["n"] == 8
