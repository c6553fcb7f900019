"""Reading glTF 2.0 faces: meshes, parts and materials, morph targets, skins, animations.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from os import PathLike

import numpy as np

from facer.io.gltf.animation import WeightsAnimation
from facer.io.gltf.container import (FAN, STRIP, TRIANGLES, GltfFile, GltfWarning,
                                     _check_schema)
from facer.io.gltf.extras import EXTRAS, EXTRAS_VERSION
from facer.io.gltf.joints import UNITS_PER_METRE, _diag, bind_skins, build_rig, skeleton_of
from facer.io.gltf.read_anim import read_animations
from facer.io.gltf.textures import texture_colors

__all__ = ["GltfFace", "read_gltf", "read_gltf_animations", "READ_EXTENSIONS"]

#: Extensions facer reads: integer (normalized) vertex data is decoded as any accessor.
READ_EXTENSIONS = frozenset({"KHR_mesh_quantization"})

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


def _linear(rows: np.ndarray, m: np.ndarray) -> np.ndarray:
    """``rows @ m.T`` for (n, 3) rows; a multiple of the identity (the usual case: a unit
    scale) as one multiplication, several times faster than a 3-wide matmul."""
    if np.array_equal(m, np.diag(np.full(3, m[0, 0]))):
        return rows * m[0, 0]
    return rows @ m.T


def read_gltf(path: PathArg, tol: float = 0.0) -> GltfFace:
    """Read a ``.glb`` / ``.gltf`` file into a :class:`GltfFace` (see the module docstring).

    ``tol``: target deltas whose components are all at or below it (centimetres) are left out
    of the sparse targets (0 keeps every non-zero delta).
    """
    from facer.io.obj import vertex_normals
    from facer.io.objset import canonical_part
    from facer.morph import MorphTarget
    from facer.skinning import Skin

    f = GltfFile(path)
    doc, raw = f.doc, f.raw
    unused: list[str] = []
    extras = raw.get("extras", {}).get("facer") if isinstance(raw.get("extras"), dict) else None
    if extras is not None and (not isinstance(extras, dict) or extras.get("version") != EXTRAS_VERSION):
        unused.append("extras.facer: expected version 1 of facer's rig data, got "
                      f"{extras.get('version') if isinstance(extras, dict) else extras!r}; "
                      "the rig is rebuilt from the file alone")
        extras = None
    if extras is not None:
        _check_schema(extras, EXTRAS, "extras.facer", f.error)
    required = raw.get("extensionsRequired") or []
    if not isinstance(required, list) or not all(isinstance(e, str) for e in required):
        raise f.error(f"extensionsRequired: expected an array of names, got {required!r:.60}")
    missing = [e for e in required if e not in READ_EXTENSIONS]
    if missing:
        raise f.error(f"extensionsRequired: {', '.join(missing)}: facer does not decode it "
                      f"(it reads {', '.join(sorted(READ_EXTENSIONS))}); decompress the file "
                      "first, e.g. `npx @gltf-transform/cli copy IN OUT`")
    for e in raw.get("extensionsUsed") or []:
        if isinstance(e, str) and e not in READ_EXTENSIONS and e not in required:
            unused.append(f"extension {e}: not read (optional in this file)")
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
    translated: set[int] = set()
    for a in raw.get("animations") or []:
        for ch in a.get("channels", []):
            t = ch.get("target", {})
            if t.get("path") in ("rotation", "translation") and t.get("node") in world:
                candidates.add(t["node"])
                if t["path"] == "translation":
                    translated.add(t["node"])
    rig = build_rig(f, scene, candidates, instances, unused, translated) if candidates else None
    skin_ok = bind_skins(f, rig, skins, used_skins, bool(candidates), unused)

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
                world_pos = _linear(pos, lin) + xf[:3, 3]
                scale_n = None
                if nrm is not None:
                    nw = _linear(nrm, nrm_mat)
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
                                    "deltas like the primitive's POSITION")
                        dp = _linear(dp, lin)
                    dn = None
                    if target.get("NORMAL") is not None:
                        if nrm is None:
                            raise f.error(f"{twhere}.NORMAL: the primitive has no NORMAL "
                                          "attribute for these deltas")
                        dn = f.rows(target["NORMAL"], f"{twhere}.NORMAL", n, 3,
                                    "deltas like the primitive's NORMAL")
                        dn = _linear(dn, nrm_mat) / scale_n[:, None]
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
                    rgb = texture_colors(f, tex, uv_all[local], f"materials[{prim.material}]")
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
        skeleton = skeleton_of(rig)
        if extras is not None:
            # facer's node translation is the offset plus the translation DOFs' defaults: its
            # translation keys are offsets from the joint's own offset (extras), not the node's
            own = {j.get("name"): j.get("offset") for j in extras.get("joints", [])}
            for j, name in enumerate(rig.names):
                if own.get(name) is not None and len(own[name]) == 3:
                    shift = skeleton.offsets[j] - np.asarray(own[name], dtype=np.float64)
                    rig.rest_v[j] = rig.rest_v[j] - np.linalg.solve(rig.tmap[j], shift)
        k = max(i[0].shape[1] for i in influences)
        jj = np.concatenate([np.pad(j, ((0, 0), (0, k - j.shape[1]))) for j, _ in influences])
        ww = np.concatenate([np.pad(w, ((0, 0), (0, k - w.shape[1]))) for _, w in influences])
        skin = Skin(jj, ww, np.array(rig.binds))
    animations = read_animations(f, mesh_names, instances, rig, extras, unused)
    name = ""
    if doc.scenes:
        scene_i = doc.scene if isinstance(doc.scene, int) else 0
        name = doc.scenes[scene_i].name or ""
    return GltfFace(all_points, all_normals, all_uv, all_tris, parts, materials,
                    tuple(targets), weights, tuple(animations), name or f.path.stem,
                    tuple(unused), skeleton, skin, channels, extras, vertex_colors)


def read_gltf_animations(path: PathArg) -> tuple[WeightsAnimation, ...]:
    """The animations of a glTF file (morph weights and joint rotations)."""
    return read_gltf(path).animations


