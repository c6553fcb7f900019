"""The on-disk cache of built render assets (skin colour tables, crease maps, the triangles
near open edges).

Entries are ``.npy`` files (no pickles) under ``$FACER_CACHE_DIR``, else
``$XDG_CACHE_HOME/facer``, else ``~/.cache/facer``; ``FACER_CACHE_DIR=""`` switches caching off.
A missing, damaged or mismatched entry is rebuilt by the caller; an unwritable cache only costs
time. Writes are atomic, so concurrent renders never read half a file.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

__all__ = ["cache_file", "load_array", "save_array"]


def cache_file(prefix: str, digest: hashlib._Hash, length: int = 20) -> Path | None:
    """``<cache dir>/<prefix>-<hex digest>.npy``, or None when caching is off."""
    from facer.io.facecache import cache_root

    base = cache_root()
    return None if base is None else base / f"{prefix}-{digest.hexdigest()[:length]}.npy"


def load_array(path: Path | None, shape: tuple[int, ...], dtype) -> np.ndarray | None:
    """The cached array at ``path`` if it exists with this shape and dtype, else None."""
    if path is None or not path.exists():
        return None
    try:
        a = np.load(path, allow_pickle=False)
    except (OSError, ValueError):
        return None  # a damaged entry is rebuilt by the caller
    return a if a.shape == tuple(shape) and a.dtype == np.dtype(dtype) else None


def save_array(path: Path | None, array: np.ndarray) -> None:
    """Store ``array`` at ``path`` atomically; an unwritable cache is not an error."""
    if path is None:
        return
    from facer.io.atomic import atomic_path

    try:
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            np.save(fh, array, allow_pickle=False)
    except OSError:
        pass
