"""Atomic file output: write to a temporary file beside the target, then rename.

A failed or interrupted write never leaves a broken or half-overwritten file: the old file (if
any) stays intact until the new one is complete, and the temporary file is removed on failure.

    with atomic_path("face.png") as tmp:      # tmp: a Path in the same folder
        write_png(tmp, image)

The temporary file is ``.NAME.PID.RANDOM.partSUFFIX`` (PID: the writing process). A process
killed outright (SIGKILL, a power cut) cannot remove its part; the next write of the same
target removes the parts whose process is gone (:func:`remove_stale_parts`).

Problems with the target are :class:`~facer.errors.FormatError` naming it: a folder where a
file is asked for, a parent that is a file, a folder that cannot be created or written
(:func:`check_target` says so before any work; :func:`atomic_path` for what only the write
finds out, e.g. ``/proc/x.png``).
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
from collections.abc import Iterator
from pathlib import Path

from facer.errors import FormatError

__all__ = ["atomic_path", "atomic_write_text", "atomic_write_bytes", "check_target",
           "remove_stale_parts"]


def check_target(target: str | os.PathLike[str], what: str = "output") -> Path:
    """``target`` as a Path if a file can be written there; else a FormatError naming it.

    Refused: an existing folder, a parent path that is a file, and a folder (or the nearest
    existing ancestor of a missing one) this process may not write in.
    """
    target = Path(target)
    if target.is_dir():
        raise FormatError(f"expected a file name for the {what}, got a folder", target)
    folder = target.parent
    while not folder.exists():
        if folder == folder.parent:
            break
        folder = folder.parent
    if folder.exists() and not folder.is_dir():
        raise FormatError(f"cannot write the {what}: {folder} is a file, not a folder", target)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise FormatError(f"cannot write the {what}: no permission to write in {folder}",
                          target)
    return target


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:         # another user's live process
        return True
    return True


def remove_stale_parts(target: str | os.PathLike[str], suffix: str | None = None) -> list[Path]:
    """Remove the temporary parts of ``target`` left by processes that no longer run
    (files ``.STEM.PID.*.partSUFFIX`` and folders ``.NAME.PID.*.part`` beside it; ``suffix``
    defaults to the target's); returns what was removed."""
    import shutil

    target = Path(target)
    folder = target.parent
    removed = []
    suffix = target.suffix if suffix is None else suffix
    pattern = re.compile(re.escape(f".{target.stem}.") + r"(\d+)\.[^.]+\.part"
                         + re.escape(suffix) + "$")
    pattern_dir = re.compile(re.escape(f".{target.name}.") + r"(\d+)\.[^.]+\.part$")
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        m = pattern.match(entry.name) or pattern_dir.match(entry.name)
        if m is None or _alive(int(m.group(1))):
            continue
        path = Path(entry.path)
        with contextlib.suppress(OSError):
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(path)
            else:
                path.unlink()
            removed.append(path)
    return removed


def _cannot_write(target: Path, err: OSError) -> FormatError:
    return FormatError(f"cannot write: {err.strerror or err}", target)


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike[str], suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path in ``target``'s folder; rename it onto ``target`` on success.

    ``suffix`` defaults to the target's suffix, so writers that choose a format by extension
    (imageio, ffmpeg) see the right one. The folder is created if missing. Stale parts of the
    same target (their process gone) are removed first.
    """
    target = check_target(target)
    suffix = target.suffix if suffix is None else suffix
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_parts(target, suffix)
        fd, name = tempfile.mkstemp(prefix=f".{target.stem}.{os.getpid()}.",
                                    suffix=f".part{suffix}", dir=target.parent)
        os.close(fd)
    except OSError as err:
        raise _cannot_write(target, err) from None
    tmp = Path(name)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual mode
    try:
        yield tmp
        try:
            os.replace(tmp, target)
        except OSError as err:
            raise _cannot_write(target, err) from None
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(target: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")


def atomic_write_bytes(target: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)
