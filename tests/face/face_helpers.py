"""Geometry checks shared by the face tests."""

from __future__ import annotations

import numpy as np


def tooth_clearances(frame, p: np.ndarray):
    """For every tooth of both rows (mouth.MouthFrame ``frame``), ``(x, clearance)``: the tooth's
    x and the smallest superellipsoid measure ``sum |q / r|^3.2`` of the points ``p (n, 3)`` in
    its frame (below 1: a point inside the tooth)."""
    from facer.face import mouth

    out = []
    for upper in (True, False):
        for (x, y, z), (w, h, t), turn, _ in mouth.tooth_row(frame, upper):
            for sx in (1.0, -1.0):
                c, s = np.cos(sx * turn), np.sin(sx * turn)
                rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
                q = (p - np.array([sx * x, y, z])) @ rot
                inside = (np.abs(q / (0.5 * np.array([w, h, t]))) ** 3.2).sum(axis=1)
                out.append((sx * x, float(inside.min())))
    return out
