"""Where a scene's camera stands (numpy only): the points it frames and the view that fits
them.

The view is framed once from the bind-pose points (the nearest camera distance at which all
of them fit with an 8 % margin; with face landmarks, the head down to just below the chin),
so it stays still through a clip; the camera render DOFs turn it round the framed centre and
scale its distance (:mod:`facer.render.look`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MARGIN", "VIEW_ANGLE", "View", "framing_points", "view_from"]

VIEW_ANGLE = 24.0  # degrees, vertical: a short telephoto, flattering for faces
MARGIN = 1.08  # framing: the bounds fill 1 / MARGIN of the view


@dataclass(frozen=True)
class View:
    """A camera placement: ``focal (3,)``, ``position (3,)``, ``up (3,)``, ``clipping``
    (near, far), and ``backdrop (4, 3) float32``, the corners of a quad behind every framed
    point, inside the far plane, a little larger than the view."""

    focal: np.ndarray
    position: np.ndarray
    up: np.ndarray
    clipping: tuple[float, float]
    backdrop: np.ndarray


def framing_points(character, bind_points: np.ndarray) -> np.ndarray:
    """The points the camera frames, ``(p, 3)``: the face at its default DOF values (a shape
    moved by its default weight, a skinned body in its rest pose), the head down to just below
    the chin when landmarks place the face (a neck is not the subject), else every point.
    ``bind_points (n, 3)`` stand in when ``character`` is None (a bare mesh)."""
    from facer.render import creases

    points = bind_points
    if character is not None and hasattr(character, "evaluate"):
        points = np.asarray(character.evaluate().points[0], dtype=np.float32)
    landmarks = getattr(character, "landmarks", None) or {}
    frame = creases.face_frame(landmarks, points) if landmarks else None
    if frame is None or "chin" not in landmarks:
        return points
    b = frame.to_face(points)[:, 1]
    keep = b >= frame.anchors["chin"][1] - 0.3
    return points[keep] if keep.sum() >= 4 else points


def view_from(pts: np.ndarray, size: tuple[int, int], az: float, el: float,
              scale: float = 1.0) -> View:
    """The view of the framed points ``pts (p, 3)`` in a ``size`` (W, H) picture from
    (azimuth, elevation) degrees, at ``scale`` times the nearest distance that fits them."""
    a, e = math.radians(az), math.radians(el)
    d = np.array([math.sin(a) * math.cos(e), math.sin(e), math.cos(a) * math.cos(e)])
    up0 = np.array([0.0, 1.0, 0.0])
    right = np.cross(up0, d)
    right /= np.linalg.norm(right)
    up = np.cross(d, right)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2.0
    # the nearest distance at which every bind-pose point is inside the view (with margin):
    # a point at (r, u) across the view and d toward the camera needs
    # dist - d >= MARGIN * max(|u| / tan(fov/2), |r| / (tan(fov/2) * aspect))
    rel = pts - centre
    W, H = size
    t = math.tan(math.radians(VIEW_ANGLE) / 2.0)
    need = MARGIN * np.maximum(np.abs(rel @ up) / t, np.abs(rel @ right) / (t * W / H))
    dist = float((rel @ d + need).max())
    if scale != 1.0:
        dist *= scale
    depth = float(np.abs(rel @ d).max())
    span = float(np.linalg.norm(hi - lo))
    clipping = (max(dist - depth - 0.05 * span, 1e-3 * dist), dist + depth + span)
    # behind every point, inside the far plane, a little larger than the view
    D = dist + depth + 0.5 * span
    hh = 1.05 * t * D
    hw = hh * W / H
    c = centre + (dist - D) * d
    corners = [c + sx * hw * right + sy * hh * up
               for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    return View(centre, centre + dist * d, up, clipping, np.asarray(corners, dtype=np.float32))
