"""Scalp hair: a short crop as a shell over the scalp, bounded by a hairline.

The hair is a decal (see ``decals.py``): every hair vertex is bound to a skin triangle and
floats a height ``h`` above it along the skin's normal, so the hair follows the skin through
every action (a raised forehead lifts the hairline a little) and every joint (the nape bends
with the neck). Its normals come from its own triangles, so the rounded edge at the hairline
shades as the hair's own surface.

Layout. The hair's grid is drawn in the skin's directions from
:data:`~facer.face.sculpt.RAY_ORIGIN` (polar angle ``theta`` from +y, azimuth ``phi`` toward
+x, as in ``geometry.py``): columns at even azimuths all the way round, rows from the crown
(``theta = 0``, a pole) down to the hairline ``theta_h(phi)``::

    theta(s, phi) = s theta_h(phi),       s = 1 - (1 - sigma)^1.5,  sigma in [0, 1]

(rows closer together toward the hairline, where the shell's edge is rounded). The hairline
is given as the height ``y_h(|phi|)`` on the skin (:data:`HAIRLINE`: forehead, the temples'
recession, the sideburn in front of the ear, the arc over the ear, down to the nape) and
``theta_h`` is where each column of the skin's grid first drops below it.

Height (cm)::

    h(s, phi) = H0 + T(phi) (1 - (1 - e)^2),    e = min(d / EDGE, 1)

with ``d`` the distance along the skin from the hairline (``(1 - s) theta_h`` times the
column's mean radius), ``T`` the thickness (fullest over the crown, thinner over the sides
and the nape) and ``H0`` the small lift every decal has over the skin.

Binding. A hair vertex's direction gives its texture coordinates exactly as the skin's grid
does (``geometry.texture_coordinates``); on the scalp the skin's texture coordinates are the
unrelaxed grid, so the vertex lies in grid cell ``(i, j)`` found from them directly, and in
one of the cell's two triangles (the one with the larger least barycentric weight).
"""

from __future__ import annotations

import numpy as np

from facer.face import decals as decal_mod
from facer.face import geometry as geo
from facer.face.sculpt import RAY_ORIGIN

__all__ = ["HAIRLINE", "hair_decal", "hairline_theta", "hair_height"]

#: The hairline: (|azimuth| degrees, height y on the skin in cm). Forehead, the corners of
#: the temples' recession, the sideburn (in front of the ear, down to about the tragus's
#: top), up and over the ear, and down behind it to the nape.
HAIRLINE = (
    (0.0, 7.7), (16.0, 7.8), (30.0, 8.3), (40.0, 8.2), (50.0, 7.3), (60.0, 5.9),
    (68.0, 4.3), (74.0, 2.4), (79.0, 1.2), (84.0, 1.1), (88.0, 2.6), (92.0, 4.0),
    (100.0, 4.6), (114.0, 4.6), (126.0, 3.2), (140.0, 0.0), (154.0, -3.0), (166.0, -4.4),
    (180.0, -4.8),
)
#: Hair thickness (|azimuth| degrees, cm): fullest over the top and back of the crown.
THICKNESS = ((0.0, 0.75), (40.0, 0.7), (75.0, 0.38), (100.0, 0.42), (140.0, 0.55),
             (180.0, 0.5))
EDGE = 1.1      # cm over which the shell rounds down to the skin at the hairline
H0 = 0.03       # cm: the lift of the hair's edge over the skin
COLUMNS = 144
ROWS = 22


def _periodic(table, phi_deg: np.ndarray) -> np.ndarray:
    a, v = np.asarray(table, float).T
    return np.interp(np.abs((phi_deg + 180.0) % 360.0 - 180.0), a, v)


def hairline_theta(skin: geo.SkinSurface, phi: np.ndarray,
                   origin=RAY_ORIGIN) -> tuple[np.ndarray, np.ndarray]:
    """Polar angle of the hairline at each azimuth, read off the shot skin grid (each of its
    columns crosses the hairline's height between two rows; linear between them, then
    periodic-linear across columns). phi : (c,) rad -> (theta_h (c,), mean distance of the
    column's scalp from ``origin`` (c,) cm)."""
    grid = skin.grid
    body = skin.points[: grid.n_grid].reshape(grid.nv, grid.nu + 1, 3)[:, :-1]
    cols = grid.phi[:-1]
    y = body[..., 1]
    yh = _periodic(HAIRLINE, np.degrees(cols))
    below = y < yh[None, :]
    below[0] = False
    k = np.maximum(np.argmax(below, axis=0), 1)   # the first row under the hairline
    j = np.arange(cols.size)
    y0, y1 = y[k - 1, j], y[k, j]
    w = np.clip((y0 - yh) / np.maximum(y0 - y1, 1e-9), 0.0, 1.0)
    th = grid.theta[k - 1] + w * (grid.theta[k] - grid.theta[k - 1])
    r = np.linalg.norm(body - np.asarray(origin, float), axis=2)
    inside = grid.theta[:, None] <= th[None, :]
    rad = (r * inside).sum(axis=0) / np.maximum(inside.sum(axis=0), 1)
    phi = np.asarray(phi, dtype=np.float64)
    period = 2.0 * np.pi
    return (np.interp(phi, cols, th, period=period), np.interp(phi, cols, rad, period=period))


def hair_height(s: np.ndarray, phi: np.ndarray, theta_h: np.ndarray,
                radius: np.ndarray) -> np.ndarray:
    """Height of the hair over the skin (cm). s : (r, 1) rows, phi, theta_h, radius : (c,)
    per column -> (r, c)."""
    d = (1.0 - s) * theta_h[None, :] * radius[None, :]
    e = np.clip(d / EDGE, 0.0, 1.0)
    thick = _periodic(THICKNESS, np.degrees(phi))
    return H0 + thick[None, :] * (1.0 - (1.0 - e) ** 2)


def _bind(skin: geo.SkinSurface, theta: np.ndarray, phi: np.ndarray):
    """(tri (k, 3), bary (k, 3)) of directions (k,) in the skin's scalp grid."""
    grid = skin.grid
    nv, nu = grid.nv, grid.nu
    st = geo.theta_to_s(theta)
    sp = geo.phi_to_s(phi)
    i = np.clip(np.floor(st * nv - 0.5).astype(int), 0, nv - 2)
    j = np.clip(np.floor(sp * nu).astype(int), 0, nu - 1)
    q = np.stack([sp, 1.0 - st], axis=1)
    best_w = np.full((theta.size, 3), -np.inf)
    best_t = np.zeros((theta.size, 3), dtype=np.int64)
    for k in range(2):
        tri = skin.triangles[nu + 2 * (i * nu + j) + k]
        a, b, c = (skin.uv[tri[:, m]] for m in range(3))
        v0, v1, v2 = b - a, c - a, q - a
        det = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
        det = np.where(np.abs(det) > 1e-15, det, 1e-15)
        u = (v2[:, 0] * v1[:, 1] - v2[:, 1] * v1[:, 0]) / det
        v = (v0[:, 0] * v2[:, 1] - v0[:, 1] * v2[:, 0]) / det
        w = np.stack([1.0 - u - v, u, v], axis=1)
        better = w.min(axis=1) > best_w.min(axis=1)
        best_w[better] = w[better]
        best_t[better] = tri[better]
    w = np.clip(best_w, 0.0, None)
    return best_t, w / np.maximum(w.sum(axis=1, keepdims=True), 1e-12)


def hair_decal(skin: geo.SkinSurface, columns: int = COLUMNS, rows: int = ROWS,
               origin=RAY_ORIGIN) -> decal_mod.Decal:
    """The scalp hair as a shell decal ("hair") over the rest skin ``skin``."""
    phi = np.linspace(-np.pi, np.pi, columns, endpoint=False)
    theta_h, radius = hairline_theta(skin, phi, origin)
    sigma = np.linspace(0.0, 1.0, rows + 1)[1:]
    s = (1.0 - (1.0 - sigma) ** 1.5)[:, None]
    theta = s * theta_h[None, :]
    height = hair_height(s, phi, theta_h, radius)
    f = np.broadcast_to(phi, theta.shape)
    # the crown: one vertex
    theta = np.concatenate([[0.0], theta.ravel()])
    f = np.concatenate([[0.0], f.ravel()])
    lift = np.concatenate([[H0 + _periodic(THICKNESS, np.zeros(1))[0]], height.ravel()])
    tri, bary = _bind(skin, theta, f)
    # triangles: the crown fan and the quads between rows, columns wrapping round; wound so
    # that the normals point out of the head (columns run toward +x at the front)
    idx = 1 + np.arange(rows * columns).reshape(rows, columns)
    j = np.arange(columns)
    jn = (j + 1) % columns
    faces = [np.stack([np.zeros(columns, int), idx[0, j], idx[0, jn]], 1)]
    for r in range(rows - 1):
        a, b, c, d = idx[r, j], idx[r + 1, j], idx[r + 1, jn], idx[r, jn]
        faces += [np.stack([a, b, c], 1), np.stack([a, c, d], 1)]
    faces = np.concatenate(faces)
    return decal_mod.Decal("hair", tri, bary, lift, faces, shell=True, skin_channels=False)
