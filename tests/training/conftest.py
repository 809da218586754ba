"""Shared, session-scoped fixtures: a tiny curriculum config and one full run of it.

Torch + tsai import and one five-stage run of the tiny model on 80 channels cost ~20 s, so every
test that needs trained checkpoints shares :func:`tiny_run`.
"""

from __future__ import annotations

import pytest

from axionml.config import compose_config

TINY_STAGE_EPOCHS = {"pretrain": 2, "high": 2, "medium": 2, "low": 1, "extremely_low": 1}


def tiny_overrides(root) -> list[str]:
    """Overrides of a seconds-long curriculum: 80 channels, tiny sets, 3 batches per epoch."""
    overrides = [
        "experiment=smoke",
        f"paths.root_dir={root}",
        f"paths.data_dir={root}/data",
        "observation.channels_per_tile=4",
        "data.n_per_tier=96",
        "data.n_test_per_tier=16",
        "data.n_pretrain_pairs=48",
        "data.n_workers=1",
        "stage.datamodule.batch_size=16",
        "trainer.limit_train_batches=3",
        "trainer.enable_progress_bar=false",
    ]
    overrides += [f"stage.protocol.{name}.max_epochs={n}" for name, n in TINY_STAGE_EPOCHS.items()]
    return overrides


@pytest.fixture(autouse=True, scope="session")
def _one_torch_thread(one_torch_thread):
    """Training tests run on one torch thread (see the root conftest)."""
    yield


@pytest.fixture(scope="session")
def tiny_root(tmp_path_factory):
    return tmp_path_factory.mktemp("tiny_training")


@pytest.fixture(scope="session")
def tiny_cfg_factory(tiny_root):
    def make(*extra: str):
        return compose_config([*tiny_overrides(tiny_root), *extra])

    return make


@pytest.fixture(scope="session")
def tiny_run(tiny_cfg_factory, tiny_root):
    """One complete tiny curriculum (all five stages)."""
    from axionml.training.curriculum import run_curriculum

    return run_curriculum(tiny_cfg_factory(), run_dir=tiny_root / "full_run")
