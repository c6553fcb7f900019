"""Identity faces by spec: built once per process, their warped arrays kept on disk.

``identity_face(identity, resolution)`` applies the identity to the built-in face at that
resolution. In memory: the last 8 identity faces. On disk (the cache folder,
:mod:`facer.cachedir`: ``$FACER_CACHE_DIR`` / ``$XDG_CACHE_HOME/facer`` / ``~/.cache/facer``;
``FACER_CACHE_DIR=""`` switches it off): one ``.npy`` of every warped array (rest points and normals, every shape's
position and normal deltas, joint pivots), keyed by the identity's values, the resolution and
a digest of the source of ``facer/face`` and ``facer/identity`` (a changed sculpt or warp is
rebuilt, never loaded stale). The cached load skips the warp and its Jacobians; it rebuilds
the morph set's packing from the arrays.
"""

from __future__ import annotations

import functools
import hashlib
from collections import OrderedDict
from pathlib import Path

import numpy as np

from facer.identity.params import Identity

__all__ = ["identity_face", "cache_path", "source_digest", "clear_memory"]

_FORMAT = 1


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """sha1 of the source files the built face and the warp come from."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha1()
    for sub in ("face", "identity"):
        for f in sorted((root / sub).glob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def cache_path(identity: Identity, resolution: int):
    from facer.cachedir import cache_file

    key = repr((_FORMAT, identity.digest(), int(resolution), source_digest()))
    return cache_file("identity", hashlib.sha1(key.encode()), 24)


def _pack(face) -> np.ndarray:
    ms = face.morphs
    parts = [ms.base_points.ravel(), ms.base_normals.ravel()]
    shapes = list(ms.targets) + [ib.shape for ib in ms.inbetweens] + \
        [c.shape for c in ms.combinations]
    for t in shapes:
        parts.append(t.positions.ravel())
        if t.normals is not None:
            parts.append(t.normals.ravel())
    if face.skeleton is not None:
        parts.append(np.concatenate([j.offset for j in face.skeleton.joints]))
    parts.append(ms.base_channels.ravel())
    return np.concatenate(parts)


def _unpack(base, identity: Identity, flat: np.ndarray):
    """The identity face from the base face's structure and the cached arrays (None when the
    arrays do not fit the base)."""
    from facer.identity.apply import assemble, combination_indices

    ms = base.morphs
    n = ms.n_vertices
    sizes = [3 * n, 3 * n]
    layout = []
    for t in list(ms.targets) + [ib.shape for ib in ms.inbetweens]:
        layout.append((t.indices, t.normals is not None))
    for c in ms.combinations:
        layout.append((combination_indices(ms, c), True))
    for idx, has_n in layout:
        sizes += [3 * len(idx)] * (2 if has_n else 1)
    if base.skeleton is not None:
        sizes.append(3 * len(base.skeleton))
    sizes.append(ms.base_channels.size)
    if sum(sizes) != flat.size:
        return None
    pieces = iter(np.split(flat, np.cumsum(sizes)[:-1]))
    P, N = next(pieces).reshape(n, 3), next(pieces).reshape(n, 3)
    deltas = []
    for idx, has_n in layout:
        dp = next(pieces).reshape(-1, 3)
        deltas.append((idx, dp, next(pieces).reshape(-1, 3) if has_n else None))
    offsets = next(pieces).reshape(-1, 3) if base.skeleton is not None else None
    channels = next(pieces).reshape(ms.base_channels.shape)
    nt, ni = len(ms.targets), len(ms.inbetweens)
    return assemble(base, identity, P, N, deltas[:nt], deltas[nt:nt + ni], deltas[nt + ni:],
                    offsets, channels)


_MEMORY: OrderedDict[tuple[str, int], object] = OrderedDict()
_KEEP = 8


def clear_memory() -> None:
    """Forget the identity faces kept in this process (the disk cache stays)."""
    _MEMORY.clear()


def _build(identity: Identity, resolution: int):
    from facer.face import builtin_face
    from facer.identity.apply import apply_identity
    from facer.cachedir import save_array

    base = builtin_face(resolution)
    if identity.is_default:
        return base
    path = cache_path(identity, resolution)
    if path is not None and path.exists():
        try:
            flat = np.load(path, allow_pickle=False)
        except (OSError, ValueError):
            flat = None                 # a damaged entry is rebuilt
        if flat is not None and flat.ndim == 1:
            face = _unpack(base, identity, flat)
            if face is not None:
                return face
    face = apply_identity(base, identity)
    save_array(path, _pack(face))
    return face


def identity_face(identity: Identity, resolution: int | None = None):
    """The built-in face at ``resolution`` as ``identity`` (the default identity: the
    built-in face itself); the last 8 are kept in memory, keyed by their values."""
    from facer.face import DEFAULT_RESOLUTION

    res = DEFAULT_RESOLUTION if resolution is None else int(resolution)
    key = (identity.digest(), res)
    face = _MEMORY.get(key)
    if face is None:
        face = _build(identity, res)
        _MEMORY[key] = face
        while len(_MEMORY) > _KEEP:
            _MEMORY.popitem(last=False)
    else:
        _MEMORY.move_to_end(key)
    return face
