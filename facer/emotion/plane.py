r"""The emotion plane: faces blended by (valence, arousal).

An :class:`EmotionPlane` holds N presets' points ``p_i`` (N, 2) and
absolute DOF values ``V`` (N, K) and blends any points ``q`` (P, 2)::

    blend(q) = W(q) @ V,   W (P, N),   W >= 0,   sum_i W[:, i] = 1

Convex weights keep every DOF inside the range the presets span, hence inside its own range.
Every method (:data:`~facer.emotion.methods.METHODS`, their weights in
:mod:`facer.emotion.methods`) is exact at each preset's point (``W(p_i) = e_i``; the origin is
the neutral preset) and continuous everywhere, and each states what happens outside the
presets. The presets themselves (points on the plane, DOF values from the AU map) are
:mod:`facer.emotion.presets`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from facer.emotion.methods import DEFAULT_METHOD, METHODS, BlendMethods
from facer.emotion.presets import POINT_TOLERANCE, Preset, load_presets, presets_values
from facer.errors import NonFiniteError, UnknownNameError, excerpt, shape_error

if TYPE_CHECKING:  # pragma: no cover
    from facer.character import Character
    from facer.dof import Pose

__all__ = ["EmotionPlane"]


def _as_points(points: object, what: str = "emotion points") -> np.ndarray:
    q = np.asarray(points, dtype=np.float64)
    if q.ndim == 1 and q.shape == (2,):
        q = q[None, :]
    if q.ndim != 2 or q.shape[1] != 2:
        raise shape_error(what, "shape (P, 2) (valence, arousal)", q.shape)
    bad = ~np.isfinite(q).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise NonFiniteError(f"{what}: expected finite (valence, arousal), got "
                             f"{tuple(q[i])} at row {i} ({int(bad.sum())} such row(s))")
    return q


class EmotionPlane(BlendMethods):
    """Blend N presets placed on the (valence, arousal) plane; see the module docstring (and
    :mod:`facer.emotion.methods` for each method).

    Parameters
    ----------
    points : (N, 2) preset coordinates in [-1, 1]², distinct, one of them the origin.
    values : (N, K) absolute DOF values of each preset.
    dof_names : K names ordering the columns of ``values``.
    method : ``"polar"`` (default), ``"barycentric"`` or ``"gradient_band"``.
    names : N preset names (for messages and markers), default ``p0, p1, ...``.

    ``plane.blend(q (P, 2)) -> (P, K)``, ``plane.weights(q) -> (P, N)``; both vectorised.
    """

    def __init__(self, points: object, values: object, dof_names: Sequence[str],
                 method: str | None = None, *, names: Sequence[str] | None = None) -> None:
        pts = _as_points(points, "preset points")
        vals = np.asarray(values, dtype=np.float64)
        n = pts.shape[0]
        if vals.ndim != 2 or vals.shape[0] != n:
            raise shape_error("preset values", f"shape ({n}, K)", vals.shape)
        if not np.isfinite(vals).all():
            raise NonFiniteError("preset values: expected finite DOF values")
        self.dof_names = tuple(dof_names)
        if len(self.dof_names) != vals.shape[1]:
            raise shape_error("dof_names", f"{vals.shape[1]} names", len(self.dof_names))
        self.names = tuple(names) if names is not None else tuple(f"p{i}" for i in range(n))
        if len(self.names) != n:
            raise shape_error("names", f"{n} names", len(self.names))
        if (np.abs(pts) > 1.0).any():
            i = int(np.flatnonzero((np.abs(pts) > 1.0).any(axis=1))[0])
            raise ValueError(f"preset {excerpt(self.names[i])}: expected a point in [-1, 1]², got "
                             f"{tuple(pts[i])}")
        d = np.linalg.norm(pts[:, None] - pts[None], axis=2) + np.eye(n) * 9.0
        if (d < POINT_TOLERANCE).any():
            i, j = np.argwhere(d < POINT_TOLERANCE)[0]
            raise ValueError(f"presets {excerpt(self.names[i])} and {excerpt(self.names[j])} are at one point "
                             f"{tuple(pts[i])}")
        origin = np.flatnonzero(np.linalg.norm(pts, axis=1) < POINT_TOLERANCE)
        if origin.size == 0:
            given = ", ".join(f"{a}{tuple(p)}" for a, p in zip(self.names, pts))
            raise ValueError("the emotion plane needs a neutral preset at the origin (0, 0); "
                             f"points: {given}")
        self.points = pts
        self.values = vals
        self.neutral = int(origin[0])
        #: {name: Preset} when built by :meth:`for_character`, else empty
        self.presets: dict[str, Preset] = {}
        # DOFs no preset moves are constant over the plane: written as they are, not blended
        lo, hi = vals.min(axis=0), vals.max(axis=0)
        self._moved = np.flatnonzero(hi > lo)
        self._all_moved = self._moved.size == vals.shape[1]
        self._v_moved = np.ascontiguousarray(vals[:, self._moved])
        self._lo, self._hi = lo[self._moved], hi[self._moved]
        self.method = DEFAULT_METHOD if method is None else method
        if self.method not in METHODS:
            raise UnknownNameError("blend method", [self.method], METHODS)
        getattr(self, f"_prepare_{self.method}")()
        for a in (self.points, self.values):
            a.flags.writeable = False

    def __repr__(self) -> str:
        return (f"EmotionPlane({len(self.names)} presets, {len(self.dof_names)} DOFs, "
                f"method={excerpt(self.method)})")

    # -- construction from a character --------------------------------------------------
    @classmethod
    def for_character(cls, character: Character,
                      presets: Mapping[str, Preset] | Iterable[Preset] | None = None,
                      method: str | None = None, missing: str = "warn") -> EmotionPlane:
        """The plane of ``presets`` (default :func:`load_presets`) on ``character``.

        Preset values come from ``character.au_map``. If no preset sits at the origin, the
        character's rest pose is placed there as ``"neutral"``.
        """
        if presets is None:
            presets = load_presets()
        if isinstance(presets, str):
            raise TypeError(f"EmotionPlane.for_character: presets: expected a mapping or "
                            f"iterable of Preset, got the string {excerpt(presets)} (pass the "
                            f"blending method as method=...)")
        plist = list(presets.values() if isinstance(presets, Mapping) else presets)
        for p in plist:
            if not isinstance(p, Preset):
                raise TypeError(f"EmotionPlane.for_character: expected Preset items, got "
                                f"{type(p).__name__}")
        values = presets_values(plist, character, missing=missing)
        points = [p.at for p in plist]
        names = [p.name for p in plist]
        if not any(math.hypot(*p) < POINT_TOLERANCE for p in points):
            dofs = character.dofs
            rest = Preset("neutral", (0.0, 0.0), {}, source="the character's rest pose")
            plist.append(rest)
            points.append(rest.at)
            names.append(rest.name)
            values = np.vstack([values, dofs.clamp(dofs.defaults[None])])
        plane = cls(np.array(points, dtype=np.float64).reshape(-1, 2), values,
                    character.dofs.names, method, names=names)
        plane.presets = {p.name: p for p in plist}
        return plane

    def with_method(self, method: str) -> EmotionPlane:
        """The same presets blended by another method."""
        plane = EmotionPlane(self.points, self.values, self.dof_names, method, names=self.names)
        plane.presets = dict(self.presets)
        return plane

    def preset_values(self, name: str) -> np.ndarray:
        """(K,) DOF values of the preset called ``name`` (a copy)."""
        if name not in self.names:
            raise UnknownNameError("emotion preset", [name], self.names)
        return self.values[self.names.index(name)].copy()

    # -- evaluation ---------------------------------------------------------------------
    #: points per block: the temporaries of one block stay in cache; blocks are not points,
    #: every block is evaluated by whole-array operations.
    CHUNK = 1024

    def weights(self, points: object) -> np.ndarray:
        """(P, N) convex weights of the presets at ``points`` (P, 2)."""
        q = _as_points(points)
        n = len(self.names)
        out = np.zeros((q.shape[0], n))
        for lo in range(0, q.shape[0], self.CHUNK):
            idx, w = self._sparse(q[lo:lo + self.CHUNK])
            block = out[lo:lo + self.CHUNK]
            if idx is None:
                block[:] = w
                continue
            rows = np.arange(block.shape[0])
            for c in range(idx.shape[1]):  # distinct rows per statement: += is exact
                block[rows, idx[:, c]] += w[:, c]
        return out

    def blend(self, points: object, out: np.ndarray | None = None) -> np.ndarray:
        """(P, K) absolute DOF values at ``points`` (P, 2) (a single (2,) point gives (1, K)).

        ``W (c, N) @ V`` per block of points, over the DOFs some preset moves; DOFs that all
        presets share are copied, exactly. ``out``: a (P, K) float64 C-contiguous array to
        write into (reused buffers save the allocation when streaming).
        """
        q = _as_points(points)
        shape = (q.shape[0], self.values.shape[1])
        if out is None:
            out = np.empty(shape)
        elif out.shape != shape or out.dtype != np.float64 or not out.flags.c_contiguous:
            raise shape_error("blend out", f"a C-contiguous float64 array of shape {shape}",
                              f"{out.dtype} {out.shape}")
        c0 = min(self.CHUNK, q.shape[0])
        dense = np.empty((c0, len(self.names)))
        moved = None if self._all_moved else np.empty((c0, self._moved.size))
        rows = np.arange(c0)
        for lo in range(0, q.shape[0], self.CHUNK):
            idx, w = self._sparse(q[lo:lo + self.CHUNK])
            block = out[lo:lo + self.CHUNK]
            c = block.shape[0]
            if idx is not None:  # scatter the few weights per point into a dense (c, N) block
                wd = dense[:c]
                wd.fill(0.0)
                for m in range(idx.shape[1]):
                    wd[rows[:c], idx[:, m]] += w[:, m]
                w = wd
            target = block if moved is None else moved[:c]
            np.matmul(w, self._v_moved, out=target)
            # round-off only (W is convex); minimum/maximum in place are ~1.5x np.clip here
            np.minimum(target, self._hi, out=target)
            np.maximum(target, self._lo, out=target)
            if moved is not None:
                block[:] = self.values[0]
                block[:, self._moved] = target
        return out

    def pose(self, points: object) -> Pose:
        """:meth:`blend` as a :class:`~facer.dof.Pose` (the plane's DOF names)."""
        from facer.dof import Pose

        return Pose(self.dof_names, self.blend(points))

    def _sparse(self, q: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        """(P, m) preset indices and (P, m) weights (m = 4 polar, 3 barycentric; an index may
        repeat in a row, its weights add up), or (None, (P, N) dense weights)."""
        return getattr(self, f"_weights_{self.method}")(q)
