"""Both denoise configs compose and instantiate their class."""

from __future__ import annotations

import pytest
from hydra.utils import instantiate

from axionml.config import compose_config
from axionml.denoise import PintGlsDenoiser, TheorySubtraction


@pytest.mark.parametrize("option, cls", [("pint_gls", PintGlsDenoiser), ("theory", TheorySubtraction)])
def test_denoise_group_instantiates(option, cls):
    cfg = compose_config([f"denoise={option}"])
    assert isinstance(instantiate(cfg.denoise), cls)


def test_fast_path_and_fit_settings_override():
    cfg = compose_config(["denoise=pint_gls", "denoise.fast_path=true", "denoise.fit_params=[F0]",
                          "denoise.max_iterations=3"])
    denoiser = instantiate(cfg.denoise)
    assert denoiser.fast_path and denoiser.fit_params == ("F0",) and denoiser.max_iterations == 3
