"""load_spec builds the spec of one resolved ``data`` node once per process and hands out copies."""

from __future__ import annotations

import pytest
from omegaconf import OmegaConf

from axionml.config import compose_config
from axionml.data.tiers import load_spec
from axionml.exceptions import ConfigError


def test_cached_specs_are_equal_copies_in_the_configured_tier_order():
    data = OmegaConf.to_container(compose_config(["data=matched"]).data, resolve=True)
    data["tiers"] = {"low": [4.0, 6.0], "high": [8.0, 10.0], "medium": [6.0, 8.0]}
    first, second = load_spec(data), load_spec(data)
    assert first.tier_names == ["low", "high", "medium"]          # not sorted: the tier field indexes this order
    assert first == second and first is not second
    first.tiers["low"] = (0.0, 1.0)
    assert tuple(load_spec(data).tiers["low"]) == (4.0, 6.0)          # a caller's change does not leak


def test_bad_values_still_fail_every_time():
    cfg = compose_config(["data.n_per_tier=3"])
    for _ in range(2):
        with pytest.raises(ConfigError, match="data.n_per_tier"):
            load_spec(cfg.data)
