"""The shared scalar validators: integers, numbers, choices (a bool is none of them)."""

from __future__ import annotations

import numpy as np
import pytest

from axionml.exceptions import ConfigError, require_choice, require_int, require_number


@pytest.mark.parametrize("value, expected", [(3, 3), (np.int64(4), 4), (0, 0)])
def test_integers_pass_and_come_back_as_int(value, expected):
    out = require_int("n", value, ge=0)
    assert out == expected and type(out) is int


@pytest.mark.parametrize("value, allowed", [(True, "an integer >= 1"), (2.0, "an integer >= 1"),
                                            ("3", "an integer >= 1"), (0, "an integer >= 1"),
                                            (None, "an integer >= 1")])
def test_non_integers_and_out_of_range_values_are_refused(value, allowed):
    with pytest.raises(ConfigError) as info:
        require_int("data.n", value, ge=1)
    assert info.value.field == "data.n" and info.value.allowed == allowed


def test_integer_ranges_none_and_hints():
    assert require_int("n", None, ge=0, allow_none=True) is None
    with pytest.raises(ConfigError, match=r"null or an integer in \[1, 4\] \(tiles\)"):
        require_int("n", 5, ge=1, le=4, allow_none=True, hint="tiles")


@pytest.mark.parametrize("value", [True, "1.0", float("nan"), float("inf"), None, [1.0]])
def test_numbers_must_be_finite_reals(value):
    with pytest.raises(ConfigError, match="a finite number"):
        require_number("x", value)


def test_number_bounds_open_and_closed():
    assert require_number("x", 1, ge=1) == 1.0 and require_number("x", 0.5, le=0.5) == 0.5
    assert type(require_number("x", np.float32(0.5), gt=0, lt=1)) is float
    for kwargs, text in [({"gt": 1}, "> 1"), ({"le": 0.5}, "<= 0.5"), ({"gt": 0, "le": 0.5}, "in (0, 0.5]"),
                         ({"ge": 2, "lt": 3}, "in [2, 3)")]:
        with pytest.raises(ConfigError) as info:
            require_number("x", 1 if "ge" not in kwargs else 5, **kwargs)
        assert info.value.allowed == f"a finite number {text}"
    assert require_number("x", None, gt=0, allow_none=True) is None


def test_choices():
    assert require_choice("mode", "a", ("a", "b")) == "a"
    with pytest.raises(ConfigError) as info:
        require_choice("mode", True, ("a", "b"))
    assert info.value.allowed == "'a' | 'b'"
