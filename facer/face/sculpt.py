"""The head as a sculpted signed-distance field.

The skin of the built-in face is the zero level set of a field ``F(p)`` (negative inside),
built from ellipsoids and tapered capsules joined by polynomial smooth minimum::

    smin(a, b; k) = min(a, b) - h^2 k / 4,     h = max(k - |a - b|, 0) / k
    smax(a, b; k) = -smin(-a, -b; k)            (smooth subtraction: smax(a, -b; k))

    ellipsoid(p; c, r) ~= k0 (k0 - 1) / k1,    k0 = |(p - c) / r|,  k1 = |(p - c) / r^2|
    capsule(p; a, b, ra, rb) = |p - (a + h (b - a))| - (ra + h (rb - ra)),
                               h = clip((p - a).(b - a) / |b - a|^2, 0, 1)

The field is only ever sampled along rays from :data:`RAY_ORIGIN` (see ``geometry.py``), so it
need not be an exact distance: it must be negative inside, positive outside, and bounded by
the true distance up to a factor (sphere tracing steps by ``0.8 |F|``).

Units are centimetres; +x is the subject's left, +y up, +z out of the face. All the sculpted
proportions live in this module (and the eye and mouth constants in ``eyes.py`` / ``mouth.py``
are read from here), so the face's shape is changed in one place.
"""

from __future__ import annotations

import numpy as np

__all__ = ["head_field", "RAY_ORIGIN", "EYE_CENTRES", "EYE_RADIUS", "LID_RADIUS", "to_design",
           "from_design", "design_jacobian"]

#: Every skin vertex is where a ray from this point leaves the head.
RAY_ORIGIN = np.array([0.0, -1.0, 0.0])

#: The skin ends in a flat cut this low (cm), below the collarbones.
NECK_BASE = -21.5

#: Eyeball centres (left, right) and radii; the lids lie on a sphere of LID_RADIUS.
EYE_CENTRES = np.array([[3.1, 1.0, 6.6], [-3.1, 1.0, 6.6]])
EYE_RADIUS = 1.25
LID_RADIUS = 1.47


# ------------------------------------------------------------------------------------------
# Proportions of the lower face. The features below the nose are sculpted in a design space
# and placed on the face by a smooth map of heights (the field is evaluated at
# ``to_design(p)``), so that the face's vertical thirds and mouth width meet adult norms
# (``facer.face.anthropometry``) while every feature, muscle and blob of the lower face keeps
# its design-space coordinates::
#
#     y_d = Y(y)                   monotone C1 (piecewise cubic Hermite through LOWER_FACE_KNOTS)
#     x_d = x (1 - a G(y_d) H(x)),  G = exp(-((y_d - y_m) / s_m)^2),  H = exp(-(x / w_m)^4)
#
# Y is the identity above the nose and down the neck; it brings the subnasale, stomion,
# pogonion and menton up (sn-me / n-sn and sn-sto / sn-me as in Farkas' tables; the mouth
# 1.1 E below the eyes as on scanned heads). The x map widens the mouth (cheilion to
# cheilion about 5.3 cm) without moving the cheeks' silhouette.

#: (face y, design y) knots of Y (cm): identity at both ends.
LOWER_FACE_KNOTS = ((0.0, 0.0), (-0.6, -0.6), (-1.2, -1.2), (-3.62, -3.88), (-5.25, -5.98),
                    (-5.85, -6.58), (-6.45, -7.18), (-8.7, -9.52), (-9.9, -11.0), (-13.6, -13.6), (-14.2, -14.2),
                    (-14.8, -14.8))
MOUTH_WIDEN = (0.21, -6.6, 1.5, 3.8)   # a, y_m, s_m, w_m of the x map


class _Pchip:
    """Monotone piecewise-cubic Hermite interpolation through knots (x ascending): the
    derivatives of Fritsch and Carlson (weighted harmonic means; three-point ends), as
    ``scipy.interpolate.PchipInterpolator``, without importing scipy.interpolate at start-up."""

    def __init__(self, x: np.ndarray, y: np.ndarray) -> None:
        h, m = np.diff(x), np.diff(y) / np.diff(x)
        d = np.zeros_like(y)
        w1, w2 = 2.0 * h[1:] + h[:-1], h[1:] + 2.0 * h[:-1]
        same = (np.sign(m[:-1]) == np.sign(m[1:])) & (m[:-1] != 0.0) & (m[1:] != 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            d[1:-1] = np.where(same, (w1 + w2) / (w1 / m[:-1] + w2 / m[1:]), 0.0)
        d[0], d[-1] = self._edge(h[0], h[1], m[0], m[1]), self._edge(h[-1], h[-2], m[-1], m[-2])
        self.x, self.y, self.d, self.h = x, y, d, h

    @staticmethod
    def _edge(h0: float, h1: float, m0: float, m1: float) -> float:
        d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        if np.sign(d) != np.sign(m0):
            return 0.0
        if np.sign(m0) != np.sign(m1) and abs(d) > 3.0 * abs(m0):
            return 3.0 * m0
        return float(d)

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Values and derivatives at t (inside the knots' range)."""
        i = np.clip(np.searchsorted(self.x, t) - 1, 0, self.h.size - 1)
        h = self.h[i]
        u = (t - self.x[i]) / h
        y0, y1, d0, d1 = self.y[i], self.y[i + 1], self.d[i] * h, self.d[i + 1] * h
        u2, u3 = u * u, u * u * u
        v = ((2 * u3 - 3 * u2 + 1) * y0 + (u3 - 2 * u2 + u) * d0 + (-2 * u3 + 3 * u2) * y1
             + (u3 - u2) * d1)
        dv = ((6 * u2 - 6 * u) * (y0 - y1) + (3 * u2 - 4 * u + 1) * d0 + (3 * u2 - 2 * u) * d1) / h
        return v, dv


_KNOTS = np.asarray(LOWER_FACE_KNOTS, float)[::-1]
_Y = _Pchip(_KNOTS[:, 0], _KNOTS[:, 1])
_Y_LO, _Y_HI = LOWER_FACE_KNOTS[-1][0], LOWER_FACE_KNOTS[0][0]


def _y_design(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Y(y) and Y'(y) for face heights y (n,)."""
    inside = np.flatnonzero((y > _Y_LO) & (y < _Y_HI))
    yd, dy = y.copy(), np.ones_like(y)
    if inside.size:
        yd[inside], dy[inside] = _Y(y[inside])
    return yd, dy


def _x_factor(x: np.ndarray, yd: np.ndarray):
    """1 - a G H and its partial derivatives by x and by y_d (G H < 1e-8 is taken as 0)."""
    a, ym, sm, wm = MOUTH_WIDEN
    f, df_dx, df_dy = np.ones_like(x), np.zeros_like(x), np.zeros_like(x)
    near = np.flatnonzero((np.abs(yd - ym) < 4.3 * sm) & (np.abs(x) < 2.0 * wm))
    if near.size:
        xs, t = x[near], (yd[near] - ym) / sm
        u = (xs / wm) ** 4
        gh = a * np.exp(-(t * t) - u)
        f[near] = 1.0 - gh
        df_dx[near] = gh * 4.0 * u / np.where(xs == 0.0, 1.0, xs)
        df_dy[near] = gh * 2.0 * t / sm
    return f, df_dx, df_dy


def _design(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """to_design(p) and design_jacobian(p) in one pass."""
    yd, dy = _y_design(p[:, 1])
    f, df_dx, df_dy = _x_factor(p[:, 0], yd)
    q = np.stack([p[:, 0] * f, yd, p[:, 2]], axis=1)
    a = np.abs(f + p[:, 0] * df_dx)      # d x_d / dx
    b = np.abs(p[:, 0] * df_dy * dy)     # d x_d / dy
    c = np.abs(dy)                       # d y_d / dy
    # ||J||_2 <= sqrt(||J||_1 ||J||_inf) for J = [[a, b], [0, c]] (z is unchanged)
    return q, np.maximum(np.sqrt(np.maximum(a, b + c) * np.maximum(a + b, c)), 1.0)


def to_design(p: np.ndarray) -> np.ndarray:
    """Face points (n, 3) -> design-space points (n, 3) (see LOWER_FACE_KNOTS)."""
    p = np.asarray(p, dtype=np.float64)
    yd, _ = _y_design(p[:, 1])
    f, _, _ = _x_factor(p[:, 0], yd)
    return np.stack([p[:, 0] * f, yd, p[:, 2]], axis=1)


def from_design(q: np.ndarray) -> np.ndarray:
    """The inverse of :func:`to_design` (Newton's method, to 1e-12 cm)."""
    q = np.asarray(q, dtype=np.float64)
    yd = q[:, 1]
    y = np.interp(yd, _KNOTS[:, 1], _KNOTS[:, 0])   # identity beyond the knots
    for _ in range(6):
        v, dv = _y_design(y)
        y = y - (v - yd) / dv
    x = q[:, 0].copy()
    for _ in range(5):
        f, df_dx, _ = _x_factor(x, yd)
        x = x - (x * f - q[:, 0]) / (f + x * df_dx)
    return np.stack([x, y, q[:, 2]], axis=1)


def design_jacobian(p: np.ndarray) -> np.ndarray:
    """(n,) an upper bound of the spectral norm of d to_design / dp (>= 1 where it matters):
    the field divided by it stays bounded by the true distance."""
    return _design(np.asarray(p, dtype=np.float64))[1]


def _len(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("...i,...i->...", v, v))


def ellipsoid(p: np.ndarray, c, r) -> np.ndarray:
    """Approximate signed distance of ellipsoid (centre c, radii r). p : (n, 3) -> (n,)."""
    q = (p - np.asarray(c, float)) / np.asarray(r, float)
    k0 = _len(q)
    k1 = _len(q / np.asarray(r, float))
    return k0 * (k0 - 1.0) / np.maximum(k1, 1e-9)


def capsule(p: np.ndarray, a, b, ra: float, rb: float) -> np.ndarray:
    """Signed distance of a capsule from a (radius ra) to b (radius rb), linearly tapered."""
    a = np.asarray(a, float)
    ba = np.asarray(b, float) - a
    h = np.clip(((p - a) @ ba) / (ba @ ba), 0.0, 1.0)
    return _len(p - (a + h[:, None] * ba)) - (ra + h * (rb - ra))


def smin(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth minimum (smooth union) with blend width k."""
    h = np.maximum(k - np.abs(a - b), 0.0) / k
    return np.minimum(a, b) - h * h * k * 0.25


def smax(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth maximum (smooth intersection; smax(a, -b) subtracts b)."""
    return -smin(-a, -b, k)


def _mirror(p: np.ndarray) -> np.ndarray:
    """Fold the subject's right onto the left (|x|): the head is left-right symmetric."""
    q = p.copy()
    q[:, 0] = np.abs(q[:, 0])
    return q


def _front_features(p: np.ndarray, q: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The face's front features blended into the field d: design-space points p (n, 3), their
    mirror q, the field so far d (n,) -> (n,)."""
    # the medial canthus sits in a small recess beside the nose (the fissure reaches in to an
    # intercanthal width of about 3.3 cm)
    canthus = ellipsoid(q, (1.72, 0.88, 8.62), (0.32, 0.24, 0.34))
    d = smax(d, -canthus, 0.3)

    # glabella, the prominence between the brows, and the nasion below it: the bridge of the
    # nose starts in a saddle about 0.6 cm above the eyes (nasion-menton ~11.5 cm)
    glabella = ellipsoid(p, (0.0, 2.85, 8.95), (1.5, 0.9, 0.6))
    d = smin(d, glabella, 0.6)
    nasion = capsule(p, (-0.9, 1.55, 9.62), (0.9, 1.55, 9.62), 0.32, 0.32)
    d = smax(d, -nasion, 0.5)
    # nose: bridge, tip, alae and the columella
    bridge = capsule(q, (0.0, 1.7, 8.2), (0.0, -2.6, 10.45), 0.62, 0.7)
    d = smin(d, bridge, 1.2)
    tip = ellipsoid(q, (0.0, -2.95, 10.35), (0.95, 0.82, 0.95))
    d = smin(d, tip, 0.7)
    ala = ellipsoid(q, (1.05, -3.55, 9.2), (0.62, 0.58, 0.85))
    d = smin(d, ala, 0.9)
    # the alar-facial groove: wide and soft enough for the grid to follow (a narrow groove
    # between two grid columns shades as a staircase)
    crease = capsule(q, (1.95, -2.9, 8.95), (1.95, -4.15, 8.8), 0.2, 0.2)
    d = smax(d, -crease, 0.6)

    # lips: upper (with a cupid's bow) and lower, the philtrum groove between nose and lip
    upper = capsule(q, (0.0, -5.72, 9.05), (2.25, -6.45, 7.85), 0.58, 0.2)
    bow = ellipsoid(q, (0.42, -5.68, 9.15), (0.7, 0.55, 0.55))
    upper = smin(upper, bow, 0.35)
    lower = capsule(q, (0.0, -7.02, 8.98), (2.05, -6.6, 7.85), 0.66, 0.2)
    lips = smin(upper, lower, 0.2)
    d = smin(d, lips, 0.5)
    philtrum = capsule(q, (0.0, -4.55, 9.63), (0.0, -5.12, 9.87), 0.3, 0.34)
    d = smax(d, -philtrum, 0.45)
    fold = capsule(q, (0.0, -8.25, 9.15), (1.7, -7.95, 8.1), 0.2, 0.2)
    d = smax(d, -fold, 0.9)
    return d


def head_field(p: np.ndarray) -> np.ndarray:
    """The head-and-neck field. p : (n, 3) cm -> (n,) (negative inside)."""
    p, stretch = _design(np.asarray(p, dtype=np.float64))
    q = _mirror(p)
    y = q[:, 1]

    d = _cranium(p, q)

    # face mass (maxilla and cheeks) and the jaw
    mid = ellipsoid(p, (0.0, -2.0, 2.6), (5.6, 5.0, 6.4))
    d = smin(d, mid, 2.2)
    cheek = ellipsoid(q, (4.1, -0.5, 5.2), (2.05, 1.5, 2.1))
    d = smin(d, cheek, 1.8)
    # the soft tissue over the cheekbone (malar fat) and the buccal fat pad under it
    malar = ellipsoid(q, (2.95, -2.4, 7.1), (1.95, 1.6, 1.35))
    d = smin(d, malar, 1.8)
    buccal = ellipsoid(q, (3.75, -4.8, 5.35), (2.0, 2.15, 2.25))
    d = smin(d, buccal, 2.4)
    # temples: the temporalis and its fat fill the hollow behind the orbit
    temple = ellipsoid(q, (5.15, 2.3, 3.4), (1.3, 2.1, 2.4))
    d = smin(d, temple, 2.0)
    # the zygomatic arch, from the cheekbone back to the front of the ear: the face's widest
    # point (bizygomatic width ~13.2 cm, Farkas) sits on it, in front of the temple
    arch = capsule(q, (5.3, -0.6, 3.8), (5.95, -0.55, 0.0), 0.46, 0.46)
    d = smin(d, arch, 1.2)
    # mandible: body from the jaw angle to the chin, ramus up to the ear. Blended narrower
    # than the cheeks, and the neck too: the skin turns in under the jaw's lower border, so
    # the jaw line shows from the side and the front (blended 3.4 and 3.8 wide with a fuller
    # buccal pad, the lower face bulged beside the mouth like jowls and ran into the neck as
    # one round mass)
    body = capsule(q, (4.6, -7.2, -0.4), (1.9, -9.4, 5.3), 0.9, 1.0)
    ramus = capsule(q, (5.0, -1.6, -1.4), (4.7, -7.1, -0.6), 1.2, 0.9)
    jaw = smin(body, ramus, 1.5)
    d = smin(d, jaw, 2.6)
    # the masseter over the ramus, from the arch to the jaw's angle: the side of the face a
    # smooth plane down to the angle (without it the angle stood out under the ear as a
    # knob behind a hollow, seen from three-quarters)
    masseter = capsule(q, (5.25, -1.4, 2.3), (4.85, -6.6, 0.7), 0.95, 0.85)
    d = smin(d, masseter, 1.5)
    # the soft lower face over the jaw beside the mouth (no hollow above the jaw line)
    lower_cheek = ellipsoid(q, (3.8, -7.1, 4.55), (1.65, 1.5, 2.05))
    d = smin(d, lower_cheek, 2.4)
    chin = ellipsoid(p, (0.0, -9.45, 7.1), (2.0, 1.6, 1.8))
    d = smin(d, chin, 2.2)
    # muzzle: the round of the dental arches under the lips
    muzzle = ellipsoid(p, (0.0, -5.9, 5.6), (3.35, 2.8, 3.4))
    d = smin(d, muzzle, 2.2)

    # brow ridge, the lid domes and the hollow above them
    brow = ellipsoid(q, (2.6, 2.55, 7.35), (2.55, 0.8, 1.45))
    d = smin(d, brow, 1.6)
    # the orbit: near the eye the surface becomes the lid dome (a sphere about the eyeball
    # centre), blending into brow and cheek further out
    lid = _len(q - EYE_CENTRES[0]) - LID_RADIUS
    rho = _len((q - EYE_CENTRES[0]) / np.array([2.5, 2.1, 3.0]))
    w = 1.0 - np.clip((rho - 0.55) / 0.45, 0.0, 1.0)
    w = w * w * (3.0 - 2.0 * w)
    # (the orbit is sunk 0.35 cm and blended wide, so neither the hollow under the brow nor
    # the lower lid's run into the cheek shades as a dark ring)
    d = d + w * (smin(lid, d + 0.35, 0.9) - d)
    d = smin(d, lid, 0.6)
    # the features of the face's front (canthi, glabella, nose, lips) are evaluated in front
    # of the face alone: each changes the field within its blend width (<= 1.2 cm) of its
    # extent, and the box is larger than that by a margin, so the surface is the same
    front = np.flatnonzero((p[:, 2] > 5.8) & (q[:, 0] < 4.3) & (y > -10.0) & (y < 6.2))
    d[front] = _front_features(p[front], q[front], d[front])

    # (the ears are their own meshes: ears.py)
    return _neck(p, q, d) / stretch


def _cranium(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The braincase. p : (n, 3) points, q : the same mirrored (|x|) -> (n,) field.

    A vault (glabella to opisthocranion ~20.5 cm, vertex ~11.5 cm above the eyes), widened
    over the parietal eminences (the head's greatest breadth, ~15 cm, above and behind the
    ears), the occipital curve bulging behind and tucking in above the nape, and the
    forehead: upright low down, curving back into the vault above the frontal eminences.
    """
    vault = ellipsoid(p, (0.0, 4.0, -1.75), (7.0, 8.45, 8.95))
    parietal = ellipsoid(q, (3.4, 6.4, -3.9), (4.05, 4.6, 5.0))
    d = smin(vault, parietal, 3.0)
    occiput = ellipsoid(p, (0.0, 2.9, -6.85), (5.6, 5.3, 3.85))
    d = smin(d, occiput, 2.6)
    forehead = ellipsoid(p, (0.0, 4.4, 1.9), (5.9, 6.4, 6.9))
    d = smin(d, forehead, 2.5)
    # the frontal eminences: the forehead's two soft domes
    eminence = ellipsoid(q, (2.3, 6.3, 4.6), (2.6, 2.4, 3.4))
    return smin(d, eminence, 2.0)


def _neck(p: np.ndarray, q: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The neck down to the collarbones, joined to the head field ``d`` (n,); p, q as in
    :func:`_cranium`.

    A column leaning slightly forward; the sternocleidomastoids from behind the ears down to
    the top of the breastbone; the inner ends of the collarbones;
    the whole cut flat at ``y = NECK_BASE``. (The shoulders are not sculpted: seen from
    :data:`RAY_ORIGIN` they lie behind the neck, which a ray-cast skin cannot show.)
    """
    y = p[:, 1]
    neck = capsule(p, (0.0, -3.0, -1.9), (0.0, -21.0, -0.4), 5.0, 5.4)
    d = smin(d, neck, 2.4)      # (narrow enough for the jaw line to show: head_field)
    scm = capsule(q, (4.9, -6.6, -2.6), (1.35, -17.6, 3.3), 1.0, 0.75)
    d = smin(d, scm, 1.6)
    clavicle = capsule(q, (1.7, -18.9, 4.05), (7.0, -19.6, 2.2), 0.5, 0.55)
    d = smin(d, clavicle, 0.9)
    larynx = ellipsoid(p, (0.0, -13.4, 3.6), (0.9, 1.2, 0.9))
    d = smin(d, larynx, 1.2)
    # under the chin: the soft tissue that rounds the angle between the chin and the throat
    submental = ellipsoid(p, (0.0, -12.0, 3.9), (2.3, 1.1, 1.6))
    d = smin(d, submental, 1.6)
    return np.maximum(d, -(y - NECK_BASE))
