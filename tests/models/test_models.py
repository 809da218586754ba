"""Shapes and behaviour of the attention-InceptionTime parts (models/)."""

from __future__ import annotations

import pytest
import torch

from axionml.exceptions import ConfigError
from axionml.models.attention import TemporalAttention
from axionml.models.backbone import InceptionBackbone
from axionml.models.network import AttentionInceptionNet
from axionml.models.spec import NetworkSpec

TINY = dict(n_filters=4, depth=3, kernel_sizes=[9, 5, 3], lstm_hidden=8, latent_dim=6, latent_pool=4,
            decoder_hidden=16)


def _net(n_chan: int = 64, **overrides) -> AttentionInceptionNet:
    return AttentionInceptionNet(NetworkSpec(**{**TINY, **overrides}), n_chan)


@pytest.mark.parametrize("n_chan", [64, 100, 640])
def test_network_shapes_for_several_channel_counts(n_chan):
    torch.manual_seed(0)
    net = _net(n_chan).eval()
    x = torch.randn(3, 1, n_chan)
    assert net(x).shape == (3, 2)
    assert net.reconstruct(x).shape == (3, 1, n_chan)
    assert net.embed(x).shape == (3, TINY["latent_dim"]) and net.latent_dim == TINY["latent_dim"]
    assert net.encoder(x).shape == (3, 4 * TINY["n_filters"], n_chan)
    # (B, L) input is the same as (B, 1, L)
    torch.testing.assert_close(net(x[:, 0, :]), net(x))


def test_the_decoder_sees_the_latent_and_nothing_else():
    """Zeroing the latent (a hook on the bottleneck) changes every reconstruction, and makes them all equal."""
    torch.manual_seed(4)
    net = _net(100).eval()
    x = torch.randn(16, 1, 100)
    x[8:, 0, 40:44] += 5.0  # signal-like bumps on half of them
    with torch.no_grad():
        normal = net.reconstruct(x)
        handle = net.latent.register_forward_hook(lambda module, args, out: torch.zeros_like(out))
        try:
            zeroed = net.reconstruct(x)
        finally:
            handle.remove()
        # with the latent fixed, the input cannot reach the output any other way: all rows are the same
        torch.testing.assert_close(zeroed, zeroed[:1].expand_as(zeroed), rtol=0, atol=0)
        torch.testing.assert_close(zeroed[:1], net.decode(torch.zeros(1, net.latent_dim)))
        assert bool(((normal - zeroed).abs().amax(dim=(1, 2)) > 0).all())  # every reconstruction changed
        # swapping two curves' latents swaps their reconstructions
        z = net.embed(x)
        torch.testing.assert_close(net.decode(z.flip(0)), normal.flip(0))
    assert net.latent_dim < net.n_chan


def test_the_reconstruction_depends_on_the_input_only_through_the_latent():
    torch.manual_seed(5)
    net = _net(64)
    x = torch.randn(4, 1, 64, requires_grad=True)
    z = net.embed(x)
    out = net.decode(z)
    # d(out)/d(x) = d(out)/d(z) · d(z)/d(x): with the latent detached, no gradient reaches the input
    assert torch.autograd.grad(net.decode(z.detach()).sum(), x, allow_unused=True)[0] is None
    assert torch.autograd.grad(out.sum(), x)[0].abs().sum() > 0


def test_network_spec_validates_and_round_trips():
    spec = NetworkSpec(**TINY)
    assert NetworkSpec.from_mapping(spec.to_dict()) == spec and spec.kernel_sizes == (9, 5, 3)
    with pytest.raises(ConfigError, match="^model: unknown keys \\['_target_'\\]"):
        NetworkSpec.from_mapping({"_target_": "os.system", **TINY})
    with pytest.raises(ConfigError, match="^model.latent_dim"):
        NetworkSpec(**{**TINY, "latent_dim": 0})
    with pytest.raises(ConfigError, match="^model.n_filters: got a str"):
        NetworkSpec.from_mapping({**TINY, "n_filters": "8"})
    with pytest.raises(ConfigError, match="^model.bottleneck"):
        NetworkSpec(**{**TINY, "bottleneck": 1})
    assert NetworkSpec(**{**TINY, "kernel_sizes": 40}).kernel_sizes == (39, 19, 9)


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


def test_head_and_autoencoder_share_one_encoder():
    net = _net(64)
    x = torch.randn(2, 64)
    assert net(x).shape == (2, 2)
    assert net.reconstruct(x).shape == (2, 1, 64)
    encoder_params = {id(p) for p in net.encoder.parameters()}
    for part in ("head", "latent", "decoder"):
        assert encoder_params and not encoder_params & {id(p) for p in net.part(part).parameters()}


def test_head_has_paper_layers_and_dropout_is_config():
    net = _net(64, dropout=0.3)
    assert isinstance(net.head.norm, torch.nn.BatchNorm1d)
    assert net.head.dropout.p == pytest.approx(0.3)
    assert net.head.linear.out_features == 2
    with pytest.raises(ConfigError, match="model.dropout"):
        _net(64, dropout=1.5)
    with pytest.raises(ConfigError, match="model.lstm_hidden"):
        _net(64, lstm_hidden=0)


def test_training_mode_learns_a_trivial_task():
    """A few Adam steps separate bumps from flat curves: gradients reach every part."""
    torch.manual_seed(3)
    net = _net(64)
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
