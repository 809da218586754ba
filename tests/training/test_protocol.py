"""The protocol: validated stage settings from conf/stage, stop rules and the lr schedule (no training)."""

from __future__ import annotations

import copy
import math

import pytest
import yaml
from omegaconf import OmegaConf

from axionml.config import compose_config
from axionml.exceptions import ConfigError
from axionml.training.protocol import PAPER_STAGES, Protocol, StageSpec
from axionml.training.run import load_protocol


@pytest.fixture(scope="module")
def base_cfg():
    return compose_config([])


def _stage(**kwargs) -> StageSpec:
    base = dict(name="s", data="high", mode="supervised", optimizer="adamw", lr=1e-3, max_epochs=10)
    return StageSpec(**{**base, **kwargs})


def test_protocol_matches_the_paper(base_cfg):
    protocol = load_protocol(base_cfg)
    assert isinstance(protocol, Protocol) and protocol.names == list(PAPER_STAGES)
    specs = {s.name: s for s in protocol.stages}
    assert specs["pretrain"].mode == "autoencoder" and specs["pretrain"].stop == "sustained"
    assert specs["pretrain"].threshold == 1.0 and specs["pretrain"].patience == 5
    assert specs["high"].mode == "autoencoder" and specs["high"].optimizer == "adam" and specs["high"].lr == 1e-3
    assert specs["high"].stop == "early_stopping" and specs["high"].patience == 5
    assert (specs["medium"].mode, specs["medium"].optimizer, specs["medium"].weight_decay) == \
        ("supervised", "adamw", 1e-4)
    assert (specs["medium"].lr, specs["medium"].lr_end, specs["medium"].max_epochs) == (1e-3, 3e-4, 50)
    for name in ("low", "extremely_low"):
        assert (specs[name].lr, specs[name].lr_end, specs[name].max_epochs) == (1e-4, None, 50)
    assert specs["high"].trainable_parts() == ("encoder", "latent", "decoder")
    assert specs["medium"].trainable_parts() == ("encoder", "head")
    assert protocol.target_fpr == 0.05 and protocol.n_clusters == 2
    assert protocol.total_epochs() == 100 + 100 + 50 + 50 + 50


@pytest.mark.parametrize("option,names", [("curriculum", list(PAPER_STAGES)), ("pretrain", ["pretrain"]),
                                          ("medium", ["medium"]), ("mixed", ["mixed"])])
def test_stage_options_build_their_protocol(option, names):
    overrides = [f"stage={option}"] + (["init_ckpt=x.ckpt"] if option in ("medium",) else [])
    protocol = load_protocol(compose_config(overrides))
    assert protocol.names == names and protocol.name == option


def test_mixed_stage_trains_on_every_tier():
    (mixed,) = load_protocol(compose_config(["stage=mixed"])).stages
    assert mixed.data == ("high", "medium", "low", "extremely_low") and mixed.mode == "supervised"


@pytest.mark.parametrize("override,field", [
    ("stage.protocol.medium.lr=0", "stage.protocol.medium.lr"),
    ("stage.protocol.low.lr=-1e-4", "stage.protocol.low.lr"),
    ("stage.protocol.high.max_epochs=0", "stage.protocol.high.max_epochs"),
    ("stage.protocol.medium.lr_end=-3e-4", "stage.protocol.medium.lr_end"),
    ("stage.protocol.pretrain.patience=0", "stage.protocol.pretrain.patience"),
    ("stage.protocol.low.stop=sometimes", "stage.protocol.low.stop"),
    ("stage.protocol.low.mode=clustering", "stage.protocol.low.mode"),
    ("stage.protocol.low.optimizer=sgd", "stage.protocol.low.optimizer"),
    ("++stage.protocol.low.label_fraction=0", "stage.protocol.low.label_fraction"),
    ("++stage.protocol.low.label_fraction=1.5", "stage.protocol.low.label_fraction"),
    ("++stage.protocol.low.monitor_mode=up", "stage.protocol.low.monitor_mode"),
    ("++stage.protocol.low.trainable=[encoder,wings]", "stage.protocol.low.trainable"),
    ("+stage.protocol.low.colour=red", "stage.protocol.low"),
    ("stage.run=[pretrain,warmup]", "stage.run"),
    ("stage.run=[low,low]", "stage.run"),
    ("stage.run=[]", "stage.run"),
    ("stage.target_fpr=1.0", "stage.target_fpr"),
    ("stage.target_fpr=0", "stage.target_fpr"),
    ("stage.n_clusters=1", "stage.n_clusters"),
])
def test_bad_protocol_values_name_the_field(base_cfg, override, field):
    key, value = override.lstrip("+").split("=", 1)
    cfg = copy.deepcopy(base_cfg)
    OmegaConf.update(cfg, key, yaml.safe_load(value), force_add=True)  # as the override would (one compose)
    with pytest.raises(ConfigError, match="^" + field.replace(".", r"\.")):
        load_protocol(cfg)


def test_unknown_stage_option_is_refused():
    with pytest.raises(ConfigError, match="stage"):
        compose_config(["stage=warmup"])


def test_lr_is_constant_or_a_cosine_from_lr_to_lr_end():
    assert _stage(lr=1e-4).lr_at(0) == _stage(lr=1e-4).lr_at(9) == 1e-4
    spec = _stage(lr=1e-3, lr_end=3e-4, max_epochs=5)
    lrs = [spec.lr_at(e) for e in range(7)]
    assert lrs[0] == pytest.approx(1e-3) and lrs[4] == pytest.approx(3e-4) and lrs[6] == pytest.approx(3e-4)
    assert all(a > b for a, b in zip(lrs[:4], lrs[1:5]))  # strictly decreasing over the stage
    assert lrs[2] == pytest.approx(3e-4 + 0.5 * 7e-4)  # half way: the mean of the two
    assert _stage(lr=1e-3, lr_end=3e-4, max_epochs=1).lr_at(0) == pytest.approx(1e-3)


def test_sustained_stop_needs_patience_epochs_in_a_row_at_the_threshold():
    spec = _stage(stop="sustained", threshold=1.0, patience=3, max_epochs=20)
    assert spec.stop_reason([1.0, 1.0]) is None
    assert spec.stop_reason([1.0, 1.0, 0.99, 1.0, 1.0]) is None  # the streak was broken
    assert "for 3 epochs" in spec.stop_reason([0.5, 1.0, 1.0, 1.0])
    low = _stage(stop="sustained", threshold=0.1, patience=2, monitor="val/loss", monitor_mode="min")
    assert low.stop_reason([0.3, 0.09]) is None and low.stop_reason([0.3, 0.09, 0.1]) is not None


def test_early_stopping_counts_epochs_since_the_last_real_improvement():
    spec = _stage(stop="early_stopping", patience=2, max_epochs=20)
    assert spec.stop_reason([0.5, 0.6, 0.6]) is None  # a tie is no improvement, but only 1 epoch since
    assert "no val/acc improvement for 2 epochs" in spec.stop_reason([0.5, 0.6, 0.6, 0.55])
    assert spec.stop_reason([0.5, 0.6, 0.55, 0.7]) is None  # improved at the last epoch
    strict = _stage(stop="early_stopping", patience=2, min_delta=0.05, max_epochs=20)
    assert strict.stop_reason([0.5, 0.52, 0.54]) is not None  # +0.02 steps are below min_delta
    lossy = _stage(stop="early_stopping", patience=1, monitor="val/loss", monitor_mode="min")
    assert lossy.stop_reason([1.0, 0.8]) is None and lossy.stop_reason([1.0, 0.8, 0.9]) is not None


def test_every_stage_stops_at_max_epochs_and_none_runs_them_all():
    spec = _stage(stop="none", max_epochs=3)
    assert spec.stop_reason([0.1, 0.2]) is None and spec.stop_reason([0.1, 0.2, 0.3]) == "max_epochs=3"
    assert _stage(stop="sustained", threshold=0.5, patience=5, max_epochs=2).stop_reason([0.9, 0.9]) == "max_epochs=2"


def test_best_keeps_the_later_of_equal_values_in_the_monitors_direction():
    assert _stage().improved(0.7, 0.7) and _stage().improved(0.8, 0.7) and not _stage().improved(0.6, 0.7)
    assert _stage(monitor_mode="min").improved(0.6, 0.7) and not _stage(monitor_mode="min").improved(0.8, 0.7)
    assert _stage().improved(float("-inf"), None)
    assert not math.isnan(_stage(lr=1e-3, lr_end=1e-4).lr_at(100))
