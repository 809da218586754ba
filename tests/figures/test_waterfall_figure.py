"""`axionml figure waterfall`: the two-panel PsrSigSim waterfall, and its bad input."""

import numpy as np
import pytest

from axionml.cli import main
from axionml.config import compose_config
from axionml.figures.waterfall import figure_settings, simulate_panels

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
    panels = simulate_panels(cfg, figure_settings(cfg))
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
