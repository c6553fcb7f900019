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

Styles (:class:`HairStyle`, ``(length, recession)``; the identity parameters ``hair_length``
and ``hair_recession``). The default ``(0.5, 0)`` is the layout above, unchanged. Every other
style keeps the same vertices and triangles and moves its rows between two edges per column:
the front hairline (:data:`HAIRLINE` moved toward :data:`LONG_HAIRLINE` as the length goes from
0.5 to 1, raised by recession times :data:`RECEDE`) and the bald crown's edge (from above the
crown, :data:`CROWN_Y`, down toward :data:`BALD` as recession goes from 0.3 to 1)::

    theta(s, phi) = theta_b + s max(theta_t - theta_b, 0.04)
    h = base + T(phi) G(length) (1 - 0.35 recession) E_lower E_upper
        (+ the hang of longer hair and its stand-off over the ears, OVER_EARS)

``G`` the thickness factor (:data:`LENGTH_THICKNESS`: 0 shaved, 0.3 close crop, 1 short, 1.7
longer), ``base`` the stubble's lift (:data:`STUBBLE`) when shaved, ``E`` the rounding at
both edges; where the band between the edges has closed (the bald top) the rows lie at
:data:`HIDE`, under the skin.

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

__all__ = ["HAIRLINE", "LONG_HAIRLINE", "HairStyle", "DEFAULT_STYLE", "hair_decal",
           "hairline_theta", "hair_height"]

#: The hairline: (|azimuth| degrees, height y on the skin in cm). Forehead, the corners of
#: the temples' recession, the sideburn (in front of the ear, down to about the tragus's
#: top), up and over the ear (clear of its back edge, 118 degrees), and down behind it to a
#: broad nape (within 2 cm of its lowest point from 140 degrees on).
HAIRLINE = (
    (0.0, 7.7), (16.0, 7.8), (30.0, 8.3), (40.0, 8.2), (50.0, 7.3), (60.0, 5.9),
    (68.0, 4.3), (74.0, 2.4), (79.0, 1.2), (84.0, 1.1), (88.0, 2.6), (92.0, 4.0),
    (100.0, 4.6), (114.0, 4.6), (126.0, 3.0), (140.0, -2.4), (154.0, -4.0), (166.0, -4.6),
    (180.0, -4.8),
)
#: Hair thickness (|azimuth| degrees, cm): fullest over the top and back of the crown.
THICKNESS = ((0.0, 0.75), (40.0, 0.7), (75.0, 0.38), (100.0, 0.42), (140.0, 0.55),
             (180.0, 0.5))
EDGE = 1.1      # cm over which the shell rounds down to the skin at the hairline
H0 = 0.03       # cm: the lift of the hair's edge over the skin
COLUMNS = 144
ROWS = 22


#: The hairline of the longest style (hair_length 1): a fringe a little lower on the forehead,
#: the hair down past the temple, over the ear to the jaw line (a bob), and down the back of the
#: neck to the nape.
LONG_HAIRLINE = (
    (0.0, 7.0), (16.0, 7.2), (30.0, 7.6), (40.0, 7.4), (50.0, 6.6), (60.0, 5.3),
    (68.0, 3.9), (74.0, 1.2), (79.0, -2.6), (84.0, -5.8), (88.0, -6.6), (92.0, -6.8),
    (100.0, -7.0), (114.0, -7.2), (126.0, -7.6), (140.0, -8.4), (154.0, -9.0), (166.0, -9.4),
    (180.0, -9.5),
)
#: Where longer hair stands off the head to fall over the ears (|azimuth| degrees, lift cm):
#: clear of the ear's outer edge (2 cm from the skin) over its whole height, less in front of it.
OVER_EARS = ((0.0, 0.0), (70.0, 0.0), (80.0, 0.9), (90.0, 2.3), (120.0, 2.4), (135.0, 1.6),
             (155.0, 0.9), (180.0, 0.9))
#: Thickness factor of each hair length (shaved, close crop, short, longer).
LENGTH_THICKNESS = ((0.0, 0.0), (0.25, 0.3), (0.5, 1.0), (1.0, 1.7))
#: How far the front hairline rises at recession 1 (|azimuth| degrees, cm on the skin): the
#: temples' corners most (the M of a receding hairline), nothing behind the ear.
RECEDE = ((0.0, 2.6), (25.0, 3.2), (45.0, 3.8), (60.0, 3.0), (75.0, 1.0), (90.0, 0.0),
          (180.0, 0.0))
#: The bald top's edge at recession 1 (|azimuth| degrees, height y on the skin, cm): bald down
#: to the receded hairline in front, a fringe round the sides above the ears and the back
#: (the horseshoe). Lesser recession: the edge lies between the crown and this line.
BALD = ((0.0, 8.0), (50.0, 8.0), (62.0, 5.2), (70.0, 5.0), (78.0, 5.7), (90.0, 6.6),
        (115.0, 6.4), (140.0, 5.4), (180.0, 4.4))
CROWN_Y = 13.0    # cm: above the top of the head (no bald crown)
STUBBLE = 0.11    # cm: the lift of a shaved head's stubble over the skin
HIDE = -0.45      # cm: where hair that a style has not lies (under the skin, unseen)
NARROW = 1.5      # cm (x 1.6 for the longest hair): a band of hair narrower than this (along
                  # the skin) sinks into it, so the closing band thins away (no island of a
                  # forelock, no tuft at its ends)


class HairStyle(tuple):
    """``(length, recession)``: length 0 shaved, 0.25 close crop, 0.5 short (the built-in
    face's), 1 a bob (over the ears to the jaw line, to the nape); recession 0 a full
    hairline .. 0.4 receded temples .. 0.7 a bald crown .. 1 bald on top (a fringe round the
    sides and back).
    """

    def __new__(cls, length: float = 0.5, recession: float = 0.0):
        return super().__new__(cls, (float(length), float(recession)))

    @property
    def length(self) -> float:
        return self[0]

    @property
    def recession(self) -> float:
        return self[1]


DEFAULT_STYLE = HairStyle()


def _smooth(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _periodic(table, phi_deg: np.ndarray) -> np.ndarray:
    a, v = np.asarray(table, float).T
    return np.interp(np.abs((phi_deg + 180.0) % 360.0 - 180.0), a, v)


def hairline_theta(skin: geo.SkinSurface, phi: np.ndarray,
                   origin=RAY_ORIGIN, hairline=HAIRLINE) -> tuple[np.ndarray, np.ndarray]:
    """Polar angle of the hairline at each azimuth, read off the shot skin grid (each of its
    columns crosses the hairline's height between two rows; linear between them, then
    periodic-linear across columns). phi : (c,) rad -> (theta_h (c,), mean distance of the
    column's scalp from ``origin`` (c,) cm)."""
    grid = skin.grid
    body = skin.points[: grid.n_grid].reshape(grid.nv, grid.nu + 1, 3)[:, :-1]
    cols = grid.phi[:-1]
    y = body[..., 1]
    yh = _periodic(hairline, np.degrees(cols))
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


def _height(skin: geo.SkinSurface, phi: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """(r, c) height y of the skin at polar angles ``theta`` (r, c) of columns ``phi`` (c,)."""
    grid = skin.grid
    body = skin.points[: grid.n_grid].reshape(grid.nv, grid.nu + 1, 3)[:, :-1]
    cols = grid.phi[:-1]
    j = np.clip(np.searchsorted(cols, phi), 0, cols.size - 1)
    out = np.empty_like(theta)
    for c in range(phi.size):
        out[:, c] = np.interp(theta[:, c], grid.theta, body[:, j[c], 1])
    return out


def _styled(skin, phi, s, style: HairStyle, origin):
    """(theta (r, c), lift (r, c), crown lift) of a style's rows (see :func:`hair_decal`)."""
    length, rec = style
    deg = np.degrees(phi)
    long = _smooth((length - 0.5) / 0.5)
    line = np.asarray(HAIRLINE, float)
    line[:, 1] += long * (np.asarray(LONG_HAIRLINE)[:, 1] - line[:, 1])
    line[:, 1] += rec * _periodic(RECEDE, line[:, 0])              # the front hairline
    top, radius = hairline_theta(skin, phi, origin, tuple(map(tuple, line)))
    spot = _smooth((rec - 0.3) / 0.7)
    if spot > 0.0:                                                 # the bald crown's edge
        bald = np.asarray(BALD, float)
        bald[:, 1] = CROWN_Y + spot * (bald[:, 1] - CROWN_Y)
        inner = hairline_theta(skin, phi, origin, tuple(map(tuple, bald)))[0]
    else:
        inner = np.zeros_like(top)
    band = np.maximum(top - inner, 0.0)
    # (rows of a closed band stay apart, under the skin, so their triangles keep normals)
    theta = inner[None, :] + s * np.maximum(band, 0.04)[None, :]
    # thickness: the style's length, thinning with recession; the cut edge of longer hair is
    # blunter (it rounds over a shorter distance)
    grow = float(np.interp(length, *np.asarray(LENGTH_THICKNESS).T)) * (1.0 - 0.35 * rec)
    edge = EDGE * (1.0 - 0.45 * long)
    thick = _periodic(THICKNESS, deg)[None, :] * grow * (1.0 + 0.25 * long * s)
    # longer hair hangs from the back of the head instead of following the nape in
    y = _height(skin, phi, theta)
    behind = _smooth((np.abs(deg) - 95.0) / 40.0)[None, :]
    thick = thick + long * behind * 1.1 * _smooth((-1.0 - y) / 5.0)
    # and falls fuller over the sides (a bob's silhouette), most toward its ends
    beside = (_smooth((np.abs(deg) - 55.0) / 25.0) * _smooth((150.0 - np.abs(deg)) / 30.0))
    thick = thick + long * 0.45 * beside[None, :] * s
    # and stands off the sides to fall over the ears, from above them down to its ends
    over = _periodic(OVER_EARS, deg)[None, :] * _smooth((6.0 - y) / 3.0)
    # under a bald top it grows from the fringe's upper edge over 2.5 cm (no shelf of hair;
    # full above the ears' tops, 3.5 cm under the fringe's edge at recession 1)
    rise = _smooth((theta - inner[None, :]) * radius[None, :] / 2.5)
    over = over * (1.0 - _smooth(spot / 0.08) * (1.0 - rise))
    # (fully once the hairline is past the ears' middle, so they stay under it)
    thick = thick + _smooth(long / 0.6) * np.maximum(over - thick, 0.0)
    lower = np.clip((top[None, :] - theta) * radius[None, :] / edge, 0.0, 1.0)
    upper = np.clip((theta - inner[None, :]) * radius[None, :] / EDGE, 0.0, 1.0)
    open_crown = _smooth(spot / 0.08)
    env = (1.0 - (1.0 - lower) ** 2) * (1.0 - open_crown * (1.0 - upper) ** 2)
    base = H0 + (STUBBLE - H0) * (1.0 - _smooth(length / 0.25))
    lift = base + thick * env
    # where the band has closed (the bald top) the hair lies under the skin
    gone = 1.0 - _smooth(band * radius / (NARROW * (1.0 + 0.6 * long)))
    lift = lift + gone[None, :] * (HIDE - lift)
    crown = base + _periodic(THICKNESS, np.zeros(1))[0] * grow
    crown = crown + open_crown * (HIDE - crown)
    return theta, lift, crown


def hair_decal(skin: geo.SkinSurface, columns: int = COLUMNS, rows: int = ROWS,
               origin=RAY_ORIGIN, style: HairStyle = DEFAULT_STYLE) -> decal_mod.Decal:
    """The scalp hair as a shell decal ("hair") over the rest skin ``skin``.

    style : a :class:`HairStyle`; every style has the same vertices and triangles (the rows
    run between the style's bald crown and its hairline, and where a style has no hair they
    lie under the skin), so styles morph into one another.
    """
    phi = np.linspace(-np.pi, np.pi, columns, endpoint=False)
    sigma = np.linspace(0.0, 1.0, rows + 1)[1:]
    s = (1.0 - (1.0 - sigma) ** 1.5)[:, None]
    if HairStyle(*style) == DEFAULT_STYLE:
        theta_h, radius = hairline_theta(skin, phi, origin)
        theta = s * theta_h[None, :]
        height = hair_height(s, phi, theta_h, radius)
        crown = H0 + _periodic(THICKNESS, np.zeros(1))[0]
    else:
        theta, height, crown = _styled(skin, phi, s, HairStyle(*style), origin)
    f = np.broadcast_to(phi, theta.shape)
    # the crown: one vertex
    theta = np.concatenate([[0.0], theta.ravel()])
    f = np.concatenate([[0.0], f.ravel()])
    lift = np.concatenate([[crown], height.ravel()])
    tri, bary = _bind(skin, theta, f)
    # triangles: the crown fan and the quads between rows, columns wrapping round; wound so
    # that the normals point out of the head (columns run toward +x at the front)
    faces = geo.cap_triangles(rows, columns)
    return decal_mod.Decal("hair", tri, bary, lift, faces, shell=True, skin_channels=False)
