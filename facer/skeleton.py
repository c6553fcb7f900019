"""Skeletons of ball joints and forward kinematics over batches of frames.

Each joint j has a parent p(j) (-1 for the root), an offset o_j (the pivot in the parent's
space), per-axis limits and a rest pose. With angles theta_j = (x, y, z) in radians and a
translation t_j = (tx, ty, tz) in the file's units (added to the offset; 0 at rest)::

    L_j = T(o_j + t_j) . Rz(theta_z) . Ry(theta_y) . Rx(theta_x)   (translation, then Rz Ry Rx;
    W_j = W_p(j) . L_j                                               x applied first)

Translation DOFs: each joint has translation limits (3, 2); by default the root translates
freely and every other joint is fixed (limits [0, 0]). :meth:`Skeleton.dofs` gives a DOF
``<joint>.tx|ty|tz`` for every translation axis whose limits are not [0, 0], after all the
rotation DOFs ``<joint>.rx|ry|rz`` (so the rotation DOFs keep their places).

Joints are stored depth-first pre-order (the CSE169 numbering), so every parent precedes its
children and FK is one pass over J with every frame of a batch done at once: angles (T, J, 3)
-> world matrices (T, J, 4, 4).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from facer.dof import DOF, DOFSet
from facer.errors import ShapeError, UnknownNameError, shape_error

__all__ = ["Joint", "Skeleton", "rotation_xyz", "AXES", "TRANSLATION_AXES"]

AXES = ("rx", "ry", "rz")
TRANSLATION_AXES = ("tx", "ty", "tz")


def _unlimited() -> np.ndarray:
    return np.array([[-math.inf, math.inf]] * 3)


@dataclass(frozen=True, eq=False)
class Joint:
    """A ball joint.

    name : str (may repeat or be empty in files; the Skeleton indexes by position)
    parent : int, index of the parent joint, -1 for the root
    offset : (3,) pivot in the parent's space
    limits : (3, 2) [min, max] radians for x, y, z (default unlimited)
    pose : (3,) rest angles, clamped to the limits by the Skeleton
    translation_limits : (3, 2) [min, max] of the translation added to the offset, per axis;
        default (None): unlimited for a root (parent -1), [0, 0] (fixed) otherwise
    """

    name: str
    parent: int = -1
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    limits: np.ndarray = field(default_factory=_unlimited)
    pose: np.ndarray = field(default_factory=lambda: np.zeros(3))
    translation_limits: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.translation_limits is None:
            object.__setattr__(self, "translation_limits",
                               _unlimited() if self.parent == -1 else np.zeros((3, 2)))
        for attr, shape in (("offset", (3,)), ("limits", (3, 2)), ("pose", (3,)),
                            ("translation_limits", (3, 2))):
            a = np.asarray(getattr(self, attr), dtype=np.float64)
            if a.shape != shape:
                raise shape_error(f"joint {self.name!r} {attr}", f"shape {shape}", a.shape)
            object.__setattr__(self, attr, a)
        for attr in ("limits", "translation_limits"):
            lim = getattr(self, attr)
            if np.isnan(lim).any() or (lim[:, 0] > lim[:, 1]).any():
                raise ShapeError(f"joint {self.name!r} {attr}: expected min <= max per axis, "
                                 f"got {lim.tolist()}")
            if attr == "translation_limits" and ((lim[:, 0] > 0) | (lim[:, 1] < 0)).any():
                raise ShapeError(f"joint {self.name!r} translation_limits: expected ranges "
                                     f"holding 0 (the rest offset), got {lim.tolist()}")
        if not (np.isfinite(self.offset).all() and np.isfinite(self.pose).all()):
            raise ShapeError(f"joint {self.name!r}: offset and pose must be finite")


def rotation_xyz(angles: np.ndarray) -> np.ndarray:
    """Rz . Ry . Rx for angles (..., 3) = (x, y, z) radians -> (..., 3, 3)."""
    a = np.asarray(angles, dtype=np.float64)
    cx, cy, cz = np.cos(a[..., 0]), np.cos(a[..., 1]), np.cos(a[..., 2])
    sx, sy, sz = np.sin(a[..., 0]), np.sin(a[..., 1]), np.sin(a[..., 2])
    r = np.empty(a.shape[:-1] + (3, 3))
    r[..., 0, 0] = cz * cy
    r[..., 0, 1] = cz * sy * sx - sz * cx
    r[..., 0, 2] = cz * sy * cx + sz * sx
    r[..., 1, 0] = sz * cy
    r[..., 1, 1] = sz * sy * sx + cz * cx
    r[..., 1, 2] = sz * sy * cx - cz * sx
    r[..., 2, 0] = -sy
    r[..., 2, 1] = cy * sx
    r[..., 2, 2] = cy * cx
    return r


class Skeleton:
    """Joints in depth-first pre-order (every parent before its children).

    Attributes: ``names`` (J,) tuple, ``parents`` (J,) int, ``offsets`` (J, 3),
    ``limits`` (J, 3, 2), ``pose`` (J, 3) rest angles clamped to the limits,
    ``translation_limits`` (J, 3, 2).
    """

    def __init__(self, joints: Sequence[Joint]) -> None:
        self.joints = tuple(joints)
        if not self.joints:
            raise ShapeError("Skeleton: expected at least one joint, got none")
        self.names = tuple(j.name for j in self.joints)
        self.parents = np.array([j.parent for j in self.joints], dtype=np.intp)
        for i, p in enumerate(self.parents):
            if i == 0 and p != -1:
                raise ShapeError(f"Skeleton: joint 0 {self.names[0]!r} must be the root "
                                 f"(parent -1), got parent {p}")
            if i > 0 and not 0 <= p < i:
                raise ShapeError(f"Skeleton: joint {i} {self.names[i]!r} has parent {p}; "
                                 f"expected a joint before it (0..{i - 1}) in depth-first order")
        self.offsets = np.array([j.offset for j in self.joints])
        self.limits = np.array([j.limits for j in self.joints])
        self.translation_limits = np.array([j.translation_limits for j in self.joints])
        self.pose = self.clamp(np.array([j.pose for j in self.joints]))

    def __len__(self) -> int:
        return len(self.joints)

    def __repr__(self) -> str:
        return f"Skeleton({len(self)} joints: {', '.join(self.names[:6])}{', ...' * (len(self) > 6)})"

    def index(self, name: str) -> int:
        """Index of the first joint called ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise UnknownNameError("joint", [name], self.names) from None

    def dofs(self) -> DOFSet:
        """Joint DOFs ``"<joint>.rx" / ".ry" / ".rz"`` with the joint limits and rest pose,
        then ``"<joint>.tx" / ".ty" / ".tz"`` (default 0) for every translation axis that may
        move (limits not [0, 0]).

        Joint names must be unique and non-empty here (readers of files with empty or
        repeated names make them unique first).
        """
        rotations = [
            DOF(f"{j.name}.{axis}", float(self.pose[i, a]), float(self.limits[i, a, 0]),
                float(self.limits[i, a, 1]), "joint")
            for i, j in enumerate(self.joints) for a, axis in enumerate(AXES)
        ]
        return DOFSet(rotations + [
            DOF(f"{j.name}.{axis}", 0.0, *map(float, self.translation_limits[i, a]), "joint")
            for i, j in enumerate(self.joints) for a, axis in enumerate(TRANSLATION_AXES)
            if self.translation_moves(i, a)
        ])

    def translation_moves(self, joint: int, axis: int) -> bool:
        """Whether joint ``joint`` may translate along ``axis`` (0, 1, 2 = x, y, z)."""
        lo, hi = self.translation_limits[joint, axis]
        return not lo == hi == 0.0

    def clamp(self, angles: np.ndarray) -> np.ndarray:
        """Clamp (..., J, 3) angles to the joint limits."""
        return np.clip(angles, self.limits[..., 0], self.limits[..., 1])

    def local(self, angles: np.ndarray, translations: np.ndarray | None = None) -> np.ndarray:
        """(T, J, 3) angles [+ (T, J, 3) translations] -> (T, J, 4, 4) local matrices
        L = T(offset + translation) Rz Ry Rx."""
        a = np.asarray(angles, dtype=np.float64)
        out = np.zeros(a.shape[:-1] + (4, 4))
        out[..., :3, :3] = rotation_xyz(a)
        out[..., :3, 3] = self.offsets
        if translations is not None:
            out[..., :3, 3] += translations
        out[..., 3, 3] = 1.0
        return out

    def forward(self, angles: np.ndarray | None = None,
                root_translation: np.ndarray | None = None,
                translations: np.ndarray | None = None) -> np.ndarray:
        """World matrices of every joint.

        angles : (T, J, 3) or (J, 3) radians (None: the rest pose); not clamped here — the
            rig clamps DOFs to their ranges.
        root_translation : (T, 3) or (3,) added to the root's offset, or None.
        translations : (T, J, 3) or (J, 3) added to every joint's offset (the ``.tx|ty|tz``
            DOFs), or None.
        Returns (T, J, 4, 4).
        """
        a = self.pose if angles is None else np.asarray(angles, dtype=np.float64)
        if a.ndim == 2:
            a = a[None]
        if a.ndim != 3 or a.shape[1:] != (len(self), 3):
            raise shape_error("joint angles", f"shape (T, {len(self)}, 3)", a.shape)
        tr = None
        if translations is not None:
            tr = np.asarray(translations, dtype=np.float64)
            if tr.ndim == 2:
                tr = tr[None]
            if tr.ndim != 3 or tr.shape[1:] != (len(self), 3) or tr.shape[0] not in (1, len(a)):
                raise shape_error("joint translations", f"shape ({len(a)}, {len(self)}, 3)",
                                  tr.shape)
        local = self.local(a, tr)
        if root_translation is not None:
            rt = np.asarray(root_translation, dtype=np.float64)
            local[:, 0, :3, 3] += rt.reshape(-1, 3) if rt.ndim > 1 else rt
        world = np.empty_like(local)
        world[:, 0] = local[:, 0]
        for j in range(1, len(self)):
            np.matmul(world[:, self.parents[j]], local[:, j], out=world[:, j])
        return world

    def bind_world(self, angles: np.ndarray | None = None) -> np.ndarray:
        """(J, 4, 4) world matrices of the bind pose (default: the rest pose)."""
        return self.forward(angles)[0]
