"""Test-session settings shared by every test module."""

import pytest


@pytest.fixture(autouse=True, scope="session")
def settled_state_cache(tmp_path_factory):
    """Keep settled states in a fresh directory of this session, not in ~/.cache."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("REARIMPACT_CACHE_DIR", str(tmp_path_factory.mktemp("settled")))
        yield
