"""Reading glTF 2.0 faces: meshes, parts and materials, morph targets, skins, animations.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from os import PathLike

import numpy as np

from facer.errors import FormatError, UnknownNameError
from facer.io.gltf.animation import WeightsAnimation
from facer.io.gltf.container import FAN, STRIP, TRIANGLES, GltfFile, GltfWarning

__all__ = ["GltfFace", "read_gltf", "load_gltf", "read_gltf_animations"]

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
    skipped : what was not imported (skins, other animation paths, ...), for messages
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


def _scene_nodes(f: GltfFile) -> list[tuple[int, np.ndarray]]:
    """(node index, world matrix) for every node of the default scene, depth first."""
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
    stack = [(r, np.eye(4), "scenes.nodes") for r in reversed(roots)]
    while stack:
        i, parent, where = stack.pop()
        if not isinstance(i, int) or not 0 <= i < n:
            raise f.error(f"{where}: node {i!r} out of range ({n} nodes)")
        if i in seen:
            raise f.error(f"nodes[{i}] is reached twice (node hierarchy is not a tree)")
        seen.add(i)
        world = parent @ _node_local(doc.nodes[i], f"nodes[{i}]", f)
        out.append((i, world))
        for c in reversed(doc.nodes[i].children or []):
            stack.append((c, world, f"nodes[{i}].children"))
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
    for extras in [mesh.extras] + [p.extras for p in mesh.primitives[:1]]:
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


def read_gltf(path: PathArg, tol: float = 0.0) -> GltfFace:
    """Read a ``.glb`` / ``.gltf`` file into a :class:`GltfFace` (see the module docstring).

    ``tol``: target deltas whose components are all at or below it are left out of the
    sparse targets (0 keeps every non-zero delta).
    """
    from facer.io.obj import canonical_part, vertex_normals
    from facer.morph import MorphTarget

    f = GltfFile(path)
    doc = f.doc
    skipped: list[str] = []
    instances = [(i, w) for i, w in _scene_nodes(f) if doc.nodes[i].mesh is not None]
    if not instances:
        raise f.error("expected a node with a mesh in the scene, got none")
    # names of each mesh's targets
    unnamed_meshes = []
    mesh_names: dict[int, list[str] | None] = {}
    for i, _ in instances:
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

    points, normals, uvs, tris, tri_parts = [], [], [], [], []
    any_uv = False
    part_of_material: dict[int | None, str] = {}
    materials: dict[str, dict] = {}
    target_chunks: dict[str, list[tuple[int, np.ndarray, np.ndarray | None]]] = {}
    defaults: dict[str, float] = {}
    offset = 0
    for node_index, world in instances:
        node = doc.nodes[node_index]
        m = node.mesh
        mesh = doc.meshes[m]
        names = mesh_names[m]
        # pygltflib has no Node.weights: read it from the JSON
        node_weights = (f.raw.get("nodes") or [{}] * (node_index + 1))[node_index].get("weights")
        weights = list(node_weights or mesh.weights or [])
        if weights and len(weights) != len(names):
            raise f.error(f"{'nodes' if node_weights else 'meshes'}"
                          f"[{node_index if node_weights else m}].weights: expected "
                          f"{len(names)} weights (one per target), got {len(weights)}")
        if not all(isinstance(w, (int, float)) and math.isfinite(w) for w in weights):
            raise f.error(f"weights of nodes[{node_index}]: expected finite numbers, got "
                          f"{weights}")
        for k, name in enumerate(names):
            defaults.setdefault(name, float(weights[k]) if weights else 0.0)
        if node.skin is not None:
            world = np.eye(4)
            if "skins" not in skipped:
                skipped.append("skins")
        lin = world[:3, :3]
        det = np.linalg.det(lin)
        if abs(det) < 1e-300:
            raise f.error(f"nodes[{node_index}]: world transform is singular")
        nrm_mat = np.linalg.inv(lin).T
        shared: dict[tuple, int] = {}
        for p_index, prim in enumerate(mesh.primitives):
            where = f"meshes[{m}].primitives[{p_index}]"
            mode = TRIANGLES if prim.mode is None else prim.mode
            if mode not in (TRIANGLES, STRIP, FAN):
                warnings.warn(f"{f.path}: {where}: mode {mode} (points or lines) skipped",
                              GltfWarning, stacklevel=2)
                continue
            attrs = prim.attributes
            prim_targets = [(_attr(t, "POSITION"), _attr(t, "NORMAL"))
                            for t in (prim.targets or [])]
            key = (_attr(attrs, "POSITION"), _attr(attrs, "NORMAL"),
                   _attr(attrs, "TEXCOORD_0"), tuple(prim_targets))
            if key in shared:
                base = shared[key]
                n = len(f.accessor(_attr(attrs, "POSITION"), f"{where}.attributes.POSITION"))
            else:
                pos = f.accessor(_attr(attrs, "POSITION"), f"{where}.attributes.POSITION")
                if pos.shape[1] != 3:
                    raise f.error(f"{where}.attributes.POSITION: expected VEC3, got "
                                  f"{pos.shape[1]} components")
                n = len(pos)
                nrm = uv = None
                if _attr(attrs, "NORMAL") is not None:
                    nrm = f.rows(_attr(attrs, "NORMAL"), f"{where}.attributes.NORMAL", n, 3,
                                 "values like POSITION")
                if _attr(attrs, "TEXCOORD_0") is not None:
                    uv = f.rows(_attr(attrs, "TEXCOORD_0"), f"{where}.attributes.TEXCOORD_0", n,
                                2, "values like POSITION")
                    uv = np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])
                    any_uv = True
                world_pos = pos @ lin.T + world[:3, 3]
                scale_n = None
                if nrm is not None:
                    nw = nrm @ nrm_mat.T
                    scale_n = np.linalg.norm(nw, axis=1)
                    scale_n[scale_n < 1e-20] = 1.0
                    nrm = nw / scale_n[:, None]
                for t_index, (t_pos, t_nrm) in enumerate(prim_targets):
                    twhere = f"{where}.targets[{t_index}]"
                    dp = np.zeros((n, 3))
                    if t_pos is not None:
                        dp = f.rows(t_pos, f"{twhere}.POSITION", n, 3,
                                    "deltas like the primitive's POSITION") @ lin.T
                    dn = None
                    if t_nrm is not None:
                        if nrm is None:
                            raise f.error(f"{twhere}.NORMAL: the primitive has no NORMAL "
                                          "attribute for these deltas")
                        dn = f.rows(t_nrm, f"{twhere}.NORMAL", n, 3,
                                    "deltas like the primitive's NORMAL")
                        dn = (dn @ nrm_mat.T) / scale_n[:, None]
                    target_chunks.setdefault(names[t_index], []).append((offset, dp, dn))
                points.append(world_pos)
                normals.append(nrm)
                uvs.append(uv)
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
                    mat = doc.materials[prim.material]
                part = canonical_part(mat.name) if mat is not None and mat.name else "skin"
                part_of_material[prim.material] = part
                # a colour only when it says something: not the default white, and not a
                # factor on a base colour texture (facer shades by part then)
                raw_mat = (f.raw.get("materials") or [])[prim.material] if mat else {}
                pbr = raw_mat.get("pbrMetallicRoughness") or {}
                color = pbr.get("baseColorFactor")
                if color is not None and len(color) != 4:
                    raise f.error(f"materials[{prim.material}].pbrMetallicRoughness."
                                  f"baseColorFactor: expected 4 numbers, got {len(color)}")
                if color is not None and (list(color) == [1, 1, 1, 1]
                                          or "baseColorTexture" in pbr):
                    color = None
                if part not in materials and color:
                    materials[part] = {"color": tuple(float(c) for c in color[:3]),
                                       "name": mat.name or ""}
            tris.append(tri)
            tri_parts.append(np.full(len(tri), part_of_material[prim.material], dtype=object))

    if not points:
        raise f.error("expected a mesh primitive with triangles in the scene, got none")
    all_points = np.concatenate(points)
    all_tris = np.concatenate(tris) if tris else np.zeros((0, 3), np.int64)
    computed = vertex_normals(all_points, all_tris)
    all_normals = np.concatenate([
        computed[o:o + len(p)] if nrm is None else nrm
        for o, p, nrm in zip(np.cumsum([0] + [len(p) for p in points[:-1]]), points, normals)])
    all_uv = None
    if any_uv:
        all_uv = np.concatenate([np.zeros((len(p), 2)) if uv is None else uv
                                 for p, uv in zip(points, uvs)])
    labels = np.concatenate(tri_parts) if tri_parts else np.zeros(0, dtype=object)
    parts = {name: np.flatnonzero(labels == name) for name in dict.fromkeys(labels.tolist())}

    targets = []
    for name, chunks in target_chunks.items():
        has_normals = any(dn is not None for _, _, dn in chunks)
        idx_list, dp_list, dn_list = [], [], []
        for off, dp, dn in chunks:
            if dn is None and has_normals:
                dn = np.zeros_like(dp)
            mag = np.abs(dp).max(axis=1)
            if dn is not None:
                mag = np.maximum(mag, np.abs(dn).max(axis=1))
            keep = np.flatnonzero(mag > tol)
            idx_list.append(keep + off)
            dp_list.append(dp[keep])
            if has_normals:
                dn_list.append(dn[keep])
        targets.append(MorphTarget(name, np.concatenate(idx_list), np.concatenate(dp_list),
                                   np.concatenate(dn_list) if has_normals else None))
    order = [n for names in mesh_names.values() for n in names]
    order = list(dict.fromkeys(order))
    by_name = {t.name: t for t in targets}
    targets = [by_name[n] for n in order if n in by_name]
    weights = np.array([defaults.get(t.name, 0.0) for t in targets])

    animations = _read_animations(f, mesh_names, instances, skipped)
    name = ""
    if doc.scenes:
        scene = doc.scene if isinstance(doc.scene, int) else 0
        name = doc.scenes[scene].name or ""
    return GltfFace(all_points, all_normals, all_uv, all_tris, parts, materials,
                    tuple(targets), weights, tuple(animations), name or f.path.stem,
                    tuple(skipped))


def _read_animations(f: GltfFile, mesh_names, instances, skipped: list[str]):
    from facer.channel import Channel

    doc = f.doc
    placed = {i for i, _ in instances}
    out = []
    for a_index, anim in enumerate(doc.animations):
        channels: dict[str, Channel] = {}
        kinds = set()
        for c_index, ch in enumerate(anim.channels):
            where = f"animations[{a_index}].channels[{c_index}]"
            target = ch.target
            if target is None or target.path != "weights":
                path = None if target is None else target.path
                tag = f"animation paths other than weights ({path})"
                if tag not in skipped:
                    skipped.append(tag)
                continue
            node = target.node
            if not isinstance(node, int) or not 0 <= node < len(doc.nodes):
                raise f.error(f"{where}.target.node: {node!r} out of range")
            if node not in placed or doc.nodes[node].mesh is None:
                continue
            names = mesh_names[doc.nodes[node].mesh]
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
            k, m = len(times), len(names)
            per_key = 3 * m if interp == "CUBICSPLINE" else m
            if values.shape[1] != 1 or values.shape[0] != k * per_key:
                three = " x 3 (in-tangent, value, out-tangent)" if per_key > m else ""
                raise f.error(f"{swhere}.output: expected {k * per_key} SCALAR weights ({k} "
                              f"keys x {m} targets{three}), got {values.shape[0]} x "
                              f"{values.shape[1]}")
            if m == 0:
                continue
            values = values[:, 0].astype(np.float64)
            kinds.add(interp)
            if interp == "CUBICSPLINE":
                v = values.reshape(k, 3, m)
                curves = [(v[:, 1, j], v[:, 0, j], v[:, 2, j]) for j in range(m)]
            else:
                v = values.reshape(k, m)
                rule = "step" if interp == "STEP" else "linear"
                curves = [(v[:, j], rule, rule) for j in range(m)]
            for name, (vals, t_in, t_out) in zip(names, curves):
                channel = Channel.from_arrays(times, vals, t_in, t_out, "constant", name=name)
                if name in channels:
                    old = channels[name]
                    if not (len(old) == len(channel) and np.allclose(old.times, channel.times)
                            and np.allclose(old.values, channel.values)):
                        warnings.warn(f"{f.path}: {where}: target {name!r} is animated by more "
                                      "than one node with different curves; the first is kept",
                                      GltfWarning, stacklevel=3)
                    continue
                channels[name] = channel
        if channels:
            kind = kinds.pop() if len(kinds) == 1 else "mixed"
            out.append(WeightsAnimation(anim.name or f"animation{a_index}", channels, kind))
    return out


def read_gltf_animations(path: PathArg) -> tuple[WeightsAnimation, ...]:
    """The ``weights`` animations of a glTF file."""
    return read_gltf(path).animations


def load_gltf(path: PathArg, name: str | None = None, tol: float = 0.0):
    """A :class:`~facer.character.Character` from a glTF file.

    One morph DOF per target (named as the target; default the file's default weight; range
    ``[min(0, default), max(1, default)]``); an AU map when the targets carry ARKit names
    (:func:`facer.io.arkit.arkit_au_entries`). The file's animations are read by
    :func:`read_gltf_animations` (or :func:`read_gltf`).
    """
    from facer.character import Character, Mesh
    from facer.dof import DOF, DOFSet
    from facer.io.arkit import arkit_au_entries
    from facer.morph import MorphSet
    from facer.rig import Rig

    face = read_gltf(path, tol)
    mesh = Mesh(face.points, face.normals, face.triangles, face.uv, face.parts,
                {k: v for k, v in face.materials.items() if k in face.parts})
    morphs = MorphSet(face.points, face.normals, face.targets)
    dofs = DOFSet(DOF(t.name, float(w), min(0.0, float(w)), max(1.0, float(w)), "morph")
                  for t, w in zip(face.targets, face.default_weights))
    rig = Rig(dofs, morph_bindings={t.name: t.name for t in face.targets})
    entries = arkit_au_entries(face.target_names)
    au_map = None
    if entries:
        from facer.facs import AUMap

        au_map = AUMap(entries, name="arkit52")
    return Character(name or face.name, mesh, morphs, rig=rig, au_map=au_map)


