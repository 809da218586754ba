"""The up-front check of every evaluate.* setting accepts the shipped configs and names a bad field."""

from __future__ import annotations

import pytest

from axionml.config import compose_config
from axionml.evaluate.settings import check_evaluate_settings
from axionml.exceptions import ConfigError


@pytest.mark.parametrize("overrides", [[], ["experiment=smoke"], ["experiment=paper"], ["evaluate.bound_only=true"],
                                       ["evaluate.ensemble.signal_snr=3", "evaluate.output_subdir=runs/a"]])
def test_shipped_configs_pass(overrides):
    check_evaluate_settings(compose_config(overrides).evaluate)


@pytest.mark.parametrize("override, field", [
    ("evaluate.efficiency.snr_step=0", "evaluate.efficiency.snr_step"),
    ("evaluate.threshold=nan", "evaluate.threshold"),
    ("evaluate.efficiency.fprs=[2]", "evaluate.efficiency.fprs"),
    ("evaluate.negative_control.ambiguous_band=[0.8,0.2]", "evaluate.negative_control.ambiguous_band"),
])
def test_a_bad_setting_is_named(override, field):
    with pytest.raises(ConfigError, match=f"^{field}: "):
        check_evaluate_settings(compose_config([override]).evaluate)


def test_bound_only_skips_the_network_settings():
    cfg = compose_config(["evaluate.bound_only=true", "evaluate.threshold=7", "evaluate.ensemble.n_epochs=0"])
    check_evaluate_settings(cfg.evaluate)
    with pytest.raises(ConfigError, match="evaluate.efficiency.n_null"):
        check_evaluate_settings(compose_config(["evaluate.bound_only=true", "evaluate.efficiency.n_null=1"]).evaluate)
