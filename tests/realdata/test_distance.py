"""Distances with their uncertainty (parallax, NE2001, DM/<n_e>), the column along the line of sight, and the
limit marginalised over the distance."""

from __future__ import annotations

import importlib.util
import math
from types import SimpleNamespace

import numpy as np
import pytest

from axionml.exceptions import ConfigError
from axionml.realdata.distance import (
    KPC_M,
    add_distance_limits,
    line_of_sight_column,
    marginalised_upper_limit,
    pulsar_distance,
)
from axionml.realdata.settings import RealDataSettings

B1855 = {"dm_pc_cm3": 13.3, "galactic_deg": (42.29, 3.06)}


def pulsar(px=float("nan"), px_err=float("nan"), **kw):
    return SimpleNamespace(px_mas=px, px_err_mas=px_err, **{**B1855, **kw})


def test_significant_parallax_is_used_with_its_error():
    d = pulsar_distance(pulsar(1.2, 0.2), "dm")
    assert d.source == "parallax" and d.distance_m / KPC_M == pytest.approx(1 / 1.2)
    assert d.fractional_error == pytest.approx(0.2 / 1.2)
    nodes, weights = d.nodes()
    assert weights.sum() == pytest.approx(1.0) and np.all(nodes > 0)
    assert np.sum(weights * 1e3 * 3.0856775814913673e16 / nodes) == pytest.approx(1.2, rel=1e-6)   # mean PX


def test_weak_or_implausible_parallax_falls_back_to_dm_with_a_factor_two():
    weak = pulsar_distance(pulsar(0.5, 0.3), "dm")
    assert weak.source == "dm" and weak.distance_m / KPC_M == pytest.approx(13.3 / 0.03 / 1e3)
    assert weak.fractional_error == pytest.approx(1.0)                      # x2
    far = pulsar_distance(pulsar(14.6, 4.5, dm_pc_cm3=61.2), "dm")          # J0218+4232: 68 pc against ~2 kpc
    assert far.source == "dm" and "not used" in far.detail
    with pytest.raises(ConfigError, match="realdata.distance_model"):
        RealDataSettings(distance_model="ymw16")


@pytest.mark.skipif(importlib.util.find_spec("mwprop") is None, reason="mwprop (extra 'ne') not installed")
def test_ne2001_distance_of_b1855():
    d = pulsar_distance(pulsar(), "ne2001")
    assert d.source == "ne2001" and 0.8 < d.distance_m / KPC_M < 1.6      # NE2001: 1.17 kpc (DM/0.03: 0.44)
    assert d.sigma_ln == pytest.approx(0.4)


def test_no_position_or_no_mwprop_is_said():
    d = pulsar_distance(pulsar(galactic_deg=(float("nan"), float("nan"))), "ne2001")
    assert d.source == "dm" and "no sky position" in d.detail


def test_column_and_its_error_follow_the_distance():
    col = line_of_sight_column(pulsar(1.0, 0.1), rho_gev_cm3=0.4)
    assert col.profile == "uniform" and col.distance.source == "parallax"
    assert col.value / KPC_M == pytest.approx(0.4 * 1.01, rel=0.01)       # E[1/PX] = (1 + (σ/PX)²)/PX
    assert col.error / col.value == pytest.approx(0.1, rel=0.1)


def test_marginalised_limit():
    assert marginalised_upper_limit(0.0, 1.0, np.ones(1), np.ones(1)) == pytest.approx(1.95996, rel=1e-4)
    x, w = np.polynomial.hermite_e.hermegauss(24)
    factors = np.exp(math.log(2) * x)
    wide = marginalised_upper_limit(0.0, 1.0, factors, w / w.sum())
    assert wide > 1.96                                  # a distance uncertain by x2 weakens the limit
    rows = add_distance_limits([{"persistent_a_hat": 0.0, "persistent_a_sigma": 1.0}],
                               pulsar_distance(pulsar(0.5, 0.3), "dm"))
    assert rows[0]["persistent_inv_fa_95_gev_fixed_distance"] == pytest.approx(math.sqrt(1.95996), rel=1e-4)
    assert rows[0]["persistent_inv_fa_95_gev_distance_marginalised"] == pytest.approx(math.sqrt(wide), rel=1e-6)
