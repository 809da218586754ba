"""The curve-set builder: y0/y1 logic, tiers, splits, determinism, caching, bad input (analytic level)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from axionml import cli
from axionml.commands.build_data import run
from axionml.config import compose_config
from axionml.data.build import build_curve_set, config_hash, curve_set_path, ensure_curve_set
from axionml.data.curves import SPLIT_TEST, SPLIT_TRAIN, SPLIT_VAL, CurveSet
from axionml.exceptions import ConfigError

SMALL = ["observation.channels_per_tile=8",   # 160 channels
         "data.n_per_tier=40", "data.n_test_per_tier=20", "data.n_pretrain_pairs=25",
         "data.epochs_per_block=16", "data.n_workers=1"]


def small_cfg(*extra: str):
    return compose_config([*SMALL, *extra])


@pytest.fixture(scope="module")
def paper_sets(tmp_path_factory):
    """Every set of the paper tiers (analytic level), built once for the module."""
    cfg = small_cfg(f"paths.data_dir={tmp_path_factory.mktemp('curves')}")
    return cfg, {which: CurveSet.load(ensure_curve_set(cfg, which))
                 for which in ("pretrain", "high", "extremely_low", "test")}


def test_defaults_pair_analytic_with_the_linear_fit_and_toa_with_pint():
    assert compose_config([]).denoise._target_.endswith("LinearFitDenoiser")
    assert compose_config(["denoise=theory"]).denoise._target_.endswith("TheorySubtraction")
    assert compose_config(["simulator=toa"]).denoise._target_.endswith("PintGlsDenoiser")
    assert compose_config(["simulator=waterfall"]).denoise._target_.endswith("PintGlsDenoiser")
    assert compose_config(["simulator=toa", "denoise.fast_path=true"]).denoise.fast_path is True


def test_tier_set_snrs_labels_and_split(paper_sets):
    cfg, sets = paper_sets
    for which, (low, high) in (("high", (1.5, 2.0)), ("extremely_low", (0.1, 0.5))):
        cs = sets[which]
        assert len(cs) == 40 and cs.n_chan == 160
        sig = cs.label == 1
        assert sig.sum() == 20                                   # 4 blocks of 10 epochs, 2 with a signal
        np.testing.assert_array_equal(np.bincount(cs.block), [10, 10, 10, 10])
        assert np.all((cs.snr_peak[sig] >= low) & (cs.snr_peak[sig] < high))
        assert np.all(cs.snr_matched[sig] >= cs.snr_peak[sig] - 1e-6)
        assert np.all(cs.snr_peak[~sig] == 0) and np.all(np.isnan(cs.m_a_ev[~sig]))
        assert np.all(cs.inv_fa_gev[sig] > 0)
        assert np.all(cs.tier == cs.tier_names.index(which))
        for value in (0, 1):                                     # one block of each label in validation
            assert np.sum((cs.split == SPLIT_VAL) & (cs.label == value)) == 10
        assert set(np.unique(cs.split)) == {SPLIT_TRAIN, SPLIT_VAL}
        assert cs.attrs["simulator"] == "analytic" and cs.attrs["snr_definition"] == "peak"
        assert cs.attrs["convention"] == "physical" and cs.attrs["which"] == which
        assert cs.tier_names == ["high", "medium", "low", "extremely_low"]


def test_x_is_the_whitened_y_k_minus_y(paper_sets):
    _, sets = paper_sets
    cs = sets["high"]
    noise = cs.x[cs.label == 0]
    assert abs(noise.mean()) < 0.05 and abs(noise.std() - 1) < 0.05
    # a label-1 curve is noise + what the timing fit leaves of the template (offset and ν⁻² removed)
    assert cs.nuisance_basis.shape == (2, cs.n_chan)
    sig = np.flatnonzero(cs.label == 1)
    resid = cs.x[sig] - cs.project(cs.template[sig])
    assert abs(resid.std() - 1) < 0.05
    np.testing.assert_allclose(np.max(np.abs(cs.template[sig]), axis=1), cs.snr_peak[sig], rtol=1e-5)


def test_pretrain_pairs_noise_and_noiseless_signal(paper_sets):
    _, sets = paper_sets
    cs = sets["pretrain"]
    assert len(cs) == 50
    np.testing.assert_array_equal(cs.label, np.tile([0, 1], 25))
    assert np.all(cs.tier == -1)
    sig = cs.label == 1
    np.testing.assert_allclose(cs.x[sig], cs.project(cs.template[sig]), atol=1e-6)   # x = P_⊥ s/σ exactly
    assert np.all((cs.snr_peak[sig] >= 0.1) & (cs.snr_peak[sig] < 2.0))  # span of the tiers
    assert abs(cs.x[~sig].std() - 1) < 0.1
    np.testing.assert_array_equal(cs.split[0::2], cs.split[1::2])       # a pair stays together
    np.testing.assert_array_equal(cs.block[0::2], cs.block[1::2])
    val_blocks = np.unique(cs.block[cs.split == SPLIT_VAL])
    assert val_blocks.size == 1 and np.all(cs.split[np.isin(cs.block, val_blocks)] == SPLIT_VAL)


def test_test_set_has_equal_shares_of_every_tier(paper_sets):
    _, sets = paper_sets
    cs = sets["test"]
    assert len(cs) == 80
    np.testing.assert_array_equal(np.bincount(cs.tier), [20, 20, 20, 20])
    for t in range(4):
        assert np.sum(cs.label[cs.tier == t]) == 10
    assert np.all(cs.split == SPLIT_TEST)
    ranges = json.loads(cs.attrs["tier_ranges"])
    for t, name in enumerate(cs.tier_names):
        sig = (cs.tier == t) & (cs.label == 1)
        low, high = ranges[name]
        assert np.all((cs.snr_peak[sig] >= low) & (cs.snr_peak[sig] < high))


def test_matched_tiers_bound_the_matched_snr():
    cs = build_curve_set(small_cfg("data=matched"), "medium")
    sig = cs.label == 1
    assert np.all((cs.snr_matched[sig] >= 6.0) & (cs.snr_matched[sig] < 8.0))
    assert cs.attrs["snr_definition"] == "matched"


def test_same_arrays_for_one_and_two_workers():
    one = build_curve_set(small_cfg("data.n_workers=1"), "low")
    two = build_curve_set(small_cfg("data.n_workers=2"), "low")
    for name in ("x", "label", "snr_peak", "m_a_ev", "split", "template"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name))
    assert config_hash(small_cfg("data.n_workers=1"), "low") == config_hash(small_cfg("data.n_workers=2"), "low")
    other_seed = build_curve_set(small_cfg("seed=1"), "low")
    assert not np.array_equal(other_seed.x, one.x)


def test_sets_differ_from_each_other(paper_sets):
    _, sets = paper_sets
    assert not np.allclose(sets["high"].x[:, :10], sets["extremely_low"].x[:, :10])


def test_cache_is_reused_by_hash_and_rebuilt_when_the_config_changes(tmp_path):
    cfg = small_cfg(f"paths.data_dir={tmp_path}")
    path = ensure_curve_set(cfg, "medium")
    assert path.parent == tmp_path / "curves" and path.name.startswith("medium-")
    stamp = path.stat().st_mtime_ns
    assert ensure_curve_set(small_cfg(f"paths.data_dir={tmp_path}", "data.n_workers=2"), "medium") == path
    assert path.stat().st_mtime_ns == stamp                                 # not rewritten
    changed = ensure_curve_set(small_cfg(f"paths.data_dir={tmp_path}", "noise.radiometer_scale=2.0"), "medium")
    assert changed != path and changed.is_file()
    path.write_bytes(b"corrupt")                                           # a damaged cache is rebuilt
    assert CurveSet.load(ensure_curve_set(cfg, "medium")).attrs["which"] == "medium"
    assert not list((tmp_path / "curves").glob("*.tmp"))


def test_build_data_command_prints_the_path(tmp_path, capsys):
    code = cli.main(["build-data", *SMALL, f"paths.data_dir={tmp_path}", "data.which=high"])
    assert code == 0
    printed = capsys.readouterr().out.strip().splitlines()
    assert printed == [str(curve_set_path(small_cfg(f"paths.data_dir={tmp_path}"), "high"))]
    paths = run(small_cfg(f"paths.data_dir={tmp_path}", "data.which=all"))
    assert [p.name.split("-")[0] for p in paths] == ["pretrain", "high", "medium", "low", "extremely_low", "test"]


@pytest.mark.parametrize(("override", "field"), [
    ("data.tiers.high=[2.0,1.5]", "data.tiers.high"),
    ("data.tiers.low=[0.5,0.5]", "data.tiers.low"),
    ("data.snr_definition=loud", "data.snr_definition"),
    ("data.n_per_tier=41", "data.n_per_tier"),
    ("data.val_fraction=1.5", "data.val_fraction"),
    ("data.which=huge", "data.which"),
    ("+data.bogus=1", "data"),
])
def test_bad_config_is_one_clear_error_and_writes_nothing(tmp_path, capsys, override, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        ensure_curve_set(small_cfg(f"paths.data_dir={tmp_path}", override), "high")
    assert cli.main(["build-data", *SMALL, f"paths.data_dir={tmp_path}", override]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "curves").exists() or not list((tmp_path / "curves").iterdir())


def test_unknown_which_lists_the_sets(tmp_path):
    with pytest.raises(ConfigError, match="which.*'pretrain'.*'high'.*'test'"):
        ensure_curve_set(small_cfg(f"paths.data_dir={tmp_path}"), "validation")


def test_theory_subtraction_with_a_red_noise_level_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="denoise"):
        ensure_curve_set(small_cfg(f"paths.data_dir={tmp_path}", "simulator=toa", "denoise=theory"), "high")


@pytest.mark.parametrize("seed", ["abc", "1.5"])
def test_non_integer_seed_names_the_field(tmp_path, seed):
    with pytest.raises(ConfigError, match="^seed"):
        ensure_curve_set(small_cfg(f"paths.data_dir={tmp_path}", f"seed={seed}"), "high")


@pytest.mark.parametrize("override", ["data.epochs_per_block=1", "data.n_per_tier=2"])
def test_one_epoch_block_at_a_red_noise_level_names_epochs_per_block(tmp_path, override):
    cfg = small_cfg(f"paths.data_dir={tmp_path}", "simulator=toa", "denoise.fast_path=true", override)
    with pytest.raises(ConfigError, match=r"^data\.epochs_per_block"):
        ensure_curve_set(cfg, "high")


@pytest.mark.slow  # starts two worker processes that import PINT
def test_config_error_in_a_worker_process_names_the_field(tmp_path):
    """A ConfigError raised inside a joblib worker reaches the caller as itself, not BrokenProcessPool."""
    cfg = small_cfg(f"paths.data_dir={tmp_path}", "simulator=toa",            # the full PINT fit, in the workers
                    "data.epochs_per_block=20", "data.n_workers=2", "pulsar.ra=abc")
    with pytest.raises(ConfigError, match="par_text"):
        ensure_curve_set(cfg, "high")
    assert not (tmp_path / "curves").exists() or not list((tmp_path / "curves").iterdir())
