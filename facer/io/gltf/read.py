"""Reading glTF 2.0 faces: meshes, parts and materials, morph targets, skins, animations.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from os import PathLike

import numpy as np

from facer.errors import FormatError, UnknownNameError
from facer.io.gltf.animation import WeightsAnimation
from facer.io.gltf.container import (FAN, STRIP, TRIANGLES, GltfFile, GltfWarning,
                                     _check_schema)

__all__ = ["GltfFace", "read_gltf", "load_gltf", "read_gltf_animations", "euler_continuous",
           "UNITS_PER_METRE"]

#: facer centimetres per glTF metre.
UNITS_PER_METRE = 100.0

# the fields of extras.facer (version 1) the loader reads, in the container's schema terms
_EXTRAS = {
    "version!": "int", "name": "string", "unit": "string", "generator": "string",
    "rig!": {"dofs!": {"*": {"default": "number", "min": "number", "max": "number",
                             "kind": "string"}}, "groups": {"*": {"*": "number"}},
             "expressions": ["string"], "morphs": {"*": "string"}, "joints": {"*": "string"}},
    "targets!": ["string"],
    "inbetweens": [{"target!": "string", "weight!": "number", "shape!": "string"}],
    "combinations": [{"name!": "string", "drivers!": ["string"], "mode!": "string"}],
    "channels": {"*": "string"}, "parts": ["string"], "landmarks": {"*": "index"},
    "materials": {"*": {"*": "any"}},
    "au_map": {"name": "string", "description": "string", "entries!": {"*": {"*": "number"}}},
    "joints": [{"name!": "string", "limits!": [["any"]]}],
}

PathArg = str | PathLike[str]


@dataclass(frozen=True, eq=False)
class GltfFace:
    """A glTF file's faces merged into one mesh (see the module docstring).

    points, normals : (n, 3) float64; uv : (n, 2) or None; triangles : (m, 3) int64
    parts : {part: (m_p,) triangle indices}; materials : {part: {"color": (r, g, b), ...}}
    targets : tuple of :class:`~facer.morph.MorphTarget` (sparse deltas)
    default_weights : (M,) float64, in target order
    animations : tuple of :class:`WeightsAnimation`
    name : scene or file name
    skipped : what was not used, each with the reason (``facer info`` lists them)
    skeleton, skin : :class:`~facer.skeleton.Skeleton` and :class:`~facer.skinning.Skin`
        built from the file's skins and rotation-animated nodes, or None
    channels : {channel name: (n,)} per-vertex channels (application attributes ``_NAME``)
    extras : the ``extras.facer`` block of a file facer wrote, or None
    vertex_colors : (n, 3) sRGB from base-colour textures (NaN where no texture), or None
    """

    points: np.ndarray
    normals: np.ndarray
    uv: np.ndarray | None
    triangles: np.ndarray
    parts: dict[str, np.ndarray]
    materials: dict[str, dict]
    targets: tuple
    default_weights: np.ndarray
    animations: tuple[WeightsAnimation, ...]
    name: str
    skipped: tuple[str, ...] = ()
    skeleton: object = None
    skin: object = None
    channels: dict = field(default_factory=dict)
    extras: dict | None = None
    vertex_colors: np.ndarray | None = None

    @property
    def target_names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.targets)



def _attr(obj, name: str):
    """Attribute ``name`` of a pygltflib Attributes object or of a plain dict (targets)."""
    if isinstance(obj, dict):
        return obj.get(name)
    return getattr(obj, name, None)


def _node_local(node, where: str, f: GltfFile) -> np.ndarray:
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


def _scene_nodes(f: GltfFile) -> list[tuple[int, np.ndarray, int | None]]:
    """(node index, world matrix, parent node or None) for every node of the default scene
    (else of every root node), depth-first pre-order."""
    doc = f.doc
    n = len(doc.nodes)
    if doc.scenes:
        scene = doc.scene if isinstance(doc.scene, int) else 0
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


def _triangles(indices: np.ndarray, mode: int, where: str, f: GltfFile) -> np.ndarray:
    if mode == TRIANGLES:
        if len(indices) % 3:
            raise f.error(f"{where}: expected a multiple of 3 indices for TRIANGLES, got "
                          f"{len(indices)}")
        return indices.reshape(-1, 3)
    if len(indices) < 3:
        return np.zeros((0, 3), dtype=np.int64)
    k = np.arange(len(indices) - 2)
    if mode == STRIP:
        a, b, c = indices[k], indices[k + 1], indices[k + 2]
        odd = (k % 2) == 1
        a, b = np.where(odd, b, a), np.where(odd, a, b)  # keep the winding
        return np.stack([a, b, c], axis=1)
    return np.stack([np.full(len(k), indices[0]), indices[k + 1], indices[k + 2]], axis=1)


def _target_names(mesh, m: int, count: int, f: GltfFile) -> list[str] | None:
    names = None
    raw = f.raw["meshes"][m]
    for extras in [raw.get("extras")] + [p.get("extras") for p in raw["primitives"][:1]]:
        if isinstance(extras, dict) and "targetNames" in extras:
            names = extras["targetNames"]
            break
    if names is None:
        return None
    if (not isinstance(names, list) or len(names) != count
            or not all(isinstance(x, str) and x for x in names)):
        warnings.warn(f"{f.path}: meshes[{m}].extras.targetNames: expected {count} names, got "
                      f"{names!r}; targets are numbered instead", GltfWarning, stacklevel=3)
        return None
    if len(set(names)) != len(names):
        warnings.warn(f"{f.path}: meshes[{m}].extras.targetNames repeats names; targets are "
                      "numbered instead", GltfWarning, stacklevel=3)
        return None
    return list(names)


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


def _build_rig(f: GltfFile, scene, candidates: set[int], instances, unused: list[str]):
    """A :class:`_Rig` over ``candidates`` and their ancestors, or None (with the reason in
    ``unused``) when the file's node hierarchy has no rigid form."""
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
    out = _Rig([], {}, [], [], [], [], [], [])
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
    return out


def _skeleton(rig: _Rig):
    from facer.skeleton import Joint, Skeleton

    joints = []
    pose = []
    for j, name in enumerate(rig.names):
        p = rig.parents[j]
        local = rig.rigid[j] if p < 0 else np.linalg.inv(rig.rigid[p]) @ rig.rigid[j]
        angles = euler_continuous(local[None, :3, :3])[0]
        pose.append(angles)
        joints.append(Joint(name, p, local[:3, 3], pose=angles))
    return Skeleton(joints)


def _image_colors(f: GltfFile, tex_index: int, uv: np.ndarray, where: str) -> np.ndarray | None:
    """(n, 3) sRGB 0..1 of base-colour texture ``tex_index`` at ``uv`` (facer's v-up), nearest
    texel, repeat wrapping; None (with a warning) when the image cannot be read."""
    import imageio.v3 as iio

    raw = f.raw
    textures = raw.get("textures") or []
    images = raw.get("images") or []
    if not 0 <= tex_index < len(textures):
        raise f.error(f"{where}.baseColorTexture.index: {tex_index} out of range "
                      f"({len(textures)} textures)")
    source = textures[tex_index].get("source")
    if source is None or not 0 <= source < len(images):
        warnings.warn(f"{f.path}: textures[{tex_index}] has no image facer reads; the part "
                      "keeps its colour", GltfWarning, stacklevel=3)
        return None
    image = images[source]
    try:
        if "bufferView" in image:
            data = f.view_bytes(image["bufferView"], f"images[{source}]")
        else:
            data = f.uri_bytes(image.get("uri", ""), f"images[{source}]")
        pixels = np.asarray(iio.imread(data))
    except FormatError:
        raise
    except Exception as err:  # imageio raises assorted types on bad images
        warnings.warn(f"{f.path}: images[{source}] could not be decoded ({err}); the part "
                      "keeps its colour", GltfWarning, stacklevel=3)
        return None
    if pixels.ndim == 2:
        pixels = np.repeat(pixels[:, :, None], 3, axis=2)
    rgb = pixels[..., :3].astype(np.float64)
    rgb /= 65535.0 if pixels.dtype == np.uint16 else 255.0
    h, w = rgb.shape[:2]
    col = np.floor((uv[:, 0] % 1.0) * w).astype(np.int64).clip(0, w - 1)
    row = np.floor(((1.0 - uv[:, 1]) % 1.0) * h).astype(np.int64).clip(0, h - 1)
    return rgb[row, col]


def read_gltf(path: PathArg, tol: float = 0.0) -> GltfFace:
    """Read a ``.glb`` / ``.gltf`` file into a :class:`GltfFace` (see the module docstring).

    ``tol``: target deltas whose components are all at or below it (centimetres) are left out
    of the sparse targets (0 keeps every non-zero delta).
    """
    from facer.io.obj import canonical_part, vertex_normals
    from facer.morph import MorphTarget
    from facer.skinning import Skin

    f = GltfFile(path)
    doc, raw = f.doc, f.raw
    unused: list[str] = []
    extras = raw.get("extras", {}).get("facer") if isinstance(raw.get("extras"), dict) else None
    if extras is not None and (not isinstance(extras, dict) or extras.get("version") != 1):
        unused.append("extras.facer: expected version 1 of facer's rig data, got "
                      f"{extras.get('version') if isinstance(extras, dict) else extras!r}; "
                      "the rig is rebuilt from the file alone")
        extras = None
    if extras is not None:
        _check_schema(extras, _EXTRAS, "extras.facer", f.error)
    U = UNITS_PER_METRE
    scene = _scene_nodes(f)
    world = {i: w for i, w, _ in scene}
    instances = [i for i, _, _ in scene if doc.nodes[i].mesh is not None]
    if not instances:
        raise f.error("expected a node with a mesh in the scene, got none")

    # -- names of each mesh's targets -------------------------------------------------------
    unnamed_meshes = []
    mesh_names: dict[int, list[str]] = {}
    for i in instances:
        m = doc.nodes[i].mesh
        if not isinstance(m, int) or not 0 <= m < len(doc.meshes):
            raise f.error(f"nodes[{i}].mesh: {m!r} out of range ({len(doc.meshes)} meshes)")
        if m in mesh_names:
            continue
        mesh = doc.meshes[m]
        counts = {len(p.targets or []) for p in mesh.primitives}
        if len(counts) > 1:
            raise f.error(f"meshes[{m}]: expected every primitive to have the same number of "
                          f"targets, got {sorted(counts)}")
        count = counts.pop() if counts else 0
        mesh_names[m] = _target_names(mesh, m, count, f) if count else []
        if mesh_names[m] is None:
            unnamed_meshes.append(m)
    for m in unnamed_meshes:
        count = len(doc.meshes[m].primitives[0].targets)
        label = doc.meshes[m].name or f"mesh{m}"
        mesh_names[m] = [f"target{k}" if len(unnamed_meshes) == 1 else f"{label}_target{k}"
                         for k in range(count)]

    # -- the skeleton: skin joints, rotation-animated nodes and their ancestors ---------------
    skins = raw.get("skins") or []
    used_skins = []
    for i in instances:
        s = doc.nodes[i].skin
        if s is not None:
            if not 0 <= s < len(skins):
                raise f.error(f"nodes[{i}].skin: {s} out of range ({len(skins)} skins)")
            if s not in used_skins:
                used_skins.append(s)
    candidates: set[int] = set()
    for s in used_skins:
        for k, j in enumerate(skins[s]["joints"]):
            if j not in world:
                raise f.error(f"skins[{s}].joints[{k}]: node {j} is not in the scene")
            candidates.add(j)
    for a in raw.get("animations") or []:
        for ch in a.get("channels", []):
            t = ch.get("target", {})
            if t.get("path") == "rotation" and t.get("node") in world:
                candidates.add(t["node"])
    rig = _build_rig(f, scene, candidates, instances, unused) if candidates else None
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
                binds[fj] = _diag(U * rig.scale[fj]) @ ibm[k] @ _diag(1.0 / U)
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
                      if candidates else "skins")

    # -- meshes ------------------------------------------------------------------------------
    points, normals, uvs, tris, tri_parts = [], [], [], [], []
    influences: list[tuple[np.ndarray, np.ndarray]] = []
    chan_base: dict[str, list[tuple[int, np.ndarray]]] = {}
    channel_of_attr = {}
    if extras is not None and isinstance(extras.get("channels"), dict):
        channel_of_attr = {v: k for k, v in extras["channels"].items() if isinstance(v, str)}
    any_uv = False
    part_of_material: dict[int | None, str] = {}
    part_colors: dict[str, tuple] = {}
    materials: dict[str, dict] = {}
    target_chunks: dict[str, list[tuple[int, np.ndarray, np.ndarray | None, dict]]] = {}
    defaults: dict[str, float] = {}
    textured: dict[str, np.ndarray] = {}
    chunk_uv: dict[int, np.ndarray | None] = {}
    offset = 0
    raw_meshes = raw["meshes"]
    for node_index in instances:
        node = doc.nodes[node_index]
        m = node.mesh
        mesh = doc.meshes[m]
        names = mesh_names[m]
        node_weights = raw["nodes"][node_index].get("weights")
        weights = list(node_weights or raw_meshes[m].get("weights") or [])
        if weights and len(weights) != len(names):
            raise f.error(f"{'nodes' if node_weights else 'meshes'}"
                          f"[{node_index if node_weights else m}].weights: expected "
                          f"{len(names)} weights (one per target), got {len(weights)}")
        for k, name in enumerate(names):
            defaults.setdefault(name, float(weights[k]) if weights else 0.0)
        # mesh space -> facer bind space (centimetres), and the joint(s) moving the vertices
        rigid_joint = None
        skinned = node.skin is not None and rig is not None and skin_ok.get(node.skin)
        if rig is None:
            xf = _diag(U) @ (np.eye(4) if node.skin is not None else world[node_index])
        elif skinned:
            xf = _diag(U)
        else:
            j = node_index
            parent = {i: p for i, _, p in scene}
            while j is not None and j not in rig.index:
                j = parent[j]
            if node.skin is not None:  # a skin that could not be used: its bind pose, still
                j = None
            if j is None:
                rigid_joint = 0
                xf = _diag(U) @ (np.eye(4) if node.skin is not None else world[node_index])
            else:
                rigid_joint = rig.index[j]
                local = np.linalg.inv(world[j]) @ world[node_index]
                xf = np.linalg.inv(rig.binds[rigid_joint]) @ _diag(U * rig.scale[rigid_joint]) \
                    @ local
        lin = xf[:3, :3]
        if abs(np.linalg.det(lin)) < 1e-300:
            raise f.error(f"nodes[{node_index}]: world transform is singular")
        nrm_mat = np.linalg.inv(lin).T
        shared: dict[tuple, int] = {}
        for p_index, prim in enumerate(mesh.primitives):
            where = f"meshes[{m}].primitives[{p_index}]"
            raw_prim = raw_meshes[m]["primitives"][p_index]
            mode = TRIANGLES if prim.mode is None else prim.mode
            if mode not in (TRIANGLES, STRIP, FAN):
                note = f"{where}: mode {mode} (points or lines)"
                warnings.warn(f"{f.path}: {note} skipped", GltfWarning, stacklevel=2)
                unused.append(f"{note}: facer draws triangles only")
                continue
            attrs = raw_prim["attributes"]
            prim_targets = raw_prim.get("targets") or []
            key = (tuple(sorted(attrs.items())),
                   tuple(tuple(sorted(t.items())) for t in prim_targets))
            if key in shared:
                base = shared[key]
                n = len(f.accessor(attrs.get("POSITION"), f"{where}.attributes.POSITION"))
            else:
                pos = f.accessor(attrs.get("POSITION"), f"{where}.attributes.POSITION")
                if pos.shape[1] != 3:
                    raise f.error(f"{where}.attributes.POSITION: expected VEC3, got "
                                  f"{pos.shape[1]} components")
                n = len(pos)
                nrm = uv = None
                if attrs.get("NORMAL") is not None:
                    nrm = f.rows(attrs["NORMAL"], f"{where}.attributes.NORMAL", n, 3,
                                 "values like POSITION")
                if attrs.get("TEXCOORD_0") is not None:
                    uv = f.rows(attrs["TEXCOORD_0"], f"{where}.attributes.TEXCOORD_0", n,
                                2, "values like POSITION")
                    uv = np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])
                    any_uv = True
                world_pos = pos @ lin.T + xf[:3, 3]
                scale_n = None
                if nrm is not None:
                    nw = nrm @ nrm_mat.T
                    scale_n = np.linalg.norm(nw, axis=1)
                    scale_n[scale_n < 1e-20] = 1.0
                    nrm = nw / scale_n[:, None]
                # per-vertex channels: application attributes (SCALAR float)
                for attr, acc in attrs.items():
                    if not attr.startswith("_"):
                        continue
                    values = f.accessor(acc, f"{where}.attributes.{attr}")
                    if values.shape[1] != 1 or len(values) != n:
                        note = (f"attribute {attr} of {where}: not a per-vertex channel "
                                f"(expected {n} SCALARs)")
                        if note not in unused:
                            unused.append(note)
                        continue
                    cname = channel_of_attr.get(attr, attr[1:].lower())
                    chan_base.setdefault(cname, []).append((offset, values[:, 0]))
                # skin influences of these vertices
                if rig is not None:
                    if skinned:
                        jl, wl = [], []
                        s = 0
                        while f"JOINTS_{s}" in attrs:
                            jj = f.rows(attrs[f"JOINTS_{s}"], f"{where}.attributes.JOINTS_{s}",
                                        n, 4, "joint indices like POSITION")
                            if f"WEIGHTS_{s}" not in attrs:
                                raise f.error(f"{where}.attributes: JOINTS_{s} without "
                                              f"WEIGHTS_{s}")
                            ww = f.rows(attrs[f"WEIGHTS_{s}"],
                                        f"{where}.attributes.WEIGHTS_{s}", n, 4,
                                        "weights like POSITION")
                            jl.append(jj)
                            wl.append(ww)
                            s += 1
                        if not jl:
                            raise f.error(f"{where}: the node has a skin but the primitive "
                                          "has no JOINTS_0/WEIGHTS_0")
                        jj = np.concatenate(jl, axis=1)
                        ww = np.clip(np.concatenate(wl, axis=1), 0.0, None)
                        skin_joints = skins[node.skin]["joints"]
                        if jj.max() >= len(skin_joints) or jj.min() < 0:
                            raise f.error(f"{where}.attributes.JOINTS_0: joint {int(jj.max())} "
                                          f"out of range (skins[{node.skin}] has "
                                          f"{len(skin_joints)} joints)")
                        mapping = np.array([rig.index[j] for j in skin_joints])
                        jj = mapping[jj]
                        total = ww.sum(axis=1, keepdims=True)
                        zero = total[:, 0] <= 0
                        ww = np.where(zero[:, None], 0.0, ww / np.where(zero, 1, total[:, 0])[:, None])
                        ww[zero, 0] = 1.0
                        influences.append((jj, ww))
                    else:
                        influences.append((np.full((n, 1), rigid_joint), np.ones((n, 1))))
                for t_index, target in enumerate(prim_targets):
                    twhere = f"{where}.targets[{t_index}]"
                    dp = np.zeros((n, 3))
                    if target.get("POSITION") is not None:
                        dp = f.rows(target["POSITION"], f"{twhere}.POSITION", n, 3,
                                    "deltas like the primitive's POSITION") @ lin.T
                    dn = None
                    if target.get("NORMAL") is not None:
                        if nrm is None:
                            raise f.error(f"{twhere}.NORMAL: the primitive has no NORMAL "
                                          "attribute for these deltas")
                        dn = f.rows(target["NORMAL"], f"{twhere}.NORMAL", n, 3,
                                    "deltas like the primitive's NORMAL")
                        dn = (dn @ nrm_mat.T) / scale_n[:, None]
                    dc = {}
                    for attr, acc in target.items():
                        if attr.startswith("_"):
                            vals = f.accessor(acc, f"{twhere}.{attr}")
                            if vals.shape == (n, 1):
                                dc[channel_of_attr.get(attr, attr[1:].lower())] = vals[:, 0]
                    target_chunks.setdefault(names[t_index], []).append((offset, dp, dn, dc))
                points.append(world_pos)
                normals.append(nrm)
                uvs.append(uv)
                chunk_uv[offset] = uv
                base = shared[key] = offset
                offset += n
            if prim.indices is None:
                idx = np.arange(n, dtype=np.int64)
            else:
                idx = f.accessor(prim.indices, f"{where}.indices")
                if idx.shape[1] != 1 or not np.issubdtype(idx.dtype, np.integer):
                    raise f.error(f"{where}.indices: expected unsigned integer SCALARs")
                idx = idx[:, 0]
                if len(idx) and (idx.min() < 0 or idx.max() >= n):
                    raise f.error(f"{where}.indices: vertex index {int(idx.max())} out of range "
                                  f"(the primitive has {n} vertices)")
            tri = _triangles(idx, mode, f"{where}.indices", f) + base
            if prim.material not in part_of_material:
                mat = None
                if prim.material is not None:
                    if not 0 <= prim.material < len(doc.materials):
                        raise f.error(f"{where}.material: {prim.material} out of range "
                                      f"({len(doc.materials)} materials)")
                    mat = raw["materials"][prim.material]
                name = (mat or {}).get("name") or ""
                if extras is not None and name:
                    part = name  # facer wrote the part names as material names
                else:
                    part = canonical_part(name) if name else (
                        "skin" if prim.material is None else f"material{prim.material}")
                pbr = (mat or {}).get("pbrMetallicRoughness") or {}
                color = pbr.get("baseColorFactor")
                look = (tuple(color or (1, 1, 1, 1)), pbr.get("baseColorTexture", {}).get("index"))
                if part in part_colors and part_colors[part] != look:
                    # another material with another look maps to this part: a part of its own
                    part = "".join(ch if ch.isalnum() else "_" for ch in name.lower()) or \
                        f"material{prim.material}"
                    while part in part_colors and part_colors[part] != look:
                        part += "_2"
                part_colors[part] = look
                part_of_material[prim.material] = part
                entry: dict = {"name": name}
                if (color is not None and list(color) != [1, 1, 1, 1] and extras is None
                        and "baseColorTexture" not in pbr):
                    entry["color"] = tuple(float(c) for c in color[:3])
                    if color[3] < 1.0:
                        entry["opacity"] = float(color[3])
                if "roughnessFactor" in pbr and extras is None:
                    entry["roughness"] = float(min(max(pbr["roughnessFactor"], 0.0), 1.0))
                if "baseColorTexture" in pbr:
                    if chunk_uv[base] is None:
                        unused.append(f"materials[{prim.material}].baseColorTexture: the "
                                      "primitive has no TEXCOORD_0")
                    else:
                        entry["texture_index"] = int(pbr["baseColorTexture"]["index"])
                        entry["texture_factor"] = tuple(float(c) for c in (color or (1,) * 4)[:3])
                if part not in materials:
                    materials[part] = entry
            part = part_of_material[prim.material]
            tex = materials.get(part, {}).get("texture_index")
            if tex is not None:
                vid = np.unique(tri)
                uv_all = chunk_uv[base]
                if uv_all is not None:
                    local = vid - base
                    rgb = _image_colors(f, tex, uv_all[local], f"materials[{prim.material}]")
                    if rgb is not None:
                        rgb = rgb * np.asarray(materials[part]["texture_factor"])
                        textured[part] = textured.get(part, np.zeros((0, 4)))
                        textured[part] = np.concatenate(
                            [textured[part], np.column_stack([vid, rgb])])
            tris.append(tri)
            tri_parts.append((part, len(tri)))

    if not points:
        raise f.error("expected a mesh primitive with triangles in the scene, got none")
    all_points = np.concatenate(points)
    total = len(all_points)
    all_tris = np.concatenate(tris) if tris else np.zeros((0, 3), np.int64)
    computed = vertex_normals(all_points, all_tris)
    starts = np.cumsum([0] + [len(p) for p in points[:-1]])
    all_normals = np.concatenate([computed[o:o + len(p)] if nrm is None else nrm
                                  for o, p, nrm in zip(starts, points, normals)])
    all_uv = None
    if any_uv:
        all_uv = np.concatenate([np.zeros((len(p), 2)) if uv is None else uv
                                 for p, uv in zip(points, uvs)])
    part_names = list(dict.fromkeys(p for p, _ in tri_parts))
    labels = np.repeat([part_names.index(p) for p, _ in tri_parts],
                       [k for _, k in tri_parts]).astype(np.int64)
    parts = {name: np.flatnonzero(labels == k) for k, name in enumerate(part_names)}
    vertex_colors = None
    for part, rows in textured.items():
        if vertex_colors is None:
            vertex_colors = np.full((total, 3), np.nan)
        vertex_colors[rows[:, 0].astype(np.int64)] = rows[:, 1:]
    for entry in materials.values():
        entry.pop("texture_index", None)
        entry.pop("texture_factor", None)

    channels = {}
    for cname, chunks in chan_base.items():
        v = np.zeros(total)
        for off, vals in chunks:
            v[off:off + len(vals)] = vals
        channels[cname] = v

    targets = []
    for name, chunks in target_chunks.items():
        has_normals = any(dn is not None for _, _, dn, _ in chunks)
        cnames = sorted({c for _, _, _, dc in chunks for c in dc})
        idx_list, dp_list, dn_list = [], [], []
        dc_list: dict[str, list] = {c: [] for c in cnames}
        for off, dp, dn, dc in chunks:
            if dn is None and has_normals:
                dn = np.zeros_like(dp)
            mag = np.abs(dp).max(axis=1)
            if dn is not None:
                mag = np.maximum(mag, np.abs(dn).max(axis=1))
            for c in cnames:
                if c in dc:
                    mag = np.maximum(mag, np.abs(dc[c]))
            keep = np.flatnonzero(mag > tol)
            idx_list.append(keep + off)
            dp_list.append(dp[keep])
            if has_normals:
                dn_list.append(dn[keep])
            for c in cnames:
                dc_list[c].append(dc[c][keep] if c in dc else np.zeros(len(keep)))
        for c in cnames:
            channels.setdefault(c, np.zeros(total))
        targets.append(MorphTarget(name, np.concatenate(idx_list), np.concatenate(dp_list),
                                   np.concatenate(dn_list) if has_normals else None,
                                   {c: np.concatenate(v) for c, v in dc_list.items()}))
    order = list(dict.fromkeys(n for names in mesh_names.values() for n in names))
    by_name = {t.name: t for t in targets}
    targets = [by_name[n] for n in order if n in by_name]
    weights = np.array([defaults.get(t.name, 0.0) for t in targets])

    skeleton = skin = None
    if rig is not None:
        skeleton = _skeleton(rig)
        k = max(i[0].shape[1] for i in influences)
        jj = np.concatenate([np.pad(j, ((0, 0), (0, k - j.shape[1]))) for j, _ in influences])
        ww = np.concatenate([np.pad(w, ((0, 0), (0, k - w.shape[1]))) for _, w in influences])
        skin = Skin(jj, ww, np.array(rig.binds))
    animations = _read_animations(f, mesh_names, instances, rig, extras, unused)
    name = ""
    if doc.scenes:
        scene_i = doc.scene if isinstance(doc.scene, int) else 0
        name = doc.scenes[scene_i].name or ""
    return GltfFace(all_points, all_normals, all_uv, all_tris, parts, materials,
                    tuple(targets), weights, tuple(animations), name or f.path.stem,
                    tuple(unused), skeleton, skin, channels, extras, vertex_colors)


def _sampler(f: GltfFile, anim, a_index: int, ch, where: str, width: int, what: str):
    """(interpolation, times (K,), values (K, width) at the keys, in-tangents, out-tangents
    (K, width) or None) of channel ``ch``'s sampler."""
    if not isinstance(ch.sampler, int) or not 0 <= ch.sampler < len(anim.samplers):
        raise f.error(f"{where}.sampler: {ch.sampler!r} out of range "
                      f"({len(anim.samplers)} samplers)")
    sampler = anim.samplers[ch.sampler]
    swhere = f"animations[{a_index}].samplers[{ch.sampler}]"
    interp = (sampler.interpolation or "LINEAR").upper()
    if interp not in ("STEP", "LINEAR", "CUBICSPLINE"):
        raise f.error(f"{swhere}.interpolation: expected STEP, LINEAR or CUBICSPLINE, "
                      f"got {sampler.interpolation!r}")
    times = f.accessor(sampler.input, f"{swhere}.input")
    if times.shape[1] != 1:
        raise f.error(f"{swhere}.input: expected SCALAR times")
    times = times[:, 0].astype(np.float64)
    if len(times) > 1 and (np.diff(times) <= 0).any():
        k = int(np.flatnonzero(np.diff(times) <= 0)[0]) + 1
        raise f.error(f"{swhere}.input: expected strictly increasing times, got "
                      f"{times[k]:g} after {times[k - 1]:g} (key {k})")
    values = f.accessor(sampler.output, f"{swhere}.output")
    k = len(times)
    per_key = 3 * width if interp == "CUBICSPLINE" else width
    if values.size != k * per_key:
        three = " x 3 (in-tangent, value, out-tangent)" if interp == "CUBICSPLINE" else ""
        raise f.error(f"{swhere}.output: expected {k * per_key // (4 if width == 4 else 1)} "
                      f"{what} ({k} keys{f' x {width} targets' if width != 4 else ''}{three}), "
                      f"got {values.shape[0]} x {values.shape[1]}")
    values = values.reshape(-1).astype(np.float64)
    if interp == "CUBICSPLINE":
        v = values.reshape(k, 3, width)
        return interp, times, v[:, 1], v[:, 0], v[:, 2]
    return interp, times, values.reshape(k, width), None, None


def _read_animations(f: GltfFile, mesh_names, instances, rig, extras, unused: list[str]):
    """The file's animations as :class:`WeightsAnimation` objects (weights and joint DOFs)."""
    from facer.channel import Channel

    doc = f.doc
    placed = set(instances)
    derived = set()
    if extras is not None:
        derived = {ib.get("shape") for ib in extras.get("inbetweens", [])} | \
            {c.get("name") for c in extras.get("combinations", [])}
    out = []
    for a_index, anim in enumerate(doc.animations):
        channels: dict[str, Channel] = {}
        kinds = set()
        notes: list[str] = []
        label = anim.name or f"animation{a_index}"
        for c_index, ch in enumerate(anim.channels):
            where = f"animations[{a_index}].channels[{c_index}]"
            target = ch.target
            path = target.path
            node = target.node
            if node is None:
                notes.append(f"{where}: no target node ({path})")
                continue
            if not isinstance(node, int) or not 0 <= node < len(doc.nodes):
                raise f.error(f"{where}.target.node: {node!r} out of range")
            node_name = doc.nodes[node].name or f"node{node}"
            if path == "weights":
                if node not in placed or doc.nodes[node].mesh is None:
                    notes.append(f"{where}: weights of node {node_name!r}, which has no mesh "
                                 "in the scene")
                    continue
                names = mesh_names[doc.nodes[node].mesh]
                if not names:
                    continue
                interp, times, vals, t_in, t_out = _sampler(f, anim, a_index, ch, where,
                                                            len(names), "SCALAR weights")
                kinds.add(interp)
                for j, name in enumerate(names):
                    if name in derived:
                        continue
                    if interp == "CUBICSPLINE":
                        curve = (vals[:, j], t_in[:, j], t_out[:, j])
                    else:
                        rule = "step" if interp == "STEP" else "linear"
                        curve = (vals[:, j], rule, rule)
                    channel = Channel.from_arrays(times, curve[0], curve[1], curve[2],
                                                  "constant", name=name)
                    if name in channels:
                        old = channels[name]
                        if not (len(old) == len(channel) and np.allclose(old.times, channel.times)
                                and np.allclose(old.values, channel.values)):
                            warnings.warn(f"{f.path}: {where}: target {name!r} is animated by "
                                          "more than one node with different curves; the first "
                                          "is kept", GltfWarning, stacklevel=3)
                        continue
                    channels[name] = channel
                if derived & set(names):
                    note = ("weights of in-between and corrective targets: facer's rig "
                            "recomputes them from their drivers")
                    if note not in notes:
                        notes.append(note)
            elif path == "rotation":
                if rig is None or node not in rig.index:
                    notes.append(f"{where}: rotation of node {node_name!r}, which facer did "
                                 "not make a joint (no skeleton could be built)")
                    continue
                j = rig.index[node]
                interp, times, vals, _, _ = _sampler(f, anim, a_index, ch, where, 4,
                                                "VEC4 rotations")
                kinds.add(interp)
                norms = np.linalg.norm(vals, axis=1)
                if not (norms > 0).all():
                    raise f.error(f"{where}: a rotation key is not a quaternion (zero length)")
                from scipy.spatial.transform import Rotation

                rot = rig.prefix[j] @ Rotation.from_quat(vals / norms[:, None]).as_matrix()
                angles = euler_continuous(rot)
                rule = "step" if interp == "STEP" else "linear"
                if interp == "CUBICSPLINE":
                    note = (f"{where}: CUBICSPLINE rotation tangents (keys kept, linear "
                            "between them)")
                    notes.append(note)
                for a, axis in enumerate(("rx", "ry", "rz")):
                    dof = f"{rig.names[j]}.{axis}"
                    channels[dof] = Channel.from_arrays(times, angles[:, a], rule, rule,
                                                        "constant", name=dof)
            elif path == "translation":
                # joint translation DOFs would take these keys: <joint>.tx|ty|tz
                notes.append(f"{where}: translation of node {node_name!r}: facer joints have "
                             "rotation DOFs only")
            elif path == "scale":
                notes.append(f"{where}: scale of node {node_name!r}: facer joints have no "
                             "scale")
            else:
                notes.append(f"{where}: path {path!r} is not one facer plays")
        for note in notes:
            unused.append(f"animation {label!r}: {note}")
        if channels or notes:
            kind = kinds.pop() if len(kinds) == 1 else ("mixed" if kinds else "none")
            out.append(WeightsAnimation(label, channels, kind, tuple(notes)))
    return out


def read_gltf_animations(path: PathArg) -> tuple[WeightsAnimation, ...]:
    """The animations of a glTF file (morph weights and joint rotations)."""
    return read_gltf(path).animations


def load_gltf(path: PathArg, name: str | None = None, tol: float = 0.0, face=None):
    """A :class:`~facer.character.Character` from a glTF file.

    A file facer wrote (``extras.facer``) comes back as the character it was: its rig (DOFs,
    groups, expressions), in-betweens and correctives, per-vertex channels, AU map, landmarks,
    skeleton limits and materials. Any other file: one morph DOF per target (named as the
    target; default the file's default weight; range ``[min(0, default), max(1, default)]``),
    the skeleton's joint DOFs ``<joint>.rx|ry|rz`` (unlimited, default the rest pose), and an
    AU map when the targets carry ARKit names (:func:`facer.io.arkit.arkit_au_entries`).
    ``face``: an already read :class:`GltfFace` of ``path``.
    """
    from facer.character import Character, Mesh
    from facer.dof import DOF, DOFSet
    from facer.io.arkit import arkit_au_entries
    from facer.morph import Combination, InBetween, MorphSet, MorphTarget
    from facer.rig import Rig

    face = read_gltf(path, tol) if face is None else face
    materials = {k: v for k, v in face.materials.items() if k in face.parts}
    extras = face.extras
    skeleton, skin = face.skeleton, face.skin
    if extras is not None:
        return _load_facer(path, face, name)
    mesh = Mesh(face.points, face.normals, face.triangles, face.uv, face.parts, materials)
    base_channels = {c: np.clip(v, 0.0, 1.0) for c, v in face.channels.items()}
    morphs = MorphSet(face.points, face.normals, face.targets, base_channels)
    dofs = [DOF(t.name, float(w), min(0.0, float(w)), max(1.0, float(w)), "morph")
            for t, w in zip(face.targets, face.default_weights)]
    joints = {}
    if skeleton is not None:
        dofs.extend(skeleton.dofs())
        for joint in skeleton.names:
            for a, axis in enumerate(("rx", "ry", "rz")):
                joints[f"{joint}.{axis}"] = (joint, a)
    rig = Rig(DOFSet(dofs), morph_bindings={t.name: t.name for t in face.targets},
              joint_bindings=joints)
    entries = arkit_au_entries(face.target_names)
    au_map = None
    if entries:
        from facer.facs import AUMap

        au_map = AUMap(entries, name="arkit52")
    del Combination, InBetween, MorphTarget
    return Character(name or face.name, mesh, morphs, skeleton, skin, rig=rig, au_map=au_map)


def _load_facer(path, face: GltfFace, name: str | None):
    """The character of a file facer wrote, from its ``extras.facer``."""
    from facer.character import Character, Mesh
    from facer.facs import AUMap
    from facer.morph import Combination, InBetween, MorphSet, MorphTarget
    from facer.rig import Rig
    from facer.skeleton import Joint, Skeleton

    x = face.extras
    where = f"{path}: extras.facer"

    def fail(message: str):
        return FormatError(message, path)

    try:
        by_name = {t.name: t for t in face.targets}

        def shape(shape_name: str) -> MorphTarget:
            if shape_name in by_name:
                return by_name[shape_name]
            return MorphTarget(shape_name, np.zeros(0, np.int64), np.zeros((0, 3)))

        targets = [shape(t) for t in x["targets"]]
        inbetweens = [InBetween(ib["target"], float(ib["weight"]), shape(ib["shape"]))
                      for ib in x.get("inbetweens", [])]
        combos = [Combination(c["name"], tuple(c["drivers"]), shape(c["name"]), c["mode"])
                  for c in x.get("combinations", [])]
        materials = {k: dict(v) for k, v in x.get("materials", {}).items() if k in face.parts}
        for part, entry in face.materials.items():
            if part in face.parts and part not in materials and "color" in entry:
                materials[part] = {"color": entry["color"]}
        mesh = Mesh(face.points, face.normals, face.triangles, face.uv, face.parts, materials)
        channel_names = list(x.get("channels", {}))
        base_channels = {c: face.channels.get(c, np.zeros(len(face.points)))
                         for c in channel_names}
        morphs = MorphSet(face.points, face.normals, targets, base_channels, inbetweens, combos)
        skeleton, skin = face.skeleton, face.skin
        if skeleton is not None and "joints" in x:
            limits = {j["name"]: np.array([[-np.inf if a is None else a,
                                            np.inf if b is None else b]
                                           for a, b in j["limits"]], dtype=np.float64)
                      for j in x["joints"]}
            skeleton = Skeleton([Joint(j.name, j.parent, j.offset,
                                       limits.get(j.name, j.limits), j.pose)
                                 for j in skeleton.joints])
        # Rig.to_dict leaves out an empty expression list, which from_dict wants as a list
        rig = Rig.from_dict({"expressions": [], **x["rig"]}, where)
        au_map = None
        if x.get("au_map"):
            au = x["au_map"]
            au_map = AUMap(au["entries"], name=au.get("name", ""),
                           description=au.get("description", ""))
        landmarks = {k: int(v) for k, v in x.get("landmarks", {}).items()}
        return Character(name or x.get("name") or face.name, mesh, morphs, skeleton, skin,
                         rig=rig, au_map=au_map, landmarks=landmarks)
    except FormatError as err:
        if err.path is None:
            raise fail(f"extras.facer: {err.message}") from None
        raise
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        detail = f"missing {err}" if isinstance(err, KeyError) else str(err)
        raise fail(f"extras.facer: expected facer's rig data (version 1), got a broken "
                   f"block ({detail})") from None
    except Exception as err:  # facer's own constructors: ShapeError, UnknownNameError, ...
        from facer.errors import FacerError

        if isinstance(err, FacerError):
            raise fail(f"extras.facer: {err}") from None
        raise
