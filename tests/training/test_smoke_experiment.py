"""The smoke experiment end to end (what `make demo` trains): slow, ~1–2 min on 2 cores."""

from __future__ import annotations

import pytest

from axionml.config import compose_config


@pytest.mark.slow
def test_smoke_curriculum_learns_above_chance(tmp_path):
    from axionml.training.curriculum import STAGES, run_curriculum
    from axionml.training.module import load_for_inference

    cfg = compose_config(["experiment=smoke", f"paths.root_dir={tmp_path}", f"paths.data_dir={tmp_path}/data",
                          "trainer.enable_progress_bar=false"])
    result = run_curriculum(cfg, run_dir=tmp_path / "smoke")
    assert list(result.summary) == list(STAGES)
    # matched-SNR tiers: the supervised stages are far above chance (0.5)
    assert result.summary["medium"]["last"] > 0.85
    assert result.summary["low"]["last"] > 0.75
    assert result.summary["extremely_low"]["last"] > 0.6
    module = load_for_inference(result.final_ckpt)
    assert module.freqs_hz.shape == (100,)
