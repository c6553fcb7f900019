"""The cornea: a clear dome over each iris that carries the eye's moist highlight.

The eyeball (``eyes.eyeball_mesh``) is one sphere of radius ``R`` with the iris painted on
it; a real cornea is a steeper sphere (radius of curvature ~7.8 mm on a ~12 mm eyeball,
so ``r_c = 0.65 R``) standing in front of the iris. Its sphere passes through the limbus (the
iris's border, at angle ``gamma`` from the gaze axis on the eyeball), so its centre sits on
the gaze axis at::

    c = R cos(gamma) - sqrt(r_c^2 - (R sin gamma)^2)          (from the eyeball's centre)

and its apex at ``c + r_c`` (about 1.1 mm in front of the eyeball's surface). The cap is
drawn a little past the limbus (where it sinks under the sclera), so no gap shows.
It rides on the eye joint with the eyeball and is drawn with the renderer's ``"cornea"``
material (clear, with a sharp specular lobe).
"""

from __future__ import annotations

import numpy as np

from facer.face import eyes as eyes_mod
from facer.face import geometry as geo
from facer.face.sculpt import EYE_RADIUS

__all__ = ["cornea_mesh", "CURVATURE"]

CURVATURE = 0.65  # corneal radius of curvature / eyeball radius


def cornea_mesh(eye, rings: int = 8, segments: int = 36, iris_angle: float | None = None):
    """(points (k, 3), normals (k, 3), triangles (m, 3)) of one eye's cornea at rest (gaze
    along +z), wound like its outward normals."""
    gamma = eyes_mod.IRIS_ANGLE if iris_angle is None else iris_angle
    R = EYE_RADIUS
    rc = CURVATURE * R
    br = R * np.sin(gamma)
    c = R * np.cos(gamma) - np.sqrt(rc * rc - br * br)
    beta_max = 1.08 * np.arcsin(br / rc)
    beta = np.linspace(0.0, beta_max, rings + 1)[1:]
    phi = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    b, f = np.meshgrid(beta, phi, indexing="ij")
    dirs = np.stack([np.sin(b) * np.cos(f), np.sin(b) * np.sin(f), np.cos(b)], -1).reshape(-1, 3)
    dirs = np.concatenate([[[0.0, 0.0, 1.0]], dirs])
    points = np.asarray(eye.centre, float) + np.array([0.0, 0.0, c]) + rc * dirs
    return points, dirs.copy(), geo.cap_triangles(rings, segments)
