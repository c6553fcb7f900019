"""Geometry and picture checks shared by the face and identity tests."""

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


def part_ids(face, frame, camera="front", size: int = 256) -> np.ndarray:
    """(size, size) part ids (``facer.render.masks.PART_IDS``) of ``frame`` (a one-frame
    Frame) seen from ``camera``, without anti-aliasing."""
    from facer.render import Scene

    with Scene(face, camera=camera, size=(size, size), aa="none", ids=True) as scene:
        scene.render(frame, 0)
        return np.asarray(scene.part_ids()).reshape(size, size)


def seen_through_eye_corners(ids: np.ndarray, through=("ears", "hair", "mouth", "neck")) -> int:
    """Pixels within 3 of the eyeballs and sockets in ``ids`` (size, size) that show a part of
    ``through`` or the background inside the head's silhouette: what a view past the
    eyeball's edge at the fissure's corners sees of the far side of the head."""
    from scipy import ndimage

    from facer.render.masks import PART_IDS

    eyes = np.isin(ids, [PART_IDS[k] for k in ("sclera", "iris", "pupil", "socket")])
    near = ndimage.binary_dilation(eyes, iterations=3) & ~eyes
    # background inside the head's silhouette is seen through it (beside the far eye the
    # silhouette's own edge may come within the 3 pixels)
    hole = ndimage.binary_fill_holes(ids != PART_IDS["background"]) & (ids == 0)
    return (np.count_nonzero(np.isin(ids[near], [PART_IDS[k] for k in through]))
            + np.count_nonzero(hole[near]))
