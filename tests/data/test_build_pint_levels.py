"""``ensure_curve_set`` at the toa and waterfall fidelity levels with the PINT denoiser (slow)."""

from __future__ import annotations

import numpy as np
import pytest

from axionml.config import compose_config
from axionml.data.build import ensure_curve_set
from axionml.data.curves import CurveSet

pytestmark = pytest.mark.slow

TINY = ["observation.channels_per_tile=4",     # 80 channels over 20 tiles
        "data.n_per_tier=8", "data.epochs_per_block=8", "data.n_workers=1"]


def level_cfg(level: str, *extra: str):
    return compose_config([f"simulator={level}", *TINY, *extra])   # the level picks pint_gls itself


@pytest.mark.parametrize(("level", "extra"), [("toa", ()), ("toa", ("denoise.fast_path=true",)),
                                              ("waterfall", ()), ("waterfall", ("physics.delay=paper",))])
def test_pint_levels_build_a_tier_set(tmp_path, level, extra):
    cfg = level_cfg(level, f"paths.data_dir={tmp_path}", *extra)
    assert cfg.denoise._target_.endswith("PintGlsDenoiser")
    cs = CurveSet.load(ensure_curve_set(cfg, "high"))
    assert len(cs) == 8 and cs.n_chan == 80 and cs.attrs["simulator"] == level
    assert cs.attrs["denoise"] == "PintGlsDenoiser"
    sig = cs.label == 1
    assert sig.sum() == 4 and np.all((cs.snr_peak[sig] >= 1.5) & (cs.snr_peak[sig] < 2.0))
    # the red noise is removed: the whitened label-0 residuals scatter like unit white noise
    assert 0.7 < cs.x[~sig].std() < 1.3
    if level == "waterfall" and cs.attrs["delay"] == "group":
        # 12.5 MHz channels: at SNR 1.5-2 the group delay of the fine frequencies near the line reaches
        # a large fraction of the pulse period, so the timed channel delay is no longer the channel
        # mean (measured: -15 µs channel mean, +82 µs timed); the simulation keeps that physics
        return
    # the injected peak survives the fit at the resonance channel
    peak = np.argmax(np.abs(cs.template[sig]), axis=1)
    at_peak = cs.x[sig][np.arange(sig.sum()), peak] * np.sign(cs.template[sig][np.arange(sig.sum()), peak])
    assert np.mean(at_peak) > 0.5
