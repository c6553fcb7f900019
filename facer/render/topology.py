"""Triangle topology of the parts a scene draws (numpy and scipy only): which way triangles
are wound against their normals, which parts may have their back faces culled and which
triangles lie near an open edge (eye and mouth slits), where a channel can reach, and the
split of a mesh's triangles into parts.

Shared by :mod:`facer.render.scene` and :mod:`facer.render.masks`, which must agree on what
is culled.
"""

from __future__ import annotations

import numpy as np

from facer.errors import ShapeError

__all__ = ["OPEN_EDGE_RINGS", "against_normals", "channel_support", "cullable",
           "near_open_edges", "split_parts"]

OPEN_EDGE_RINGS = 6  # triangles this close to a slit keep their back faces


def split_parts(mesh, m: int) -> dict[str, np.ndarray]:
    """Part name -> ``(m_p,)`` triangle indices of a mesh with ``m`` triangles; triangles in
    no part are added to ``skin``."""
    given = getattr(mesh, "parts", None) or {}
    parts: dict[str, np.ndarray] = {}
    covered = np.zeros(m, dtype=bool)
    for name, index in given.items():
        index = np.asarray(index, dtype=np.int64).ravel()
        if len(index) and (index.min() < 0 or index.max() >= m):
            raise ShapeError(f"mesh part {name!r}: triangle indices must be in 0..{m - 1}, "
                             f"got {index.min()}..{index.max()}")
        if len(index):
            parts[name] = index
            covered[index] = True
    rest = np.flatnonzero(~covered)
    if len(rest):
        skin = parts.get("skin")
        parts["skin"] = rest if skin is None else np.concatenate([skin, rest])
    return parts


def against_normals(tris: np.ndarray, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(m,) bool: triangles whose winding (right-hand rule) points against their vertex
    normals. Rendering rewinds them, so front faces are the faces the normals point out of."""
    a, b, c = (points[tris[:, k]] for k in range(3))
    geometric = np.cross(b - a, c - a)
    smooth = normals[tris[:, 0]] + normals[tris[:, 1]] + normals[tris[:, 2]]
    return np.einsum("ij,ij->i", geometric, smooth) < 0


def channel_support(morphs, name: str, n: int) -> np.ndarray | None:
    """(n,) bool: vertices whose channel ``name`` can be nonzero (in the base or in any
    target, in-between or corrective), or None when that cannot be told."""
    if morphs is None or name not in getattr(morphs, "channel_names", ()):
        return None
    try:
        k = morphs.channel_names.index(name)
        reach = np.asarray(morphs.base_channels)[:, k] != 0
        shapes = list(morphs.targets)
        shapes += [ib.shape for ib in getattr(morphs, "inbetweens", ())]
        shapes += [c.shape for c in getattr(morphs, "combinations", ())]
        for shape in shapes:
            values = shape.channels.get(name)
            if values is not None:
                values = np.asarray(values)
                reach[np.asarray(shape.indices)[values != 0]] = True
    except (AttributeError, IndexError, TypeError, ValueError):
        return None
    return reach


def near_open_edges(tris: np.ndarray, rings: int) -> np.ndarray:
    """(m,) bool: triangles within ``rings`` vertex rings of an open edge (an edge with one
    triangle: slits, rims, seams)."""
    from scipy import sparse

    edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(edges, axis=0, return_counts=True)
    ids, local = np.unique(tris, return_inverse=True)
    local = local.reshape(-1, 3)
    near = np.zeros(len(ids), bool)
    near[np.searchsorted(ids, uniq[count == 1].ravel())] = True
    if not near.any():
        return np.zeros(len(tris), bool)
    rows = np.repeat(np.arange(len(tris)), 3)
    incidence = sparse.csr_matrix((np.ones(rows.size), (rows, local.ravel())),
                                  shape=(len(tris), len(ids)))
    for _ in range(rings):
        touched = incidence @ near.astype(float) > 0            # triangles on a marked vertex
        near = near | (incidence.T @ touched.astype(float) > 0)  # their vertices
    return incidence @ near.astype(float) > 0


def cullable(tris: np.ndarray, points: np.ndarray, normals: np.ndarray) -> bool:
    """Whether a part's back faces may be culled: its triangles agree on a side (winding and
    normals consistent for >= 99.5 % of them, either way round), so it is a closed or
    outward-facing surface, not a double-sided card. Culling halves the rasteriser's work on
    a head seen from outside."""
    if not len(tris):
        return False
    against = float(against_normals(tris, points, normals).mean())
    return min(against, 1.0 - against) <= 0.005
