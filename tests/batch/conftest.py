"""Shared fixtures of the batch tests: tiny sweeps on the built-in face at its lowest
resolution, and one reference dataset rendered in this process."""

from __future__ import annotations

from pathlib import Path

import pytest

from batch_helpers import SWEEP, write_sweep


@pytest.fixture(scope="session")
def tiny_sweep(tmp_path_factory):
    from facer.batch.sweep import load_sweep

    folder = tmp_path_factory.mktemp("sweep")
    return load_sweep(write_sweep(folder, SWEEP))


@pytest.fixture(scope="session")
def reference(tiny_sweep, tmp_path_factory) -> Path:
    """The tiny sweep rendered by the local engine in this process (one worker)."""
    from facer.batch.run import run_batch

    out = tmp_path_factory.mktemp("reference") / "ds"
    report = run_batch(tiny_sweep, out, engine="local", workers=1)
    assert report.rendered == report.total == 4
    return out


