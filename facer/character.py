"""Characters: a mesh with its morphs, skeleton, skin and rig, evaluated layer by layer.

The layered order (the CSE169 facial rig, batched over T frames)::

    values (T, K)  --Rig.resolve-->  resolved DOFs (T, K)      groups, expressions, clamp
        -> morph weights (T, M), joint angles and translations (T, J, 3)  split by binding
        -> MorphSet.blend         bind-space points, normals (T, n, 3), channels (T, n, C)
        -> Skeleton.forward       world matrices (T, J, 4, 4)
        -> Skin.apply             posed points and normals (T, n, 3)
        -> Frame

Morphing happens in bind (local) space before skinning, so a smile stays on the lips when the
head turns and the jaw opens.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from facer.dof import DOF, DOFSet, Pose
from facer.errors import ShapeError, UnknownNameError, shape_error
from facer.morph import MorphSet
from facer.skeleton import AXES, TRANSLATION_AXES, Skeleton
from facer.skinning import Skin

if TYPE_CHECKING:  # pragma: no cover
    from facer.facs import AUMap
    from facer.rig import Rig

__all__ = ["Mesh", "Frame", "Character"]


@dataclass(frozen=True, eq=False)
class Mesh:
    """Rest geometry of a character.

    points : (n, 3); normals : (n, 3); triangles : (m, 3) int; uv : (n, 2) or None;
    parts : {part name: (m_p,) triangle indices} — "skin", "sclera", "iris", "pupil",
        "teeth", "mouth", ...; each triangle in exactly one part (default: all "skin");
    materials : {part name: {key: value}} read by the renderer.
    """

    points: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray
    uv: np.ndarray | None = None
    parts: Mapping[str, np.ndarray] = field(default_factory=dict)
    materials: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise shape_error("mesh points", "shape (n, 3)", pts.shape)
        n = pts.shape[0]
        nrm = np.asarray(self.normals, dtype=np.float64)
        if nrm.shape != (n, 3):
            raise shape_error("mesh normals", f"shape ({n}, 3)", nrm.shape)
        tri = np.asarray(self.triangles)
        if tri.ndim != 2 or tri.shape[1] != 3 or not np.issubdtype(tri.dtype, np.integer):
            raise shape_error("mesh triangles", "an (m, 3) integer array", f"{tri.dtype} {tri.shape}")
        if tri.size and (tri.min() < 0 or tri.max() >= n):
            bad = int(np.argwhere((tri < 0) | (tri >= n))[0, 0])
            raise ShapeError(f"mesh triangle {bad} {tri[bad].tolist()}: vertex index out of "
                             f"range 0..{n - 1}")
        uv = None
        if self.uv is not None:
            uv = np.asarray(self.uv, dtype=np.float64)
            if uv.shape != (n, 2):
                raise shape_error("mesh uv", f"shape ({n}, 2)", uv.shape)
        m = tri.shape[0]
        parts = {k: np.asarray(v, dtype=np.intp) for k, v in dict(self.parts).items()}
        if not parts:
            parts = {"skin": np.arange(m)}
        owner = np.zeros(m, dtype=np.int64)
        for name, idx in parts.items():
            if idx.ndim != 1 or (idx.size and (idx.min() < 0 or idx.max() >= m)):
                raise ShapeError(f"mesh part {name!r}: expected triangle indices in 0..{m - 1}")
            np.add.at(owner, idx, 1)
        if (owner != 1).any():
            bad = int(np.flatnonzero(owner != 1)[0])
            raise ShapeError(f"mesh parts: triangle {bad} belongs to {owner[bad]} parts; "
                             f"expected exactly one")
        unknown = [k for k in self.materials if k not in parts]
        if unknown:
            raise UnknownNameError("material part", unknown, parts)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "normals", nrm)
        object.__setattr__(self, "triangles", tri.astype(np.int64))
        object.__setattr__(self, "uv", uv)
        object.__setattr__(self, "parts", parts)
        object.__setattr__(self, "materials", {k: dict(v) for k, v in dict(self.materials).items()})

    @property
    def n_vertices(self) -> int:
        return self.points.shape[0]

    def part_vertices(self, part: str) -> np.ndarray:
        """(v,) sorted vertex indices used by the triangles of ``part``."""
        if part not in self.parts:
            raise UnknownNameError("mesh part", [part], self.parts)
        return np.unique(self.triangles[self.parts[part]])


@dataclass(frozen=True, eq=False)
class Frame:
    """Evaluated frames.

    points : (T, n, 3) float32; normals : (T, n, 3) float32 unit length;
    channels : (T, n, C) float32 in 0..1 named by ``channel_names`` (wrinkle, blush, ...).
    dof_values : (T, K) float64 resolved DOF values named by ``dof_names``, or None: what the
        renderer reads beyond the geometry (the render DOFs of :mod:`facer.renderdofs`, an
        identity morph's colours).
    Arrays may be views with non-C-contiguous strides; copy with ``np.ascontiguousarray``
    where a contiguous buffer is needed.
    """

    points: np.ndarray
    normals: np.ndarray
    channels: np.ndarray
    channel_names: tuple[str, ...] = ()
    dof_values: np.ndarray | None = None
    dof_names: tuple[str, ...] = ()

    def __len__(self) -> int:
        return self.points.shape[0]

    def __getitem__(self, i: int | slice) -> Frame:
        """Frame ``i`` (T = 1) or a slice of frames."""
        s = slice(i, i + 1) if isinstance(i, (int, np.integer)) else i
        if isinstance(i, (int, np.integer)) and not -len(self) <= i < len(self):
            raise IndexError(f"frame {i} out of range for {len(self)} frames")
        if isinstance(i, (int, np.integer)) and i < 0:
            s = slice(len(self) + i, len(self) + i + 1)
        values = None if self.dof_values is None else self.dof_values[s]
        return Frame(self.points[s], self.normals[s], self.channels[s], self.channel_names,
                     values, self.dof_names)

    def channel(self, name: str) -> np.ndarray:
        """(T, n) values of channel ``name``."""
        try:
            return self.channels[..., self.channel_names.index(name)]
        except ValueError:
            raise UnknownNameError("channel", [name], self.channel_names) from None


class Character:
    """A face (or any character): mesh, morphs, skeleton, skin and rig.

    Parameters
    ----------
    name : str
    mesh : Mesh
    morphs : MorphSet over the mesh's vertices (its base must match ``mesh.points``)
    skeleton, skin : optional (both or neither)
    rig : the DOF mapping; default: one morph DOF per target (range 0..1) and the
        skeleton's joint DOFs ``"<joint>.rx|ry|rz"`` (then ``"<joint>.tx|ty|tz"`` where the
        joint may translate: :meth:`facer.skeleton.Skeleton.dofs`)
    au_map : FACS AU map (AU -> DOFs with gains), optional
    landmarks : {name: vertex index}
    """

    def __init__(self, name: str, mesh: Mesh, morphs: MorphSet | None = None,
                 skeleton: Skeleton | None = None, skin: Skin | None = None,
                 rig: Rig | None = None, au_map: AUMap | None = None,
                 landmarks: Mapping[str, int] | None = None) -> None:
        self.name = name
        self.mesh = mesh
        n = mesh.n_vertices
        if morphs is None:
            morphs = MorphSet(mesh.points, mesh.normals)
        if morphs.n_vertices != n:
            raise ShapeError(f"character {name!r}: morph set has {morphs.n_vertices} vertices, "
                             f"mesh has {n}")
        self.morphs = morphs
        if (skeleton is None) != (skin is None):
            raise ShapeError(f"character {name!r}: give both a skeleton and a skin, or neither")
        if skin is not None:
            if skin.n_vertices != n:
                raise ShapeError(f"character {name!r}: skin has {skin.n_vertices} vertices, "
                                 f"mesh has {n}")
            if skin.n_joints != len(skeleton):
                raise ShapeError(f"character {name!r}: skin binds {skin.n_joints} joints, "
                                 f"skeleton has {len(skeleton)}")
        self.skeleton = skeleton
        self.skin = skin
        self.rig = rig if rig is not None else self.default_rig(morphs, skeleton)
        self.au_map = au_map
        self.landmarks = dict(landmarks or {})
        bad = {k: v for k, v in self.landmarks.items() if not 0 <= int(v) < n}
        if bad:
            raise ShapeError(f"character {name!r}: landmark vertex out of range 0..{n - 1}: {bad}")
        if au_map is not None and hasattr(au_map, "validate"):
            au_map.validate(self.dofs)

    @staticmethod
    def default_rig(morphs: MorphSet, skeleton: Skeleton | None) -> Rig:
        """One morph DOF per target (0..1) and the skeleton's joint DOFs."""
        from facer.rig import Rig

        dofs = [DOF.morph(t) for t in morphs.names]
        joints: dict[str, tuple[str, int]] = {}
        if skeleton is not None:
            jd = skeleton.dofs()
            dofs.extend(jd)
            for i, joint in enumerate(skeleton.names):
                for a, axis in enumerate(AXES):
                    joints[f"{joint}.{axis}"] = (joint, a)
                for a, axis in enumerate(TRANSLATION_AXES):
                    if skeleton.translation_moves(i, a):
                        joints[f"{joint}.{axis}"] = (joint, 3 + a)
        return Rig(DOFSet(dofs), morph_bindings={t: t for t in morphs.names},
                   joint_bindings=joints)

    @property
    def dofs(self) -> DOFSet:
        """The character's DOFs (the rig's), the column order of pose arrays."""
        return self.rig.dofs

    def __repr__(self) -> str:
        return (f"Character({self.name!r}: {self.mesh.n_vertices} vertices, "
                f"{len(self.morphs)} targets, {0 if self.skeleton is None else len(self.skeleton)}"
                f" joints, {len(self.dofs)} DOFs)")

    def pose_values(self, pose: Pose | Mapping[str, object] | np.ndarray | None = None,
                    frames: int | None = None) -> np.ndarray:
        """(T, K) resolved DOF values (rig applied, clamped) for ``pose``."""
        values = self.dofs.values(pose, frames, where=f"character {self.name!r}")
        return self.rig.resolve(values)

    def evaluate(self, pose: Pose | Mapping[str, object] | np.ndarray | None = None,
                 frames: int | None = None) -> Frame:
        """Evaluate the layered rig.

        pose : a Pose, a ``{DOF name: value or (T,) array}`` mapping (missing DOFs take their
            defaults), a (T, K) / (K,) array in ``self.dofs`` order, or None (rest).
        Returns a Frame with T frames.
        """
        resolved = self.pose_values(pose, frames)
        weights = self.rig.morph_weights(resolved, self.morphs.names)
        blend = self.morphs.blend(weights)
        points, normals = blend.points, blend.normals
        if self.skeleton is not None:
            angles = self.rig.joint_angles(resolved, self.skeleton.names, base=self.skeleton.pose)
            moves = self.rig.joint_translations(resolved, self.skeleton.names)
            world = self.skeleton.forward(angles, translations=moves)
            points, normals = self.skin.apply(points, normals, world)
        return Frame(points, normals, blend.channels, blend.channel_names, resolved,
                     self.dofs.names)
