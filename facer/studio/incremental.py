"""One pose at a time, incrementally: only the vertices the changed morph shapes move.

A slider edit changes a few DOFs, which change a few morph shapes' activations; the rest of
the face stays where it was. :class:`IncrementalRig` keeps the last pose's bind-space sums
(points, un-normalised normals and channels, float64, ``(n, 3)`` / ``(n, C)``) and, for an
edit whose joint angles are unchanged, adds ``Δa_s · δ_s`` for each changed shape ``s`` on its
own vertices, then renormalises, clamps and skins just the union of those vertices (a
:class:`~facer.skinning.Skin` of those rows, kept per set of changed shapes). An edit that
moves a joint (head, jaw, eyes), the first pose, and every :data:`FULL_EVERY`-th edit (so the
float64 sums never drift) go through ``character.evaluate`` in full.

The result is ``character.evaluate(values)`` to float32 round-off (the test suite checks it
over random edit sequences), resolved DOF values included (``Frame.dof_values``: the renderer
reads the render DOFs and an identity morph's colours from them; an edit of those alone moves
no vertex). On the built-in face an AU12 edit (two targets, 3 323 of the
25 980 vertices) took 0.51 ms instead of 3.15 ms (best of 50 edits; medians 1.8 vs 7.7 ms on
a loaded machine; ``bench/studio.py`` prints both paths' medians): the rig becomes a small
part of an edit, whose cost is the render.
"""

from __future__ import annotations

import numpy as np

from facer.character import Frame

__all__ = ["IncrementalRig", "FULL_EVERY"]

#: A full evaluation every this many incremental edits (round-off of the running sums).
FULL_EVERY = 200
#: Changed shapes touching more than this fraction of the vertices: a full evaluation.
FULL_FRACTION = 0.5


class IncrementalRig:
    """``evaluate(values (1, K)) -> Frame (T = 1)`` like ``character.evaluate``, incrementally.

    Parameters
    ----------
    character : the Character whose rig, morphs, skeleton and skin are used.
    """

    def __init__(self, character) -> None:
        self.character = character
        m = self.morphs = character.morphs
        shapes = [*m.targets, *(ib.shape for ib in m.inbetweens),
                  *(c.shape for c in m.combinations)]
        c = len(m.channel_names)
        self._shapes = []
        for t in shapes:
            chan = None
            if t.channels:
                chan = np.zeros((len(t), c))
                for name, v in t.channels.items():
                    chan[:, m.channel_names.index(name)] = v
            self._shapes.append((np.asarray(t.indices, dtype=np.intp),
                                 np.asarray(t.positions, dtype=np.float64),
                                 None if t.normals is None else np.asarray(t.normals, np.float64),
                                 chan))
        self._act: np.ndarray | None = None
        self._angles: np.ndarray | None = None
        self._subsets: dict[tuple[int, ...], tuple[np.ndarray, object]] = {}
        self._edits = 0
        #: how the last call evaluated: "full" or "incremental"
        self.last = ""

    def _weights_angles(self, values: np.ndarray):
        ch = self.character
        resolved = self._resolved = ch.pose_values(values)
        act = self.morphs.activations(ch.rig.morph_weights(resolved, self.morphs.names))[0]
        angles = None
        if ch.skeleton is not None:
            angles = ch.rig.joint_angles(resolved, ch.skeleton.names, base=ch.skeleton.pose)
        return act, angles

    def evaluate(self, values: np.ndarray) -> Frame:
        """``values (1, K)`` in ``character.dofs`` order -> a Frame with one frame (new arrays)."""
        values = np.asarray(values, dtype=np.float64).reshape(1, -1)
        act, angles = self._weights_angles(values)
        if (self._act is None or self._edits >= FULL_EVERY
                or (angles is not None and not np.array_equal(angles, self._angles))):
            return self._full(values, act, angles)
        changed = tuple(int(s) for s in np.flatnonzero(act != self._act))
        if not changed:
            self.last = "incremental"
            return self._frame()
        subset = self._subset(changed)
        if subset is None:
            return self._full(values, act, angles)
        rows, skin = subset
        for s in changed:
            idx, dp, dn, dc = self._shapes[s]
            da = act[s] - self._act[s]
            self._acc_p[idx] += da * dp
            if dn is not None:
                self._acc_n[idx] += da * dn
            if dc is not None:
                self._acc_c[idx] += da * dc
        self._act = act
        p = self._acc_p[rows].astype(np.float32)
        n = self._acc_n[rows]
        n = (n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)).astype(np.float32)
        if skin is not None:
            p, n = skin.apply(p[None], n[None], self._world)
            p, n = p[0], n[0]
        self._points[rows] = p
        self._normals[rows] = n
        if self._channels.shape[1]:
            self._channels[rows] = np.clip(self._acc_c[rows], 0.0, 1.0)
        self._edits += 1
        self.last = "incremental"
        return self._frame()

    def _frame(self) -> Frame:
        return Frame(self._points[None].copy(), self._normals[None].copy(),
                     self._channels[None].copy(), self.morphs.channel_names,
                     self._resolved.copy(), self.character.dofs.names)

    def _full(self, values, act, angles) -> Frame:
        ch, m = self.character, self.morphs
        frame = ch.evaluate(values)
        self._points = frame.points[0].copy()
        self._normals = frame.normals[0].copy()
        self._channels = frame.channels[0].copy()
        self._acc_p = m.base_points.astype(np.float64).copy()
        self._acc_n = m.base_normals.astype(np.float64).copy()
        self._acc_c = m.base_channels.astype(np.float64).copy()
        for s in np.flatnonzero(act):
            idx, dp, dn, dc = self._shapes[s]
            self._acc_p[idx] += act[s] * dp
            if dn is not None:
                self._acc_n[idx] += act[s] * dn
            if dc is not None:
                self._acc_c[idx] += act[s] * dc
        self._act, self._angles = act, angles
        self._world = None if angles is None else ch.skeleton.forward(angles)
        self._edits = 0
        self.last = "full"
        return frame

    def _subset(self, changed: tuple[int, ...]):
        """(rows, Skin of those rows or None) for a set of changed shapes; None: too many."""
        hit = self._subsets.get(changed)
        if hit is not None:
            return hit
        rows = np.unique(np.concatenate([self._shapes[s][0] for s in changed]))
        if len(rows) > FULL_FRACTION * self.morphs.n_vertices:
            return None
        skin = None
        full = self.character.skin
        if full is not None:
            from facer.skinning import Skin

            skin = Skin(full.joint_indices[rows], full.weights[rows], full.inverse_binds)
        if len(self._subsets) > 256:
            self._subsets.clear()
        self._subsets[changed] = (rows, skin)
        return rows, skin
