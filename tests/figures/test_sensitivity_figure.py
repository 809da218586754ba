"""`axionml figure sensitivity` writes a PNG, with and without the AxionLimits overlays."""

import pytest

from axionml.cli import main
from axionml.exceptions import DataFileError

FAST = ["sensitivity.n_masses=25", "sensitivity.scenarios.future.resolution_hz=1e8",
        "sensitivity.scenarios.current.resolution_hz=1e7"]


def _limits_dir(tmp_path):
    folder = tmp_path / "limits"
    folder.mkdir()
    for name in ("SolarCore", "WhiteDwarfs", "SN1987A", "PlanckBAO"):
        (folder / f"{name}.txt").write_text("# test bound\n1e-30 1e-9\n1e6 1e-9\n")
    (folder / "NeutronStarCooling.txt").write_text("1e-8 1e-14\n1e-3 1e-10\n1e-3 1e-12\n1e-8 1e-14\n")
    (folder / "NeutronStarCooling_Kumamoto.txt").write_text("1e-8 1e-15\n1e-4 1e-11\n1e-8 1e-15\n")
    return folder


@pytest.mark.slow   # the fast suite draws the same figure in both conventions in ..._draws_realdata_overlays
@pytest.mark.parametrize("convention", ["physical", "paper"])
def test_sensitivity_figure_is_written(physics_conf, tmp_path, convention, png_ok):
    out = tmp_path / convention
    rc = main(["figure", "sensitivity", f"paths.figures_dir={out}", f"paths.limits_dir={_limits_dir(tmp_path)}",
               f"physics.convention={convention}", *FAST])
    assert rc == 0
    assert png_ok(out / "sensitivity.png")


def test_missing_limits_folder_warns_and_still_draws(physics_conf, tmp_path):
    out = tmp_path / "nolimits"
    with pytest.warns(UserWarning, match="not found"):
        rc = main(["figure", "sensitivity", f"paths.figures_dir={out}", f"paths.limits_dir={tmp_path / 'none'}",
                   *FAST])
    assert rc == 0
    assert (out / "sensitivity.png").stat().st_size > 10_000


def test_malformed_limit_file_exits_2_naming_it(physics_conf, tmp_path, capsys):
    folder = _limits_dir(tmp_path)
    (folder / "SN1987A.txt").write_text("# ok\n1e-30 2.5e-9\n1e6 two\n")
    out = tmp_path / "broken"
    assert main(["figure", "sensitivity", f"paths.figures_dir={out}", f"paths.limits_dir={folder}", *FAST]) == 2
    err = capsys.readouterr().err
    assert "SN1987A.txt:3" in err and len(err.strip().splitlines()) == 1
    assert not (out / "sensitivity.png").exists()


@pytest.mark.parametrize("override, word", [
    ("sensitivity.alignment=best", "sensitivity.alignment"),
    ("sensitivity.n_masses=0", "sensitivity.n_masses"),
    ("sensitivity.scenarios.current.dt_min_s=-1e-8", "dt_min_s"),
    ("physics.channel_response=average", "physics.channel_response"),  # abs + average: resonance inside a channel
])
def test_bad_sensitivity_config_exits_2(physics_conf, tmp_path, capsys, override, word):
    assert main(["figure", "sensitivity", f"paths.figures_dir={tmp_path}", *FAST, override]) == 2
    assert word in capsys.readouterr().err


@pytest.mark.parametrize("override, field", [
    ("sensitivity.scenarios.current.color=notacolour", "scenario current.color"),
    ("sensitivity.bounds.0.facecolor=notacolour", "overlay WhiteDwarfs.txt.facecolor"),
])
def test_bad_colours_name_their_field(physics_conf, tmp_path, capsys, override, field):
    out = tmp_path / "colours"
    assert main(["figure", "sensitivity", f"paths.figures_dir={out}", *FAST, override]) == 2
    err = capsys.readouterr().err.strip()
    assert field in err and len(err.splitlines()) == 1
    assert not (out / "sensitivity.png").exists()


def _real_limits_csv(path, conventions=("physical", "paper"), bad=None):
    """A limits CSV with the columns `axionml realdata` writes (two masses per convention)."""
    header = ["psr", "backend", "convention", "m_a_ev", "resonance_hz", "persistent_inv_fa_95_gev",
              "per_epoch_optimal_inv_fa_95_gev"]
    lines = [",".join(header)]
    for convention in conventions:
        for m, lim in ((1.3e-5, 6.0), (1.1e-5, 3.6)):
            lines.append(f"B1855+09,L-wide_PUPPI,{convention},{m},1.3e9,{lim},{bad or 26.0}")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_realdata_limits_are_read_in_the_figures_convention(tmp_path):
    from axionml.figures.realdata_overlay import read_realdata_limits, y_range_with

    limits = read_realdata_limits(_real_limits_csv(tmp_path / "a.limits.csv"), "paper")
    assert [lim.kind for lim in limits] == ["persistent", "per-epoch optimal"]
    assert limits[0].label == "B1855+09 L-wide_PUPPI"
    assert list(limits[0].m_a_ev) == [1.1e-5, 1.3e-5] and list(limits[0].inv_fa_95_gev) == [3.6, 6.0]
    assert y_range_with(limits, 1e-18, 1e-4) == (1e-18, pytest.approx(260.0))


def test_a_static_limits_csv_draws_its_calibrated_limit_per_backend_grid(tmp_path):
    from axionml.figures.realdata_overlay import read_realdata_limits

    header = ("backend,convention,m_a_ev,resonance_hz,n_pulsars,n_epochs,static_inv_fa_95_gev,"
              "static_calibrated_inv_fa_95_gev")
    path = tmp_path / "static.limits.csv"
    path.write_text(f"{header}\nA,physical,1.2e-5,1.4e9,3,40,0.04,0.05\nA,physical,1.1e-5,1.3e9,3,40,0.02,0.03\n"
                    f"B,physical,7e-6,8e8,2,20,0.01,0.01\nA,paper,2e-6,1.4e9,3,40,0.005,0.006\n")
    limits = read_realdata_limits(path, "physical")
    assert [(lim.backend, lim.kind) for lim in limits] == [("A", "static (calibrated)"), ("B", "static (calibrated)")]
    assert list(limits[0].inv_fa_95_gev) == [0.03, 0.05] and limits[0].label == "static likelihood, 2 backend grids"
    bad = tmp_path / "bad.limits.csv"
    bad.write_text("backend,convention,m_a_ev,static_inv_fa_95_gev\nA,physical,1e-5,0.1\n")
    with pytest.raises(DataFileError, match="static_calibrated_inv_fa_95_gev"):
        read_realdata_limits(bad, "physical")


def test_a_combined_limits_csv_is_labelled_by_its_pulsars_and_grids(tmp_path):
    from axionml.figures.realdata_overlay import read_realdata_limits

    header = "backend,convention,m_a_ev,resonance_hz,n_pulsars,persistent_inv_fa_95_gev"
    one = tmp_path / "one.limits.csv"
    one.write_text(f"{header}\nL,physical,1.1e-5,1.3e9,2,3.0\nL,physical,1.2e-5,1.4e9,2,4.0\n")
    assert read_realdata_limits(one, "physical")[0].label == "2 pulsars combined"
    two = tmp_path / "two.limits.csv"
    two.write_text(f"{header}\nL,physical,1.1e-5,1.3e9,20,3.0\nS,physical,1.9e-5,2.3e9,5,4.0\n")
    assert read_realdata_limits(two, "physical")[0].label == "combined, 2 backends (≤ 20 pulsars each)"


@pytest.mark.parametrize("convention", ["physical", "paper"])
def test_sensitivity_figure_draws_realdata_overlays(physics_conf, tmp_path, convention, png_ok):
    from PIL import Image

    csv_file = _real_limits_csv(tmp_path / "B1855+09_L-wide_PUPPI.limits.csv")
    out = tmp_path / "overlay"
    rc = main(["figure", "sensitivity", f"paths.figures_dir={out}", f"paths.limits_dir={_limits_dir(tmp_path)}",
               f"physics.convention={convention}", f"sensitivity.overlays=[{csv_file}]", *FAST])
    assert rc == 0
    assert png_ok(out / "sensitivity.png")
    assert Image.open(out / "sensitivity.png").text["RealDataLimits"] == str(csv_file)


@pytest.mark.parametrize("kind, word", [
    ("other_convention", "'physical' convention"),
    ("no_column", "no column 'persistent_inv_fa_95_gev'"),
    ("bad_number", "per_epoch_optimal_inv_fa_95_gev = 'nan'"),
    ("missing", "cannot read"),
])
def test_bad_realdata_overlay_exits_2_with_one_line(physics_conf, tmp_path, capsys, kind, word):
    path = tmp_path / "x.limits.csv"
    if kind == "other_convention":
        _real_limits_csv(path, conventions=("paper",))
    elif kind == "no_column":
        path.write_text("convention,m_a_ev,inv_fa\nphysical,1e-5,3\n")
    elif kind == "bad_number":
        _real_limits_csv(path, bad="nan")
    out = tmp_path / "refused"
    assert main(["figure", "sensitivity", f"paths.figures_dir={out}", "physics.convention=physical",
                 f"sensitivity.overlays=[{path}]", *FAST]) == 2
    err = capsys.readouterr().err.strip()
    assert word in err and str(path) in err and len(err.splitlines()) == 1
    assert not (out / "sensitivity.png").exists()


def test_sensitivity_figure_has_group_and_paper_panels_and_a_pdf(physics_conf, tmp_path):
    from PIL import Image

    out = tmp_path / "both"
    assert main(["figure", "sensitivity", f"paths.figures_dir={out}", f"paths.limits_dir={_limits_dir(tmp_path)}",
                 *FAST]) == 0
    description = Image.open(out / "sensitivity.png").text["Description"]
    assert description.startswith("group delay") and "| paper delay" in description
    assert (out / "sensitivity.pdf").read_bytes()[:5] == b"%PDF-"
