"""injection.per=pulsar: one signal (or none) per block, tiers and splits by block; per=epoch: the paper's."""

from __future__ import annotations

import json

import numpy as np
import pytest

from axionml.config import compose_config
from axionml.data.blocks import leakage
from axionml.data.build import _block_seed, _cached_context, build_curve_set, relevant_config
from axionml.data.curves import SPLIT_VAL
from axionml.data.plan import block_sizes, make_plan

SMALL = ["observation.channels_per_tile=4",    # 80 channels
         "data.n_per_tier=96", "data.n_test_per_tier=48", "data.epochs_per_block=12", "data.n_workers=1"]


def cfg_for(*extra: str):
    return compose_config([*SMALL, *extra])


@pytest.fixture(scope="module")
def pulsar_set():
    return build_curve_set(cfg_for(), "high")


def test_block_sizes_are_even_in_number_and_never_one_epoch():
    for n, size in [(96, 12), (10_000, 64), (2000, 64), (13, 64), (65, 64)]:
        sizes = block_sizes(n, size)
        assert sizes.sum() == n and sizes.size % 2 == 0 and sizes.max() <= size
        assert sizes.max() - sizes.min() <= 1


def test_every_epoch_of_a_block_carries_the_same_signal_or_none(pulsar_set):
    cs = pulsar_set
    assert cs.attrs["injection_per"] == "pulsar" and cs.attrs["optimal_likelihood"] == "exact"
    np.testing.assert_array_equal(np.bincount(cs.block), np.full(8, 12))
    labels = []
    for b in np.unique(cs.block):
        rows = cs.block == b
        labels.append(cs.label[rows][0])
        assert np.all(cs.label[rows] == cs.label[rows][0])
        assert np.all(cs.split[rows] == cs.split[rows][0])                   # split by block
        if cs.label[rows][0] == 1:
            assert np.unique(cs.m_a_ev[rows]).size == 1 and np.unique(cs.inv_fa_gev[rows]).size == 1
            np.testing.assert_array_equal(cs.template[rows], np.tile(cs.template[rows][0], (12, 1)))
            np.testing.assert_allclose(cs.snr_block[rows], np.sqrt(12) * cs.snr_peak[rows], rtol=1e-6)
        else:
            assert np.all(cs.template[rows] == 0) and np.all(cs.snr_block[rows] == 0)
    assert sum(labels) == 4                                                   # half the blocks
    for value in (0, 1):                                                       # one block of each in validation
        assert np.sum((cs.split == SPLIT_VAL) & (cs.label == value)) == 12


def test_a_persistent_signal_enters_x_as_its_projected_template():
    """Radiometer noise off: x is exactly what the timing fit leaves of the template, P_⊥ s/σ."""
    cs = build_curve_set(cfg_for("noise.radiometer=false"), "high")
    sig = cs.label == 1
    np.testing.assert_allclose(cs.x[sig], cs.project(cs.template[sig]), atol=2e-5)
    assert np.all(cs.x[~sig] == 0)
    lost = np.linalg.norm(cs.template[sig] - cs.project(cs.template[sig]), axis=1)
    assert np.all(lost > 0)                                                   # the offset and ν⁻² parts are gone


def test_tier_snr_block_bounds_the_whole_block_snr():
    cs = build_curve_set(cfg_for("injection.tier_snr=block"), "high")
    sig = cs.label == 1
    assert np.all((cs.snr_block[sig] >= 1.5) & (cs.snr_block[sig] < 2.0))
    np.testing.assert_allclose(cs.snr_peak[sig], cs.snr_block[sig] / np.sqrt(12), rtol=1e-6)


def test_per_epoch_injection_is_the_papers_setup_and_labelled():
    cs = build_curve_set(cfg_for("injection.per=epoch"), "high")
    assert cs.attrs["injection_per"] == "epoch"
    assert cs.attrs["optimal_likelihood"] == "white-noise approximation"     # signals leak into the shared fit
    assert cs.label.sum() == 48
    mixed = [np.unique(cs.label[cs.block == b]).size == 2 for b in np.unique(cs.block)]
    assert any(mixed)
    sig = cs.label == 1
    assert np.unique(cs.m_a_ev[sig]).size == sig.sum()                        # one mass per curve
    np.testing.assert_array_equal(cs.snr_block[sig], cs.snr_peak[sig])


def _context(cfg):
    return _cached_context(json.dumps(relevant_config(cfg), sort_keys=True, default=str))


def test_the_plan_never_depends_on_the_fidelity_level():
    plans = []
    for extra in ((), ("simulator=toa",)):
        ctx = _context(cfg_for(*extra))
        plans.append(make_plan(ctx.spec, ctx.injection, "high", 0))
    for key in ("label", "split", "block"):
        np.testing.assert_array_equal(getattr(plans[0], key), getattr(plans[1], key))


@pytest.mark.parametrize(("per", "leaks"), [("pulsar", False), ("epoch", True)])
def test_signal_leaks_into_noise_curves_only_when_it_shares_their_fit(per, leaks):
    """Same noise, with and without the block's signals: the noise curves differ only with per=epoch."""
    ctx = _context(cfg_for(f"injection.per={per}", "data=matched"))   # matched SNR 8–10: a clear leak if any
    plan = make_plan(ctx.spec, ctx.injection, "high", 0)
    diffs = [leakage(ctx, plan.rows(b), _block_seed(0, "high", b)) for b in range(plan.n_blocks)]
    rms = float(np.sqrt(np.mean(np.concatenate(diffs) ** 2)))
    if leaks:
        assert rms > 1e-3
    else:
        assert rms == 0.0
