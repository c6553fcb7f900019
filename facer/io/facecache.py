"""The on-disk cache of parsed face files: arrays in one ``.npz`` per source, no pickles.

The folder is the project's cache folder (:func:`cache_root`): ``$FACER_CACHE_DIR``, else
``$XDG_CACHE_HOME/facer``, else ``~/.cache/facer``; ``FACER_CACHE_DIR=""`` switches caching
off. An entry's key is a hash of the reader's name and version, its parameters and, for every
file read, its absolute path, size and modification time (nanoseconds): an edited, touched,
moved or replaced file is a new key, so a stale entry is never read. A missing or damaged entry
is rebuilt; an unwritable cache costs only time. Writes are atomic.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

import numpy as np

__all__ = ["cache_root", "file_key", "cached_arrays"]


def cache_root() -> Path | None:
    """The cache folder, or None when caching is off (``FACER_CACHE_DIR=""``)."""
    root = os.environ.get("FACER_CACHE_DIR")
    if root == "":
        return None
    return Path(root) if root else Path(os.environ.get("XDG_CACHE_HOME") or
                                        Path.home() / ".cache") / "facer"


def file_key(paths: Iterable[Path], **params) -> hashlib._Hash:
    """A hash of ``params`` and each file's absolute path, size and modification time."""
    h = hashlib.sha256(json.dumps(params, sort_keys=True, default=str).encode())
    for p in paths:
        st = Path(p).stat()
        h.update(f"{Path(p).resolve()}\0{st.st_size}\0{st.st_mtime_ns}\n".encode())
    return h


def cached_arrays(prefix: str, key: hashlib._Hash,
                  build: Callable[[], Mapping[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The arrays cached under ``key``, else ``build()`` stored there and returned.

    Arrays must be numeric or strings (``np.str_``); object arrays are refused by numpy.
    """
    root = cache_root()
    path = None if root is None else root / f"{prefix}-{key.hexdigest()[:24]}.npz"
    if path is not None and path.is_file():
        try:
            with np.load(path, allow_pickle=False) as data:
                return {k: data[k] for k in data.files}
        except (OSError, ValueError, EOFError, KeyError):
            pass                                # damaged: rebuilt below
    arrays = dict(build())
    if path is not None:
        from facer.io.atomic import atomic_path

        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with atomic_path(path) as tmp, open(tmp, "wb") as fh:
                np.savez(fh, **arrays)
        except OSError:
            pass
    return arrays
