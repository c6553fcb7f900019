"""Skin geometry of the built-in face: a warped sphere grid shot onto the sculpted field.

Parameterisation. A vertex is a direction from :data:`~facer.face.sculpt.RAY_ORIGIN`, polar
angle ``theta`` from +y (0 at the crown, pi under the neck) and azimuth ``phi`` around +y
(0 facing +z, positive toward the subject's left, +x)::

    d(theta, phi) = (sin theta sin phi, cos theta, sin theta cos phi)
    p(theta, phi) = o + t* d,     t* = first root of F(o + t d) = 0   (F: sculpt.head_field)

Rows and columns are spaced by a density: sample ``s`` uniformly and set
``theta = C_theta^-1(s)`` where ``C`` is the normalised cumulative density, so the face gets
about three times the vertices per degree of the scalp. The texture coordinates are the same
cumulative densities, ``uv = (C_phi(phi), 1 - C_theta(theta))``: they do not depend on the
resolution, so one wrinkle or blush map fits every resolution.

Ray casting: march with steps ``max(0.8 |F|, h_min)`` (``F`` bounds the distance, so no step
passes the first root by more than ``h_min``) until ``F > 0``, then bisect the bracket.

Where rays graze the surface (the sides of the nose, the underside of the brow) neighbouring
rays land far apart; :func:`relax` evens the spacing there by tangential umbrella steps
projected back onto the field, and the texture coordinates follow the relaxed points. Each
quad is split along the diagonal whose midpoint lies nearer the surface (:func:`grid_triangles`).

Topology. The grid has a seam column (phi = pi, a copy of phi = -pi carrying u = 1) and a
pole row at each end (one vertex per column, so each pole triangle has its own u). These copies
share positions; :func:`vertex_normals` welds them through ``weld`` so shading is seamless.
Slits (the mouth and the two eye fissures) are grid-row segments whose interior vertices are
duplicated: the rows above keep the originals, the rows below get the copies, so lips and lids
can part.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from facer.face.sculpt import RAY_ORIGIN, head_field

__all__ = ["Grid", "SkinSurface", "make_grid", "raycast", "vertex_normals", "density_warp",
           "shoot_grid", "relax", "field_gradient", "cut_slits", "texture_coordinates",
           "grid_triangles", "grid_shape", "cap_triangles"]


def _bump(x: np.ndarray, lo: float, hi: float, soft: float) -> np.ndarray:
    """Smooth window: 1 inside [lo, hi], 0 beyond a soft margin."""
    a = np.clip((x - (lo - soft)) / soft, 0.0, 1.0)
    b = np.clip(((hi + soft) - x) / soft, 0.0, 1.0)
    return (a * a * (3 - 2 * a)) * (b * b * (3 - 2 * b))


def _theta_density(theta: np.ndarray) -> np.ndarray:
    deg = np.degrees(theta)
    # the face band (brows to chin) three times denser; the eyes and the mouth a bit more
    return (1.0 + 2.2 * _bump(deg, 52.0, 148.0, 12.0) + 0.9 * _bump(deg, 64.0, 80.0, 5.0)
            + 0.9 * _bump(deg, 117.0, 131.0, 5.0))


def _phi_density(phi: np.ndarray) -> np.ndarray:
    deg = np.degrees(phi)
    return 1.0 + 2.4 * _bump(np.abs(deg), -1.0, 62.0, 22.0)


def density_warp(density, lo: float, hi: float, samples: int = 8192):
    """(forward, inverse) maps between an angle range and [0, 1] by cumulative density."""
    x = np.linspace(lo, hi, samples)
    rho = density(x)
    c = np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(x))])
    c /= c[-1]

    def forward(a: np.ndarray) -> np.ndarray:
        return np.interp(a, x, c)

    def inverse(s: np.ndarray) -> np.ndarray:
        return np.interp(s, c, x)

    return forward, inverse


THETA_RANGE = (0.0, np.pi)
PHI_RANGE = (-np.pi, np.pi)
theta_to_s, s_to_theta = density_warp(_theta_density, *THETA_RANGE)
phi_to_s, s_to_phi = density_warp(_phi_density, *PHI_RANGE)


def directions(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """(...) polar angles, azimuths -> (..., 3) unit directions."""
    st = np.sin(theta)
    return np.stack([st * np.sin(phi), np.cos(theta), st * np.cos(phi)], axis=-1)


def raycast(origins: np.ndarray, dirs: np.ndarray, field=head_field, t_max: float = 40.0,
            h_min: float = 0.04, bisect: int = 11) -> np.ndarray:
    """Distance along each ray to the first exit of the field (origins inside).

    origins : (n, 3) or (3,); dirs : (n, 3) unit. Returns t : (n,) float64. Rays that find no
    exit before ``t_max`` stop there.
    """
    dirs = np.asarray(dirs, dtype=np.float64)
    n = dirs.shape[0]
    origins = np.broadcast_to(np.asarray(origins, dtype=np.float64), (n, 3))
    t = np.zeros(n)
    lo = np.zeros(n)
    active = np.arange(n)
    while active.size:
        f = field(origins[active] + t[active, None] * dirs[active])
        crossed = f > 0.0              # crossed rays keep t (outside), lo (inside) their bracket
        stay = active[~crossed]
        lo[stay] = t[stay]
        t[stay] += np.maximum(-0.8 * f[~crossed], h_min)
        over = t[stay] >= t_max
        t[stay[over]] = t_max
        active = stay[~over]
    hi = t
    for _ in range(bisect):
        mid = 0.5 * (lo + hi)
        inside = field(origins + mid[:, None] * dirs) <= 0.0
        lo = np.where(inside, mid, lo)
        hi = np.where(inside, hi, mid)
    return 0.5 * (lo + hi)


def vertex_normals(points: np.ndarray, triangles: np.ndarray,
                   weld: np.ndarray | None = None) -> np.ndarray:
    """Area-weighted unit vertex normals, summed over welded copies.

    points : (n, 3); triangles : (m, 3); weld : (n,) canonical vertex of each vertex (copies
    that share a position and must shade as one), or None. Returns (n, 3).
    """
    pts = np.asarray(points, dtype=np.float64)
    n = pts.shape[0]
    a, b, c = (pts[triangles[:, k]] for k in range(3))
    fn = np.cross(b - a, c - a)  # length = twice the area
    w = np.arange(n) if weld is None else np.asarray(weld)
    acc = np.zeros((n, 3))
    for k in range(3):
        for d in range(3):
            acc[:, d] += np.bincount(w[triangles[:, k]], fn[:, d], minlength=n)
    acc = acc[w]
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    return acc / np.maximum(length, 1e-12)


@dataclass
class Grid:
    """The skin grid before slits: rows x columns of directions plus pole rows.

    theta : (nv,) row angles; phi : (nu + 1,) column angles (the last is the seam copy);
    index(i, j) -> vertex index of row i (0..nv-1), column j (0..nu); pole rows follow.
    """

    nv: int
    nu: int
    theta: np.ndarray
    phi: np.ndarray

    @property
    def n_grid(self) -> int:
        return self.nv * (self.nu + 1)

    def index(self, i, j):
        return np.asarray(i) * (self.nu + 1) + np.asarray(j)

    def top_pole(self, j):
        return self.n_grid + np.asarray(j)

    def bottom_pole(self, j):
        return self.n_grid + (self.nu + 1) + np.asarray(j)

    @property
    def n_vertices(self) -> int:
        return self.n_grid + 2 * (self.nu + 1)


def grid_shape(resolution: int) -> tuple[int, int]:
    """Rows and columns (nv, nu) whose vertex count is close to ``resolution``."""
    nu = 2 * max(12, int(round(np.sqrt(resolution * 1.25) / 2)))  # even: a midline column
    nv = max(16, int(round(resolution / (nu + 1))) - 2)
    return nv, nu


def make_grid(resolution: int) -> Grid:
    nv, nu = grid_shape(resolution)
    s_rows = (np.arange(nv) + 0.5) / nv
    s_cols = np.arange(nu + 1) / nu
    theta = s_to_theta(s_rows)
    phi = s_to_phi(s_cols)
    phi[-1] = np.pi
    return Grid(nv, nu, theta, phi)


def grid_triangles(grid: Grid, points: np.ndarray | None = None, field=head_field) -> np.ndarray:
    """(m, 3) counter-clockwise (outward) triangles of the grid and its two pole fans.

    Each quad (a, b, c, d) is split along one diagonal. Given the shot ``points`` (n, 3), the
    split is the diagonal whose midpoint lies nearer the surface, ``|F(mid)|`` the smaller of
    the two: a crease or a ridge running across the grid (the alar crease, the philtrum) is
    then followed by triangle edges instead of being cut into a staircase, and the choice is
    mirror-symmetric like the field. Without points every quad is split along a-c.
    """
    nv, nu = grid.nv, grid.nu
    i, j = np.meshgrid(np.arange(nv - 1), np.arange(nu), indexing="ij")
    a = grid.index(i, j)
    b = grid.index(i + 1, j)
    c = grid.index(i + 1, j + 1)
    d = grid.index(i, j + 1)
    split_ac = np.ones(a.shape, bool)
    if points is not None:
        p = np.asarray(points, dtype=np.float64)
        f_ac = np.abs(field(0.5 * (p[a.ravel()] + p[c.ravel()])))
        f_bd = np.abs(field(0.5 * (p[b.ravel()] + p[d.ravel()])))
        split_ac = (f_ac <= f_bd).reshape(a.shape)
    first = np.where(split_ac[..., None], np.stack([a, b, c], -1), np.stack([a, b, d], -1))
    second = np.where(split_ac[..., None], np.stack([a, c, d], -1), np.stack([b, c, d], -1))
    quads = np.stack([first, second], axis=2).reshape(-1, 3)
    jj = np.arange(nu)
    top = np.stack([grid.top_pole(jj), grid.index(0, jj), grid.index(0, jj + 1)], -1)
    bottom = np.stack([grid.bottom_pole(jj), grid.index(nv - 1, jj + 1),
                       grid.index(nv - 1, jj)], -1)
    return np.concatenate([top, quads, bottom]).astype(np.int64)


@dataclass
class SkinSurface:
    """The skin surface before any action: topology, texture coordinates and bookkeeping.

    points : (n, 3) raw positions (grid shot onto the field; slit copies coincide);
    triangles : (m, 3); uv : (n, 2); weld : (n,) canonical vertex of each vertex;
    row, col : (n,) grid row and column, duplicated for slit copies (pole rows: row -1 at the
    crown, nv under the neck; col -1);
    below : (n,) bool, True for the slit copies (the side under each slit);
    slits : {name: (row, col_a, col_b, copies)} where copies maps the slit's interior columns
    col_a+1..col_b-1 to the vertex indices of the lower side.
    """

    grid: Grid
    points: np.ndarray
    triangles: np.ndarray
    uv: np.ndarray
    weld: np.ndarray
    row: np.ndarray
    col: np.ndarray
    below: np.ndarray
    slits: dict

    @property
    def n(self) -> int:
        return self.points.shape[0]

    def side(self, name: str) -> np.ndarray:
        """(n,) +1 for vertices on the lower side of slit ``name`` (rows below it and its
        copies), -1 on the upper side (rows above and the slit row's originals), per grid."""
        r, _, _, copies = self.slits[name]
        out = np.where(self.row > r, 1, -1)
        out[copies] = 1
        return out

    def slit_vertices(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(upper, lower) vertex indices along slit ``name``, corner to corner (k,) each;
        the two corners are shared."""
        r, ja, jb, copies = self.slits[name]
        upper = self.grid.index(r, np.arange(ja, jb + 1))
        lower = np.concatenate([[upper[0]], copies, [upper[-1]]])
        return upper, lower


def shoot_grid(grid: Grid, origin=RAY_ORIGIN) -> np.ndarray:
    """(n_vertices, 3) positions of the grid (pole rows included) on the field."""
    t, p = np.meshgrid(grid.theta, grid.phi, indexing="ij")
    d = directions(t, p).reshape(-1, 3)
    ends = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
    d = np.concatenate([d, ends])
    pts = origin + raycast(origin, d, head_field)[:, None] * d
    poles = np.repeat(pts[-2:], grid.nu + 1, axis=0)
    out = np.concatenate([pts[:-2], poles])
    # the seam column is the first column again, exactly
    body = out[: grid.n_grid].reshape(grid.nv, grid.nu + 1, 3)
    body[:, -1] = body[:, 0]
    return out


def field_gradient(points: np.ndarray, field=head_field, h: float = 1e-3) -> np.ndarray:
    """(n, 3) central-difference gradient of the field at (n, 3) points."""
    p = np.asarray(points, dtype=np.float64)
    g = np.empty_like(p)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        g[:, k] = (field(p + e) - field(p - e)) / (2.0 * h)
    return g


def relax(grid: Grid, points: np.ndarray, weight: np.ndarray, field=head_field,
          iterations: int = 8, step: float = 0.5) -> np.ndarray:
    """Even out the grid's spacing on the surface where rays meet it at a grazing angle.

    Rays from one origin sample a wall parallel to them (the sides of the nose and the alae)
    sparsely: neighbouring rays jump from the wall's top to its foot, and the long triangles
    between shade as jagged streaks. Each iteration moves the grid vertices a ``step`` of the
    tangential part of their umbrella vector (the mean of their four grid neighbours minus
    the vertex), scaled by ``weight``, and projects them back onto the field::

        u = mean(p_(i+-1, j), p_(i, j+-1)) - p,    p <- p + step w (u - (u.n) n),
        p <- p - F(p) grad F / |grad F|^2      (twice; n = grad F / |grad F|, grad F taken
                                                before the move, which is small)

    points : (n_vertices, 3) shot grid; weight : (nv, nu + 1) in 0..1, zero at the grid's
    edges and seam. Returns the relaxed points (a copy; the seam column stays the first's).
    Neighbours are symmetric and the gradient central, so a mirror-symmetric field and grid
    stay symmetric.
    """
    out = np.asarray(points, dtype=np.float64).copy()
    body = out[: grid.n_grid].reshape(grid.nv, grid.nu + 1, 3)
    rows, cols = np.nonzero(weight > 0.0)
    if rows.size == 0:
        return out
    if rows.min() == 0 or rows.max() == grid.nv - 1 or cols.min() == 0 or cols.max() == grid.nu:
        raise ValueError("relax: the weight must be zero on the grid's edges and seam")
    w = weight[rows, cols][:, None]
    for _ in range(iterations):
        p = body[rows, cols]
        mean = 0.25 * (body[rows - 1, cols] + body[rows + 1, cols]
                       + body[rows, cols - 1] + body[rows, cols + 1])
        g = field_gradient(p, field)
        n = g / np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-12)
        u = mean - p
        u -= np.einsum("ij,ij->i", u, n)[:, None] * n
        p = p + step * w * u
        gg = np.maximum(np.einsum("ij,ij->i", g, g), 1e-12)
        for _ in range(2):  # the move is small: the gradient before it serves the projection
            p = p - (field(p) / gg)[:, None] * g
        body[rows, cols] = p
    body[:, -1] = body[:, 0]
    return out


def cut_slits(grid: Grid, triangles: np.ndarray, slits: dict[str, tuple[int, int, int]]):
    """Duplicate the interior vertices of each slit and rewire the triangles below it.

    slits : {name: (row, col_a, col_b)}. The triangles of the quad row under a slit (those
    touching grid row ``row + 1``) take the copies. Returns (triangles, {name: copies (k,)})
    where copies are new vertex indices numbered on from ``grid.n_vertices``.
    """
    tri = triangles.copy()
    row_of = np.full(grid.n_vertices, -1)
    row_of[: grid.n_grid] = np.repeat(np.arange(grid.nv), grid.nu + 1)
    next_index = grid.n_vertices
    out = {}
    for name, (r, ja, jb) in slits.items():
        inner = grid.index(r, np.arange(ja + 1, jb))
        copies = next_index + np.arange(inner.size)
        next_index += inner.size
        remap = np.arange(next_index)
        remap[inner] = copies
        grid_tri = np.where(tri < grid.n_vertices, tri, 0)
        below = (row_of[grid_tri] == r + 1).any(axis=1)
        tri[below] = remap[tri[below]]
        out[name] = copies
    return tri, out


def texture_coordinates(grid: Grid, points: np.ndarray | None = None,
                        origin=RAY_ORIGIN) -> np.ndarray:
    """(n_vertices, 2) uv of the grid and its pole rows (resolution independent).

    uv is a function of the surface point: the cumulative densities of the direction from
    ``origin``. Without ``points`` that is each grid vertex's own ray; given the (relaxed)
    ``points`` the directions are taken from them, so vertices that slid along the surface
    keep the texture of where they are. The seam column keeps u = 1.
    """
    u = phi_to_s(grid.phi)
    u[-1] = 1.0
    v = 1.0 - theta_to_s(grid.theta)
    uv = np.stack(np.meshgrid(u, v), axis=-1).reshape(-1, 2)
    if points is not None:
        d = np.asarray(points, dtype=np.float64)[: grid.n_grid] - np.asarray(origin, float)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        own = np.stack([phi_to_s(np.arctan2(d[:, 0], d[:, 2])),
                        1.0 - theta_to_s(np.arccos(np.clip(d[:, 1], -1.0, 1.0)))], axis=1)
        body = np.arange(grid.n_grid) % (grid.nu + 1) != grid.nu  # not the seam column
        uv[body] = own[body]
    mid = (np.arange(grid.nu + 1) + 0.5) / grid.nu
    mid[-1] = 1.0
    top = np.stack([mid, np.ones_like(mid)], axis=1)
    bottom = np.stack([mid, np.zeros_like(mid)], axis=1)
    return np.concatenate([uv, top, bottom])


def cap_triangles(rows: int, columns: int, flip: bool = False) -> np.ndarray:
    """(columns * (2 rows - 1), 3) triangles of a polar cap: vertex 0 is the pole, then
    ``rows x columns`` vertices row-major from the pole outward, columns wrapping round; a fan
    from the pole to the first row and two triangles per quad between rows. ``flip`` reverses
    the winding."""
    idx = 1 + np.arange(rows * columns).reshape(rows, columns)
    j = np.arange(columns)
    jn = (j + 1) % columns
    tris = [np.stack([np.zeros(columns, int), idx[0, j], idx[0, jn]], 1)]
    for r in range(rows - 1):
        a, b, c, d = idx[r, j], idx[r + 1, j], idx[r + 1, jn], idx[r, jn]
        tris += [np.stack([a, b, c], 1), np.stack([a, c, d], 1)]
    tris = np.concatenate(tris)
    return tris[:, [0, 2, 1]] if flip else tris
