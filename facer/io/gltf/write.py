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
  the joints' limits, so :func:`facer.io.gltf.read.load_gltf` rebuilds the same character.

The output follows the specification's rules the Khronos validator checks (POSITION min/max,
4-byte aligned views, the smallest index type, animation inputs with min/max, weights summing
to one, no sparse accessor without values) and is written atomically.
"""

from __future__ import annotations

import json
import math
import struct
import warnings
from collections.abc import Callable, Iterable, Mapping
from os import PathLike
from pathlib import Path

import numpy as np

from facer.errors import FacerError, UnknownNameError
from facer.io.gltf.animation import WeightsAnimation, clip_times, sampler_curves
from facer.io.gltf.extras import EXTRAS_VERSION
from facer.io.gltf.container import (ARRAY_BUFFER, CHUNK_BIN, CHUNK_JSON, COMPONENT_TYPES,
                                     ELEMENT_ARRAY_BUFFER, GLB_MAGIC, TRIANGLES, GltfWarning)

__all__ = ["write_glb", "write_gltf", "METRES_PER_UNIT", "channel_attribute", "EXTRAS_VERSION"]

PathArg = str | PathLike[str]

#: glTF metres per facer centimetre.
METRES_PER_UNIT = 0.01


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
        itype = 5121 if n <= 0xFF else 5123 if n <= 0xFFFF else 5125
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
        if sparse:
            return self.sparse(n, indices, values, kind, bounds)
        dense = np.zeros((n,) + values.shape[1:], dtype=np.float32)
        dense[indices] = values
        return self.accessor(dense, kind, 5126, ARRAY_BUFFER, bounds=bounds)


def _num(x) -> float | int:
    return int(x) if isinstance(x, (np.integer, int)) else float(x)


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _quaternions(angles: np.ndarray) -> np.ndarray:
    """(T, 3) Euler angles (x, y, z), L = Rz Ry Rx -> (T, 4) unit quaternions (x, y, z, w),
    signs chosen so consecutive keys have a non-negative dot product (no flips)."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_euler("ZYX", np.asarray(angles)[:, ::-1]).as_quat()
    if len(q) > 1:
        dots = np.einsum("ij,ij->i", q[1:], q[:-1])
        flips = np.concatenate([[1.0], np.cumprod(np.where(dots < 0, -1.0, 1.0))])
        q = q * flips[:, None]
    return q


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


_DROP = object()


def _json_safe(value):
    """Material settings that JSON can carry (paths as strings, arrays dropped)."""
    if isinstance(value, (str, bool, int, float)) or value is None:
        return value if not isinstance(value, float) or math.isfinite(value) else None
    if isinstance(value, (list, tuple)):
        items = [_json_safe(v) for v in value]
        return items if all(i is not _DROP for i in items) else _DROP
    if isinstance(value, PathLike):
        return str(value)
    return _DROP


def _rig_extras(character, channel_attrs: dict[str, str]) -> dict:
    from facer import __version__

    mesh = character.mesh
    morphs = character.morphs
    extras: dict = {
        "version": EXTRAS_VERSION,
        "generator": f"facer {__version__}",
        "unit": "metre",
        "name": character.name,
        "rig": character.rig.to_dict(),
        "targets": list(morphs.names),
        "inbetweens": [{"target": ib.target, "weight": float(ib.weight), "shape": ib.shape.name}
                       for ib in morphs.inbetweens],
        "combinations": [{"name": c.name, "drivers": list(c.drivers), "mode": c.mode}
                         for c in morphs.combinations],
        "channels": channel_attrs,
        "parts": list(mesh.parts),
        "landmarks": {k: int(v) for k, v in character.landmarks.items()},
    }
    materials = {}
    for part, given in mesh.materials.items():
        clean = {k: _json_safe(v) for k, v in given.items()}
        clean = {k: v for k, v in clean.items() if v is not _DROP}
        if clean:
            materials[part] = clean
    if materials:
        extras["materials"] = materials
    if character.au_map is not None:
        au = character.au_map
        extras["au_map"] = {"name": au.name, "description": au.description,
                            "entries": {k: dict(v) for k, v in au.entries.items()}}
    identity = getattr(character, "identity", None)
    if identity is not None:  # who the built-in face is (facer.identity)
        extras["identity"] = {"name": identity.name, "values": dict(identity.values)}
    if character.skeleton is not None:
        sk = character.skeleton
        def ranges(limits):
            return [[_finite_or_none(a), _finite_or_none(b)] for a, b in limits]

        extras["joints"] = [{"name": n, "limits": ranges(sk.limits[j]),
                             "translation_limits": ranges(sk.translation_limits[j]),
                             "offset": [float(x) for x in sk.offsets[j]]}
                            for j, n in enumerate(sk.names)]
    return extras


def _shape_columns(morphs) -> list[tuple[int, object]]:
    """(activation column, MorphTarget) of every shape facer blends, in column order."""
    shapes = list(morphs.targets) + [ib.shape for ib in morphs.inbetweens] + \
        [c.shape for c in morphs.combinations]
    return list(enumerate(shapes))


def _moves(shape) -> bool:
    if not len(shape):
        return False
    if np.abs(shape.positions).max() > 0:
        return True
    if shape.normals is not None and np.abs(shape.normals).max() > 0:
        return True
    return any(np.abs(v).max() > 0 for v in shape.channels.values())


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
    from facer import __version__
    from facer.channel import Channel
    from facer.clip import Clip

    path = Path(path)
    if isinstance(animations, Mapping):
        animations = [WeightsAnimation(k, dict(v)) for k, v in animations.items()]
    suffix = path.suffix.lower()
    if suffix not in (".glb", ".gltf"):
        raise FacerError(f"glTF output {path}: expected a name ending in .glb or .gltf, got "
                         f"{path.suffix or 'no suffix'!r}")
    mesh = character.mesh
    morphs = character.morphs
    skeleton, skin = character.skeleton, character.skin
    unit = METRES_PER_UNIT
    n = mesh.n_vertices
    b = _Builder()

    # -- vertices ---------------------------------------------------------------------------
    attributes = {
        "POSITION": b.accessor((mesh.points * unit).astype(np.float32), "VEC3", 5126,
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
        idx, w = skin.joint_indices, skin.weights
        k = idx.shape[1]
        sets = -(-k // 4)
        idx = np.pad(idx, ((0, 0), (0, 4 * sets - k)))
        w = np.pad(w, ((0, 0), (0, 4 * sets - k)))
        idx = np.where(w > 0, idx, 0)
        w32 = w.astype(np.float32)
        w32 /= w32.sum(axis=1, keepdims=True)
        jtype = 5121 if len(skeleton) <= 0xFF else 5123
        for s in range(sets):
            attributes[f"JOINTS_{s}"] = b.accessor(idx[:, 4 * s:4 * s + 4], "VEC4", jtype,
                                                   ARRAY_BUFFER)
            attributes[f"WEIGHTS_{s}"] = b.accessor(w32[:, 4 * s:4 * s + 4], "VEC4", 5126,
                                                    ARRAY_BUFFER)

    # -- targets ----------------------------------------------------------------------------
    written: list[int] = []
    target_names: list[str] = []
    skipped: list[str] = []
    gl_targets: list[dict] = []
    shapes = _shape_columns(morphs)
    any_normals = any(s.normals is not None and len(s) and np.abs(s.normals).max() > 0
                      for _, s in shapes)
    zero_pos = zero_nrm = None
    for column, shape in shapes:
        if not _moves(shape):
            skipped.append(shape.name)
            continue
        use_sparse = (3 * len(shape) < n) if sparse is None else sparse
        entry = {}
        if np.abs(shape.positions).max() > 0:
            entry["POSITION"] = b.deltas(n, shape.indices, shape.positions * unit, "VEC3",
                                         use_sparse, bounds=True)
        else:
            if zero_pos is None:
                zero_pos = b.zeros(n, "VEC3", bounds=True)
            entry["POSITION"] = zero_pos
        if shape.normals is not None and np.abs(shape.normals).max() > 0:
            entry["NORMAL"] = b.deltas(n, shape.indices, shape.normals, "VEC3", use_sparse)
        elif any_normals:
            if zero_nrm is None:
                zero_nrm = b.zeros(n, "VEC3", bounds=False)
            entry["NORMAL"] = zero_nrm
        for cname, values in shape.channels.items():
            if np.abs(values).max() > 0:
                entry[channel_attrs[cname]] = b.deltas(n, shape.indices, values, "SCALAR",
                                                       use_sparse)
        gl_targets.append(entry)
        written.append(column)
        target_names.append(shape.name)

    # -- materials and primitives -------------------------------------------------------------
    given_materials = dict(mesh.materials)
    if materials:
        for part, keys in materials.items():
            if part not in mesh.parts:
                raise UnknownNameError("mesh part", [part], mesh.parts, "glTF export materials")
            given_materials[part] = {**given_materials.get(part, {}), **keys}
    itype = 5121 if n <= 0xFF else 5123 if n <= 0xFFFF else 5125
    gl_materials, primitives, textures, images = [], [], [], []
    for part, tri_index in mesh.parts.items():
        tri = mesh.triangles[tri_index]
        if not len(tri):
            continue
        given = given_materials.get(part, {})
        material = _palette(part, {k: v for k, v in given.items() if k != "texture"})
        texture = given.get("texture")
        if texture is not None and mesh.uv is not None:
            data = Path(texture).read_bytes()
            mime = "image/png" if data[:8] == b"\x89PNG\r\n\x1a\n" else (
                "image/jpeg" if data[:3] == b"\xff\xd8\xff" else None)
            if mime is None:
                raise FacerError(f"material {part!r} texture {texture}: expected a PNG or JPEG "
                                 "image for glTF")
            images.append({"bufferView": b.view(data), "mimeType": mime})
            textures.append({"source": len(images) - 1})
            material["pbrMetallicRoughness"]["baseColorTexture"] = {"index": len(textures) - 1}
            material["pbrMetallicRoughness"]["baseColorFactor"][:3] = [1.0, 1.0, 1.0]
        gl_materials.append(material)
        prim = {"attributes": dict(attributes), "mode": TRIANGLES,
                "material": len(gl_materials) - 1,
                "indices": b.accessor(tri.reshape(-1, 1), "SCALAR", itype,
                                      ELEMENT_ARRAY_BUFFER)}
        if gl_targets:
            prim["targets"] = gl_targets
        primitives.append(prim)

    # -- nodes, skin ---------------------------------------------------------------------------
    rest_values = character.pose_values()
    rest_act = morphs.activations(character.rig.morph_weights(rest_values, morphs.names))
    gl_mesh = {"name": character.name, "primitives": primitives}
    if gl_targets:
        gl_mesh["weights"] = [float(x) for x in rest_act[0, written]]
        gl_mesh["extras"] = {"targetNames": target_names}
    nodes = [{"name": character.name, "mesh": 0}]
    scene_nodes = [0]
    skins = []
    if skeleton is not None:
        rest_angles = character.rig.joint_angles(rest_values, skeleton.names,
                                                 base=skeleton.pose)[0]
        rest_q = _quaternions(rest_angles)
        rest_moves = character.rig.joint_translations(rest_values, skeleton.names)
        rest_at = skeleton.offsets + (0.0 if rest_moves is None else rest_moves[0])
        first = len(nodes)
        for j, name in enumerate(skeleton.names):
            node = {"name": name}
            if np.any(rest_at[j]):   # the offset plus the translation DOFs' defaults
                node["translation"] = [float(x) for x in rest_at[j] * unit]
            if np.any(rest_angles[j]):
                node["rotation"] = [float(x) for x in rest_q[j]]
            nodes.append(node)
        for j, p in enumerate(skeleton.parents):
            if p < 0:
                scene_nodes.append(first + j)
            else:
                nodes[first + p].setdefault("children", []).append(first + j)
        ibm = skin.inverse_binds.copy()
        ibm[:, :3, 3] *= unit
        ibm_acc = b.accessor(ibm.transpose(0, 2, 1).reshape(len(ibm), 16).astype(np.float32),
                             "MAT4", 5126)
        skins.append({"joints": list(range(first, first + len(skeleton))),
                      "inverseBindMatrices": ibm_acc, "skeleton": first, "name": "skeleton"})
        nodes[0]["skin"] = 0

    # -- animations ----------------------------------------------------------------------------
    has_shapes = bool(morphs.inbetweens or morphs.combinations)
    gl_anims, summary = [], []
    done = 0
    for anim in animations:
        if isinstance(anim, Mapping):
            raise FacerError("glTF export: pass animations as a list (clips or "
                             "WeightsAnimation), or a mapping of name -> channels as the whole "
                             "argument")
        exact = (isinstance(anim, WeightsAnimation) and not has_shapes
                 and all(k in morphs.names for k in anim.channels))
        if isinstance(anim, WeightsAnimation) and not exact:
            unknown = [k for k in anim.channels if k not in character.dofs]
            if unknown:
                raise UnknownNameError("morph target", unknown, character.dofs.names,
                                       f"animation {anim.name!r}")
            anim = anim.to_clip(fps or 30.0)
        if exact:
            if not written:
                continue
            rest = dict(zip(morphs.names, rest_act[0]))
            chans = [anim.channels.get(morphs.names[c]) or
                     Channel((), default=float(rest[morphs.names[c]]), name=morphs.names[c])
                     for c in written]
            interp, times, output = sampler_curves(chans, fps or 60.0, anim.name)
            inp = b.accessor(times.astype(np.float32).reshape(-1, 1), "SCALAR", 5126, bounds=True)
            out = b.accessor(output.astype(np.float32).reshape(-1, 1), "SCALAR", 5126)
            gl_anims.append({"name": anim.name,
                             "samplers": [{"input": inp, "output": out, "interpolation": interp}],
                             "channels": [{"sampler": 0, "target": {"node": 0,
                                                                    "path": "weights"}}]})
            summary.append({"name": anim.name, "frames": int(len(times)), "channels": 1})
            continue
        if not isinstance(anim, Clip):
            raise FacerError(f"glTF export: expected clips or WeightsAnimation objects, got "
                             f"{type(anim).__name__}")
        times = clip_times(anim, fps)
        pose = anim.evaluate(times, character)
        resolved = character.pose_values(pose)
        samplers, channels = [], []
        inp = b.accessor(times.astype(np.float32).reshape(-1, 1), "SCALAR", 5126, bounds=True)
        if written:
            act = morphs.activations(character.rig.morph_weights(resolved, morphs.names))
            out = b.accessor(act[:, written].astype(np.float32).reshape(-1, 1), "SCALAR", 5126)
            samplers.append({"input": inp, "output": out, "interpolation": "LINEAR"})
            channels.append({"sampler": 0, "target": {"node": 0, "path": "weights"}})
        if skeleton is not None:
            angles = character.rig.joint_angles(resolved, skeleton.names, base=skeleton.pose)
            moves = character.rig.joint_translations(resolved, skeleton.names)
            for j in range(len(skeleton)):
                if not np.array_equal(angles[:, j],
                                      np.broadcast_to(rest_angles[j], angles[:, j].shape)):
                    q = _quaternions(angles[:, j]).astype(np.float32)
                    q /= np.linalg.norm(q, axis=1, keepdims=True)
                    out = b.accessor(q, "VEC4", 5126)
                    samplers.append({"input": inp, "output": out, "interpolation": "LINEAR"})
                    channels.append({"sampler": len(samplers) - 1,
                                     "target": {"node": first + j, "path": "rotation"}})
                if moves is not None and np.any(moves[:, j]):
                    # the node's translation: the joint offset plus the translation DOFs
                    v = ((skeleton.offsets[j] + moves[:, j]) * unit).astype(np.float32)
                    out = b.accessor(v, "VEC3", 5126)
                    samplers.append({"input": inp, "output": out, "interpolation": "LINEAR"})
                    channels.append({"sampler": len(samplers) - 1,
                                     "target": {"node": first + j, "path": "translation"}})
        done += len(times)
        if progress is not None:
            progress(done)
        name = anim.name or f"clip{len(gl_anims)}"
        if channels:
            gl_anims.append({"name": name, "samplers": samplers, "channels": channels})
        else:
            b.accessors.pop()  # the unused input
            b.views.pop()
            warnings.warn(f"{path}: clip {name!r} moves nothing on this face; no animation "
                          "written", GltfWarning, stacklevel=2)
        summary.append({"name": name, "frames": int(len(times)), "channels": len(channels)})

    # -- document -----------------------------------------------------------------------------
    b.blob += b"\0" * (-len(b.blob) % 4)
    doc: dict = {
        "asset": {"version": "2.0", "generator": f"facer {__version__}"},
        "scene": 0,
        "scenes": [{"name": character.name, "nodes": scene_nodes}],
        "nodes": nodes,
        "meshes": [gl_mesh],
        "materials": gl_materials,
        "accessors": b.accessors,
        "bufferViews": b.views,
        "buffers": [{"byteLength": len(b.blob)}],
        "extras": {"facer": _rig_extras(character, channel_attrs)},
    }
    if skins:
        doc["skins"] = skins
    if gl_anims:
        doc["animations"] = gl_anims
    if images:
        doc["images"] = images
        doc["textures"] = textures
    if not b.blob:
        del doc["buffers"]
    size = _save(path, doc, bytes(b.blob))
    return {"targets": target_names, "skipped_targets": skipped, "animations": summary,
            "bytes": size}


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
