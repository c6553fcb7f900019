"""Mouth: the lip slit, lips that roll in and part, teeth and gums, tongue, the mouth interior,
and the jaw's skin weights.

The lips meet along a slit of the skin grid (``geometry.cut_slits``). Near the slit both
lips roll in toward the mouth's axis, so that closed lips meet behind their fronts::

    p' = p + L(x) (1 - e / e_r)^2 u(p),   e = |y - y_slit(x)| < e_r

where u points from the vertex to the mouth axis (horizontally) and L tapers from the middle
of the mouth to the corners. Both sides of the slit coincide at rest.

Jaw weight of a skin vertex (the jaw joint's share of the head)::

    w = S(1/2 + (y_line(x) - y + side o(x)) / sigma(x)) * (under-chin and neck fade)

``y_line`` follows the slit between the corners and rises toward the ear beyond them,
``sigma`` is narrow along the slit and wide on the cheek, and ``o`` (non-zero only between the
corners, ``side`` = +1 under the slit, -1 over it) sends the two lips to the jaw and the skull.
"""

from __future__ import annotations

import numpy as np

from facer.face import geometry as geo
from facer.face.sculpt import head_field

__all__ = ["MOUTH_AXIS_Z", "MouthFrame", "inward", "level_corners", "roll_in", "teeth_mesh",
           "tooth_row", "gums_mesh", "tongue_mesh", "interior_mesh", "lower_gate", "jaw_weights"]

#: The lips roll toward this depth (z of the mouth's axis) — behind the teeth.
MOUTH_AXIS_Z = 3.0
ROLL_DEPTH = 0.42   # how far closed lips meet behind their fronts (cm)
ROLL_HEIGHT = 0.42  # vertical extent of the roll on each lip (cm)


def _smooth(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


class MouthFrame:
    """The slit's curve: y_slit(x), z_slit(x) along the slit, corners at +-x_c."""

    def __init__(self, slit_points: np.ndarray) -> None:
        order = np.argsort(slit_points[:, 0])
        sp = slit_points[order]
        self.x = sp[:, 0]
        self.y = sp[:, 1]
        self.z = sp[:, 2]
        self.corner = float(0.5 * (abs(self.x[0]) + abs(self.x[-1])))
        self.y_corner = float(0.5 * (self.y[0] + self.y[-1]))
        self.z_corner = float(0.5 * (self.z[0] + self.z[-1]))
        self.y_mid = float(np.interp(0.0, self.x, self.y))
        self.z_front = float(np.interp(0.0, self.x, self.z))

    def y_slit(self, x: np.ndarray) -> np.ndarray:
        return np.interp(x, self.x, self.y)

    def across(self, x: np.ndarray) -> np.ndarray:
        """0 in the middle of the mouth, 1 at the corners (|x| / x_c)."""
        return np.abs(x) / self.corner


def inward(points: np.ndarray) -> np.ndarray:
    """(n, 3) horizontal unit vectors from each point toward the mouth axis."""
    v = np.zeros_like(points)
    v[:, 0] = -points[:, 0]
    v[:, 2] = MOUTH_AXIS_Z - points[:, 2]
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-9)


#: How far (cm) the mouth corners sit below the middle of the slit at rest: negative, a
#: little above it (a relaxed mouth's corners are level; corners lower than the middle
#: read as a frown).
REST_CORNER_DROP = -0.04


def level_corners(points: np.ndarray, frame: MouthFrame,
                  drop: float = REST_CORNER_DROP) -> np.ndarray:
    """(n, 3) offsets that bring the mouth corners level with the middle of the slit.

    The slit is a row of the grid, which curves up toward the corners; the lips around it
    are moved down by ``y_slit(x) - (y_mid - drop (x / x_c)^2)``, fading with height above
    and below the slit and beyond the corners.
    """
    x, y = points[:, 0], points[:, 1]
    xc = np.clip(x, frame.x[0], frame.x[-1])
    target = frame.y_mid - drop * (xc / frame.corner) ** 2
    lift = frame.y_slit(xc) - target
    beyond = np.maximum(np.abs(x) - frame.corner, 0.0)
    e = y - frame.y_slit(xc)
    fade = np.exp(-(e / 1.3) ** 2) * np.exp(-(beyond / 1.4) ** 2)
    front = _smooth((points[:, 2] - (frame.z_front - 5.0)) / 2.0)
    out = np.zeros_like(points)
    out[:, 1] = -lift * fade * front
    return out


def roll_in(points: np.ndarray, frame: MouthFrame) -> np.ndarray:
    """(n, 3) offsets that roll both lips in along the slit (zero away from the mouth)."""
    x, y = points[:, 0], points[:, 1]
    e = np.abs(y - frame.y_slit(x))
    a = frame.across(x)
    depth = ROLL_DEPTH * np.where(a <= 1.0, 1.0 - 0.55 * a * a,
                                  0.45 * (1.0 - _smooth((a - 1.0) * frame.corner / 0.45)))
    front = points[:, 2] > frame.z_front - 3.0
    profile = np.where(e < ROLL_HEIGHT, (1.0 - e / ROLL_HEIGHT) ** 2, 0.0) * front
    return (depth * profile)[:, None] * inward(points)


def lower_gate(points: np.ndarray, side: np.ndarray, frame: MouthFrame) -> np.ndarray:
    """(n,) 1 on the lower lip and the jaw's side of the mouth, 0 over it.

    Sharp along the slit (the two lips are separate surfaces there), smooth around the
    corners and up the cheek toward the ear.
    """
    x, y = points[:, 0], points[:, 1]
    ax = np.abs(x)
    c = frame.corner
    beyond = np.maximum(ax - c, 0.0)
    y_line = np.where(ax <= c, frame.y_slit(np.clip(x, frame.x[0], frame.x[-1])),
                      frame.y_corner + 0.55 * beyond)
    sigma = 0.08 + 0.27 * _smooth((ax - 0.7 * c) / (0.5 * c)) + 0.7 * _smooth(beyond / 1.2)
    offset = np.where(ax < c, 0.16 * (1.0 - _smooth((ax - 0.6 * c) / (0.4 * c))), 0.0)
    return _smooth(0.5 + (y_line - y + side * offset) / sigma)


def jaw_weights(points: np.ndarray, side: np.ndarray, frame: MouthFrame) -> np.ndarray:
    """(n,) share of the jaw joint for skin vertices (the rest goes to the head)."""
    y, z = points[:, 1], points[:, 2]
    w = lower_gate(points, side, frame)
    # the back of the jaw (behind the ramus) and the neck stay with the head
    w *= _smooth((z + 0.8) / 2.5)
    # under the jaw the share falls off toward the throat, and the neck stays with the head
    under = _smooth((-8.3 - y) / 1.8)
    w *= 1.0 - under * (1.0 - _smooth((z - 0.5) / 4.5))
    w *= _smooth((y + 13.5) / 3.0)
    return np.clip(w, 0.0, 1.0)


def _superellipsoid(centre, radii, exponent: float, rings: int = 8, segments: int = 12,
                    rotation=None):
    """A closed superellipsoid |x/a|^e + |y/b|^e + |z/c|^e = 1 (triangulated UV sphere)."""
    g = np.linspace(0.0, np.pi, rings + 1)[1:-1]
    f = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    G, F = np.meshgrid(g, f, indexing="ij")
    d = np.stack([np.sin(G) * np.cos(F), np.cos(G), np.sin(G) * np.sin(F)], -1).reshape(-1, 3)
    d = np.concatenate([[[0.0, 1.0, 0.0]], d, [[0.0, -1.0, 0.0]]])
    s = np.sum(np.abs(d) ** exponent, axis=1) ** (1.0 / exponent)
    unit = d / s[:, None]
    pts = unit * np.asarray(radii, float)
    # normals of the implicit surface
    grad = np.sign(unit) * np.abs(unit) ** (exponent - 1.0) / np.asarray(radii, float)
    nrm = grad / np.maximum(np.linalg.norm(grad, axis=1, keepdims=True), 1e-12)
    if rotation is not None:
        pts = pts @ rotation.T
        nrm = nrm @ rotation.T
    pts = pts + np.asarray(centre, float)
    nr, ns = g.size, segments
    # the cap from the first pole, wound the other way, and a fan closing it at the second
    j = np.arange(ns)
    last_row = 1 + (nr - 1) * ns + j
    closing = np.stack([np.full(ns, nr * ns + 1), last_row, 1 + (nr - 1) * ns + (j + 1) % ns], 1)
    return pts, nrm, np.concatenate([geo.cap_triangles(nr, ns, flip=True), closing])


def _rot_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


CURVE = 0.11  # cm the biting edge rises per tooth behind the lateral incisors (to the power 0.8)
# half an arch, centre to back: (width, height, thickness) of each tooth (cm)
_UPPER = [(0.86, 1.0, 0.32), (0.66, 0.86, 0.3), (0.74, 0.8, 0.42), (0.68, 0.7, 0.6),
          (0.66, 0.68, 0.62), (0.96, 0.62, 0.9), (0.9, 0.56, 0.88)]
_LOWER = [(0.52, 0.74, 0.3), (0.58, 0.74, 0.3), (0.66, 0.76, 0.4), (0.68, 0.68, 0.56),
          (0.68, 0.68, 0.6), (1.02, 0.6, 0.86), (0.96, 0.56, 0.84)]


GAP = 0.01  # cm between neighbouring teeth along the arch (they touch at contact points)


def _arch(widths, front_z: float, half_width: float, depth: float):
    """Tooth centres along a parabolic arch z = front_z - depth (x / half_width)^2."""
    xs = np.linspace(0.0, half_width, 400)
    zs = front_z - depth * (xs / half_width) ** 2
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(xs), np.diff(zs)))])
    centres, angles, mids = [], [], []
    s = 0.0
    for w in widths:
        mid = s + 0.5 * w + 0.5 * GAP
        s += w + GAP
        x = np.interp(mid, arc, xs)
        z = np.interp(mid, arc, zs)
        slope = -2.0 * depth * x / half_width ** 2  # dz/dx
        centres.append((x, z))
        angles.append(np.arctan2(-slope, 1.0))
        mids.append(mid)
    return centres, angles, mids


def tooth_row(frame: MouthFrame, upper: bool):
    """Half a row of teeth, centre to back: per tooth (x, y, z) of its centre, (w, h, t),
    its turn about y along the arch and its arc length from the midline."""
    table = _UPPER if upper else _LOWER
    front = frame.z_front - (0.98 if upper else 1.34)  # the lower incisors behind the upper
    # the lower arch sits inside the upper (its teeth bite behind the upper ones)
    half_width, depth = (2.55, 3.1) if upper else (2.3, 2.9)
    centres, angles, mids = _arch([w for w, _, _ in table], front, half_width, depth)
    edge_y = frame.y_mid + (-0.32 if upper else -0.22)  # a little overbite
    out = []
    for k, ((w, h, t), (x, z), ang, mid) in enumerate(zip(table, centres, angles, mids)):
        # the biting edges curve up toward the back (upper) and down (lower): the smile line
        rise = CURVE * max(k - 1, 0) ** 0.8
        y = edge_y + rise + 0.5 * h if upper else edge_y - 0.5 * rise - 0.5 * h
        out.append(((x, y, z - 0.5 * t), (w, h, t), ang, mid))
    return out


def teeth_mesh(frame: MouthFrame, upper: bool):
    """Points, normals, triangles of one row of teeth (both sides), edges near the slit."""
    pts, nrms, tris = [], [], []
    count = 0
    for (x, y, z), (w, h, t), ang, _ in tooth_row(frame, upper):
        for sx in (1.0, -1.0):
            rot = _rot_y(sx * ang)
            p, n, tr = _superellipsoid((sx * x, y, z), (0.5 * w, 0.5 * h, 0.5 * t), 3.2,
                                       rotation=rot)
            pts.append(p)
            nrms.append(n)
            tris.append(tr + count)
            count += p.shape[0]
    return np.concatenate(pts), np.concatenate(nrms), np.concatenate(tris)


def gums_mesh(frame: MouthFrame, upper: bool, along: int = 72, around: int = 14):
    """The gums of one row: a tube swept along the dental arch over the teeth's necks.

    The tube's centre line runs over the crowns' ends (``y_end``: the tops of the upper teeth,
    the bottoms of the lower) through the teeth's centres in depth; its elliptic section has
    half-height ``GUM_HEIGHT`` and half-thickness ``t / 2 + GUM_WRAP``, so its labial face
    covers the necks of the teeth (a quarter of each crown) and the crowns show below (above)
    it. Between two teeth the gum comes down a little further (the papillae)::

        c(s) = (x(s), y_end(s) -+ (GUM_HEIGHT - cover h(s)) +- papilla(s), z(s))
        p(s, v) = c(s) + (t(s)/2 + GUM_WRAP) cos(v) n(s) + GUM_HEIGHT sin(v) e_y

    with n the arch's horizontal outward normal. Returns points, normals, triangles; the
    open ends lie at the back of the arch, hidden by the cheeks.
    """
    row = tooth_row(frame, upper)
    mids = np.array([m for *_, m in row])
    widths = np.array([w for _, (w, _, _), _, _ in row])
    xs = np.array([c[0] for c, *_ in row])
    ys = np.array([c[1] for c, *_ in row])
    zs = np.array([c[2] for c, *_ in row])
    hs = np.array([h for _, (_, h, _), _, _ in row])
    ts = np.array([t for _, (_, _, t), _, _ in row])
    angs = np.array([a for *_, a, _ in row])
    # the midline: x = 0 on the arch, the central incisors' other values
    mids, xs, angs = np.r_[0.0, mids], np.r_[0.0, xs], np.r_[0.0, angs]
    ys, zs, hs, ts = (np.r_[v[0], v] for v in (ys, zs, hs, ts))
    zs[0] += xs[1] * np.tan(angs[1]) * 0.5  # the arch still rises a little to the midline
    # and the back: on along the last tooth to its far side
    half = 0.5 * widths[-1]
    mids, angs = np.r_[mids, mids[-1] + half], np.r_[angs, angs[-1]]
    xs = np.r_[xs, xs[-1] + half * np.cos(angs[-1])]
    zs = np.r_[zs, zs[-1] - half * np.sin(angs[-1])]
    ys, hs, ts = (np.r_[v, v[-1]] for v in (ys, hs, ts))
    sign = 1.0 if upper else -1.0
    ends = ys + sign * 0.5 * hs                     # the crowns' far ends (necks)
    # arc length of both halves, back right to back left
    s_max = mids[-1]
    s = np.linspace(-s_max, s_max, along)
    a = np.abs(s)
    sx = np.where(s < 0, -1.0, 1.0)

    def at(v):
        return np.interp(a, mids, v)

    x, z, t, h, ang = sx * at(xs), at(zs), at(ts), at(hs), at(angs)
    # the papillae: the gum margin dips between teeth (at the contact points)
    edges = np.concatenate([[0.0], mids[1:-1] + 0.5 * widths])
    dist = np.min(np.abs(a[:, None] - edges[None, :]), axis=1)
    papilla = GUM_PAPILLA * np.exp(-(dist / 0.12) ** 2)
    cover = GUM_COVER if upper else GUM_COVER_LOWER
    centre_y = at(ends) - sign * (cover * h) + sign * GUM_HEIGHT - sign * papilla
    normal = np.stack([sx * np.sin(ang), np.zeros_like(ang), np.cos(ang)], axis=1)
    v = np.linspace(0.0, 2.0 * np.pi, around, endpoint=False)
    cv, sv = np.cos(v), np.sin(v)
    half_t = 0.5 * t + GUM_WRAP
    pts = (np.stack([x, centre_y, z], axis=1)[:, None, :]
           + (half_t[:, None] * cv[None, :])[:, :, None] * normal[:, None, :]
           + (GUM_HEIGHT * sv)[None, :, None] * np.array([0.0, 1.0, 0.0]))
    nrm = ((cv[None, :] / half_t[:, None])[:, :, None] * normal[:, None, :]
           + (sv / GUM_HEIGHT)[None, :, None] * np.array([0.0, 1.0, 0.0]))
    nrm /= np.linalg.norm(nrm, axis=2, keepdims=True)
    idx = np.arange(along * around).reshape(along, around)
    i, j = np.meshgrid(np.arange(along - 1), np.arange(around), indexing="ij")
    jn = (j + 1) % around
    q = [idx[i, j], idx[i + 1, j], idx[i + 1, jn], idx[i, jn]]
    tri = np.concatenate([np.stack([q[0], q[2], q[1]], -1).reshape(-1, 3),
                          np.stack([q[0], q[3], q[2]], -1).reshape(-1, 3)])
    pts, nrm = pts.reshape(-1, 3), nrm.reshape(-1, 3)
    # wind the triangles like their normals
    fn = np.cross(pts[tri[:, 1]] - pts[tri[:, 0]], pts[tri[:, 2]] - pts[tri[:, 0]])
    if np.einsum("ij,ij->i", fn, nrm[tri].sum(axis=1)).mean() < 0:
        tri = tri[:, [0, 2, 1]]
    return pts, nrm, tri


GUM_HEIGHT = 0.3   # half-height of the gums' section (cm)
GUM_WRAP = 0.09    # how far the gums stand out of the teeth's faces (cm)
GUM_COVER = 0.24   # share of each crown the gums cover (upper row)
GUM_COVER_LOWER = 0.32  # the lower row: more, so an open mouth shows their edges, not pegs
GUM_PAPILLA = 0.1  # how far the gum margin dips between teeth (cm)


def tongue_mesh(frame: MouthFrame):
    """A tongue resting on the floor of the mouth."""
    centre = (0.0, frame.y_mid - 0.95, frame.z_front - 3.5)
    return _superellipsoid(centre, (1.9, 0.55, 2.6), 2.4, rings=10, segments=18)


def interior_mesh(frame: MouthFrame):
    """The mouth interior: a wide, open-fronted cavity behind the lips, normals inward.

    Returns points, normals, triangles; the cavity wraps the teeth and its rim sits behind
    the rolled-in lips.
    """
    centre = np.array([0.0, frame.y_mid - 0.3, frame.z_front - 4.0])
    radii = np.array([3.5, 1.8, 3.6])
    pts, nrm, tri = _superellipsoid(centre, radii, 3.0, rings=14, segments=28)
    # keep the faces behind the lips' rim: drop triangles whose centroid is too far forward
    rim_z = frame.z_front - 1.7  # behind the front teeth
    keep = pts[tri].mean(axis=1)[:, 2] < rim_z
    tri = tri[keep][:, [0, 2, 1]]  # inward facing
    # whatever lies outside the head (or too close to the skin) moves back, keeping its
    # height and its distance from the midline, so the cavity's sides stay outside the dental
    # arch (moving them toward the centre would stand a wall in front of the back teeth)
    for _ in range(80):
        out = head_field(pts) > -0.45
        if not out.any():
            break
        pts[out, 2] -= 0.08
        pts[out, 0] *= 0.995
    return pts, -nrm, tri
