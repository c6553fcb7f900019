"""The cache folder every on-disk cache of facer shares: where it is, how entries are named,
how they are written and read. Standard library only at import (numpy is imported by the two
``.npy`` helpers when called), so any layer may use it.

- Folder: ``$FACER_CACHE_DIR``, else ``$XDG_CACHE_HOME/facer``, else ``~/.cache/facer``;
  ``FACER_CACHE_DIR=""`` switches every cache off (:func:`cache_root` is None).
- Entries: ``<prefix>-<hex digest>[:length]<suffix>`` (:func:`cache_file`). The digest is the
  writer's key: it hashes the writer's format version and everything the entry is built from,
  so a changed input or a new format is a new name and a stale entry is never read.
- Writes are atomic (a temporary part beside the entry, renamed onto it) and best effort: a
  cache that cannot be written only costs time (:func:`write_entry`). A missing, damaged or
  mismatched entry is rebuilt by its writer.

Users: :mod:`facer.io.facecache` (parsed face files), :mod:`facer.identity` (identity faces,
appearance colour tables), :mod:`facer.render` (skin colour tables, crease maps, the triangles
near open edges).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable
from pathlib import Path

__all__ = ["ENV_VAR", "cache_root", "cache_file", "write_entry", "load_array", "save_array"]

ENV_VAR = "FACER_CACHE_DIR"


def cache_root() -> Path | None:
    """The cache folder, or None when caching is off (``FACER_CACHE_DIR=""``)."""
    root = os.environ.get(ENV_VAR)
    if root == "":
        return None
    return Path(root) if root else Path(os.environ.get("XDG_CACHE_HOME") or
                                        Path.home() / ".cache") / "facer"


def cache_file(prefix: str, digest, length: int = 20, suffix: str = ".npy") -> Path | None:
    """``<cache dir>/<prefix>-<hex digest>[:length]<suffix>``, or None when caching is off.
    ``digest``: a hashlib object or its hex digest."""
    base = cache_root()
    if base is None:
        return None
    hexdigest = digest if isinstance(digest, str) else digest.hexdigest()
    return base / f"{prefix}-{hexdigest[:length]}{suffix}"


def write_entry(path: Path | None, write: Callable[[Path], object]) -> bool:
    """Write the entry at ``path`` atomically: ``write(tmp)`` fills a temporary file beside it
    (``.NAME.PID.RANDOM.partSUFFIX``, the parts :mod:`facer.io.atomic` also writes), which is
    then renamed onto ``path``. False (and nothing left behind) when the cache cannot be
    written, or ``path`` is None (caching off)."""
    if path is None:
        return False
    import tempfile

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{path.stem}.{os.getpid()}.",
                                    suffix=f".part{path.suffix}", dir=path.parent)
        os.close(fd)
    except OSError:
        return False
    tmp = Path(name)
    try:
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes 0600; entries get the usual mode
        write(tmp)
        os.replace(tmp, path)
    except OSError:
        with contextlib.suppress(OSError):
            tmp.unlink()
        return False
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return True


def load_array(path: Path | None, shape: tuple[int, ...], dtype):
    """The ``.npy`` entry at ``path`` if it exists with this shape and dtype, else None
    (no pickles)."""
    if path is None or not path.exists():
        return None
    import numpy as np

    try:
        a = np.load(path, allow_pickle=False)
    except (OSError, ValueError):
        return None  # a damaged entry is rebuilt by the caller
    return a if a.shape == tuple(shape) and a.dtype == np.dtype(dtype) else None


def save_array(path: Path | None, array) -> bool:
    """Store ``array`` as the ``.npy`` entry at ``path`` (:func:`write_entry`)."""
    import numpy as np

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            np.save(fh, array, allow_pickle=False)

    return write_entry(path, write)
