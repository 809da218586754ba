"""Shared, session-scoped fixtures: a tiny curriculum config and one full run of it, recorded epoch by epoch.

Torch + tsai import and one five-stage run of the tiny model on 80 channels cost ~20 s, so every
test that needs trained checkpoints shares :func:`tiny_run`.
"""

from __future__ import annotations

import pytest
from training_helpers import Recorder, tiny_overrides

from axionml.config import compose_config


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
    """One complete tiny curriculum (all five stages) in one fit; ``.records`` holds its epochs."""
    from axionml.training.run import run_curriculum

    recorder = Recorder()
    result = run_curriculum(tiny_cfg_factory(), run_dir=tiny_root / "full_run", extra_callbacks=[recorder])
    result.records = recorder.records
    return result
