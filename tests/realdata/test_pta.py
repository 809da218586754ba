"""A folder of pulsars on several backends: automatic grids, combined limits and summary, all-or-nothing outputs."""

from __future__ import annotations

import json

import numpy as np
import pytest
from realdata_helpers import PAR, tim_text

from axionml.cli import main
from axionml.realdata.epochs import EpochGrid
from axionml.realdata.grids import grid_for
from axionml.realdata.toas import TimingData

pytestmark = pytest.mark.filterwarnings("ignore")

L_MHZ = tuple(1400.0 + 10.0 * k for k in range(6))      # backend L: 10 MHz channels
S_MHZ = tuple(2000.0 + 4.0 * k for k in range(5))       # backend S: 4 MHz channels
FAST = ["realdata.grid.flag_value=auto", "realdata.n_sim=100", "realdata.limits.n_sim=20",
        "realdata.limits.per_epoch=false", "realdata.bank_offsets_per_channel=2", "realdata.grid.min_epochs=3",
        "physics.distance_m=3e19", "realdata.likelihood.n_null=8"]


def two_backend_tim(n_epochs: int, skip: dict | None = None) -> str:
    l_band = tim_text(n_epochs=n_epochs, freqs_mhz=L_MHZ, skip=skip)
    s_band = tim_text(n_epochs=n_epochs, freqs_mhz=S_MHZ).replace("-f L", "-f S").replace("FORMAT 1\n", "")
    return l_band + s_band.replace(" 1.000  ao", " 2.000  ao")


@pytest.fixture()
def pta_folder(tmp_path):
    folder = tmp_path / "pta"
    folder.mkdir()
    for name, dm, n in (("J1000+1000", 10.0, 6), ("J1100+1100", 30.0, 5)):
        par = PAR.replace("J1000+1000", name).replace("DM 10.0", f"DM {dm}")
        (folder / f"{name}.par").write_text(par)
        (folder / f"{name}.tim").write_text(two_backend_tim(n, skip={1: 2}))
    return folder


def test_auto_grid_finds_width_phase_and_trims_rare_edge_channels():
    rng = np.random.default_rng(1)
    width, first = 12.5e6, 1151.25e6
    freqs, epochs = [], []
    for e in range(20):
        chans = np.arange(10) if e else np.arange(-2, 10)             # channels -2, -1 only in one epoch
        freqs.append(first + width * chans + rng.normal(0, 0.4e6, chans.size))   # centres drift by < 1 MHz
        epochs.append(np.full(chans.size, e))
    grid = grid_for(np.concatenate(freqs), np.concatenate(epochs), EpochGrid(flag_value="X", min_coverage=0.8))
    assert grid.channel_width_hz == pytest.approx(width, abs=0.02e6)
    assert grid.first_centre_hz == pytest.approx(first, abs=0.3e6) and grid.n_chan == 10
    assert grid.min_coverage == pytest.approx(0.8) and grid.flag_value == "X"


def synthetic_pulsar(name: str, dm: float, n_epochs: int, rng) -> TimingData:
    """White-noise residuals (1 µs) of one pulsar on backends L and S, one TOA per channel and epoch."""
    freq, mjd, flags = [], [], []
    for e in range(n_epochs):
        for backend, channels in (("L", L_MHZ), ("S", S_MHZ)):
            for k, f in enumerate(channels):
                freq.append(f * 1e6 + rng.normal(0, 0.5e6))    # centres drift between epochs
                mjd.append(55000.0 + 10.0 * e + 0.001 * k)
                flags.append({"f": backend})
    n = len(freq)
    return TimingData(resid_s=rng.normal(0, 1e-6, n), sigma_s=np.full(n, 1e-6), freq_hz=np.array(freq),
                      mjd=np.array(mjd), flags=flags, psr=name, px_mas=float("nan"), px_err_mas=float("nan"),
                      dm_pc_cm3=dm, par=f"{name}.par", tim=f"{name}.tim")


def test_combined_limits_and_summary_of_two_pulsars_on_two_backends():
    from dataclasses import replace

    from axionml.physics import PhysicsSettings
    from axionml.realdata.combine import combined_limits, combined_summary
    from axionml.realdata.grids import backend_grids
    from axionml.realdata.pipeline import analyse
    from axionml.realdata.settings import LimitSettings, RealDataSettings

    rng = np.random.default_rng(3)
    data = [synthetic_pulsar("A", 10.0, 8, rng), synthetic_pulsar("B", 30.0, 6, rng)]
    settings = RealDataSettings(grid=EpochGrid(flag_value="auto", min_epochs=3), n_sim=100,
                                bank_offsets_per_channel=2, limits=LimitSettings(per_epoch=False))
    grids, skipped = backend_grids(data, settings.grid)
    assert sorted(grids) == ["L", "S"] and not skipped
    assert (grids["L"].n_chan, grids["S"].n_chan) == (6, 5)
    assert grids["L"].channel_width_hz == pytest.approx(10e6, abs=0.05e6)
    physics = PhysicsSettings(distance_m=3e19)
    results = [analyse(d, replace(settings, grid=g), physics, rng) for d in data for g in grids.values()]
    rows = combined_limits(results, settings, physics)
    assert {r["backend"] for r in rows} == {"L", "S"} and all(r["n_pulsars"] == 2 for r in rows)
    assert {r["n_epochs"] for r in rows} == {14}
    summary = combined_summary(results, rows, skipped, settings, min_epochs=1000)
    assert summary["n_pulsars"] == 2 and summary["n_analyses"] == 4 and summary["n_epochs_total"] == 28
    assert summary["pooled_verdict"]["optimal"]["ensemble_rule"].startswith("no detection (28 epochs")
    assert len(summary["combined_limits_at_three_masses"]["L"]) == 6     # three masses x two conventions
    # a persistent amplitude shared by both pulsars: the combined error is below either pulsar's alone
    from axionml.realdata.pipeline import pulsar_limits

    for row in (r for r in rows if r["backend"] == "L"):
        alone = [next(a for a in pulsar_limits(res, replace(settings, grid=grids["L"]), physics, rng)
                      if a["convention"] == row["convention"] and a["m_a_ev"] == row["m_a_ev"])
                 for res in results if res.flag_value == "L"]
        sigmas = [a["persistent_a_sigma"] for a in alone]
        assert row["persistent_a_sigma"] == pytest.approx(sum(s**-2 for s in sigmas) ** -0.5, rel=1e-9)


def test_a_bad_pair_in_a_folder_stops_before_anything_unless_skipped_is_asked(tmp_path, capsys, pta_folder):
    (pta_folder / "A0000+0000.par").write_text(PAR.replace("F0 100.0 1\n", ""))
    (pta_folder / "A0000+0000.tim").write_text(tim_text())
    out = tmp_path / "out"
    assert main(["realdata", f"par={pta_folder}", f"output={out}", *FAST, "realdata.n_workers=1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "A0000+0000.par" in err and "F0" in err and len(err.splitlines()) == 1 and not out.exists()
    assert main(["realdata", f"par={pta_folder}", f"output={out}", "realdata.skip_bad_pairs=maybe"]) == 2
    assert "realdata.skip_bad_pairs" in capsys.readouterr().err


@pytest.mark.slow
def test_two_pulsars_two_backends_combined_limits_and_summary(tmp_path, capsys, pta_folder):
    (pta_folder / "A0000+0000.par").write_text(PAR.replace("F0 100.0 1\n", ""))   # PINT cannot build it
    (pta_folder / "A0000+0000.tim").write_text(tim_text())
    out = tmp_path / "out"
    status = main(["realdata", f"par={pta_folder}", f"output={out}", "realdata.skip_bad_pairs=true", *FAST,
                   "realdata.n_workers=2", "realdata.distance_model=dm"])   # two processes; distances DM/<n_e>
    assert status == 0, capsys.readouterr().err
    names = sorted(f.name for f in out.iterdir())
    assert {f"{p}_{b}.summary.json" for p in ("J1000+1000", "J1100+1100") for b in "LS"} <= set(names)
    assert not [n for n in names if n.startswith(".")]                   # no staging folder left
    summary = json.loads((out / "combined.summary.json").read_text())
    assert summary["n_pulsars"] == 2 and summary["n_analyses"] == 4 and summary["n_epochs_total"] == 22
    assert [s["par"].endswith("A0000+0000.par") and "F0" in s["reason"] for s in summary["skipped"]] == [True]
    assert summary["excluded_from_verdict"] == [] and all(p["whitened_var"] > 0 for p in summary["pulsars"])
    assert {(p["psr"], p["backend"], p["n_chan"]) for p in summary["pulsars"]} == {
        ("J1000+1000", "L", 6), ("J1000+1000", "S", 5), ("J1100+1100", "L", 6), ("J1100+1100", "S", 5)}
    distances = {p["psr"]: p["distance_kpc"] for p in summary["pulsars"]}
    assert distances["J1100+1100"] == pytest.approx(3 * distances["J1000+1000"])   # DM-based, per pulsar
    verdict = summary["pooled_verdict"]["optimal"]
    assert verdict["n_epochs"] == 22 and verdict["ensemble_rule"].startswith("no detection")
    assert set(summary["combined_limits_at_three_masses"]) == {"L", "S"}
    # combined persistent limit: one row per backend grid, convention and mass, tighter than either pulsar's
    import csv

    combined = list(csv.DictReader((out / "combined.limits.csv").open()))
    single = {p: list(csv.DictReader((out / f"{p}_L.limits.csv").open())) for p in ("J1000+1000", "J1100+1100")}
    rows = [r for r in combined if r["backend"] == "L" and r["convention"] == "physical"]
    assert rows and all(r["n_pulsars"] == "2" for r in rows)
    for row in rows:
        alone = [next(s for s in single[p] if s["convention"] == "physical" and s["m_a_ev"] == row["m_a_ev"])
                 for p in single]
        # the amplitude is the shared (1/f_a)^2: each pulsar's own-distance error combines by inverse variance
        ref = [float(a["persistent_a_sigma"]) for a in alone]
        assert float(row["persistent_a_sigma"]) < min(ref)
        combined_sigma = sum(s**-2 for s in ref) ** -0.5
        assert float(row["persistent_a_sigma"]) == pytest.approx(combined_sigma, rel=1e-4)   # CSV: 6 digits


def test_a_failure_while_writing_leaves_no_partial_set(tmp_path, capsys, pta_folder, monkeypatch):
    (pta_folder / "J1100+1100.par").unlink()          # one pulsar, two backends
    import axionml.realdata.outputs as outputs
    from axionml.exceptions import DataFileError

    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("earlier")
    real, calls = outputs.draw_curves, []

    def fails_on_the_first(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:   # the curve set and CSVs are already staged
            raise DataFileError("output", "disk full (simulated)", "space")
        return real(*args, **kwargs)

    monkeypatch.setattr(outputs, "draw_curves", fails_on_the_first)
    assert main(["realdata", f"par={pta_folder}", f"output={out}", *FAST, "realdata.n_workers=1"]) == 2
    assert "disk full" in capsys.readouterr().err and len(calls) == 1
    assert sorted(f.name for f in out.iterdir()) == ["keep.txt"]
