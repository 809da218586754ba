"""enterprise as the yardstick: B1855+09 L-wide_PUPPI at one mass, axionml's persistent limit against the
TOA-level enterprise model (par white noise with ECORR, red noise, timing model and epoch offsets marginalised)."""

from __future__ import annotations

import importlib.util

import pytest

pytestmark = [pytest.mark.filterwarnings("ignore"), pytest.mark.slow,
              pytest.mark.skipif(importlib.util.find_spec("enterprise") is None
                                 or importlib.util.find_spec("sksparse") is None,
                                 reason="enterprise-pulsar not installed (make pta, after apt-get install "
                                        "libsuitesparse-dev)")]


def test_b1855_limit_agrees_with_enterprise_within_25_percent():
    from axionml.realdata.enterprise_check import compare
    from axionml.realdata.toas import example_paths

    (row,) = compare(*example_paths(), backend="L-wide_PUPPI", positions=(0.5,))
    assert row["n_toa_with_signal"] == 2043 and row["delay"] in ("group", "paper")
    assert 0.75 < row["limit_ratio_axionml_over_enterprise"] < 1.25
    assert 0.75 < row["sigma_ratio_axionml_over_enterprise"] < 1.25
    assert abs(row["axionml_a_hat"] - row["enterprise_a_hat"]) < 0.5 * row["enterprise_a_sigma"]
