"""Shapes and behaviour of the attention-InceptionTime parts (models/)."""

from __future__ import annotations

import pytest
import torch

from axionml.exceptions import ConfigError
from axionml.models.attention import TemporalAttention
from axionml.models.backbone import InceptionBackbone
from axionml.models.network import AttentionInceptionNet

TINY = dict(n_filters=4, depth=3, kernel_sizes=[9, 5, 3], lstm_hidden=8, decoder_hidden=8, decoder_kernel_size=3)


@pytest.fixture(scope="module")
def tiny_net():
    torch.manual_seed(0)
    return AttentionInceptionNet(**TINY).eval()


@pytest.mark.parametrize("n_chan", [64, 100, 640])
def test_network_shapes_for_several_channel_counts(tiny_net, n_chan):
    x = torch.randn(3, 1, n_chan)
    assert tiny_net(x).shape == (3, 2)
    assert tiny_net.reconstruct(x).shape == (3, 1, n_chan)
    assert tiny_net.embed(x).shape == (3, tiny_net.feature_dim)
    assert tiny_net.encoder(x).shape == (3, 4 * TINY["n_filters"], n_chan)
    # (B, L) input is the same as (B, 1, L)
    torch.testing.assert_close(tiny_net(x[:, 0, :]), tiny_net(x))


def test_backbone_exposes_out_channels_and_keeps_length():
    backbone = InceptionBackbone(in_channels=1, n_filters=6, depth=3, kernel_sizes=[9, 5, 3])
    assert backbone.out_channels == 24
    assert backbone(torch.randn(2, 1, 50)).shape == (2, 24, 50)
    assert InceptionBackbone(n_filters=2, depth=1, kernel_sizes=40).kernel_sizes == [39, 19, 9]


@pytest.mark.parametrize("bad", [[8, 5, 3], [9, 5], [0, 3, 1]])
def test_backbone_rejects_bad_kernel_sizes(bad):
    with pytest.raises(ConfigError, match="model.kernel_sizes"):
        InceptionBackbone(n_filters=2, depth=1, kernel_sizes=bad)


def test_attention_gate_is_per_step_in_unit_interval_and_reweights():
    torch.manual_seed(1)
    attention = TemporalAttention(in_features=5, lstm_hidden=4)
    features = 10 * torch.randn(4, 5, 33)
    gate = attention.gate(features)
    assert gate.shape == (4, 33, 1)
    assert torch.all(gate > 0) and torch.all(gate < 1)
    out = attention(features)
    torch.testing.assert_close(out, features * gate.transpose(1, 2))
    # one gate per position shared by all features: the ratio out/features is constant across features
    ratio = out / features
    torch.testing.assert_close(ratio, ratio[:, :1, :].expand_as(ratio))


def test_attention_gate_depends_on_context():
    torch.manual_seed(2)
    attention = TemporalAttention(in_features=3, lstm_hidden=4)
    features = torch.randn(1, 3, 20)
    changed = features.clone()
    changed[0, :, 15:] += 5.0  # the BLSTM is bidirectional: later positions change earlier gates
    assert not torch.allclose(attention.gate(features)[0, :10], attention.gate(changed)[0, :10])


def test_head_and_decoder_share_one_encoder():
    net = AttentionInceptionNet(**TINY)
    x = torch.randn(2, 64)
    assert net(x).shape == (2, 2)
    assert net.reconstruct(x).shape == (2, 1, 64)
    encoder_params = {id(p) for p in net.encoder.parameters()}
    assert encoder_params and not encoder_params & {id(p) for p in net.head.parameters()}
    assert not encoder_params & {id(p) for p in net.decoder.parameters()}


def test_head_has_paper_layers_and_dropout_is_config():
    net = AttentionInceptionNet(**{**TINY, "dropout": 0.3})
    assert isinstance(net.head.norm, torch.nn.BatchNorm1d)
    assert net.head.dropout.p == pytest.approx(0.3)
    assert net.head.linear.out_features == 2
    with pytest.raises(ConfigError, match="model.dropout"):
        AttentionInceptionNet(**{**TINY, "dropout": 1.5})
    with pytest.raises(ConfigError, match="model.lstm_hidden"):
        AttentionInceptionNet(**{**TINY, "lstm_hidden": 0})


def test_training_mode_learns_a_trivial_task():
    """A few Adam steps separate bumps from flat curves: gradients reach every part."""
    torch.manual_seed(3)
    net = AttentionInceptionNet(**TINY)
    x = torch.randn(32, 1, 64) * 0.1
    y = torch.arange(32) % 2
    x[y == 1, 0, 30:34] += 3.0
    optimiser = torch.optim.Adam(net.parameters(), lr=1e-2)
    for _ in range(30):
        optimiser.zero_grad()
        loss = torch.nn.functional.cross_entropy(net(x), y)
        loss.backward()
        optimiser.step()
    assert loss.item() < 0.3
    assert net.encoder.attention.lstm.weight_ih_l0.grad is not None
