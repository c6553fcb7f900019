"""Writing a character to glTF 2.0: ``.glb`` (binary) or ``.gltf`` with its ``.bin`` beside it.

:func:`write_glb` is the one place facer writes glTF. What a consumer plays is what
:meth:`Character.evaluate <facer.character.Character.evaluate>` gives:

* **units**: glTF's unit is the metre, facer's the centimetre; every position, delta, joint
  offset and inverse-bind translation is multiplied by :data:`METRES_PER_UNIT` (0.01) on the way
  out (and divided on the way in, :mod:`facer.io.gltf.read`);
* **mesh**: one mesh, one primitive per non-empty part (``Mesh.parts``) sharing the vertex
  accessors, so a re-import has the same vertex order; ``TEXCOORD_0`` with ``v`` flipped to
  glTF's top-left origin; per-vertex channels (wrinkle, blush, ...) as application attributes
  ``_WRINKLE``, ``_BLUSH``, ... (SCALAR float);
* **targets**: every shape facer blends is a target of its own: the morph targets, then each
  in-between shape, then each combination corrective, named in ``mesh.extras.targetNames``.
  A shape that moves nothing and changes no channel is not written. A target's attributes are
  the ones it changes: ``POSITION`` (sparse when fewer than a third of the vertices move),
  ``NORMAL``, and channel deltas under the channel's attribute name. A target that changes
  only a channel gets ``POSITION`` (and ``NORMAL`` when other targets have normals) as an
  accessor without a buffer view, which the specification defines as zeros and which takes no
  bytes (three.js would otherwise read the base positions as deltas);
* **skeleton**: one node per joint (``translation`` = the offset plus the translation DOFs'
  defaults, ``rotation`` = the rest pose
  as a quaternion ``(x, y, z, w)`` of ``Rz · Ry · Rx``), a skin (joints in skeleton order,
  ``inverseBindMatrices``), ``JOINTS_0``/``WEIGHTS_0`` (and ``_1`` ... for more than four
  influences);
* **materials**: one per part, ``baseColorFactor`` = the colour facer renders the part with
  (``Mesh.materials``, else facer's palette, :func:`facer.render.shading.material_for`),
  ``roughnessFactor`` from its specular power (``r = sqrt(2 / (p + 2))``), metallic 0, opacity
  as alpha (``alphaMode`` BLEND below 1), and the part's ``texture`` image (PNG or JPEG) as
  ``baseColorTexture`` when the material names one;
* **animations**: one per clip, named after it. Clips are sampled at their fps (``t0 + i /
  fps``, the last time included; ``fps`` overrides) through the whole rig, and every channel
  shares that one time base: ``weights`` of the mesh node are the *effective* weights of every
  written target (in-betweens' hat functions, combination products: the activations facer
  computes), joint rotations are unit quaternions made continuous (no sign flips between keys),
  joints whose translation DOFs (``<joint>.tx|ty|tz``) move get node ``translation`` keys
  ``(offset + t) * 0.01``; all ``LINEAR``. The glTF mesh at every sample time is facer's frame at that time (to float32
  rounding). :class:`~facer.io.gltf.animation.WeightsAnimation` curves of morph targets on a
  face with no in-betweens or correctives are written exactly instead (``CUBICSPLINE``, ``LINEAR``
  or ``STEP`` on the union of their key times);
* **the rig** travels in the document's ``extras.facer``: DOFs with ranges and defaults,
  groups, expressions and bindings (:meth:`Rig.to_dict <facer.rig.Rig.to_dict>`), the AU map,
  landmarks, the part and channel names, which targets are in-betweens and correctives, and
  the joints' limits, so :func:`facer.io.gltf.load.load_gltf` rebuilds the same character.

The output follows the specification's rules the Khronos validator checks (POSITION min/max,
4-byte aligned views, the smallest index type, animation inputs with min/max, weights summing
to one, no sparse accessor without values) and is written atomically.
"""

from __future__ import annotations

import json
import math
import struct
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

import numpy as np

from facer.errors import FacerError, UnknownNameError
from facer.io.gltf.animation import WeightsAnimation
from facer.io.gltf.container import (ARRAY_BUFFER, CHUNK_BIN, CHUNK_JSON, COMPONENT_TYPES,
                                     ELEMENT_ARRAY_BUFFER, GLB_MAGIC, METRES_PER_UNIT,
                                     TRIANGLES)
from facer.io.gltf.extras import EXTRAS_VERSION, rig_extras
from facer.io.gltf.write_anim import AnimationWriter, quaternions

__all__ = ["write_glb", "write_gltf", "METRES_PER_UNIT", "channel_attribute", "EXTRAS_VERSION"]

PathArg = str | PathLike[str]


def channel_attribute(name: str) -> str:
    """The glTF application attribute of per-vertex channel ``name``: ``_WRINKLE``."""
    return "_" + "".join(c if c.isalnum() else "_" for c in name).upper()


class _Builder:
    """Binary buffer, buffer views and accessors of one glTF buffer, 4-byte aligned."""

    def __init__(self) -> None:
        self.blob = bytearray()
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def view(self, data: bytes, target: int | None = None, stride: int | None = None) -> int:
        self.blob += b"\0" * (-len(self.blob) % 4)
        view = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        if stride is not None:
            view["byteStride"] = stride
        self.blob += data
        self.views.append(view)
        return len(self.views) - 1

    def accessor(self, array: np.ndarray, kind: str, component: int, target: int | None = None,
                 bounds: bool = False, normalized: bool = False) -> int:
        dtype = np.dtype(COMPONENT_TYPES[component]).newbyteorder("<")
        arr = np.ascontiguousarray(array, dtype=dtype)
        flat = arr.reshape(len(arr), -1)
        stride = None
        if target == ARRAY_BUFFER and flat.shape[1] * dtype.itemsize % 4:
            # vertex attributes must be 4-byte aligned per element: pad each row
            width = flat.shape[1] * dtype.itemsize
            padded = np.zeros((len(arr), width + (-width % 4)), dtype=np.uint8)
            padded[:, :width] = flat.view(np.uint8).reshape(len(arr), width)
            data, stride = padded.tobytes(), padded.shape[1]
        else:
            data = arr.tobytes()
        acc = {"bufferView": self.view(data, target, stride), "componentType": component,
               "count": int(arr.shape[0]), "type": kind}
        if normalized:
            acc["normalized"] = True
        if bounds:
            acc["min"] = [_num(x) for x in flat.min(axis=0)]
            acc["max"] = [_num(x) for x in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def zeros(self, n: int, kind: str, bounds: bool) -> int:
        """An accessor of ``n`` zeros without a buffer view (no bytes)."""
        acc = {"componentType": 5126, "count": int(n), "type": kind}
        if bounds:
            width = {"SCALAR": 1, "VEC3": 3}[kind]
            acc["min"] = [0.0] * width
            acc["max"] = [0.0] * width
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def sparse(self, n: int, indices: np.ndarray, values: np.ndarray, kind: str,
               bounds: bool = False) -> int:
        """A sparse float accessor of ``n`` elements, zero but at ``indices`` (sorted, >= 1)."""
        itype = _index_type(n)
        idx = np.ascontiguousarray(indices, dtype=np.dtype(COMPONENT_TYPES[itype]).newbyteorder("<"))
        vals = np.ascontiguousarray(values, dtype="<f4").reshape(len(idx), -1)
        acc = {"componentType": 5126, "count": int(n), "type": kind,
               "sparse": {"count": int(len(idx)),
                          "indices": {"bufferView": self.view(idx.tobytes()),
                                      "componentType": itype},
                          "values": {"bufferView": self.view(vals.tobytes())}}}
        if bounds:
            lo, hi = vals.min(axis=0), vals.max(axis=0)
            if len(vals) < n:  # the implicit zeros count too
                lo, hi = np.minimum(lo, 0), np.maximum(hi, 0)
            acc["min"] = [_num(x) for x in lo]
            acc["max"] = [_num(x) for x in hi]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def deltas(self, n: int, indices: np.ndarray, values: np.ndarray, kind: str, sparse: bool,
               bounds: bool = False) -> int:
        """``n`` float deltas, ``values`` (k, ...) at ``indices`` and zero elsewhere, as a
        sparse or a dense accessor."""
        if sparse:
            return self.sparse(n, indices, values, kind, bounds)
        dense = np.zeros((n,) + values.shape[1:], dtype=np.float32)
        dense[indices] = values
        return self.accessor(dense, kind, 5126, ARRAY_BUFFER, bounds=bounds)


def _index_type(n: int) -> int:
    """The smallest unsigned component type that indexes ``n`` elements."""
    return 5121 if n <= 0xFF else 5123 if n <= 0xFFFF else 5125


def _num(x) -> float | int:
    return int(x) if isinstance(x, (np.integer, int)) else float(x)


def _palette(part: str, given: Mapping | None) -> dict:
    """glTF material of ``part``: the colour, roughness and opacity facer renders it with."""
    from facer.render.shading import material_for

    mat = material_for(part, given or {})
    rough = math.sqrt(2.0 / (mat.specular_power + 2.0))
    pbr = {"baseColorFactor": [float(c) for c in mat.color] + [float(mat.opacity)],
           "metallicFactor": 0.0, "roughnessFactor": round(min(max(rough, 0.0), 1.0), 6)}
    out = {"name": part, "pbrMetallicRoughness": pbr}
    if mat.opacity < 1.0:
        out["alphaMode"] = "BLEND"
    return out


def _shape_columns(morphs) -> list[tuple[int, object]]:
    """(activation column, MorphTarget) of every shape facer blends, in column order."""
    shapes = list(morphs.targets) + [ib.shape for ib in morphs.inbetweens] + \
        [c.shape for c in morphs.combinations]
    return list(enumerate(shapes))


def _moves(shape) -> bool:
    """Whether ``shape`` changes a position, a normal or a channel anywhere."""
    if not len(shape):
        return False
    if np.abs(shape.positions).max() > 0:
        return True
    if shape.normals is not None and np.abs(shape.normals).max() > 0:
        return True
    return any(np.abs(v).max() > 0 for v in shape.channels.values())


def _vertex_attributes(b: _Builder, character) -> tuple[dict[str, int], dict[str, str]]:
    """The vertex accessors every primitive shares, {attribute: accessor}: POSITION (n, 3)
    metres, NORMAL (n, 3), TEXCOORD_0 (n, 2) (v from the top), the channels' application
    attributes (n,), JOINTS_i / WEIGHTS_i (n, 4); and {channel: attribute name}."""
    mesh, morphs, skin = character.mesh, character.morphs, character.skin
    attributes = {
        "POSITION": b.accessor((mesh.points * METRES_PER_UNIT).astype(np.float32), "VEC3", 5126,
                               ARRAY_BUFFER, bounds=True),
        "NORMAL": b.accessor(morphs.base_normals.astype(np.float32), "VEC3", 5126, ARRAY_BUFFER),
    }
    if mesh.uv is not None:
        uv = np.column_stack([mesh.uv[:, 0], 1.0 - mesh.uv[:, 1]]).astype(np.float32)
        attributes["TEXCOORD_0"] = b.accessor(uv, "VEC2", 5126, ARRAY_BUFFER)
    channel_attrs = {c: channel_attribute(c) for c in morphs.channel_names}
    if len(set(channel_attrs.values())) != len(channel_attrs):
        raise FacerError(f"glTF export: channel names {list(channel_attrs)} give repeated "
                         "attribute names")
    for c, cname in enumerate(morphs.channel_names):
        attributes[channel_attrs[cname]] = b.accessor(
            morphs.base_channels[:, c].astype(np.float32), "SCALAR", 5126, ARRAY_BUFFER)
    if skin is not None:
        attributes.update(_skin_attributes(b, skin, len(character.skeleton)))
    return attributes, channel_attrs


def _skin_attributes(b: _Builder, skin, n_joints: int) -> dict[str, int]:
    """JOINTS_i / WEIGHTS_i accessors (n, 4) of ``skin``'s influences (n, k), four at a
    time: unused slots joint 0, weight 0; float32 weights renormalised to sum to one."""
    idx, w = skin.joint_indices, skin.weights
    k = idx.shape[1]
    sets = -(-k // 4)
    idx = np.pad(idx, ((0, 0), (0, 4 * sets - k)))
    w = np.pad(w, ((0, 0), (0, 4 * sets - k)))
    idx = np.where(w > 0, idx, 0)
    w32 = w.astype(np.float32)
    w32 /= w32.sum(axis=1, keepdims=True)
    jtype = 5121 if n_joints <= 0xFF else 5123
    out = {}
    for s in range(sets):
        out[f"JOINTS_{s}"] = b.accessor(idx[:, 4 * s:4 * s + 4], "VEC4", jtype, ARRAY_BUFFER)
        out[f"WEIGHTS_{s}"] = b.accessor(w32[:, 4 * s:4 * s + 4], "VEC4", 5126, ARRAY_BUFFER)
    return out


@dataclass
class _Targets:
    """The glTF targets of the mesh: ``targets`` [{attribute: accessor}]; ``columns``: the
    activation column of each (:func:`_shape_columns`); ``names`` of each; ``skipped``: the
    names of the shapes that move nothing (not written)."""

    targets: list[dict] = field(default_factory=list)
    columns: list[int] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)


def _targets(b: _Builder, morphs, n: int, channel_attrs: dict[str, str],
             sparse: bool | None) -> _Targets:
    """Every shape facer blends that moves something, as a glTF target over ``n`` vertices
    (``sparse``: None decides per shape, sparse when it moves fewer than a third of them)."""
    out = _Targets()
    shapes = _shape_columns(morphs)
    any_normals = any(s.normals is not None and len(s) and np.abs(s.normals).max() > 0
                      for _, s in shapes)
    zeros: dict[str, int] = {}  # attribute -> the one accessor of zeros it shares
    for column, shape in shapes:
        if not _moves(shape):
            out.skipped.append(shape.name)
            continue
        use_sparse = (3 * len(shape) < n) if sparse is None else sparse
        out.targets.append(_target(b, shape, n, channel_attrs, use_sparse, any_normals, zeros))
        out.columns.append(column)
        out.names.append(shape.name)
    return out


def _target(b: _Builder, shape, n: int, channel_attrs: dict[str, str], use_sparse: bool,
            any_normals: bool, zeros: dict[str, int]) -> dict[str, int]:
    """{attribute: accessor} of one target: POSITION deltas (metres), NORMAL deltas, channel
    deltas, each where the shape changes it; POSITION (and NORMAL when any target has
    normals) as an accessor of zeros without bytes where it does not."""
    entry = {}
    if np.abs(shape.positions).max() > 0:
        entry["POSITION"] = b.deltas(n, shape.indices, shape.positions * METRES_PER_UNIT,
                                     "VEC3", use_sparse, bounds=True)
    else:
        if "POSITION" not in zeros:
            zeros["POSITION"] = b.zeros(n, "VEC3", bounds=True)
        entry["POSITION"] = zeros["POSITION"]
    if shape.normals is not None and np.abs(shape.normals).max() > 0:
        entry["NORMAL"] = b.deltas(n, shape.indices, shape.normals, "VEC3", use_sparse)
    elif any_normals:
        if "NORMAL" not in zeros:
            zeros["NORMAL"] = b.zeros(n, "VEC3", bounds=False)
        entry["NORMAL"] = zeros["NORMAL"]
    for cname, values in shape.channels.items():
        if np.abs(values).max() > 0:
            entry[channel_attrs[cname]] = b.deltas(n, shape.indices, values, "SCALAR",
                                                   use_sparse)
    return entry


def _export_materials(mesh, materials: Mapping[str, Mapping] | None) -> dict[str, dict]:
    """{part: material keys}: ``Mesh.materials`` with the export's ``materials`` over them
    (an unknown part is an error)."""
    given_materials = dict(mesh.materials)
    if materials:
        for part, keys in materials.items():
            if part not in mesh.parts:
                raise UnknownNameError("mesh part", [part], mesh.parts, "glTF export materials")
            given_materials[part] = {**given_materials.get(part, {}), **keys}
    return given_materials


@dataclass
class _Surfaces:
    """One primitive per non-empty part with its material, and the textures they use."""

    materials: list[dict] = field(default_factory=list)
    primitives: list[dict] = field(default_factory=list)
    textures: list[dict] = field(default_factory=list)
    images: list[dict] = field(default_factory=list)


def _surfaces(b: _Builder, mesh, attributes: dict[str, int], targets: list[dict],
              given_materials: dict[str, dict]) -> _Surfaces:
    """A primitive (its triangles as indices, the shared ``attributes`` and ``targets``) and a
    material (:func:`_palette`, the part's texture embedded) for every non-empty part."""
    out = _Surfaces()
    itype = _index_type(mesh.n_vertices)
    for part, tri_index in mesh.parts.items():
        tri = mesh.triangles[tri_index]
        if not len(tri):
            continue
        given = given_materials.get(part, {})
        material = _palette(part, {k: v for k, v in given.items() if k != "texture"})
        texture = given.get("texture")
        if texture is not None and mesh.uv is not None:
            _embed_texture(b, out, part, texture, material)
        out.materials.append(material)
        prim = {"attributes": dict(attributes), "mode": TRIANGLES,
                "material": len(out.materials) - 1,
                "indices": b.accessor(tri.reshape(-1, 1), "SCALAR", itype,
                                      ELEMENT_ARRAY_BUFFER)}
        if targets:
            prim["targets"] = targets
        out.primitives.append(prim)
    return out


def _embed_texture(b: _Builder, out: _Surfaces, part: str, texture, material: dict) -> None:
    """Embed image file ``texture`` (PNG or JPEG) as ``material``'s base-colour texture (its
    colour factor then white: the image carries the colour)."""
    data = Path(texture).read_bytes()
    mime = "image/png" if data[:8] == b"\x89PNG\r\n\x1a\n" else (
        "image/jpeg" if data[:3] == b"\xff\xd8\xff" else None)
    if mime is None:
        raise FacerError(f"material {part!r} texture {texture}: expected a PNG or JPEG image "
                         "for glTF")
    out.images.append({"bufferView": b.view(data), "mimeType": mime})
    out.textures.append({"source": len(out.images) - 1})
    material["pbrMetallicRoughness"]["baseColorTexture"] = {"index": len(out.textures) - 1}
    material["pbrMetallicRoughness"]["baseColorFactor"][:3] = [1.0, 1.0, 1.0]


@dataclass
class _Nodes:
    """The scene's nodes: the mesh node (0), then one per joint from ``first_joint``;
    ``roots``: the scene's root nodes; ``skins``: the skin (none without a skeleton);
    ``rest_angles``: (J, 3) the joints' rest angles, or None."""

    nodes: list[dict]
    roots: list[int]
    skins: list[dict]
    first_joint: int
    rest_angles: np.ndarray | None


def _nodes_and_skin(b: _Builder, character, rest_values: np.ndarray) -> _Nodes:
    """The mesh node, and for a skeleton one node per joint at its rest pose (translation:
    the offset plus the translation DOFs' defaults, metres; rotation: a quaternion) with the
    skin (inverse binds in metres); ``rest_values``: (1, D) the rig's rest DOF values."""
    skeleton, skin, rig = character.skeleton, character.skin, character.rig
    nodes = [{"name": character.name, "mesh": 0}]
    out = _Nodes(nodes, [0], [], len(nodes), None)
    if skeleton is None:
        return out
    rest_angles = rig.joint_angles(rest_values, skeleton.names, base=skeleton.pose)[0]
    out.rest_angles = rest_angles
    rest_q = quaternions(rest_angles)
    rest_moves = rig.joint_translations(rest_values, skeleton.names)
    rest_at = skeleton.offsets + (0.0 if rest_moves is None else rest_moves[0])
    first = out.first_joint
    for j, name in enumerate(skeleton.names):
        node = {"name": name}
        if np.any(rest_at[j]):   # the offset plus the translation DOFs' defaults
            node["translation"] = [float(x) for x in rest_at[j] * METRES_PER_UNIT]
        if np.any(rest_angles[j]):
            node["rotation"] = [float(x) for x in rest_q[j]]
        nodes.append(node)
    for j, p in enumerate(skeleton.parents):
        if p < 0:
            out.roots.append(first + j)
        else:
            nodes[first + p].setdefault("children", []).append(first + j)
    ibm = skin.inverse_binds.copy()
    ibm[:, :3, 3] *= METRES_PER_UNIT
    ibm_acc = b.accessor(ibm.transpose(0, 2, 1).reshape(len(ibm), 16).astype(np.float32),
                         "MAT4", 5126)
    out.skins.append({"joints": list(range(first, first + len(skeleton))),
                      "inverseBindMatrices": ibm_acc, "skeleton": first, "name": "skeleton"})
    nodes[0]["skin"] = 0
    return out


def write_glb(path: PathArg, character, animations: Iterable = (), *, fps: float | None = None,
              sparse: bool | None = None, materials: Mapping[str, Mapping] | None = None,
              progress: Callable[[int], None] | None = None) -> dict:
    """Write ``character`` and its animations to ``path`` (``.glb``, or ``.gltf`` + ``.bin``).

    animations : :class:`~facer.clip.Clip` objects (sampled through the rig at their fps, or
        ``fps``), :class:`~facer.io.gltf.animation.WeightsAnimation` objects, or
        ``{animation name: {target name: Channel}}`` (see the module docstring).
    fps : sampling rate of clips (default: each clip's own), and of curves no glTF sampler
        represents exactly.
    sparse : target deltas as sparse accessors: None decides per target (sparse when fewer
        than a third of the vertices move), True/False forces it.
    materials : ``{part: material keys}`` overriding ``Mesh.materials`` for the export.
    progress : called with the number of frames sampled, as clips are sampled.

    Returns a summary: ``{"targets", "skipped_targets", "animations": [{name, frames,
    channels}], "bytes"}``. Written atomically.
    """
    path = Path(path)
    if isinstance(animations, Mapping):
        animations = [WeightsAnimation(k, dict(v)) for k, v in animations.items()]
    if path.suffix.lower() not in (".glb", ".gltf"):
        raise FacerError(f"glTF output {path}: expected a name ending in .glb or .gltf, got "
                         f"{path.suffix or 'no suffix'!r}")
    mesh, morphs = character.mesh, character.morphs
    b = _Builder()
    attributes, channel_attrs = _vertex_attributes(b, character)
    targets = _targets(b, morphs, mesh.n_vertices, channel_attrs, sparse)
    surfaces = _surfaces(b, mesh, attributes, targets.targets,
                         _export_materials(mesh, materials))
    rest_values = character.pose_values()
    rest_act = morphs.activations(character.rig.morph_weights(rest_values, morphs.names))
    gl_mesh = {"name": character.name, "primitives": surfaces.primitives}
    if targets.targets:
        gl_mesh["weights"] = [float(x) for x in rest_act[0, targets.columns]]
        gl_mesh["extras"] = {"targetNames": targets.names}
    nodes = _nodes_and_skin(b, character, rest_values)
    anims = AnimationWriter(b, character, targets.columns, rest_act, nodes.rest_angles,
                            nodes.first_joint, fps, progress, path)
    for anim in animations:
        anims.add(anim)
    doc = _document(b, character, nodes, gl_mesh, surfaces, anims.animations, channel_attrs)
    size = _save(path, doc, bytes(b.blob))
    return {"targets": targets.names, "skipped_targets": targets.skipped,
            "animations": anims.summary, "bytes": size}


def _document(b: _Builder, character, nodes: _Nodes, gl_mesh: dict, surfaces: _Surfaces,
              animations: list[dict], channel_attrs: dict[str, str]) -> dict:
    """The glTF JSON document (the buffer padded to 4 bytes; no buffer when it is empty),
    facer's rig in ``extras.facer``."""
    from facer import __version__

    b.blob += b"\0" * (-len(b.blob) % 4)
    doc: dict = {
        "asset": {"version": "2.0", "generator": f"facer {__version__}"},
        "scene": 0,
        "scenes": [{"name": character.name, "nodes": nodes.roots}],
        "nodes": nodes.nodes,
        "meshes": [gl_mesh],
        "materials": surfaces.materials,
        "accessors": b.accessors,
        "bufferViews": b.views,
        "buffers": [{"byteLength": len(b.blob)}],
        "extras": {"facer": rig_extras(character, channel_attrs)},
    }
    if nodes.skins:
        doc["skins"] = nodes.skins
    if animations:
        doc["animations"] = animations
    if surfaces.images:
        doc["images"] = surfaces.images
        doc["textures"] = surfaces.textures
    if not b.blob:
        del doc["buffers"]
    return doc


def write_gltf(path: PathArg, character, animations: Iterable = (), **kw) -> dict:
    """:func:`write_glb` under the other name (the suffix of ``path`` picks the container)."""
    return write_glb(path, character, animations, **kw)


def _save(path: Path, doc: dict, blob: bytes) -> int:
    """Write the GLB container (12-byte header, JSON chunk padded with spaces, BIN chunk
    padded with zeros), or the ``.gltf`` JSON and its ``.bin``; returns the bytes written."""
    from facer.io.atomic import atomic_write_bytes

    if path.suffix.lower() == ".gltf":
        if blob:
            bin_name = path.with_suffix(".bin").name
            doc["buffers"][0]["uri"] = bin_name
            atomic_write_bytes(path.with_suffix(".bin"), blob)
        text = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode("utf-8")
        atomic_write_bytes(path, text)
        return len(text) + len(blob)
    text = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode("utf-8")
    text += b" " * (-len(text) % 4)
    chunks = struct.pack("<II", len(text), CHUNK_JSON) + text
    if blob:
        chunks += struct.pack("<II", len(blob), CHUNK_BIN) + blob
    data = struct.pack("<4sII", GLB_MAGIC, 2, 12 + len(chunks)) + chunks
    atomic_write_bytes(path, data)
    return len(data)
