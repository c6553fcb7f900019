"""Helpers of the batch tests: the tiny sweep, writing sweeps, comparing folders."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

SWEEP = textwrap.dedent("""\
    name = "tiny"
    size = [64, 64]
    aa = "none"
    resolution = 2000
    [axes]
    expression = ["aus:12C+26", "preset:surprise"]
    camera = ["front", "profile"]
    """)


def write_sweep(folder: Path, text: str, name: str = "sweep.toml") -> Path:
    p = folder / name
    p.write_text(text, encoding="utf-8")
    return p


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (relative path -> bytes)."""
    return {str(p.relative_to(folder)): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst
