"""`axionml figure waterfall`: the two-panel PsrSigSim waterfall, and its bad input."""

import numpy as np
import pytest

from axionml.building import settings_from
from axionml.cli import main
from axionml.commands.figure import waterfall_simulator
from axionml.config import compose_config
from axionml.figures.waterfall import WaterfallFigure, simulate_panels

# two tiles instead of twenty keep the test fast; the code path is the same
SMALL = ["observation.band_high_hz=1.1e9", "observation.epochs_per_block=8"]


def test_writes_png(tmp_path):
    out = tmp_path / "figs"
    assert main(["figure", "waterfall", f"paths.figures_dir={out}", *SMALL]) == 0
    png = out / "waterfall.png"
    assert png.is_file() and png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob("*.tmp"))


def test_panels_share_noise_and_differ_by_the_red_noise_shift():
    cfg = compose_config(SMALL)
    panels = simulate_panels(waterfall_simulator(cfg), settings_from(cfg, "figure.waterfall", WaterfallFigure), seed=0)
    sim, base, red = panels["simulator"], panels["base"], panels["red"]
    assert panels["shift_s"] != 0.0
    delay_base, _ = sim.time_epoch(base)
    delay_red, sigma = sim.time_epoch(red)
    # same radiometer realisation: the per-channel difference is the common shift, to ≪ σ
    assert np.allclose(delay_red - delay_base, panels["shift_s"], atol=0.05 * sigma.min())


@pytest.mark.parametrize("override", ["+figure.waterfall.freq_min_hz=5e8",
                                      "+figure.waterfall.phase_bins_per_pixel=0",
                                      "+figure.waterfall.no_such_key=1",
                                      "pulsar.flux_mjy=-1",
                                      "noise.radiometer_scale=-2",
                                      "pulsar.profile=/no/such/profile.npy",
                                      "observation.tile_width_hz=3e7"])
def test_bad_input_exits_2(tmp_path, override, capsys):
    assert main(["figure", "waterfall", f"paths.figures_dir={tmp_path}", *SMALL, override]) == 2
    assert not list(tmp_path.glob("*.png"))


@pytest.mark.parametrize("kwargs, field", [
    ({"colour_percentiles": ("a", "b")}, "colour_percentiles"),
    ({"colour_percentiles": (1.0, "x")}, "colour_percentiles"),
    ({"colour_percentiles": (1.0,)}, "colour_percentiles"),
    ({"colour_percentiles": "abc"}, "colour_percentiles"),
    ({"cmap": "no_such_colour_map"}, "cmap"),
    ({"freq_min_hz": "abc"}, "freq_min_hz"),
    ({"freq_max_hz": -1.0}, "freq_max_hz"),
])
def test_bad_figure_settings_are_config_errors_naming_the_field(kwargs, field):
    from axionml.exceptions import ConfigError
    from axionml.figures.waterfall import WaterfallFigure

    with pytest.raises(ConfigError, match=rf"figure\.waterfall\.{field}"):
        WaterfallFigure(**kwargs)


def test_more_phase_bins_per_pixel_than_bins_is_a_config_error():
    from types import SimpleNamespace

    from axionml.exceptions import ConfigError
    from axionml.figures.waterfall import WaterfallFigure, _display

    obs = SimpleNamespace(band_low_hz=1e9, band_high_hz=2e9, check_in_band=lambda field, values: values)
    freqs = np.linspace(1.1e9, 1.9e9, 4)
    with pytest.raises(ConfigError, match="figure.waterfall.phase_bins_per_pixel"):
        _display(np.zeros((4, 16)), freqs, WaterfallFigure(phase_bins_per_pixel=17), SimpleNamespace(observation=obs))


def test_non_string_cmap_is_a_config_error():
    from axionml.exceptions import ConfigError
    from axionml.figures.waterfall import WaterfallFigure

    with pytest.raises(ConfigError, match=r"figure\.waterfall\.cmap"):
        WaterfallFigure(cmap=["viridis"])
