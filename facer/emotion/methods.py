r"""The emotion plane's blending methods: the weights ``W(q)`` each one gives.

:class:`~facer.emotion.plane.EmotionPlane` (``blend(q) = W(q) @ V``) takes the three methods
from :class:`BlendMethods`: per method a ``_prepare_<method>`` that precomputes what the
preset points allow and a vectorised ``_weights_<method>(q (P, 2))``, plus
:meth:`~BlendMethods.reference_weights`, the same equations transcribed point by point.
Every method below is exact at each preset's point (``W(p_i) = e_i``; the origin is the
neutral preset) and continuous everywhere, and each states what happens outside the presets.

``"polar"`` (the default): radius is intensity, angle picks the neighbouring presets.
    The non-neutral presets sorted by angle ``θ_1 < ... < θ_M`` at radii ``r_i``; for
    ``q = r (cos θ, sin θ)`` in the sector ``θ_k <= θ < θ_{k+1}`` (cyclically)::

        u = (θ - θ_k) / (θ_{k+1} - θ_k),      e = u² (3 - 2u)        (smoothstep)
        ρ = r_k + e (r_{k+1} - r_k)                                 (rim radius at θ)
        s = min(r / ρ, 1)                                           (intensity)
        W = (1 - s) · e_neutral + s (1 - e) · e_k + s e · e_{k+1}

    At most three presets mix (neutral and two neighbours), so faces stay readable; along a
    ray from the origin the face is one blend scaled from neutral, which is what the
    circumplex means (direction = kind of affect, distance = intensity); the smoothstep makes
    W continuously differentiable in the angle across every preset's ray. Outside the rim
    (r > ρ) the intensity stays at 1: the face of the rim point in that direction.
    Presets must lie in distinct directions from the origin.

``"barycentric"``: piecewise linear over a Delaunay triangulation of the preset points
    (``scipy.spatial.Delaunay``; ``find_simplex`` and the affine ``transform`` give
    ``b = T (q - c)``, ``W = (b_1, b_2, 1 - b_1 - b_2)`` on the triangle's corners). Outside
    the convex hull q is replaced by its nearest point on the hull (a segment between two
    hull presets, interpolated linearly). Exact and local, but the mix depends on how the
    triangulation happens to cut the plane, and W has creases along every triangle edge.

``"gradient_band"``: gradient-band interpolation (Johansen 2009, the scheme of 2-D freeform
    blend trees in game engines)::

        h_ij(q) = 1 - (q - p_i)·(p_j - p_i) / |p_j - p_i|²
        w_i = min_{j != i} clamp(h_ij(q), 0, 1),        W_i = w_i / sum_j w_j

    The nearest preset always has ``w_i >= 1/2``, so the sum never vanishes; the same
    formula holds on the whole plane (far outside, weights saturate on the outermost
    presets). Broader, softer mixes of several presets; O(N²) work per point.

Why polar is the default: it is the method whose geometry means something on this plane
(angle = which emotion, radius = how much), it mixes the fewest presets, it is smooth across
preset rays, and it is the fastest. Barycentric is there for layouts that are not star-shaped
around neutral (several presets in one direction); gradient band for soft, wide blends.

Sources: Johansen, R. S. (2009), Automated Semi-Procedural Animation for Character
Locomotion, MSc thesis, Aarhus University (gradient-band interpolation).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["BlendMethods", "METHODS", "DEFAULT_METHOD"]

METHODS = ("polar", "barycentric", "gradient_band")
DEFAULT_METHOD = "polar"


class BlendMethods:
    """The weights of the three blending methods, mixed into
    :class:`~facer.emotion.plane.EmotionPlane`; they read the plane's ``points`` (N, 2),
    ``names`` (N), ``neutral`` (the origin preset's index) and ``method``.
    """

    points: np.ndarray
    names: tuple[str, ...]
    neutral: int
    method: str

    # -- polar ----------------------------------------------------------------------------
    _RAY_TOL = 1e-9  # radians: presets closer in direction than this share a ray

    def _prepare_polar(self) -> None:
        others = [i for i in range(len(self.names)) if i != self.neutral]
        if not others:
            raise ValueError("polar blending needs at least one preset besides neutral")
        ang = {i: math.atan2(self.points[i, 1], self.points[i, 0]) for i in others}
        rad = {i: math.hypot(self.points[i, 0], self.points[i, 1]) for i in others}
        order = sorted(others, key=lambda i: ang[i])
        rays: list[list[int]] = []
        for i in order:
            if rays and ang[i] - ang[rays[-1][-1]] < self._RAY_TOL:
                rays[-1].append(i)
            else:
                rays.append([i])
        if len(rays) > 1 and ang[rays[0][0]] + 2 * math.pi - ang[rays[-1][-1]] < self._RAY_TOL:
            rays[-1].extend(rays.pop(0))  # one ray through ±pi
        chains = [sorted(r, key=lambda i: rad[i]) for r in rays]
        length = max(len(c) for c in chains) + 1
        theta = np.array([ang[c[-1]] for c in chains])  # a ray's direction: its outer preset
        rim = np.array([rad[c[-1]] for c in chains])
        # nodes of each ray at normalised radius t = r / rim: neutral at 0, presets up to 1;
        # padding nodes at t = 2 are never reached (t <= 1)
        node_t = np.full((len(chains), length), 2.0)
        node_i = np.full((len(chains), length), self.neutral, dtype=np.intp)
        node_t[:, 0] = 0.0
        for k, chain in enumerate(chains):
            node_t[k, 1:len(chain) + 1] = [rad[i] / rim[k] for i in chain]
            node_i[k, 1:len(chain) + 1] = chain
            node_i[k, len(chain) + 1:] = chain[-1]
        span = np.roll(theta, -1) - theta
        span[-1] += 2.0 * np.pi
        self._theta, self._inv_span, self._rim = theta, 1.0 / span, rim
        self._drim = np.roll(rim, -1) - rim
        self._node_t, self._node_i = node_t, node_i
        self._next = np.roll(np.arange(len(chains)), -1)
        self._rays = [tuple(self.names[i] for i in c) for c in chains]
        self._one_per_ray = length == 2
        self._ray_idx = node_i[:, 1].copy()  # the outer preset of each ray

    def _ray_nodes(self, k: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, ...]:
        """On rays ``k`` (P,) at normalised radii ``t`` (P,): the two nodes and the fraction."""
        nt = self._node_t[k]  # (P, L)
        j = (nt[:, 1:] < t[:, None]).sum(axis=1)
        rows = np.arange(k.size)
        t0, t1 = nt[rows, j], nt[rows, j + 1]
        v = (t - t0) / (t1 - t0)
        return self._node_i[k, j], self._node_i[k, j + 1], v

    def _weights_polar(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x, y = q[:, 0], q[:, 1]
        theta = np.arctan2(y, x)
        # sector k holds theta_k <= theta < theta_k+1; below theta_0, k = -1 is the last
        # sector (the one that wraps through ±pi): numpy's index -1 is exactly that
        k = np.searchsorted(self._theta, theta, side="right") - 1
        u = np.mod(theta - self._theta[k], 2.0 * np.pi)
        u *= self._inv_span[k]
        np.minimum(u, 1.0, out=u)
        e = (3.0 - 2.0 * u) * u * u
        rim = self._rim[k] + e * self._drim[k]
        s = np.hypot(x, y)
        s /= rim
        np.minimum(s, 1.0, out=s)
        if self._one_per_ray:  # each ray is neutral -> one preset: three weights
            idx = np.empty((q.shape[0], 3), dtype=np.intp)
            idx[:, 0] = self.neutral
            np.take(self._ray_idx, k, out=idx[:, 1], mode="wrap")
            np.take(self._ray_idx, k + 1, out=idx[:, 2], mode="wrap")
            w = np.empty((q.shape[0], 3))
            np.subtract(1.0, s, out=w[:, 0])
            np.multiply(s, e, out=w[:, 2])
            np.subtract(s, w[:, 2], out=w[:, 1])
            return idx, w
        k %= self._theta.size
        a0, a1, va = self._ray_nodes(k, s)
        b0, b1, vb = self._ray_nodes(self._next[k], s)
        idx = np.column_stack([a0, a1, b0, b1])
        w = np.empty((q.shape[0], 4))
        ea = 1.0 - e
        np.multiply(ea, va, out=w[:, 1])
        np.subtract(ea, w[:, 1], out=w[:, 0])
        np.multiply(e, vb, out=w[:, 3])
        np.subtract(e, w[:, 3], out=w[:, 2])
        return idx, w

    # -- barycentric ------------------------------------------------------------------------
    def _prepare_barycentric(self) -> None:
        from scipy.spatial import Delaunay, QhullError

        if len(self.names) < 3:
            raise ValueError("barycentric blending needs at least 3 presets, not all on a line")
        try:
            self._tri = Delaunay(self.points)
        except QhullError:
            raise ValueError("barycentric blending: the preset points lie on one line; "
                             "use method='polar' or 'gradient_band'") from None
        t = self._tri.transform  # (S, 3, 2): b = t[:2] @ (q - t[2])
        coef = np.column_stack([t[:, 0, 0], t[:, 0, 1], t[:, 1, 0], t[:, 1, 1],
                                t[:, 2, 0], t[:, 2, 1]])
        # one extra row, so that find_simplex's -1 (outside) indexes a harmless row
        self._bary = np.vstack([coef, np.zeros(6)])
        self._simplices = np.vstack([self._tri.simplices, np.zeros(3, dtype=np.intp)]
                                    ).astype(np.intp)
        edges = self._tri.convex_hull  # (E, 2) point indices
        a = self.points[edges[:, 0]]
        d = self.points[edges[:, 1]] - a
        self._edges = edges.astype(np.intp)
        self._ea, self._ed = a, d
        self._ed_inv = 1.0 / (d * d).sum(axis=1)

    def _weights_barycentric(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self._tri.find_simplex(q)
        c = self._bary[s]
        dx = q[:, 0] - c[:, 4]
        dy = q[:, 1] - c[:, 5]
        w = np.empty((q.shape[0], 3))
        w[:, 0] = c[:, 0] * dx + c[:, 1] * dy
        w[:, 1] = c[:, 2] * dx + c[:, 3] * dy
        w[:, 2] = 1.0 - w[:, 0] - w[:, 1]
        idx = self._simplices[s]
        out = np.flatnonzero(s < 0)
        if out.size:
            # outside the hull: the nearest point on the hull's edges a + t d, t in [0, 1]
            ox, oy = q[out, 0, None], q[out, 1, None]
            rx, ry = ox - self._ea[:, 0], oy - self._ea[:, 1]  # (P_out, E)
            t = (rx * self._ed[:, 0] + ry * self._ed[:, 1]) * self._ed_inv
            np.clip(t, 0.0, 1.0, out=t)
            rx -= t * self._ed[:, 0]
            ry -= t * self._ed[:, 1]
            e = np.argmin(rx * rx + ry * ry, axis=1)
            te = t[np.arange(out.size), e]
            idx[out, 0] = self._edges[e, 0]
            idx[out, 1] = self._edges[e, 1]
            idx[out, 2] = self._edges[e, 0]
            w[out, 0] = 1.0 - te
            w[out, 1] = te
            w[out, 2] = 0.0
        # round-off can leave -1e-17 on a triangle edge; remove it and renormalise
        np.maximum(w, 0.0, out=w)
        w /= w.sum(axis=1, keepdims=True)
        return idx, w

    # -- gradient band -------------------------------------------------------------------
    def _prepare_gradient_band(self) -> None:
        p = self.points
        n = p.shape[0]
        d = p[None, :, :] - p[:, None, :]  # d[i, j] = p_j - p_i
        len2 = (d * d).sum(axis=2)
        np.fill_diagonal(len2, 1.0)
        g = d / len2[..., None]  # (N, N, 2): h_ij(q) = a_ij - q . g_ij
        a = 1.0 + (p[:, None, :] * g).sum(axis=2)
        np.fill_diagonal(a, 2.0)  # h_ii = 2: never the minimum, which is clamped to <= 1
        g[np.arange(n), np.arange(n)] = 0.0
        # column j * N + i holds pair (i, j): the min over j is a reduction over the outer
        # axis of a (c, N, N) block, which numpy vectorises along the contiguous i axis
        self._gb_gx = np.ascontiguousarray(g[:, :, 0].T).reshape(n * n)
        self._gb_gy = np.ascontiguousarray(g[:, :, 1].T).reshape(n * n)
        self._gb_a = np.ascontiguousarray(a.T).reshape(n * n)

    def _weights_gradient_band(self, q: np.ndarray) -> tuple[None, np.ndarray]:
        n = len(self.names)
        h = np.multiply(q[:, 0, None], self._gb_gx)
        h += q[:, 1, None] * self._gb_gy
        np.subtract(self._gb_a, h, out=h)
        h3 = h.reshape(-1, n, n)  # h3[p, j, i] = h_ij(q_p)
        w = h3[:, 0, :].copy()
        for j in range(1, n):  # the min over j, one (c, N) slab at a time: ~3x .min(axis=1)
            np.minimum(w, h3[:, j, :], out=w)
        np.clip(w, 0.0, 1.0, out=w)
        w /= w.sum(axis=1, keepdims=True)
        return None, w

    # -- the straightforward per-point form (reference for tests and benchmarks) ----------
    def reference_weights(self, point: Sequence[float]) -> np.ndarray:
        """(N,) weights at one point by a plain Python transcription of the equations.

        Slow on purpose: it is the yardstick the vectorised :meth:`weights` is checked and
        benchmarked against.
        """
        x, y = (float(v) for v in point)
        n = len(self.names)
        pts = [tuple(map(float, p)) for p in self.points]
        w = [0.0] * n
        if self.method == "gradient_band":
            for i, (xi, yi) in enumerate(pts):
                best = 1.0
                for j, (xj, yj) in enumerate(pts):
                    if i != j:
                        dx, dy = xj - xi, yj - yi
                        h = 1.0 - ((x - xi) * dx + (y - yi) * dy) / (dx * dx + dy * dy)
                        best = min(best, max(0.0, min(1.0, h)))
                w[i] = best
            total = sum(w)
            return np.array([v / total for v in w])
        if self.method == "polar":
            ang = [math.atan2(py, px) for px, py in pts]
            rad = [math.hypot(px, py) for px, py in pts]
            rays = []  # [(theta, [(r, i), ...] sorted by r)]
            for i in sorted((i for i in range(n) if i != self.neutral), key=lambda i: ang[i]):
                if rays and ang[i] - rays[-1][2] < self._RAY_TOL:
                    rays[-1][1].append((rad[i], i))
                    rays[-1][2] = ang[i]
                else:
                    rays.append([ang[i], [(rad[i], i)], ang[i]])
            if len(rays) > 1 and rays[0][0] + 2 * math.pi - rays[-1][2] < self._RAY_TOL:
                rays[-1][1].extend(rays.pop(0)[1])
            ring = []
            for _, chain, _ in rays:
                chain.sort()
                ring.append((math.atan2(pts[chain[-1][1]][1], pts[chain[-1][1]][0]), chain))
            theta, r = math.atan2(y, x), math.hypot(x, y)

            def along(chain, t):  # piecewise linear from neutral (t = 0) to the rim (t = 1)
                nodes = [(0.0, self.neutral)] + [(ri / chain[-1][0], i) for ri, i in chain]
                for (t0, i0), (t1, i1) in zip(nodes, nodes[1:]):
                    if t <= t1:
                        v = (t - t0) / (t1 - t0)
                        return [(i0, 1 - v), (i1, v)]
                return [(nodes[-1][1], 1.0)]

            for k in range(len(ring)):
                t0, c0 = ring[k]
                t1, c1 = ring[(k + 1) % len(ring)]
                if k == len(ring) - 1:
                    t1 += 2 * math.pi
                rel = (theta - t0) % (2 * math.pi)
                if rel < t1 - t0 or k == len(ring) - 1:
                    u = min(rel / (t1 - t0), 1.0)
                    e = u * u * (3 - 2 * u)
                    rim = c0[-1][0] + e * (c1[-1][0] - c0[-1][0])
                    s = min(r / rim, 1.0)
                    for i, wi in along(c0, s):
                        w[i] += (1 - e) * wi
                    for i, wi in along(c1, s):
                        w[i] += e * wi
                    return np.array(w)
        # barycentric: test every triangle; outside, the nearest point on the hull edges
        for tri in self._tri.simplices:
            (x0, y0), (x1, y1), (x2, y2) = (pts[i] for i in tri)
            det = (y1 - y2) * (x0 - x2) + (x2 - x1) * (y0 - y2)
            l0 = ((y1 - y2) * (x - x2) + (x2 - x1) * (y - y2)) / det
            l1 = ((y2 - y0) * (x - x2) + (x0 - x2) * (y - y2)) / det
            l2 = 1.0 - l0 - l1
            if min(l0, l1, l2) >= -1e-12:
                for i, li in zip(tri, (l0, l1, l2)):
                    w[i] += max(li, 0.0)
                total = sum(w)
                return np.array([v / total for v in w])
        best = None
        for i, j in self._edges:
            (ax, ay), (bx, by) = pts[i], pts[j]
            dx, dy = bx - ax, by - ay
            t = min(max(((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy), 0.0), 1.0)
            dist = (x - ax - t * dx) ** 2 + (y - ay - t * dy) ** 2
            if best is None or dist < best[0]:
                best = (dist, i, j, t)
        _, i, j, t = best
        w[i] += 1 - t
        w[j] += t
        return np.array(w)
