"""The identity tests run on the built-in face at the face tests' low resolution (4 000 skin
vertices: the warp is defined from landmarks, so what is tested does not depend on it)."""

from __future__ import annotations

import pytest

RESOLUTION = 4000


@pytest.fixture(scope="session")
def base():
    from facer.face import builtin_face

    return builtin_face(RESOLUTION)


@pytest.fixture(autouse=True)
def _cache_dir(tmp_path_factory, monkeypatch):
    """Identity faces and colour tables go to a per-session cache folder."""
    monkeypatch.setenv("FACER_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "cache"))
