"""The scene of a glTF file: its node tree with world matrices, the nodes that place a mesh,
and where each such mesh lands in facer's bind space.

glTF nodes carry a ``matrix`` or ``translation`` / ``rotation`` / ``scale``; a node's world
matrix is its parent's times its own. The default scene (``scene``, else the first) is
walked depth-first; a file without scenes uses every root node. A mesh node's vertices are
taken to facer's bind space in centimetres: as they stand in the scene for a file without a
skeleton, in the bind pose for a skinned mesh, else in the rest frame of the nearest ancestor
joint (the mesh then moves rigidly with it).
"""

from __future__ import annotations

import numpy as np

from facer.io.gltf.container import GltfFile
from facer.io.gltf.joints import UNITS_PER_METRE, _diag

__all__ = ["scene_nodes", "default_scene", "mesh_instances", "Placement", "place_instance"]


def _node_local(node, where: str, f: GltfFile) -> np.ndarray:
    """(4, 4) local matrix of ``node``: its ``matrix``, else ``T · R · S``."""
    if node.matrix:
        m = np.asarray(node.matrix, dtype=np.float64)
        if m.shape != (16,):
            raise f.error(f"{where}.matrix: expected 16 numbers, got {m.size}")
        return m.reshape(4, 4).T  # glTF stores column-major
    from scipy.spatial.transform import Rotation

    out = np.eye(4)
    scale = np.asarray(node.scale if node.scale else (1, 1, 1), dtype=np.float64)
    if node.rotation:
        q = np.asarray(node.rotation, dtype=np.float64)
        if q.shape != (4,) or not np.linalg.norm(q) > 0:
            raise f.error(f"{where}.rotation: expected a unit quaternion (x, y, z, w), got "
                          f"{node.rotation}")
        out[:3, :3] = Rotation.from_quat(q).as_matrix()
    out[:3, :3] = out[:3, :3] * scale
    if node.translation:
        out[:3, 3] = node.translation
    return out


def default_scene(f: GltfFile) -> int:
    """Index of the scene facer reads: ``scene`` when it is a whole number, else 0."""
    return f.doc.scene if isinstance(f.doc.scene, int) else 0


def scene_nodes(f: GltfFile) -> list[tuple[int, np.ndarray, int | None]]:
    """(node index, (4, 4) world matrix, parent node or None) for every node of the default
    scene (else of every root node), depth-first pre-order."""
    doc = f.doc
    n = len(doc.nodes)
    if doc.scenes:
        scene = default_scene(f)
        if not 0 <= scene < len(doc.scenes):
            raise f.error(f"scene: {scene} out of range ({len(doc.scenes)} scenes)")
        roots = list(doc.scenes[scene].nodes or [])
    else:
        children = {c for node in doc.nodes for c in (node.children or [])}
        roots = [i for i in range(n) if i not in children]
    out = []
    seen: set[int] = set()
    stack = [(r, np.eye(4), None, "scenes.nodes") for r in reversed(roots)]
    while stack:
        i, parent, p_index, where = stack.pop()
        if not isinstance(i, int) or not 0 <= i < n:
            raise f.error(f"{where}: node {i!r} out of range ({n} nodes)")
        if i in seen:
            raise f.error(f"nodes[{i}] is reached twice (node hierarchy is not a tree)")
        seen.add(i)
        world = parent @ _node_local(doc.nodes[i], f"nodes[{i}]", f)
        out.append((i, world, p_index))
        for c in reversed(doc.nodes[i].children or []):
            stack.append((c, world, i, f"nodes[{i}].children"))
    return out


def mesh_instances(f: GltfFile, scene) -> list[int]:
    """The nodes of ``scene`` (:func:`scene_nodes`) that place a mesh, in scene order; an
    error when there is none."""
    instances = [i for i, _, _ in scene if f.doc.nodes[i].mesh is not None]
    if not instances:
        raise f.error("expected a node with a mesh in the scene, got none")
    return instances


class Placement:
    """Where mesh node ``node_index`` puts its vertices in facer's bind space (centimetres).

    xf : (4, 4) mesh space -> bind space; lin : its (3, 3) linear part; normal : (3, 3)
    ``inv(lin).T``, which takes normals and normal deltas;
    rigid_joint : the facer joint moving every vertex rigidly (0: the root, for a mesh no
    joint carries), or None (skinned by its skin's weights, or no skeleton at all).
    """

    def __init__(self, f: GltfFile, node_index: int, xf: np.ndarray,
                 rigid_joint: int | None) -> None:
        self.xf = xf
        self.rigid_joint = rigid_joint
        self.lin = xf[:3, :3]
        if abs(np.linalg.det(self.lin)) < 1e-300:
            raise f.error(f"nodes[{node_index}]: world transform is singular")
        self.normal = np.linalg.inv(self.lin).T


def place_instance(f: GltfFile, node_index: int, scene, rig, skinned: bool) -> Placement:
    """The :class:`Placement` of mesh node ``node_index``: its world matrix for a file
    without a skeleton (``rig`` None), the bind pose for a ``skinned`` mesh, else the rest
    frame of the nearest ancestor joint (a skin that could not be used: its bind pose, on the
    root joint)."""
    U = UNITS_PER_METRE
    node = f.doc.nodes[node_index]
    world = {i: w for i, w, _ in scene}
    # a mesh no joint carries: where it stands (a skinned one: its bind pose), in centimetres
    at_rest = None if skinned else _diag(U) @ (np.eye(4) if node.skin is not None
                                               else world[node_index])
    if rig is None:
        return Placement(f, node_index, at_rest, None)
    if skinned:
        return Placement(f, node_index, _diag(U), None)
    j = node_index
    parent = {i: p for i, _, p in scene}
    while j is not None and j not in rig.index:
        j = parent[j]
    if node.skin is not None:  # a skin that could not be used: its bind pose, still
        j = None
    if j is None:
        return Placement(f, node_index, at_rest, 0)
    rigid_joint = rig.index[j]
    local = np.linalg.inv(world[j]) @ world[node_index]
    xf = np.linalg.inv(rig.binds[rigid_joint]) @ _diag(U * rig.scale[rigid_joint]) @ local
    return Placement(f, node_index, xf, rigid_joint)
