"""`axionml figure peak` writes a PNG; bad physics input exits 2 with a one-line message."""

import pytest

from axionml.cli import main


def test_peak_figure_is_written(physics_conf, tmp_path, capsys, png_ok):
    out = tmp_path / "figs"
    assert main(["figure", "peak", f"paths.figures_dir={out}"]) == 0
    assert capsys.readouterr().out.strip() == str(out / "peak.png")
    assert png_ok(out / "peak.png")


def test_peak_figure_in_the_paper_convention_with_overrides(physics_conf, tmp_path, png_ok):
    out = tmp_path / "paper"
    rc = main(["figure", "peak", f"paths.figures_dir={out}", "physics.convention=paper", "physics.shape=signed",
               "physics.channel_response=average", "+figure.peak.resolution_hz=1e6"])
    assert rc == 0
    assert png_ok(out / "peak.png")


def test_peak_figure_group_default_and_paper_delay(physics_conf, tmp_path, png_ok):
    from PIL import Image

    for delay in ("group", "paper"):
        out = tmp_path / delay
        assert main(["figure", "peak", f"paths.figures_dir={out}", f"physics.delay={delay}"]) == 0
        assert png_ok(out / "peak.png")
        assert Image.open(out / "peak.png").text["Description"].startswith(f"{delay} delay")


@pytest.mark.parametrize("override, words", [
    ("physics.convention=angular", ["physics.convention", "'physical' | 'paper'"]),
    ("physics.shape=gaussian", ["physics.shape", "'abs' | 'signed'"]),
    ("physics.channel_response=median", ["physics.channel_response", "'sample' | 'average'"]),
    ("physics.rho_gev_cm3=-0.38", ["physics.rho_gev_cm3", "> 0"]),
    ("physics.distance_m=0", ["physics.distance_m", "> 0"]),
    ("physics.ref_freq_hz=nan", ["physics.ref_freq_hz", "> 0"]),
    ("+figure.peak.nu2_min_hz=-1", ["band.low_hz", "> 0"]),
    ("physics.delay=phase", ["physics.delay", "'group' | 'paper'"]),
    ("physics.bandpass=gaussian", ["physics.bandpass", "'flat' | 'raised_cosine'"]),
    ("physics.velocity.sigma_km_s=-5", ["physics.velocity.sigma_km_s", ">= 0"]),
    ("+physics.velocity.speed=5", ["physics.velocity", "unknown keys"]),
    ("physics.velocity.ra=nowhere", ["physics.velocity.ra/dec"]),
    ("+figure.peak.bogus=1", ["figure.peak", "unknown"]),
])
def test_bad_input_exits_2_with_one_line(physics_conf, tmp_path, capsys, override, words):
    out = tmp_path / "bad"
    assert main(["figure", "peak", f"paths.figures_dir={out}", override]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    for word in words:
        assert word in err
    assert not (out / "peak.png").exists()


def test_save_figure_writes_atomically_with_provenance(tmp_path):
    from PIL import Image

    from axionml.exceptions import ConfigError
    from axionml.figures.style import new_figure, save_figure

    folder = tmp_path / "new" / "dir"
    fig = new_figure(2, 2)
    fig.add_subplot().plot([0, 1], [1, 0])
    path = save_figure(fig, folder, "tiny.png", metadata={"Description": "paper convention"})
    assert path == folder / "tiny.png"
    assert Image.open(path).text["Description"] == "paper convention"
    assert sorted(p.name for p in path.parent.iterdir()) == ["tiny.pdf", "tiny.png"]   # no temporary left
    with pytest.raises(ConfigError, match="figure name"):
        save_figure(fig, folder, "../escape")
    with pytest.raises(ConfigError, match="paths.figures_dir"):
        save_figure(fig, None, "x", field="paths.figures_dir")


@pytest.mark.parametrize("override, field", [
    ("+figure.peak.mass_freq_hz=abc", "figure.peak.mass_freq_hz"),
    ("+figure.peak.mass_freq_hz=-3e9", "figure.peak.mass_freq_hz"),
    ("+figure.peak.dm_pc_cm3=abc", "figure.peak.dm_pc_cm3"),
])
def test_bad_peak_settings_name_their_field(physics_conf, tmp_path, capsys, override, field):
    assert main(["figure", "peak", f"paths.figures_dir={tmp_path / 'bad'}", override]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err


def test_unusable_figures_dir_exits_2_with_one_line(physics_conf, tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    assert main(["figure", "peak", f"paths.figures_dir={blocker / 'figs'}"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("axionml: error: paths.figures_dir")
