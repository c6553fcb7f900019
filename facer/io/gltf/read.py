"""Reading glTF 2.0 faces: meshes, parts and materials, morph targets, skins, animations.

:func:`read_gltf` takes a file in steps: facer's ``extras`` and the required extensions; the
scene's mesh nodes and world matrices (:mod:`~facer.io.gltf.scene`); each mesh's target names;
the skeleton the skins and node animations imply (:mod:`~facer.io.gltf.joints`); every
primitive's vertices, triangles, parts, materials, targets and skin influences merged into
one mesh (:mod:`~facer.io.gltf.meshes`); the skeleton and skin; the animations
(:mod:`~facer.io.gltf.read_anim`). The result is a :class:`GltfFace`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from os import PathLike

import numpy as np

from facer.io.gltf.animation import WeightsAnimation
from facer.io.gltf.container import GltfFile, GltfWarning, _check_schema
from facer.io.gltf.extras import EXTRAS, EXTRAS_VERSION
from facer.io.gltf.joints import bind_skins, build_rig, skeleton_of
from facer.io.gltf.meshes import MeshMerge
from facer.io.gltf.read_anim import read_animations
from facer.io.gltf.scene import default_scene, mesh_instances, scene_nodes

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


def _facer_extras(f: GltfFile, unused: list[str]) -> dict | None:
    """The document's ``extras.facer`` block when it is version 1 (checked against
    :data:`~facer.io.gltf.extras.EXTRAS`), else None (another version is noted in ``unused``)."""
    raw = f.raw
    extras = raw.get("extras", {}).get("facer") if isinstance(raw.get("extras"), dict) else None
    if extras is not None and (not isinstance(extras, dict)
                               or extras.get("version") != EXTRAS_VERSION):
        unused.append("extras.facer: expected version 1 of facer's rig data, got "
                      f"{extras.get('version') if isinstance(extras, dict) else extras!r}; "
                      "the rig is rebuilt from the file alone")
        extras = None
    if extras is not None:
        _check_schema(extras, EXTRAS, "extras.facer", f.error)
    return extras


def _check_extensions(f: GltfFile, unused: list[str]) -> None:
    """Refuse a file that requires an extension facer does not decode; note the optional
    extensions it uses and facer does not read."""
    raw = f.raw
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


def _target_names(m: int, count: int, f: GltfFile) -> list[str] | None:
    """The ``count`` target names of mesh ``m`` from ``extras.targetNames`` (the mesh's, else
    its first primitive's), or None (with a warning when they are unusable)."""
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
                      f"{names!r}; targets are numbered instead", GltfWarning, stacklevel=4)
        return None
    if len(set(names)) != len(names):
        warnings.warn(f"{f.path}: meshes[{m}].extras.targetNames repeats names; targets are "
                      "numbered instead", GltfWarning, stacklevel=4)
        return None
    return list(names)


def _mesh_target_names(f: GltfFile, instances: list[int]) -> dict[int, list[str]]:
    """{mesh: its target names} for the meshes the ``instances`` place: the file's names, else
    ``target<k>`` (one mesh without names) or ``<mesh name>_target<k>``."""
    doc = f.doc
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
        mesh_names[m] = _target_names(m, count, f) if count else []
        if mesh_names[m] is None:
            unnamed_meshes.append(m)
    for m in unnamed_meshes:
        count = len(doc.meshes[m].primitives[0].targets)
        label = doc.meshes[m].name or f"mesh{m}"
        mesh_names[m] = [f"target{k}" if len(unnamed_meshes) == 1 else f"{label}_target{k}"
                         for k in range(count)]
    return mesh_names


def _rig(f: GltfFile, scene, instances: list[int], unused: list[str]):
    """The skeleton the file implies: the joints of the skins the ``instances`` use and the
    nodes animations rotate or translate, with their ancestors (:func:`build_rig`), bound by
    the skins (:func:`bind_skins`). Returns (rig or None, {skin: usable})."""
    doc, raw = f.doc, f.raw
    in_scene = {i for i, _, _ in scene}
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
            if j not in in_scene:
                raise f.error(f"skins[{s}].joints[{k}]: node {j} is not in the scene")
            candidates.add(j)
    translated: set[int] = set()
    for a in raw.get("animations") or []:
        for ch in a.get("channels", []):
            t = ch.get("target", {})
            if t.get("path") in ("rotation", "translation") and t.get("node") in in_scene:
                candidates.add(t["node"])
                if t["path"] == "translation":
                    translated.add(t["node"])
    rig = build_rig(f, scene, candidates, instances, unused, translated) if candidates else None
    return rig, bind_skins(f, rig, skins, used_skins, bool(candidates), unused)


def _skeleton_and_skin(rig, extras: dict | None, influences: list[tuple[np.ndarray, np.ndarray]]):
    """(:class:`~facer.skeleton.Skeleton`, :class:`~facer.skinning.Skin`) of ``rig`` with the
    merged vertices' ``influences`` (per chunk: joints (n, k), weights (n, k), padded to the
    widest k), or (None, None). For a facer file, the joints' rest translations are set back
    to its offsets (``extras.facer.joints``), as its translation keys are offsets from them."""
    from facer.skinning import Skin

    if rig is None:
        return None, None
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
    return skeleton, Skin(jj, ww, np.array(rig.binds))


def read_gltf(path: PathArg, tol: float = 0.0) -> GltfFace:
    """Read a ``.glb`` / ``.gltf`` file into a :class:`GltfFace` (see the module docstring).

    ``tol``: target deltas whose components are all at or below it (centimetres) are left out
    of the sparse targets (0 keeps every non-zero delta).
    """
    f = GltfFile(path)
    unused: list[str] = []
    extras = _facer_extras(f, unused)
    _check_extensions(f, unused)
    scene = scene_nodes(f)
    instances = mesh_instances(f, scene)
    mesh_names = _mesh_target_names(f, instances)
    rig, skin_ok = _rig(f, scene, instances, unused)
    merge = MeshMerge(f, scene, rig, skin_ok, mesh_names, extras, unused)
    for node_index in instances:
        merge.add_instance(node_index)
    mesh = merge.finish(tol)  # GltfFace fields
    # the skeleton before the animations: a facer file's translation keys are read against
    # the rest translations _skeleton_and_skin sets
    skeleton, skin = _skeleton_and_skin(rig, extras, merge.influences)
    animations = read_animations(f, mesh_names, instances, rig, extras, unused)
    name = (f.doc.scenes[default_scene(f)].name or "") if f.doc.scenes else ""
    return GltfFace(**mesh, animations=tuple(animations), name=name or f.path.stem,
                    skipped=tuple(unused), skeleton=skeleton, skin=skin, extras=extras)


def read_gltf_animations(path: PathArg) -> tuple[WeightsAnimation, ...]:
    """The animations of a glTF file (morph weights and joint rotations)."""
    return read_gltf(path).animations


