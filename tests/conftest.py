"""Session-wide test settings."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True, scope="session")
def _private_dstar_cache(tmp_path_factory):
    """Tests never touch the user's d* cache (:mod:`instances.cache`): one private cache per run.

    Subprocesses started by tests inherit it through the environment.
    """
    mp = pytest.MonkeyPatch()
    mp.setenv("EDVRP_CACHE_DIR", str(tmp_path_factory.mktemp("dstar-cache")))
    yield
    mp.undo()
