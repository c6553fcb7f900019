"""Skeletons from glTF node hierarchies: which nodes become facer joints, their rest pose, the
skins' inverse binds in centimetres, rotations as continuous Euler angles, and node
translations as the joints' translation DOFs.

facer joints are rigid (``L = T(offset + t) · Rz · Ry · Rx``). A node's glTF translation ``v``
(metres, in its parent node's space) is the joint translation ``t = A (v - v_rest)`` in
centimetres, ``A`` (3, 3) = 100 times the parent node's world linear part seen from the parent
joint's rigid frame (its scale, and for a root joint the rotation of the nodes above it). A glTF joint's world matrix may carry
a uniform scale (an armature node scaled 0.01, say): that scale goes into the inverse bind
matrices instead, ``F_j · S(U s_j) = U · W_j`` with ``F_j`` the rigid part in centimetres, so
skinning gives what a glTF consumer shows. Non-uniform or negative scale in the hierarchy has no
rigid form: the skeleton is then not used (and the reason is reported).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from facer.io.gltf.container import GltfFile

__all__ = ["euler_continuous", "build_rig", "skeleton_of", "bind_skins", "UNITS_PER_METRE"]

#: facer centimetres per glTF metre.
UNITS_PER_METRE = 100.0


def _diag(a: float) -> np.ndarray:
    return np.diag([a, a, a, 1.0])


def _rigid(world: np.ndarray) -> tuple[np.ndarray, float] | None:
    """``world`` (4, 4) = rigid · uniform scale: (rigid part (4, 4), scale), or None."""
    lin = world[:3, :3]
    det = np.linalg.det(lin)
    if not det > 1e-300:
        return None
    s = det ** (1.0 / 3.0)
    rot = lin / s
    if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-5):
        return None
    out = np.eye(4)
    out[:3, :3] = rot
    out[:3, 3] = world[:3, 3]
    return out, float(s)


def euler_continuous(rot: np.ndarray) -> np.ndarray:
    """(T, 3, 3) rotations -> (T, 3) angles (x, y, z) with ``R = Rz · Ry · Rx``, each key the
    solution nearest the previous one (both Euler solutions, every 2π turn), so a curve
    through them has no flips."""
    from scipy.spatial.transform import Rotation

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock: scipy warns, still exact
        zyx = Rotation.from_matrix(rot).as_euler("ZYX")
    a = zyx[:, ::-1]                                     # (x, y, z)
    b = np.stack([a[:, 0] + np.pi, np.pi - a[:, 1], a[:, 2] + np.pi], axis=1)
    out = np.empty_like(a)
    prev = None
    for t in range(len(a)):
        best = None
        for cand in (a[t], b[t]):
            if prev is not None:
                cand = cand - 2 * np.pi * np.round((cand - prev) / (2 * np.pi))
            else:
                cand = (cand + np.pi) % (2 * np.pi) - np.pi
            cost = 0.0 if prev is None else float(np.abs(cand - prev).sum())
            if prev is None and best is not None:
                cost = float(np.abs(cand).sum()) - float(np.abs(best[1]).sum())
            if best is None or cost < best[0]:
                best = (cost, cand)
        out[t] = prev = best[1]
    return out


def _joint_names(f: GltfFile, nodes: Sequence[int]) -> dict[int, str]:
    names: dict[int, str] = {}
    used: set[str] = set()
    for i in nodes:
        base = f.doc.nodes[i].name or f"node{i}"
        name = base if base not in used else f"{base}_{i}"
        while name in used:
            name += "_"
        used.add(name)
        names[i] = name
    return names


@dataclass
class _Rig:
    """The skeleton facer builds from a file's skins and node animations."""

    nodes: list[int | None]               # facer joint -> glTF node (None: the added root)
    index: dict[int, int]                  # glTF node -> facer joint
    names: list[str]
    parents: list[int]
    rigid: list[np.ndarray]                # (4, 4) rigid rest world, centimetres
    scale: list[float]                     # uniform scale of the glTF world
    prefix: list[np.ndarray]               # (3, 3): facer local rotation = prefix · node rotation
    binds: list[np.ndarray | None]         # (4, 4) inverse binds, None until set
    tmap: list[np.ndarray]                 # (3, 3): facer translation (cm) = tmap · glTF (m)
    rest_v: list[np.ndarray]               # (3,) the node's rest translation (glTF metres)
    translated: set[int]                   # facer joints whose node translation is animated


def _linear(world: np.ndarray | None) -> np.ndarray:
    return np.eye(3) if world is None else world[:3, :3]


def build_rig(f: GltfFile, scene, candidates: set[int], instances, unused: list[str],
              translated: set[int] = frozenset()):
    """A :class:`_Rig` over ``candidates`` and their ancestors, or None (with the reason in
    ``unused``) when the file's node hierarchy has no rigid form. ``translated``: nodes whose
    translation is animated (their joints get translation DOFs)."""
    world = {i: w for i, w, _ in scene}
    parent = {i: p for i, _, p in scene}
    joints = set()
    for c in candidates:
        while c is not None and c not in joints:
            joints.add(c)
            c = parent[c]
    order = [i for i, _, _ in scene if i in joints]
    if not order:
        return None
    rigid, scale = {}, {}
    for i in order:
        r = _rigid(world[i])
        if r is None:
            unused.append(f"the skeleton: nodes[{i}] {f.doc.nodes[i].name or ''!r} has a "
                          "non-uniform or negative scale, which facer joints cannot carry; "
                          "skins and node animations are not used, meshes sit at rest")
            return None
        rigid[i] = r[0].copy()
        rigid[i][:3, 3] *= UNITS_PER_METRE
        scale[i] = r[1]
    roots = [i for i in order if parent[i] not in joints]

    def joint_of(node):
        while node is not None and node not in joints:
            node = parent[node]
        return node

    needs_root = len(roots) > 1 or any(
        f.doc.nodes[i].skin is None and joint_of(i) is None for i in instances)
    names = _joint_names(f, order)
    out = _Rig([], {}, [], [], [], [], [], [], [], [], set())
    if needs_root:
        root_name = "scene"
        while root_name in names.values():
            root_name += "_"
        out.nodes.append(None)
        out.names.append(root_name)
        out.parents.append(-1)
        out.rigid.append(np.eye(4))
        out.scale.append(1.0)
        out.prefix.append(np.eye(3))
        out.binds.append(np.eye(4))
        out.tmap.append(UNITS_PER_METRE * np.eye(3))
        out.rest_v.append(np.zeros(3))
    for i in order:
        out.index[i] = len(out.nodes)
        out.nodes.append(i)
        out.names.append(names[i])
        p = parent[i]
        if p in joints:
            out.parents.append(out.index[p])
            out.prefix.append(np.eye(3))
        else:
            out.parents.append(0 if needs_root else -1)
            # a root's rotation carries its ancestors' rotation
            above = world[p] if p is not None else np.eye(4)
            r = _rigid(above)
            out.prefix.append(np.eye(3) if r is None else r[0][:3, :3])
        out.rigid.append(rigid[i])
        out.scale.append(scale[i])
        out.binds.append(None)
        # the node's translation moves it in its parent node's space; facer's in the parent
        # joint's rigid frame (the identity above a root joint)
        above = world[p] if p is not None else None
        frame = rigid[p][:3, :3] if p in joints else np.eye(3)
        out.tmap.append(UNITS_PER_METRE * frame.T @ _linear(above))
        local = world[i] if above is None else np.linalg.solve(above, world[i])
        out.rest_v.append(local[:3, 3].copy())
        if i in translated:
            out.translated.add(out.index[i])
    return out


def skeleton_of(rig: _Rig):
    from facer.skeleton import Joint, Skeleton

    joints = []
    pose = []
    for j, name in enumerate(rig.names):
        p = rig.parents[j]
        local = rig.rigid[j] if p < 0 else np.linalg.inv(rig.rigid[p]) @ rig.rigid[j]
        angles = euler_continuous(local[None, :3, :3])[0]
        pose.append(angles)
        free = None
        if j in rig.translated:  # an animated node translation: every axis free, unbounded
            free = np.array([[-np.inf, np.inf]] * 3)
        joints.append(Joint(name, p, local[:3, 3], pose=angles, translation_limits=free))
    return Skeleton(joints)



def bind_skins(f: GltfFile, rig, skins: list, used_skins: list[int], has_joints: bool,
               unused: list[str]) -> dict[int, bool]:
    """Set ``rig.binds`` from the skins' inverse bind matrices (in facer's centimetres:
    ``B' = S(U s_j) · IBM · S(1 / U)``, ``U`` = 100, ``s_j`` the joint's uniform scale); joints
    no skin binds get the inverse of their rest matrix. Returns {skin: usable}; a skin whose
    matrices disagree with another's for a shared joint is not usable (noted in ``unused``)."""
    skin_ok: dict[int, bool] = {}
    if rig is not None:
        for s in used_skins:
            joints = skins[s]["joints"]
            where = f"skins[{s}]"
            if "inverseBindMatrices" in skins[s]:
                m = f.accessor(skins[s]["inverseBindMatrices"], f"{where}.inverseBindMatrices")
                if m.shape != (len(joints), 16):
                    raise f.error(f"{where}.inverseBindMatrices: expected {len(joints)} MAT4, "
                                  f"got {m.shape[0]} x {m.shape[1]} numbers")
                ibm = m.reshape(-1, 4, 4).transpose(0, 2, 1)
            else:
                ibm = np.broadcast_to(np.eye(4), (len(joints), 4, 4))
            binds = {}
            for k, node in enumerate(joints):
                fj = rig.index[node]
                binds[fj] = _diag(UNITS_PER_METRE * rig.scale[fj]) @ ibm[k] @ _diag(1.0 / UNITS_PER_METRE)
            clash = [fj for fj, bm in binds.items()
                     if rig.binds[fj] is not None and not np.allclose(rig.binds[fj], bm,
                                                                      atol=1e-6)]
            if clash:
                unused.append(f"{where}: its inverse bind matrices differ from another skin's "
                              f"for joint {rig.names[clash[0]]!r}; meshes bound to it are "
                              "placed unskinned at rest")
                skin_ok[s] = False
                continue
            for fj, bm in binds.items():
                rig.binds[fj] = bm
            skin_ok[s] = True
        for j, bm in enumerate(rig.binds):
            if bm is None:
                rig.binds[j] = np.linalg.inv(rig.rigid[j])
    elif used_skins:
        unused.append("skins: meshes are placed at their bind pose, unskinned"
                      if has_joints else "skins")
    return skin_ok
