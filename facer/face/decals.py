"""Decals: thin meshes that ride on the skin (eyebrows, the red of the lips, the mouth's lining).

A decal vertex is bound to one skin triangle (i, j, k) by barycentric weights b and floats a
small distance h above it::

    p = b_i p_i + b_j p_j + b_k p_k + h n,     n = normalize(b_i n_i + b_j n_j + b_k n_k)

``h`` is one height for the whole decal or one per vertex: a decal with a varying height is a
shell with volume (the eyebrows' tufts, the scalp hair), and a ``shell`` decal takes its
normals from its own triangles (area-weighted, like the skin's) instead of the skin's, so its
slopes shade.

The same rule gives the decal's shape in every morph target (from the target's skin positions
and normals) and its skin weights (the blend of its triangle's), so a decal follows the skin
through every action and joint. Its outline is drawn at its own resolution, so eyebrow and lip
borders are smooth curves whatever the skin's resolution.

Binding: decal points are given as (x, y) on the front of the face and located in the skin
triangles' projection onto the xy plane (among front-facing triangles of the chosen side of the
mouth slit), which is one-to-one on the brows and the lips.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Decal", "bind_xy", "place", "brow_outline", "lip_outline", "lash_outline",
           "grid_triangles", "lining", "LINING_MIDDLE", "LINING_CORNER"]


@dataclass
class Decal:
    """A decal: ``part`` (mesh part name), ``tri`` (k, 3) skin vertex indices of each vertex's
    triangle, ``bary`` (k, 3) weights, ``lift`` (cm; a number or (k,) per vertex),
    ``triangles`` (m, 3) local indices, ``offset`` (k, 3) or None: a fixed offset added in
    bind space (the mouth's lining); ``shell``: normals from the decal's own triangles;
    ``skin_channels``: whether it carries the skin's channels (wrinkle, blush) under it."""

    part: str
    tri: np.ndarray
    bary: np.ndarray
    lift: float | np.ndarray
    triangles: np.ndarray
    offset: np.ndarray | None = None
    shell: bool = False
    skin_channels: bool = True

    @property
    def n(self) -> int:
        return self.tri.shape[0]


def bind_xy(points: np.ndarray, triangles: np.ndarray, xy: np.ndarray):
    """Locate (k, 2) points in the xy projection of ``triangles`` (m, 3) over ``points``.

    Returns (tri (k, 3) vertex indices, bary (k, 3)). A point outside every triangle takes
    the triangle with the least negative weight, its weights clipped and renormalised.
    """
    a, b, c = (points[triangles[:, i], :2] for i in range(3))
    v0, v1 = b - a, c - a
    det = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
    ok = np.abs(det) > 1e-12
    a, v0, v1, det, tris = a[ok], v0[ok], v1[ok], det[ok], triangles[ok]
    tri = np.zeros((len(xy), 3), dtype=np.int64)
    bary = np.zeros((len(xy), 3))
    for start in range(0, len(xy), 256):
        q = xy[start:start + 256, None, :] - a[None]
        u = (q[..., 0] * v1[:, 1] - q[..., 1] * v1[:, 0]) / det
        v = (v0[:, 0] * q[..., 1] - v0[:, 1] * q[..., 0]) / det
        w = np.stack([1.0 - u - v, u, v], axis=-1)  # (chunk, m, 3)
        worst = w.min(axis=-1)
        best = np.argmax(worst, axis=1)
        rows = np.arange(len(best))
        wb = np.clip(w[rows, best], 0.0, None)
        bary[start:start + 256] = wb / wb.sum(axis=1, keepdims=True)
        tri[start:start + 256] = tris[best]
    return tri, bary


def place(decal: Decal, points: np.ndarray, normals: np.ndarray):
    """(k, 3) positions and unit normals of a decal over skin ``points``, ``normals``."""
    b = decal.bary[:, :, None]
    p = (points[decal.tri] * b).sum(axis=1)
    n = (normals[decal.tri] * b).sum(axis=1)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    p = p + np.asarray(decal.lift, dtype=np.float64)[..., None] * n
    if decal.offset is not None:
        p = p + decal.offset
    if decal.shell:
        from facer.face.geometry import vertex_normals

        n = vertex_normals(p, decal.triangles)
    return p, n


def grid_triangles(rows: int, cols: int) -> np.ndarray:
    """Triangles of a rows x cols vertex grid (row-major), wound counter-clockwise in (col,
    row) with rows going up: outward for a decal whose columns run toward +x."""
    i, j = np.meshgrid(np.arange(rows - 1), np.arange(cols - 1), indexing="ij")
    a = i * cols + j
    b = a + 1
    c = a + cols + 1
    d = a + cols
    return np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                           np.stack([a, c, d], -1).reshape(-1, 3)])


def brow_centre(t: np.ndarray) -> np.ndarray:
    """Height (cm) of the eyebrow's centre line at t = 0 (its head, x = 1.15 cm) .. 1 (its
    tail, x = 5.0 cm). The head sits lowest and the tail above it, the arch's peak two thirds
    out: a head higher than the tail draws the oblique brow of sadness at rest."""
    return 2.2 + 0.26 * np.sin(np.pi * t ** 1.2) + 0.16 * t


def brow_outline(cols: int = 40, rows: int = 6):
    """(rows * cols, 2) xy points of the left eyebrow, columns from the inner head to the tail,
    rows from the lower edge up; and the triangles. Mirror x for the right brow."""
    t = np.linspace(0.0, 1.0, cols)
    x = 1.15 + 3.85 * t
    centre = brow_centre(t)
    thick = (0.8 - 0.36 * t) * np.sqrt(np.clip(t / 0.05, 0.0, 1.0)) * (1.0 - t) ** 0.25
    thick = np.maximum(thick, 0.02)
    s = np.linspace(-0.5, 0.5, rows)
    # the lower edge is straighter than the upper, the head a little lower
    xy = np.stack([np.broadcast_to(x, (rows, cols)),
                   centre[None] + s[:, None] * thick[None] - 0.06 * (1.0 - t[None])], -1)
    return xy.reshape(-1, 2), grid_triangles(rows, cols)


def lip_outline(frame, upper: bool, cols: int = 44, rows: int = 7):
    """xy points of the red of one lip, from the slit (first row) to the vermilion border, and
    the triangles. ``frame`` is the mouth frame (slit curve and corners)."""
    xc = frame.corner
    x = xc * np.sin(np.linspace(-0.5 * np.pi, 0.5 * np.pi, cols)) * 0.995
    a = np.abs(x) / xc
    if upper:
        # a cupid's bow: two peaks beside the philtrum's groove, thinning to the corners
        h = (0.72 * (1.0 - a * a) ** 0.5 + 0.14 * np.exp(-((np.abs(x) - 0.48) / 0.32) ** 2)
             - 0.06 * np.exp(-(x / 0.18) ** 2))
    else:
        h = 0.9 * (1.0 - a * a) ** 0.55
    h = np.maximum(h, 0.015)
    v = np.linspace(0.03, 1.0, rows)
    y0 = frame.y_slit(x)
    sign = 1.0 if upper else -1.0
    xy = np.stack([np.broadcast_to(x, (rows, cols)), y0[None] + sign * v[:, None] * h[None]], -1)
    tri = grid_triangles(rows, cols)
    if not upper:
        tri = tri[:, [0, 2, 1]]
    return xy.reshape(-1, 2), tri


def lash_outline(margin: np.ndarray, cols: int = 30, rows: int = 3):
    """xy points of an upper lash line over ``margin`` (m, 3) lid-margin points (corner to
    corner), and the triangles: a dark band from the margin up, thickest at the outer third
    and tapering to nothing at both corners."""
    order = np.argsort(np.abs(margin[:, 0]))  # inner corner first
    m = margin[order]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(m[:, :2], axis=0), axis=1))])
    s = np.linspace(0.0, arc[-1], cols)
    x = np.interp(s, arc, m[:, 0])
    y = np.interp(s, arc, m[:, 1])
    t = s / arc[-1]
    width = 0.14 * np.sin(np.pi * t) ** 0.5 * (0.6 + 0.6 * t)
    v = np.linspace(0.02, 1.0, rows)
    xy = np.stack([np.broadcast_to(x, (rows, cols)), y[None] + v[:, None] * width[None]], -1)
    tri = grid_triangles(rows, cols)
    if x[-1] < x[0]:
        tri = tri[:, [0, 2, 1]]
    return xy.reshape(-1, 2), tri


#: The lining's rings (cm): depth behind the slit and opening up (upper lip) or down (lower),
#: in the middle of the mouth and at its corners. In the middle the lining turns up and down in
#: front of the teeth (the vestibule); toward the corners it runs back along the cheeks,
#: outside the dental arch (the buccal corridor).
#: (upper, lower) x (depths, spreads).
LINING_MIDDLE = (((0.0, 0.18, 0.34, 0.46, 0.52), (0.0, 0.25, 0.55, 0.8, 1.0)),
                 ((0.0, 0.22, 0.45, 0.65, 0.8), (0.0, 0.2, 0.42, 0.65, 0.85)))
LINING_CORNER = (((0.0, 0.5, 1.1, 1.8, 2.6), (0.0, 0.18, 0.4, 0.65, 0.85)),
                 ((0.0, 0.5, 1.1, 1.8, 2.6), (0.0, 0.16, 0.35, 0.55, 0.7)))
LINING_FLARE = 0.35  # lateral run per cm of depth at the corners


def lining(loop: np.ndarray, points: np.ndarray, side: np.ndarray, corner: float,
           middle=LINING_MIDDLE, corners=LINING_CORNER, flare: float = LINING_FLARE) -> Decal:
    """The inside of the lips and cheeks: a sleeve from the lip slit into the mouth.

    loop : (k,) skin vertices around the slit (upper side corner to corner, then the lower
    side back); points : (n, 3) the skin; side : (k,) -1 upper, +1 lower, 0 at the corners;
    corner : half the mouth's width (cm); middle, corners : ((depths, spreads) of the upper
    lip, the same of the lower). With ``a = min(|x| / corner, 1)`` and ``b = a^2``, ring r of
    a slit vertex sits::

        offset_r = depth_r(b) unit(s_x flare b, 0, -1) - spread_r(b) side e_y
        depth_r(b) = (1 - b) middle_depth_r + b corner_depth_r       (spread_r alike)

    Every ring vertex rides on its slit vertex, so the sleeve opens with the lips; it stays in
    front of the teeth in the middle and outside them at the corners, so the teeth show as a
    row inside the opening and the dark of the cheeks beside them.
    """
    k = loop.size
    lower = side > 0
    md, ms, cd, cs = (np.where(lower[None, :], np.asarray(table[1][i], float)[:, None],
                               np.asarray(table[0][i], float)[:, None])
                      for table, i in ((middle, 0), (middle, 1), (corners, 0), (corners, 1)))
    rings = md.shape[0]
    x = points[loop, 0]
    b = np.clip(np.abs(x) / corner, 0.0, 1.0) ** 2
    direction = np.stack([np.sign(x) * flare * b, np.zeros(k), -np.ones(k)], axis=1)
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    tri = np.repeat(loop[None, :], rings, axis=0).reshape(-1)
    tri = np.stack([tri, tri, tri], axis=1)
    bary = np.zeros((tri.shape[0], 3))
    bary[:, 0] = 1.0
    offset = np.zeros((rings, k, 3))
    for r in range(rings):
        depth = (1.0 - b) * md[r] + b * cd[r]
        spread = (1.0 - b) * ms[r] + b * cs[r]
        offset[r] = depth[:, None] * direction
        offset[r, :, 1] -= spread * side
    idx = np.arange(rings * k).reshape(rings, k)
    j = np.arange(k)
    jn = (j + 1) % k
    faces = []
    for r in range(rings - 1):
        a_, b_, c_, d_ = idx[r, j], idx[r, jn], idx[r + 1, jn], idx[r + 1, j]
        faces += [np.stack([a_, c_, b_], 1), np.stack([a_, d_, c_], 1)]
    return Decal("mouth", tri, bary, 0.0, np.concatenate(faces), offset.reshape(-1, 3))
