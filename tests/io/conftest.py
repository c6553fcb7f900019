"""io tests keep parsed-face caches in a temporary folder, never the user's."""

import pytest


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FACER_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "facer-cache"))
