"""Eyes: eyeballs, the palpebral fissure and lids that slide over the eyeball.

Each eye has a frame centred on the eyeball centre ``E`` with elevation ``alpha`` (up
positive) and azimuth ``beta`` (positive toward the ear, so both eyes share one set of
constants)::

    p = E + r (s cos(alpha) sin(beta), sin(alpha), cos(alpha) cos(beta)),  s = +1 left, -1 right

The skin grid has a slit across each eye (``geometry.cut_slits``); before the lids are shaped
the two sides of the slit coincide at elevation ``alpha_s(beta)``. A lid state is a pair of
margin curves ``alpha_up(t)``, ``alpha_lo(t)`` over the fissure, ``t = (beta - beta_in) /
(beta_out - beta_in)`` in [0, 1]. Lid vertices slide along their meridian (beta fixed)::

    alpha' = alpha + Delta(beta) f(d / D),   d = r_0 |alpha - alpha_s(beta)|
    Delta_up = alpha_up(t) - alpha_s(beta),        Delta_lo = alpha_lo(t) - alpha_s(beta)

with d the arc length from the slit (r_0 the vertex's distance from E), D the height of the
lid and f a falloff from 1 to 0: linear with slope c and a quadratic soft end over the last a
of the range (c = 1 / (1 - a / 2), C1 at both joins), so on the lid dome (r_0 = R) the
mapping is monotonic while |Delta| < D / (c R). The brow, far forward of the eye, is at a
small angle from it but a long arc away, and stays put. A vertex keeps its distance from E (the lid dome is a sphere about E), and
within ``d_m`` of the margin it is drawn in to ``EYE_RADIUS + gap`` so the lid margin rests on
the eyeball. Lids therefore never enter the eyeball: every lid vertex stays at
``r >= EYE_RADIUS + gap`` from E in every state. Closing follows the margins to the meet line
``alpha_meet(t)``; in-between shapes at several closures keep the blended lid on its sphere.

At rest (:data:`OPEN`) the upper margin covers the top ~2 mm of the iris and the lower margin
meets its lower edge; the lids are ``LID_RADIUS - EYE_RADIUS`` (2 mm) thick. The eyeballs' poles
point at :data:`FIXATION`, so the rest gaze converges on the viewer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from facer.face import geometry as geo
from facer.face.sculpt import EYE_CENTRES, EYE_RADIUS, LID_RADIUS

__all__ = ["Eye", "EYES", "LidState", "OPEN", "fissure_margins", "lid_positions",
           "eyeball_mesh", "socket_mesh", "gaze_rotation", "MARGIN_GAP", "FIXATION"]

#: Lid margins rest this far outside the eyeball surface (cm).
MARGIN_GAP = 0.035
BETA_IN, BETA_OUT = -0.72, 1.26     # fissure ends (rad): inner and outer canthus
CORNER_IN, CORNER_OUT = -0.06, 0.07  # elevation of the canthi (outer higher: canthal tilt)
UPPER_OPEN, LOWER_OPEN = 0.30, 0.45  # peak opening above / below the corner line (rad)
MEET_DEPTH = 0.26                    # the closed lids meet this far below the corner line
D_UP, D_LO = 1.4, 1.05                 # heights of the upper and lower lid (cm of arc)
MARGIN_ROLL = 0.1                    # angular width of the margin that rests on the eyeball
IRIS_ANGLE, PUPIL_ANGLE = 0.49, 0.19  # angular radii on the eyeball (rad)
#: At rest the eyes fixate this point (cm): on the midline where the front camera of the
#: renderer stands for the built-in face, so the gaze meets the viewer (vergence ~3 degrees).
FIXATION = (0.0, 0.6, 62.0)


def _smooth(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


_SOFT = 0.35  # the falloff's soft end (fraction of the lid height)
_SLOPE = 1.0 / (1.0 - 0.5 * _SOFT)


def _falloff(x: np.ndarray) -> np.ndarray:
    """1 at x = 0, 0 from x = 1 on, slope -_SLOPE until a soft quadratic end (C1)."""
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 1.0 - _SOFT, 1.0 - _SLOPE * x,
                    _SLOPE * (1.0 - x) ** 2 / (2.0 * _SOFT))


def _bell(t: np.ndarray, peak: float) -> np.ndarray:
    """0 at t = 0 and 1, 1 at t = peak (a beta-shaped curve, exponent sum 1.5)."""
    t = np.clip(t, 0.0, 1.0)
    a, b = 1.5 * peak, 1.5 * (1.0 - peak)
    return (t ** a) * ((1.0 - t) ** b) / (peak ** a * (1.0 - peak) ** b)


def _corner_line(t: np.ndarray) -> np.ndarray:
    return CORNER_IN + (CORNER_OUT - CORNER_IN) * np.clip(t, 0.0, 1.0)


@dataclass(frozen=True)
class LidState:
    """Lid margins relative to the open eye: ``raise_up`` lifts the upper margin (rad at the
    peak, negative lowers), ``raise_lo`` lifts the lower margin, ``close`` in [0, 1] takes
    both margins to the meet line."""

    close: float = 0.0
    raise_up: float = 0.0
    raise_lo: float = 0.0


OPEN = LidState()


def fissure_margins(t: np.ndarray, state: LidState) -> tuple[np.ndarray, np.ndarray]:
    """Upper and lower margin elevations (rad) over the fissure parameter t (in [0, 1])."""
    line = _corner_line(t)
    bu, bl = _bell(t, 0.44), _bell(t, 0.56)
    up = line + UPPER_OPEN * bu + state.raise_up * bu
    lo = line - LOWER_OPEN * bl + state.raise_lo * bl
    meet = line - MEET_DEPTH * bl
    c = state.close
    return up + c * (meet - up), lo + c * (meet - lo)


@dataclass(frozen=True)
class Eye:
    """One eye: ``side`` 'L' or 'R' (the subject's own), ``centre`` (3,)."""

    side: str
    centre: np.ndarray

    @property
    def sign(self) -> float:
        return 1.0 if self.side == "L" else -1.0

    def local(self, p: np.ndarray):
        """(n, 3) points -> alpha, beta, r (n,) in this eye's frame."""
        v = np.asarray(p, float) - self.centre
        dx = self.sign * v[:, 0]
        r = np.linalg.norm(v, axis=1)
        alpha = np.arctan2(v[:, 1], np.hypot(dx, v[:, 2]))
        beta = np.arctan2(dx, v[:, 2])
        return alpha, beta, r

    def direction(self, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
        ca = np.cos(alpha)
        return np.stack([self.sign * ca * np.sin(beta), np.sin(alpha), ca * np.cos(beta)], -1)


EYES = (Eye("L", EYE_CENTRES[0]), Eye("R", EYE_CENTRES[1]))


@dataclass
class LidRig:
    """What one eye's lid mapping needs from the skin, computed once.

    region : (k,) skin vertex indices that may move; alpha0, beta0, r0 : (k,) their
    eye-frame coordinates before the lids are shaped; side : (k,) +1 below the slit, -1 above; alpha_s : (k,) the slit elevation at each
    vertex's azimuth; beta_in, beta_out : the fissure ends (the slit's corner vertices).
    """

    eye: Eye
    region: np.ndarray
    points0: np.ndarray
    alpha0: np.ndarray
    beta0: np.ndarray
    r0: np.ndarray
    side: np.ndarray
    alpha_s: np.ndarray
    beta_in: float
    beta_out: float
    corner_shift: tuple[float, float]


def lid_rig(eye: Eye, points: np.ndarray, side: np.ndarray, upper: np.ndarray,
            radius: float = 3.4) -> LidRig:
    """Prepare the lid mapping. points : (n, 3) skin before lids; side : (n,) +1 / -1 per
    vertex for this eye's slit; upper : (k,) slit vertices corner to corner (upper side)."""
    v = points - eye.centre
    region = np.flatnonzero((np.linalg.norm(v, axis=1) < radius) & (v[:, 2] > -0.6))
    alpha0, beta0, _ = eye.local(points[region])
    sa, sb, _ = eye.local(points[upper])
    order = np.argsort(sb)
    alpha_s = np.interp(beta0, sb[order], sa[order])
    # the slit runs corner to corner along the grid (+x): inner to outer on the left eye,
    # outer to inner on the right; the fissure is parameterised from the inner canthus
    beta_in, beta_out = float(sb[order[0]]), float(sb[order[-1]])
    shift = (CORNER_IN - float(sa[order[0]]), CORNER_OUT - float(sa[order[-1]]))
    r0 = np.linalg.norm(v[region], axis=1)
    return LidRig(eye, region, points[region].copy(), alpha0, beta0, r0, side[region],
                  alpha_s, beta_in, beta_out, shift)


def lid_positions(rig: LidRig, state: LidState) -> np.ndarray:
    """(k, 3) positions of ``rig.region`` for a lid state."""
    b = rig.beta0
    t = (b - rig.beta_in) / (rig.beta_out - rig.beta_in)
    inside = (t > 0.0) & (t < 1.0)
    up_m, lo_m = fissure_margins(t, state)
    # beyond the canthi both sides shift like the corner, fading out over 0.5 rad
    excess = np.where(t <= 0.0, rig.beta_in - b, np.where(t >= 1.0, b - rig.beta_out, 0.0))
    corner = np.where(t <= 0.5, rig.corner_shift[0], rig.corner_shift[1])
    outside_delta = corner * _smooth(1.0 - excess / 0.5)
    d_up = np.where(inside, up_m - rig.alpha_s, outside_delta)
    d_lo = np.where(inside, lo_m - rig.alpha_s, outside_delta)
    upper = rig.side < 0
    # distance from the slit along the surface (arc length), so that the brow, far forward of
    # the eye and so at a small angle from it, stays put
    d = np.where(upper, rig.alpha0 - rig.alpha_s, rig.alpha_s - rig.alpha0)
    d = np.maximum(d, 0.0) * rig.r0
    delta = np.where(upper, d_up * _falloff(d / D_UP), d_lo * _falloff(d / D_LO))
    alpha = rig.alpha0 + delta
    # slide on the sphere through the vertex (the lid dome is that sphere)
    p = rig.eye.centre + rig.r0[:, None] * rig.eye.direction(alpha, b)
    # the margin rests on the eyeball
    margin = np.where(upper, up_m, lo_m)
    margin = np.where(inside, margin, np.where(t <= 0.5, CORNER_IN, CORNER_OUT))
    dm = np.abs(alpha - margin)
    pull = ((1.0 - _smooth(dm / MARGIN_ROLL)) * (1.0 - _smooth((rig.r0 - LID_RADIUS) / 0.35))
            * (1.0 - _smooth(excess / 0.06)))
    v = p - rig.eye.centre
    r = np.linalg.norm(v, axis=1)
    target = EYE_RADIUS + MARGIN_GAP
    r_new = np.maximum(r - (r - target) * pull, target)
    return rig.eye.centre + v * (r_new / r)[:, None]


def gaze_rotation(eye: Eye) -> np.ndarray:
    """(3, 3) rotation taking +z to the rest gaze of ``eye`` (toward :data:`FIXATION`)."""
    g = np.asarray(FIXATION, float) - eye.centre
    g /= np.linalg.norm(g)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, g)
    s, c = np.linalg.norm(axis), float(z @ g)
    if s < 1e-12:
        return np.eye(3)
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def eyeball_mesh(eye: Eye, rings: int = 22, segments: int = 36):
    """An eyeball with its pole on the rest gaze axis (toward :data:`FIXATION`).

    Returns points (k, 3), normals (k, 3), triangles (m, 3) local to the mesh, and
    {"pupil", "iris", "sclera"}: triangle indices of each part. Rings fall exactly on the
    pupil and iris borders so the parts are round.
    """
    pupil = np.linspace(0.0, PUPIL_ANGLE, 4)[1:]
    iris = np.linspace(PUPIL_ANGLE, IRIS_ANGLE, 5)[1:]
    rest = np.linspace(IRIS_ANGLE, np.pi, max(rings - 7, 6) + 1)[1:-1]
    gammas = np.concatenate([pupil, iris, rest])
    phi = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    g, f = np.meshgrid(gammas, phi, indexing="ij")
    dirs = np.stack([np.sin(g) * np.cos(f), np.sin(g) * np.sin(f), np.cos(g)], -1).reshape(-1, 3)
    dirs = np.concatenate([[[0.0, 0.0, 1.0]], dirs, [[0.0, 0.0, -1.0]]])
    nr, ns = gammas.size, segments
    idx = 1 + np.arange(nr * ns).reshape(nr, ns)
    tris, ring_of = [], []
    j = np.arange(ns)
    jn = (j + 1) % ns
    tris.append(np.stack([np.zeros(ns, int), idx[0, j], idx[0, jn]], 1))
    ring_of.append(np.zeros(ns))
    for i in range(nr - 1):
        a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, jn], idx[i, jn]
        tris.append(np.stack([a, b, c], 1))
        tris.append(np.stack([a, c, d], 1))
        ring_of += [np.full(ns, i + 1), np.full(ns, i + 1)]
    last = nr * ns + 1
    tris.append(np.stack([np.full(ns, last), idx[-1, jn], idx[-1, j]], 1))
    ring_of.append(np.full(ns, nr))
    tri = np.concatenate(tris)
    ring_of = np.concatenate(ring_of)
    outer = np.concatenate([[0.0], gammas, [np.pi]])
    ring_angle = outer[ring_of.astype(int) + 1]  # the outer edge angle of each band
    parts = {
        "pupil": np.flatnonzero(ring_angle <= PUPIL_ANGLE + 1e-9),
        "iris": np.flatnonzero((ring_angle > PUPIL_ANGLE + 1e-9)
                               & (ring_angle <= IRIS_ANGLE + 1e-9)),
        "sclera": np.flatnonzero(ring_angle > IRIS_ANGLE + 1e-9),
    }
    dirs = dirs @ gaze_rotation(eye).T
    points = eye.centre + EYE_RADIUS * dirs
    return points, dirs.copy(), tri, parts


#: Half-angles (rad) of the window the socket leaves open in front of the eyeball: toward the
#: ear, the nose, up and down (the fissure's ends and its open margins, and a margin of 0.12).
SOCKET_WINDOW = (BETA_OUT + 0.12, -BETA_IN + 0.12, UPPER_OPEN + 0.45, LOWER_OPEN + 0.2)


def _ray_reach(origin: np.ndarray, dirs: np.ndarray, points: np.ndarray,
               triangles: np.ndarray, chunk: int = 64) -> np.ndarray:
    """(k,) distance from ``origin`` along unit ``dirs`` (k, 3) to the first of ``triangles``
    (m, 3) over ``points`` (n, 3) (inf where a ray meets none): Moller-Trumbore, ``chunk``
    rays against every triangle at a time."""
    a, b, c = (points[triangles[:, i]] for i in range(3))
    e1, e2 = b - a, c - a
    tv = origin - a                                   # (m, 3)
    qv = np.cross(tv, e1)
    t_num = np.einsum("ij,ij->i", e2, qv)             # (m,)
    out = np.full(len(dirs), np.inf)
    for s0 in range(0, len(dirs), chunk):
        d = dirs[s0:s0 + chunk]                       # (c, 3)
        # det = e1 . (d x e2) = d . (e2 x e1); u = tv . (d x e2) = d . (e2 x tv)
        det = d @ np.cross(e2, e1).T                  # (c, m)
        ok = np.abs(det) > 1e-12
        inv = 1.0 / np.where(ok, det, 1.0)
        u = (d @ np.cross(e2, tv).T) * inv
        v = (d @ qv.T) * inv
        t = t_num[None, :] * inv
        hit = ok & (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0) & (t > 0.0)
        out[s0:s0 + chunk] = np.where(hit, t, np.inf).min(axis=1)
    return out


def socket_mesh(eye: Eye, skins, triangles: np.ndarray, rings: int = 16, segments: int = 64):
    """The eye's socket: the lining round the eyeball behind the lids, normals inward.

    Past the eyeball's edge at the fissure's corners a view runs between the lids and the
    eyeball into the head; the socket is what it meets there (the conjunctiva in shadow), not
    the inside of the far side of the head. It covers every direction from the eyeball centre
    outside :data:`SOCKET_WINDOW` (so it never passes in front of the visible eyeball), at
    0.06 cm under the skin (where the direction's ray first meets the skin ``triangles``
    (m, 3), in the nearest of ``skins``: (n, 3) points of the skin in every lid state the
    face's targets reach), at most 0.3 cm outside the lid sphere (``LID_RADIUS``: a view
    past the eyeball's edge runs within it) and at least half the lid margins' gap over the
    eyeball (so the closed lids, whose margins rest at the full gap, cover it).

    Returns points (k, 3), normals (k, 3) (toward the centre), triangles (m, 3).
    """
    out, inner, up, down = SOCKET_WINDOW
    f = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    c, v = np.cos(f), np.sin(f)          # toward the ear, up
    h = np.where(c > 0.0, out, inner)
    w = np.where(v > 0.0, up, down)
    g0 = 1.0 / np.sqrt((c / h) ** 2 + (v / w) ** 2)
    # a cap from the back pole (vertex 0) out to the window's rim, row by row
    u = np.linspace(0.0, 1.0, rings + 1)[:-1][::-1]
    g = g0[None, :] + (np.pi - g0[None, :]) * u[:, None]          # (rings, segments)
    dirs = np.stack([eye.sign * np.sin(g) * c, np.sin(g) * v, np.cos(g)], -1).reshape(-1, 3)
    dirs = np.concatenate([[[0.0, 0.0, -1.0]], dirs])
    # the skin's distance from the centre along each direction, in its nearest lid state
    tri = np.asarray(triangles)
    reach = np.full(len(dirs), np.inf)
    for points in skins:
        points = np.asarray(points, float)
        near = tri[np.linalg.norm(points[tri].mean(axis=1) - eye.centre, axis=1)
                   < 2.0 * EYE_RADIUS]
        reach = np.minimum(reach, _ray_reach(eye.centre, dirs, points, near))
    radius = np.clip(reach - 0.06, EYE_RADIUS + 0.5 * MARGIN_GAP, LID_RADIUS + 0.3)
    points = eye.centre + radius[:, None] * dirs
    # wound toward the centre (the right eye's azimuths run the other way round)
    return points, -dirs, geo.cap_triangles(rings, segments, flip=eye.sign < 0)
