"""The evaluate config group builds EvaluateSettings; every bad value is one error naming its field."""

from __future__ import annotations

import copy

import pytest

from axionml.commands.common import evaluate_settings
from axionml.config import compose_config
from axionml.evaluate.settings import EfficiencySettings, EvaluateSettings, OptimalSettings
from axionml.exceptions import ConfigError


def test_the_default_config_builds_the_settings_classes():
    settings = evaluate_settings(compose_config([]))
    assert isinstance(settings, EvaluateSettings)
    assert isinstance(settings.optimal, OptimalSettings)
    assert settings.efficiency.definitions == ("peak", "matched")
    assert settings.predict.threshold is settings.threshold is None  # null: the checkpoint's operating point
    assert settings.efficiency.snr_values()[[0, -1]].tolist() == [0.0, 8.0]


@pytest.fixture(scope="module")
def base_cfg():
    return compose_config(["evaluate.efficiency.enabled=false"])


@pytest.mark.parametrize("override, field", [
    ("evaluate.threshold=true", "evaluate.threshold"),
    ("evaluate.threshold=1.5", "evaluate.threshold"),
    ("evaluate.bound_only=1", "evaluate.bound_only"),
    ("evaluate.seed=-1", "evaluate.seed"),
    ("evaluate.output_subdir=a/b", "evaluate.output_subdir"),
    ("evaluate.optimal.offsets_per_channel=2.0", "evaluate.optimal.offsets_per_channel"),
    ("+evaluate.optimal.bogus=1", "evaluate.optimal"),
    ("evaluate.peak_search.target_fpr=0", "evaluate.peak_search.target_fpr"),
    ("evaluate.efficiency.definitions=[peak,snr]", "evaluate.efficiency.definitions"),
    ("evaluate.efficiency.n_null=1", "evaluate.efficiency.n_null"),
    ("evaluate.efficiency.fprs=[0.05,1.0]", "evaluate.efficiency.fprs"),
    ("evaluate.efficiency.snr_max=-1", "evaluate.efficiency.snr_max"),
    ("evaluate.negative_control.ambiguous_band=[0.8,0.2]", "evaluate.negative_control.ambiguous_band"),
    ("evaluate.negative_control.extra_noise_sigma=nan", "evaluate.negative_control.extra_noise_sigma"),
    ("evaluate.ensemble.min_positive_fraction=1.5", "evaluate.ensemble.min_positive_fraction"),
    ("evaluate.ensemble.min_epochs=false", "evaluate.ensemble.min_epochs"),
    ("evaluate.ensemble.signal_snr=-2", "evaluate.ensemble.signal_snr"),
    ("evaluate.predict.threshold=2", "evaluate.predict.threshold"),
])
def test_bad_values_name_their_field_even_in_disabled_sections(base_cfg, override, field):
    # one composition for all cases: the override, parsed by Hydra's own parser, is set on a copy
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf, open_dict

    parsed = OverridesParser.create().parse_override(override)
    cfg = copy.deepcopy(base_cfg)
    with open_dict(cfg):
        OmegaConf.update(cfg, parsed.key_or_group, parsed.value(), force_add=parsed.is_add())
    with pytest.raises(ConfigError) as info:
        evaluate_settings(cfg)
    assert info.value.field == field and "\n" not in str(info.value)


def test_a_bad_value_on_the_command_line_is_one_line_and_exit_2(capsys):
    from axionml.cli import main

    assert main(["predict", "input=whatever.h5", "evaluate.ensemble.min_epochs=false"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("axionml: error: evaluate.ensemble.min_epochs")


def test_sections_may_be_given_as_objects_or_mappings():
    settings = EvaluateSettings(efficiency={"n_null": 10, "fprs": [0.1]}, optimal=OptimalSettings(threshold=1.0))
    assert settings.efficiency == EfficiencySettings(n_null=10, fprs=(0.1,))
    assert settings.optimal.threshold == 1.0
    with pytest.raises(ConfigError, match="evaluate.ensemble"):
        EvaluateSettings(ensemble=3)
