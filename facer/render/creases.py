"""Procedural crease maps: where the skin folds, placed from a face's landmarks.

The wrinkle channel of a frame says where and how strongly the skin creases (an AU target sets
it on the forehead, around the eyes ...); the crease map says where the *lines* are. Lines are
drawn in a face frame built from landmarks in bind space, in units of the eye distance ``E``::

    o = (eye_L + eye_R) / 2,  x^ = (eye_L - eye_R) / E,  y^ = up ⟂ x^ (toward the brows),
    z^ = x^ × y^,             (a, b) = ((p - o)·x^, (p - o)·y^) / E

so eyes sit at (±0.5, 0) and the mouth near b = -1.1 on any face. A crease is a polyline in
(a, b) with a width ``w`` and depth ``k``; a point's value is::

    c(p) = max over creases  k · exp(-(d / w)²) · front(p)

where ``d`` is the distance from (a, b) to the polyline and ``front`` fades out points that face
away (behind the temples, under the chin) so the frame's (a, b) does not wrap around the head.

The creases (FACS names the AUs that deepen them): forehead lines (AU1, AU2), glabellar lines
(AU4), crow's feet (AU6), transverse nasal "bunny" lines (AU9), the nasolabial folds (AU10-13),
the labiomental crease and mentalis dimpling of the chin (AU17).

Landmarks used (by the first name found; ``eye_*`` may be replaced by the inner and outer
corners): ``eye_L|eye_R`` (eye centres; also ``eye_center_*``, ``pupil_*``), ``mouth_corner_*``
(also ``lip_corner_*``), ``chin``, ``nose_tip``, ``nose_wing_*`` (also ``alar_*``,
``nostril_*``), ``brow_*`` (also ``brow_mid_*``). Eyes are required; the others are estimated
from typical proportions when missing.

:func:`crease_field` builds the field; :func:`crease_map` bakes it into a UV texture by
rasterising the UV triangles and evaluating the field at each texel's surface point, so creases
are sharper than the mesh (cached on disk per face, ``$FACER_CACHE_DIR`` or ``~/.cache/facer``).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from facer.cachedir import cache_file, load_array, save_array

__all__ = ["FaceFrame", "face_frame", "crease_field", "crease_map", "CREASE_LANDMARKS"]

CREASE_LANDMARKS = {
    "eye_L": ("eye_L", "eye_center_L", "eye_centre_L", "pupil_L", "eyeball_L"),
    "eye_R": ("eye_R", "eye_center_R", "eye_centre_R", "pupil_R", "eyeball_R"),
    "eye_inner_L": ("eye_inner_L", "eye_corner_inner_L", "inner_canthus_L", "canthus_inner_L"),
    "eye_inner_R": ("eye_inner_R", "eye_corner_inner_R", "inner_canthus_R", "canthus_inner_R"),
    "eye_outer_L": ("eye_outer_L", "eye_corner_outer_L", "outer_canthus_L", "canthus_outer_L"),
    "eye_outer_R": ("eye_outer_R", "eye_corner_outer_R", "outer_canthus_R", "canthus_outer_R"),
    "mouth_L": ("mouth_corner_L", "lip_corner_L", "mouth_L"),
    "mouth_R": ("mouth_corner_R", "lip_corner_R", "mouth_R"),
    "chin": ("chin", "chin_tip", "menton", "pogonion"),
    "nose_tip": ("nose_tip", "pronasale", "nose"),
    "wing_L": ("nose_wing_L", "alar_L", "nostril_L", "nose_ala_L"),
    "wing_R": ("nose_wing_R", "alar_R", "nostril_R", "nose_ala_R"),
}

_FORMAT = 3  # bump to invalidate cached maps when the creases change


class FaceFrame:
    """The (a, b, depth) face frame of the module docstring, with named anchor points."""

    def __init__(self, origin, x, y, scale, anchors: dict[str, np.ndarray]) -> None:
        self.origin = np.asarray(origin, float)
        self.x = np.asarray(x, float)
        self.y = np.asarray(y, float)
        self.z = np.cross(self.x, self.y)
        self.scale = float(scale)
        self.anchors = anchors  # name -> (2,) in (a, b)

    def to_face(self, points: np.ndarray) -> np.ndarray:
        """``points (N, 3)`` bind space -> ``(N, 3)`` (a, b, depth) in eye-distance units."""
        d = (np.asarray(points, float) - self.origin) / self.scale
        return np.stack([d @ self.x, d @ self.y, d @ self.z], axis=1)


def _find(landmarks: Mapping[str, int], points: np.ndarray, role: str) -> np.ndarray | None:
    for name in CREASE_LANDMARKS[role]:
        if name in landmarks:
            return points[int(landmarks[name])]
    return None


def face_frame(landmarks: Mapping[str, int], points: np.ndarray) -> FaceFrame | None:
    """The face frame from landmark vertices of ``points (n, 3)``, or None without the eyes."""
    pts = np.asarray(points, float)
    got = {role: _find(landmarks, pts, role) for role in CREASE_LANDMARKS}
    eyes = {}
    for side in "LR":
        c = got[f"eye_{side}"]
        if c is None and got[f"eye_inner_{side}"] is not None and \
                got[f"eye_outer_{side}"] is not None:
            c = (got[f"eye_inner_{side}"] + got[f"eye_outer_{side}"]) / 2
        if c is None:
            return None
        eyes[side] = c
    origin = (eyes["L"] + eyes["R"]) / 2
    across = eyes["L"] - eyes["R"]
    E = float(np.linalg.norm(across))
    if E <= 0:
        return None
    x = across / E
    # up: away from the mouth (or +y when the mouth is unknown), made perpendicular to x
    if got["mouth_L"] is not None and got["mouth_R"] is not None:
        up = origin - (got["mouth_L"] + got["mouth_R"]) / 2
    elif got["chin"] is not None:
        up = origin - got["chin"]
    else:
        up = np.array([0.0, 1.0, 0.0])
    y = up - (up @ x) * x
    y /= np.linalg.norm(y)
    frame = FaceFrame(origin, x, y, E, {})

    def ab(p):
        return None if p is None else frame.to_face(p[None])[0, :2]

    a = {k: ab(v) for k, v in got.items()}
    A: dict[str, np.ndarray] = {}
    A["eye_L"], A["eye_R"] = np.array([0.5, 0.0]), np.array([-0.5, 0.0])
    for side, s in (("L", 1.0), ("R", -1.0)):
        outer = a[f"eye_outer_{side}"]
        A[f"outer_{side}"] = outer if outer is not None else np.array([s * 0.74, 0.0])
        m = a[f"mouth_{side}"]
        A[f"mouth_{side}"] = m if m is not None else np.array([s * 0.40, -1.10])
    mouth_b = (A["mouth_L"][1] + A["mouth_R"][1]) / 2
    chin = a["chin"]
    A["chin"] = chin if chin is not None else np.array([0.0, mouth_b - 0.55])
    nose = a["nose_tip"]
    A["nose_tip"] = nose if nose is not None else np.array([0.0, 0.62 * mouth_b])
    for side, s in (("L", 1.0), ("R", -1.0)):
        wing = a[f"wing_{side}"]
        if wing is None:
            wing = np.array([s * 0.28, A["nose_tip"][1] - 0.05])
        A[f"wing_{side}"] = wing
    frame.anchors = A
    return frame


# --------------------------------------------------------------------------------------------
# creases as polylines in (a, b)


def _polyline(points, n: int = 12) -> np.ndarray:
    """A quadratic Bezier through control points (3, 2), or a straight segment (2, 2)."""
    P = np.asarray(points, float)
    t = np.linspace(0.0, 1.0, n)[:, None]
    if len(P) == 2:
        return (1 - t) * P[0] + t * P[1]
    return (1 - t) ** 2 * P[0] + 2 * t * (1 - t) * P[1] + t**2 * P[2]


def _creases(A: dict[str, np.ndarray]) -> list[tuple[np.ndarray, float, float]]:
    """(polyline (q, 2), width, depth) for every crease, in eye-distance units."""
    out: list[tuple[np.ndarray, float, float]] = []
    # forehead: four gently arched lines, broken into segments, above the brows
    rng = np.random.default_rng(7)
    for k, b0 in enumerate((0.56, 0.70, 0.84, 0.98)):
        half = 0.78 - 0.05 * abs(k - 1.5)
        cuts = np.sort(rng.uniform(-half, half, 3))
        edges = np.concatenate([[-half], cuts, [half]])
        for lo, hi in zip(edges[:-1], edges[1:]):
            if hi - lo < 0.08:
                continue
            a = np.linspace(lo + 0.02, hi - 0.02, 14)
            b = b0 - 0.10 * a**2 + 0.012 * np.sin(9.0 * a + 1.7 * k)
            line = np.stack([a, b], 1)
            out.append((line, 0.015, 0.85 + 0.15 * rng.uniform()))
            out.append((line, 0.045, 0.3))  # the soft fold around the crease
    # glabella: two vertical lines converging downward between the brows, and a short third
    for s in (1.0, -1.0):
        out.append((_polyline([(s * 0.075, 0.10), (s * 0.085, 0.26), (s * 0.11, 0.44)]),
                    0.012, 1.0))
    out.append((_polyline([(0.0, 0.16), (0.005, 0.32)]), 0.010, 0.5))
    # nose bridge: transverse "bunny" lines across the upper nose and obliques at its sides
    nb = A["nose_tip"][1]
    for j, frac in enumerate((0.18, 0.30, 0.42)):
        b = frac * nb
        half = 0.10 + 0.05 * j
        a = np.linspace(-half, half, 12)
        out.append((np.stack([a, b - 0.25 * a**2], 1), 0.011, 0.8))
    for s in (1.0, -1.0):
        out.append((_polyline([(s * 0.14, 0.22 * nb), (s * 0.22, 0.45 * nb)]), 0.011, 0.7))
    # crow's feet: rays fanning out from each outer eye corner
    for side, s in (("L", 1.0), ("R", -1.0)):
        cx, cy = A[f"outer_{side}"]
        for ang in (-38.0, -18.0, 2.0, 22.0):
            t = np.radians(ang)
            r0, r1 = 0.09, 0.30 + 0.04 * np.cos(t)
            d = np.array([s * np.cos(t), np.sin(t)])
            bend = np.array([0.0, 0.02 * np.sign(ang or 1.0)])
            out.append((_polyline([(cx, cy) + r0 * d, (cx, cy) + (r0 + r1) / 2 * d + bend,
                                   (cx, cy) + r1 * d]), 0.012, 0.9))
    # nasolabial folds: from above the nose wing, bowing out, to beside the mouth corner
    for side, s in (("L", 1.0), ("R", -1.0)):
        wx, wy = A[f"wing_{side}"]
        mx, my = A[f"mouth_{side}"]
        p0 = (wx + s * 0.05, wy + 0.05)
        p1 = (mx + s * 0.14, (wy + my) / 2 + 0.02)
        p2 = (mx + s * 0.10, my - 0.22)
        out.append((_polyline([p0, p1, p2], 20), 0.022, 1.0))
    # chin: the labiomental crease (concave up) and mentalis dimpling below it
    mouth_b = (A["mouth_L"][1] + A["mouth_R"][1]) / 2
    chin_b = A["chin"][1]
    sb = mouth_b + 0.42 * (chin_b - mouth_b)
    a = np.linspace(-0.24, 0.24, 16)
    out.append((np.stack([a, sb + 0.9 * a**2], 1), 0.018, 0.9))
    rng = np.random.default_rng(17)
    n_dimples = 22
    da = rng.uniform(-0.22, 0.22, n_dimples)
    db = rng.uniform(chin_b + 0.08, sb - 0.06, n_dimples)
    for x, y in zip(da, db):
        out.append((np.array([[x, y], [x + 0.01, y]]), 0.022, 0.45))
    return out


def _segment_distance(q: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance from points ``q (N, 2)`` to a polyline ``line (k, 2)``: ``(N,)``."""
    a, b = line[:-1], line[1:]
    ab = b - a                                                     # (s, 2)
    L2 = np.maximum((ab**2).sum(1), 1e-12)
    best = np.full(len(q), np.inf)
    for i in range(len(a)):
        t = np.clip(((q - a[i]) @ ab[i]) / L2[i], 0.0, 1.0)
        d2 = ((q - (a[i] + t[:, None] * ab[i])) ** 2).sum(1)
        np.minimum(best, d2, out=best)
    return np.sqrt(best)


def crease_field(frame: FaceFrame) -> Callable[[np.ndarray], np.ndarray]:
    """``field(points (N, 3)) -> (N,) float32`` crease strength in 0..1 (bind space)."""
    creases = _creases(frame.anchors)
    boxes = [(line.min(0) - 3 * w, line.max(0) + 3 * w) for line, w, _k in creases]

    def field(points: np.ndarray) -> np.ndarray:
        f = frame.to_face(points)
        out = np.zeros(len(f), np.float32)
        # the face frame's (a, b) wraps around the head: keep points in front of the temples
        front = np.clip((f[:, 2] + 0.85) / 0.3, 0.0, 1.0).astype(np.float32)
        live = np.flatnonzero(front > 0)
        q = f[live, :2]
        # bucket the points in a grid of (a, b) cells, row-major, so each crease's box is a
        # few contiguous runs of candidates instead of a test of every point
        cell = 0.08
        lo_all = q.min(axis=0) if len(q) else np.zeros(2)
        ij = np.floor((q - lo_all) / cell).astype(np.int64)
        n_a = int(ij[:, 0].max()) + 1 if len(q) else 1
        key = ij[:, 1] * n_a + ij[:, 0]
        order = np.argsort(key, kind="stable")
        key_sorted = key[order]
        for (line, w, k), (lo, hi) in zip(creases, boxes):
            i0 = np.floor((lo - lo_all) / cell).astype(np.int64)
            i1 = np.floor((hi - lo_all) / cell).astype(np.int64)
            a0, a1 = max(i0[0], 0), min(i1[0], n_a - 1)
            if a1 < a0:
                continue
            runs = []
            for row in range(max(i0[1], 0), i1[1] + 1):
                s0 = np.searchsorted(key_sorted, row * n_a + a0, side="left")
                s1 = np.searchsorted(key_sorted, row * n_a + a1, side="right")
                if s1 > s0:
                    runs.append(order[s0:s1])
            if not runs:
                continue
            idx = np.concatenate(runs)
            d = _segment_distance(q[idx], line)
            v = (k * np.exp(-(d / w) ** 2)).astype(np.float32)
            tgt = live[idx]
            out[tgt] = np.maximum(out[tgt], v)
        out *= front
        return out

    return field


def crease_map(landmarks: Mapping[str, int], points: np.ndarray, uv: np.ndarray,
               triangles: np.ndarray, size: int = 1024, cache: bool = True) -> np.ndarray | None:
    """Bake the crease field into an ``(S, S) float32`` map in UV space (row 0 at v = 0).

    ``points (n, 3)`` bind-pose positions, ``uv (n, 2)``, ``triangles (m, 3)`` of the skin.
    Returns None when the landmarks cannot place the creases (no eyes).
    """
    from facer.render.shading import rasterize_uv

    frame = face_frame(landmarks, points)
    if frame is None:
        return None
    points = np.asarray(points, np.float64)
    uv = np.asarray(uv, np.float64)
    tris = np.asarray(triangles, np.int64)
    path = _cache_path(frame, points, uv, tris, size) if cache else None
    cached = load_array(path, (size, size), np.uint8)
    if cached is not None:
        return cached.astype(np.float32) / 255.0
    field = crease_field(frame)
    # only triangles with a vertex near a crease need rasterising
    near = field(points) > 1e-3
    f = frame.to_face(points)
    region = (f[:, 0] > -1.3) & (f[:, 0] < 1.3) & (f[:, 1] > -2.2) & (f[:, 1] < 1.5) & \
        (f[:, 2] > -1.0)
    keep = (region[tris]).any(axis=1) | near[tris].any(axis=1)
    sub = tris[keep]
    tri, bary = rasterize_uv(uv, sub, size, points=points)
    hit = tri >= 0
    corners = points[sub[tri[hit]]]                                   # (h, 3, 3)
    pos = np.einsum("hk,hkd->hd", bary[hit].astype(np.float64), corners)
    out = np.zeros((size, size), np.float32)
    out[hit] = field(pos)
    q = np.clip(np.round(out * 255.0), 0, 255).astype(np.uint8)
    save_array(path, q)
    return q.astype(np.float32) / 255.0


def _cache_path(frame: FaceFrame, points, uv, tris, size) -> Path | None:
    h = hashlib.sha1()
    h.update(repr((_FORMAT, size, frame.scale)).encode())
    for arr in (points, uv, tris, frame.origin, frame.x, frame.y,
                *(frame.anchors[k] for k in sorted(frame.anchors))):
        a = np.ascontiguousarray(arr)
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return cache_file("creases", h)
