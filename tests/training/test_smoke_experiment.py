"""The smoke experiment end to end (what `make demo` trains): slow, a few minutes on 2 cores."""

from __future__ import annotations

import pytest

from axionml.config import compose_config


@pytest.mark.slow
def test_smoke_curriculum_learns_above_chance(tmp_path):
    from axionml.training.checkpoint import load_for_inference
    from axionml.training.protocol import PAPER_STAGES
    from axionml.training.run import run_curriculum

    cfg = compose_config(["experiment=smoke", f"paths.root_dir={tmp_path}", f"paths.data_dir={tmp_path}/data",
                          "trainer.enable_progress_bar=false"])
    result = run_curriculum(cfg, run_dir=tmp_path / "smoke")
    assert list(result.summary) == list(PAPER_STAGES)
    # the autoencoder's K-Means read-out separates noise from noiseless signals
    assert result.summary["pretrain"]["best"] > 0.9
    # matched-SNR tiers: the supervised stages are far above chance (0.5)
    assert result.summary["medium"]["best"] > 0.85
    assert result.summary["low"]["best"] > 0.75
    assert result.summary["extremely_low"]["best"] > 0.6
    module = load_for_inference(result.final_ckpt)
    assert module.freqs_hz.shape == (100,) and module.operating_point.n_null >= 500
