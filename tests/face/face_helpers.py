"""Geometry checks shared by the face tests."""

from __future__ import annotations

import numpy as np


def tooth_clearances(frame, p: np.ndarray, teeth=None):
    """For every tooth of both rows (mouth.MouthFrame ``frame``), ``(x, clearance)``: the tooth's
    x and the smallest superellipsoid measure ``sum |q / r|^3.2`` of the points ``p (n, 3)`` in
    its frame (below 1: a point inside the tooth).

    teeth : None (the teeth where ``frame`` builds them: the rest face), or ``(rest, now)``:
    the (k, 3) vertices of both rows (``teeth_upper`` then ``teeth_lower``, as built from
    ``frame``) and the same vertices where they are now (a warped identity, an open jaw).
    Each tooth's built frame is carried to where its vertices are by their least-squares
    affine map, and ``p`` is read in the tooth's built frame through its inverse.
    """
    from facer.face import mouth

    out = []
    start = 0
    per_tooth = {u: len(mouth.teeth_mesh(frame, u)[0]) // (2 * len(mouth.tooth_row(frame, u)))
                 for u in (True, False)}
    for upper in (True, False):
        for (x, y, z), (w, h, t), turn, _ in mouth.tooth_row(frame, upper):
            for sx in (1.0, -1.0):
                c, s = np.cos(sx * turn), np.sin(sx * turn)
                rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
                q = p
                if teeth is not None:
                    rest, now = teeth
                    k = per_tooth[upper]
                    a = np.c_[rest[start:start + k], np.ones(k)]
                    m = np.linalg.lstsq(a, now[start:start + k], rcond=None)[0]   # (4, 3)
                    q = (p - m[3]) @ np.linalg.inv(m[:3])
                    start += k
                q = (q - np.array([sx * x, y, z])) @ rot
                inside = (np.abs(q / (0.5 * np.array([w, h, t]))) ** 3.2).sum(axis=1)
                out.append((sx * x, float(inside.min())))
    return out
