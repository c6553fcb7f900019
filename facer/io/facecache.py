"""The on-disk cache of parsed face files: arrays in one file per source, no pickles.

The folder is the project's cache folder (:mod:`facer.cachedir`): ``$FACER_CACHE_DIR``, else
``$XDG_CACHE_HOME/facer``, else ``~/.cache/facer``; ``FACER_CACHE_DIR=""`` switches caching
off. An entry's key is a hash of the reader's name and version, its parameters and, for every
file read, its absolute path, size and modification time (nanoseconds): an edited, touched,
moved or replaced file is a new key, so a stale entry is never read. A missing or damaged entry
is rebuilt; an unwritable cache costs only time. Writes are atomic.

An entry (``<prefix>-<hash>.arrays``) is a magic line, the JSON list of its array names (after
its length, 8 bytes little-endian), the arrays one after another in the ``.npy`` format, and an
end mark; it is read with one ``read`` per array straight into the array (no zip members, no
extra copies), and one that is cut short or has a wrong magic or end mark is rebuilt.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

import numpy as np

from facer.cachedir import cache_file, write_entry

__all__ = ["file_key", "cached_arrays", "write_arrays", "read_arrays"]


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
    path = cache_file(prefix, key, 24, ".arrays")
    if path is not None and path.is_file():
        try:
            return read_arrays(path)
        except (OSError, ValueError, EOFError, KeyError, UnicodeDecodeError):
            pass                                # damaged: rebuilt below
    arrays = dict(build())
    write_entry(path, lambda tmp: write_arrays(tmp, arrays))
    return arrays


_MAGIC, _END = b"facer arrays 1\n", b"facer arrays end\n"


def write_arrays(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    """Write ``arrays`` (numeric or string, no objects) as one entry (module docstring)."""
    names = json.dumps(list(arrays)).encode()
    with open(path, "wb") as fh:
        fh.write(_MAGIC + len(names).to_bytes(8, "little") + names)
        for value in arrays.values():
            np.lib.format.write_array(fh, np.asanyarray(value), allow_pickle=False)
        fh.write(_END)


def read_arrays(path: Path) -> dict[str, np.ndarray]:
    """The arrays of an entry written by :func:`write_arrays`; ValueError when it is not one
    (wrong magic, cut short, wrong end mark)."""
    with open(path, "rb") as fh:
        if fh.read(len(_MAGIC)) != _MAGIC:
            raise ValueError(f"{path}: not a facer cache entry")
        size = int.from_bytes(fh.read(8), "little")
        names = json.loads(fh.read(size).decode())
        out = {str(name): np.lib.format.read_array(fh, allow_pickle=False) for name in names}
        if fh.read() != _END:
            raise ValueError(f"{path}: cut short or followed by other bytes")
    return out
