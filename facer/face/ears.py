"""The ears: a sheet of cartilage and skin shaped over the side of the head, one mesh each.

The skin is ray-cast from one point and so is star-shaped; an ear (which folds back over
itself at the helix) cannot be part of it, so each ear is its own mesh, riding rigidly on
the head joint, shaded as skin (part ``"ears"``).

Frame. An ear is drawn in its own plane: ``u`` forward, ``v`` up along its long axis (which
leans back by :data:`TILT`), in cm from :data:`CENTRE` (the ear's middle, behind the jaw
joint; top about at the brows, lobe about at the nose's base). A point ``(u, v)`` of the
plane lies on the side of the head at ``S(u, v)`` (a ray from the head's midplane along +x
to the skin) and the ear surface stands ``h`` above it along :data:`OUT` (outward and a
little back)::

    P = S(u, v) + h OUT

Sheet. Around the centre, column ``alpha`` runs along a profile from the centre out to the
outline ``R(alpha)``, rolls over the rim (a half tube of radius :data:`RIM`) and comes back
on the medial side into the head, so the sheet is one grid (a pole at the centre, its far
edge hidden inside the skull). Heights on the lateral side are the sum of anatomical terms
(cm), after Tolleth's proportions of the auricle (length ~6.2, width ~3.3, protruding
~1.5-2 cm at the helix, the long axis leaning back ~15-20 degrees)::

    h = base(u, v)                   the plane tilted out toward the back and the top
      + helix(d) - scapha(d)         the rolled rim and the groove inside it (d: depth
                                     from the outline; fading into the lobe)
      + antihelix(u, v)              a ridge parallel to the rim, forking at the top into
                                     the superior and inferior crura
      + tragus, antitragus           bumps in front of and below the concha
    then the hollows: the concha (cavum and cymba, with the helix's root, its crus, left
    standing between them) and the triangular fossa pull h toward their floors.

The medial side descends from the rim to ``-0.8`` cm (inside the head) over ``MEDIAL`` cm.
"""

from __future__ import annotations

import numpy as np

from facer.face import geometry as geo
from facer.face.sculpt import head_field

__all__ = ["ear_meshes", "ear_surface", "CENTRE", "TILT", "OUT", "LENGTH", "WIDTH"]

#: (y, z) of the ear's middle in the plane of the head's side (cm)
CENTRE = (-0.3, -2.05)
TILT = 0.30                     # rad: the long axis leans back from vertical
OUT = np.array([1.0, 0.0, -0.16]) / np.hypot(1.0, 0.16)
RIM = 0.17                      # cm: radius of the helix's roll
MEDIAL = 1.3                    # cm: the medial side's run back into the head
#: outline half-extents (cm): back, front, up, down
BACK, FRONT, UP, DOWN = 1.72, 1.08, 3.25, 2.95
LENGTH = UP + DOWN
WIDTH = BACK + FRONT + RIM     # with the roll of the rim at the back

ANTIHELIX = ((-0.2, -1.6), (-0.72, -1.05), (-0.98, -0.15), (-0.9, 0.75), (-0.62, 1.45),
             (-0.5, 2.1), (-0.2, 2.55))
POLE = (0.2, -0.45)             # the centre of the cavum conchae
INFERIOR_CRUS = ((-0.62, 1.45), (-0.05, 1.38), (0.55, 1.12))


def _smooth(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _outline(alpha: np.ndarray) -> np.ndarray:
    """(c,) angles -> (c, 2) outline points (u, v): round at the back and the top, straighter
    in front (where the ear meets the face), the lobe narrower."""
    c, s = np.cos(alpha), np.sin(alpha)
    a = np.where(c < 0.0, BACK, FRONT)
    b = np.where(s > 0.0, UP, DOWN)
    # a rounder, fuller shape than an ellipse (superellipse, exponent 2.4)
    e = 2.0 / 2.4
    u = a * np.sign(c) * np.abs(c) ** e
    v = b * np.sign(s) * np.abs(s) ** e
    lobe = _smooth((-v - 1.4) / 1.5)
    u = u * (1.0 - 0.3 * lobe) + 0.25 * lobe
    return np.stack([u, v], axis=1)


def _ridge(uv: np.ndarray, line, width: float) -> np.ndarray:
    """Gaussian ridge of unit height along a polyline. uv : (n, 2) -> (n,)."""
    pts = np.asarray(line, float)
    best = np.full(uv.shape[0], np.inf)
    for a, b in zip(pts[:-1], pts[1:]):
        ab = b - a
        t = np.clip(((uv - a) @ ab) / (ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(uv - (a + t[:, None] * ab), axis=1))
    return np.exp(-(best / width) ** 2)


def _bowl(uv: np.ndarray, c, r) -> np.ndarray:
    """1 over the floor of an elliptic hollow, 0 beyond its rim. uv : (n, 2) -> (n,)."""
    e = np.linalg.norm((uv - np.asarray(c, float)) / np.asarray(r, float), axis=1)
    return _smooth((1.0 - e) / 0.45)


def lateral_height(uv: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Height (cm) of the ear's lateral side over the head. uv : (n, 2) plane points, d : (n,)
    their depth inside the outline (cm) -> (n,)."""
    u, v = uv[:, 0], uv[:, 1]
    h = 0.12 + 0.62 * np.clip(FRONT - u, 0.0, None) + 0.16 * np.clip(v, 0.0, None)
    # the helix runs from its root over the top and down the back into the lobe
    lobe = _smooth((-v - 1.5) / 0.9)
    front_low = _smooth((u - 0.2) / 0.55) * _smooth((1.1 - v) / 0.9)
    w_helix = (1.0 - lobe) * (1.0 - front_low)
    h = h + w_helix * (0.2 * np.exp(-(d / 0.32) ** 2) - 0.2 * np.exp(-((d - 0.62) / 0.2) ** 2))
    h = h + 0.1 * lobe * np.exp(-(d / 0.5) ** 2)
    h = h + 0.32 * _ridge(uv, ANTIHELIX, 0.26) + 0.2 * _ridge(uv, INFERIOR_CRUS, 0.19)
    # hollows: h eases toward each floor
    for c, r, floor in (((0.2, -0.45), (0.78, 1.0), 0.16),      # cavum conchae
                        ((0.2, 0.82), (0.62, 0.42), 0.22),      # cymba conchae
                        ((-0.12, 2.0), (0.42, 0.36), 0.35)):    # triangular fossa
        w = _bowl(uv, c, r)
        h = h + w * (floor - h)
    # the tragus in front of the concha and the antitragus below it
    h = h + 0.5 * np.exp(-(((u - 0.88) / 0.3) ** 2 + ((v + 0.35) / 0.42) ** 2))
    h = h + 0.22 * np.exp(-(((u + 0.3) / 0.28) ** 2 + ((v + 1.52) / 0.24) ** 2))
    return h


def ear_surface(columns: int = 64, lateral_rows: int = 20, rim_rows: int = 5,
                medial_rows: int = 5):
    """The left ear's sheet in its plane: (uv (k, 2), d (k,), h (k,)) per vertex (the centre
    first, then rows x columns, row-major) and the (m, 3) triangles (not yet oriented)."""
    alpha = np.linspace(0.0, 2.0 * np.pi, columns, endpoint=False)
    edge = _outline(alpha)                          # (c, 2)
    # the grid's pole sits on the flat floor of the concha, away from every fold
    pole = np.array(POLE)
    radius = np.linalg.norm(edge - pole, axis=1)
    rho = np.linspace(0.0, 1.0, lateral_rows + 1)[1:] ** 0.8
    uv_lat = pole + rho[:, None, None] * (edge - pole)[None]        # (r, c, 2)
    d_lat = (1.0 - rho)[:, None] * radius[None]
    h_lat = lateral_height(uv_lat.reshape(-1, 2), d_lat.ravel()).reshape(d_lat.shape)
    h1 = h_lat[-1]
    out_dir = (edge - pole) / radius[:, None]
    tau = np.linspace(0.0, np.pi, rim_rows + 2)[1:]
    uv_rim = edge[None] + (RIM * np.sin(tau))[:, None, None] * out_dir[None]
    d_rim = np.broadcast_to(-RIM * np.sin(tau)[:, None], (tau.size, columns))
    h_rim = h1[None] - RIM * (1.0 - np.cos(tau))[:, None]
    t = np.linspace(0.0, 1.0, medial_rows + 1)[1:]
    depth = MEDIAL * t
    uv_med = edge[None] - depth[:, None, None] * out_dir[None]
    d_med = np.broadcast_to(depth[:, None], (t.size, columns))
    h_med = (h1 - 2.0 * RIM)[None] * (1.0 - t[:, None]) ** 1.5 - 0.8 * t[:, None] ** 1.2
    uv = np.concatenate([pole[None], np.concatenate([uv_lat, uv_rim, uv_med]).reshape(-1, 2)])
    d = np.concatenate([[float(radius.mean())], np.concatenate([d_lat, d_rim, d_med]).ravel()])
    h = np.concatenate([lateral_height(pole[None], d[:1]),
                        np.concatenate([h_lat, h_rim, h_med]).ravel()])
    rows = lateral_rows + tau.size + t.size
    return uv, d, h, geo.cap_triangles(rows, columns), lateral_rows * columns + 1


def _plane_to_world(uv: np.ndarray) -> np.ndarray:
    """(k, 2) ear-plane points -> (k, 2) world (y, z)."""
    c, s = np.cos(TILT), np.sin(TILT)
    y = CENTRE[0] + uv[:, 0] * s + uv[:, 1] * c
    z = CENTRE[1] + uv[:, 0] * c - uv[:, 1] * s
    return np.stack([y, z], axis=1)


def ear_meshes(field=head_field, **sizes) -> dict:
    """Both ears on the rest head: {"L" (+x), "R" (-x): (points (k, 3), normals (k, 3),
    triangles (m, 3) wound like the normals, out of the lateral side)}. The head is
    symmetric: the right ear is the left one mirrored."""
    uv, _, h, tri, n_lateral = ear_surface(**sizes)
    yz = _plane_to_world(uv)
    origins = np.stack([np.zeros(len(yz)), yz[:, 0], yz[:, 1]], axis=1)
    x = geo.raycast(origins, np.tile([1.0, 0.0, 0.0], (len(yz), 1)), field)
    p = np.stack([x, yz[:, 0], yz[:, 1]], axis=1) + h[:, None] * OUT
    # orient: the lateral side's triangles face away from the head's midplane (+x)
    fn = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    lateral = (tri < n_lateral).all(axis=1)
    if fn[lateral, 0].sum() < 0:
        tri = tri[:, [0, 2, 1]]
    mirror = np.array([-1.0, 1.0, 1.0])
    n = geo.vertex_normals(p, tri)
    return {"L": (p, n, tri), "R": (p * mirror, n * mirror, tri[:, [0, 2, 1]].copy())}
