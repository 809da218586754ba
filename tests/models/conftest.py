"""Model tests run on one torch thread (see the root conftest)."""

import pytest


@pytest.fixture(autouse=True, scope="session")
def _one_torch_thread(one_torch_thread):
    yield
