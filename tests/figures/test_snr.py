"""``axionml figure snr``: the paper's y1 − y / y0 − y comparison, forced into the paper convention."""

from __future__ import annotations

import numpy as np

from axionml import cli
from axionml.commands.figure import paper_convention_config
from axionml.config import compose_config
from axionml.data.build import build_context, relevant_config
from axionml.figures.snr import PAPER_EXAMPLES, simulate_example


def test_examples_use_the_paper_convention_and_differ_only_by_the_signal():
    cfg = paper_convention_config(compose_config([]))
    assert cfg.physics.convention == "paper"
    ctx = build_context(relevant_config(cfg))
    # the paper's 1/f_a = 1e-10 GeV⁻¹ gives ~1e-26 s, below float64 resolution of the ~50 ms
    # dispersion delay; 1/f_a = 0.1 GeV⁻¹ (delays ∝ (1/f_a)², 1e18× larger) tests the same path
    left, right = (simulate_example(ctx, 0.1, m_a, seed=0) for _, m_a in PAPER_EXAMPLES)
    # paper convention: 1.3e-6 eV resonates at 0.988 GHz (below the band), 1.7e-6 eV at 1.291 GHz
    np.testing.assert_allclose(left["resonance_hz"], 0.9875e9, rtol=1e-3)
    np.testing.assert_allclose(right["resonance_hz"], 1.2914e9, rtol=1e-3)
    sigma = ctx.signal.sigma_s
    for ex in (left, right):
        # same noise realisation: y1 − y0 is what the timing fit leaves of the injected delay, P_⊥ s
        # (the same signal in every epoch: its offset and ν⁻² parts go into the offset and DM)
        left_over = ctx.project(ex["signal_s"][None] / sigma)[0] * sigma
        np.testing.assert_allclose(ex["y1_minus_y_s"] - ex["y0_minus_y_s"], left_over,
                                   rtol=0, atol=1e-4 * np.abs(ex["signal_s"]).max())
        assert ex["snr_matched"] >= ex["snr_peak"] > 0
    assert np.argmax(np.abs(right["signal_s"])) == np.argmin(np.abs(ctx.signal.freqs_hz - right["resonance_hz"]))


def test_figure_command_writes_the_png(tmp_path, capsys):
    assert cli.main(["figure", "snr", f"paths.figures_dir={tmp_path}"]) == 0
    out = capsys.readouterr().out.strip()
    assert out == str(tmp_path / "snr.png")
    assert (tmp_path / "snr.png").stat().st_size > 10_000
