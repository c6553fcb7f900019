"""glTF 2.0 faces in and out: morph targets, their default weights and ``weights`` animations.

Reading (:func:`read_gltf`, :func:`load_gltf`) accepts ``.glb`` and ``.gltf`` (buffers in the
GLB chunk, in ``data:`` URIs or in files beside it) and follows the specification:

* every mesh instance of the default scene (else of every root node) is placed by its node's
  world matrix (``matrix``, or ``T · R · S`` from translation, rotation ``(x, y, z, w)`` and
  scale); points by ``W``, normals by ``(R⁻¹)ᵀ`` renormalised, target deltas by ``R`` (normal
  deltas likewise, scaled with their normal). A skinned mesh ignores its node transform, as the
  specification says; skins themselves are not imported (the face is read in its bind pose);
* primitives in mode TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN are read (others are skipped
  with a warning); primitives sharing their attribute accessors share their vertices;
* accessors of any component type, ``normalized`` integers (``c / (2^b − 1)``, signed
  ``max(c / (2^(b−1) − 1), −1)``), interleaved buffer views (``byteStride``), and ``sparse``
  accessors (with or without a base buffer view) are decoded;
* morph targets are matched across meshes by name: names from ``mesh.extras.targetNames``
  (or the first primitive's ``extras.targetNames``), else ``target<k>`` (``<mesh>_target<k>``
  when several meshes have unnamed targets). Targets whose deltas are all zero are kept, empty,
  so weights and animations keep their order;
* default weights: ``node.weights``, else ``mesh.weights``, else 0; they become the defaults
  of the morph DOFs;
* ``TEXCOORD_0`` has its origin at the top left in glTF: ``v`` is flipped to facer's
  bottom-left convention (``v' = 1 − v``), and back on export;
* materials name the mesh parts (:func:`facer.io.obj.canonical_part`); ``baseColorFactor``
  becomes the part's ``color`` unless it is the default white or multiplies a base colour
  texture (textures are not read; the renderer's palette for the part is used then);
* ``weights`` animations become :class:`WeightsAnimation` (one :class:`~facer.channel.Channel`
  per target, keyed in seconds): ``STEP`` keys hold (tangent ``step``), ``LINEAR`` keys use
  ``linear`` tangents, ``CUBICSPLINE`` keys use the file's in- and out-tangents as slopes (the
  glTF spline ``p(t) = h₀₀ v_k + h₁₀ Δt b_k + h₀₁ v_{k+1} + h₁₁ Δt a_{k+1}`` is the
  course's Hermite span with ``v0 = b_k``, ``v1 = a_{k+1}``). glTF holds the end values outside the
  keys: channels extrapolate ``constant``.

Writing (:func:`write_glb`) produces one binary ``.glb``: one mesh with one primitive per part
(sharing the vertex accessors), named morph targets (``mesh.extras.targetNames``) with
POSITION and NORMAL deltas (sparse accessors where fewer than a third of the vertices move),
``mesh.weights``, materials, and ``weights`` animations. It keeps to the specification's
rules: POSITION accessors (base and targets) carry ``min``/``max``; buffer views start on
4-byte boundaries; index accessors use the smallest unsigned type; animation inputs are float
seconds with ``min``/``max``. Curves are written exactly: the union of the channels' key times
becomes the sampler input and every channel is re-expressed on it as a cubic Hermite spline
(``CUBICSPLINE``), or as ``LINEAR`` / ``STEP`` keys when that is exact. A curve no glTF
sampler represents (a stepped span among smooth ones, or cyclic extrapolation inside the
animation's range) is sampled at ``fps`` with ``LINEAR`` keys instead, with a warning.
"""

from __future__ import annotations

import base64
import json
import math
import struct
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from facer.errors import FormatError, UnknownNameError
from facer.io.text import read_bytes

__all__ = [
    "GltfWarning",
    "WeightsAnimation",
    "GltfFace",
    "read_gltf",
    "load_gltf",
    "read_gltf_animations",
    "write_glb",
    "weights_animation_from_samples",
    "clip_weights",
    "COMPONENT_TYPES",
]

PathArg = str | PathLike[str]

COMPONENT_TYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16,
                   5125: np.uint32, 5126: np.float32}
_NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_GLB_MAGIC = b"glTF"
_CHUNK_JSON = 0x4E4F534A
_CHUNK_BIN = 0x004E4942
_ARRAY_BUFFER = 34962
_ELEMENT_ARRAY_BUFFER = 34963
_TRIANGLES, _STRIP, _FAN = 4, 5, 6


class GltfWarning(UserWarning):
    """Something in a glTF file was skipped, or an export was not exact."""


@dataclass(frozen=True, eq=False)
class WeightsAnimation:
    """Morph-weight curves of one animation: ``{target name: Channel}`` keyed in seconds.

    name : the animation's name
    channels : {target name: :class:`~facer.channel.Channel`}; targets not listed keep their
        default weight
    interpolation : how the file stored the keys (``"STEP"``, ``"LINEAR"``, ``"CUBICSPLINE"``),
        ``"mixed"`` when samplers differ; informational
    """

    name: str
    channels: Mapping[str, object]
    interpolation: str = "CUBICSPLINE"

    @property
    def span(self) -> tuple[float, float]:
        """(first, last) key time over all channels; (0, 0) with no keys."""
        spans = [c.span for c in self.channels.values() if len(c)]
        if not spans:
            return (0.0, 0.0)
        return (min(s[0] for s in spans), max(s[1] for s in spans))

    def to_clip(self, fps: float = 30.0):
        """A :class:`~facer.clip.Clip` of DOF channels (the targets' morph DOFs, named as the
        targets, as :func:`load_gltf` names them), range = the keys' span, at ``fps``."""
        from facer.clip import Clip, ClipChannel, target_kind

        channels = [ClipChannel(n if target_kind(n)[0] == "dof" else f"dof:{n}", c,
                                f"animation {self.name!r}")
                    for n, c in self.channels.items()]
        return Clip(channels, fps=fps, range=self.span, name=self.name)

    def evaluate(self, t: np.ndarray | float, names: Sequence[str] | None = None) -> np.ndarray:
        """(T, C) weights at times ``t`` (T,) for ``names`` (default: the channels' order)."""
        from facer.channel import ChannelSet

        names = list(self.channels) if names is None else list(names)
        unknown = [n for n in names if n not in self.channels]
        if unknown:
            raise UnknownNameError("animated target", unknown, self.channels,
                                   f"animation {self.name!r}")
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if not names:
            return np.zeros((len(t), 0))
        return ChannelSet([self.channels[n] for n in names], names).evaluate(t)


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


# ==========================================================================================
# container
# ==========================================================================================
# The parts of the glTF 2.0 JSON schema facer reads: field -> spec. A spec is a type tag
# ("index": int >= 0, "int", "number", "string", "bool", "any"), a dict (an object), or a
# list of one spec (an array of it). A trailing "!" marks a required field.
_IDX, _INT, _NUM, _STR, _BOOL, _ANY = "index", "int", "number", "string", "bool", "any"
_SPARSE = {"count!": _INT, "indices!": {"bufferView!": _IDX, "byteOffset": _INT,
                                         "componentType!": _INT},
           "values!": {"bufferView!": _IDX, "byteOffset": _INT}}
_SCHEMA = {
    "asset!": {"version!": _STR},
    "scene": _IDX,
    "scenes": [{"nodes": [_IDX], "name": _STR}],
    "nodes": [{"mesh": _IDX, "skin": _IDX, "children": [_IDX], "matrix": [_NUM],
               "rotation": [_NUM], "scale": [_NUM], "translation": [_NUM],
               "weights": [_NUM], "name": _STR}],
    "meshes": [{"primitives!": [{"attributes!": {"*": _IDX}, "indices": _IDX,
                                 "material": _IDX, "mode": _INT,
                                 "targets": [{"*": _IDX}], "extras": _ANY}],
                "weights": [_NUM], "name": _STR, "extras": _ANY}],
    "materials": [{"name": _STR, "pbrMetallicRoughness": {"baseColorFactor": [_NUM]}}],
    "accessors": [{"bufferView": _IDX, "byteOffset": _INT, "componentType!": _INT,
                   "normalized": _BOOL, "count!": _INT, "type!": _STR, "sparse": _SPARSE,
                   "min": [_NUM], "max": [_NUM], "name": _STR}],
    "bufferViews": [{"buffer!": _IDX, "byteOffset": _INT, "byteLength!": _INT,
                     "byteStride": _INT, "target": _INT, "name": _STR}],
    "buffers": [{"uri": _STR, "byteLength!": _INT, "name": _STR}],
    "animations": [{"channels!": [{"sampler!": _IDX, "target!": {"node": _IDX, "path!": _STR}}],
                    "samplers!": [{"input!": _IDX, "output!": _IDX, "interpolation": _STR}],
                    "name": _STR}],
}
_TAG_TEXT = {_IDX: "an index (whole number >= 0)", _INT: "a whole number", _NUM: "a number",
             _STR: "a string", _BOOL: "true or false"}


def _check_schema(value, spec, where: str, fail) -> None:
    """Raise ``fail(message)`` where ``value`` does not follow ``spec`` (see _SCHEMA)."""
    if spec == _ANY:
        return
    if isinstance(spec, dict):
        if not isinstance(value, dict):
            raise fail(f"{where}: expected an object, got {json.dumps(value)[:40]}")
        wildcard = spec.get("*")
        for key, sub in spec.items():
            if key == "*":
                continue
            name = key.rstrip("!")
            if name not in value:
                if key.endswith("!"):
                    raise fail(f"{where}: expected a '{name}' field, got none")
                continue
            _check_schema(value[name], sub, f"{where}.{name}" if where else name, fail)
        if wildcard is not None:
            for name, item in value.items():
                _check_schema(item, wildcard, f"{where}.{name}", fail)
        return
    if isinstance(spec, list):
        if not isinstance(value, list):
            raise fail(f"{where}: expected an array, got {json.dumps(value)[:40]}")
        for i, item in enumerate(value):
            _check_schema(item, spec[0], f"{where}[{i}]", fail)
        return
    ok = {
        _IDX: lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0,
        _INT: lambda v: isinstance(v, int) and not isinstance(v, bool),
        _NUM: lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)
        and math.isfinite(v),
        _STR: lambda v: isinstance(v, str),
        _BOOL: lambda v: isinstance(v, bool),
    }[spec](value)
    if not ok:
        raise fail(f"{where}: expected {_TAG_TEXT[spec]}, got {json.dumps(value)[:40]}")


class _File:
    """A parsed glTF document with its buffers, and accessor decoding."""

    def __init__(self, path: PathArg) -> None:
        from pygltflib import GLTF2

        self.path = Path(path)
        data = read_bytes(self.path, "glTF file")
        bin_chunk = None
        if data[:4] == _GLB_MAGIC:
            text, bin_chunk = self._glb_chunks(data)
        else:
            try:
                text = data.decode("utf-8-sig")
            except UnicodeDecodeError:
                raise self.error("expected glTF JSON (UTF-8) or a GLB container, got binary "
                                 "data") from None
        try:
            raw = json.loads(text)
        except json.JSONDecodeError as err:
            raise FormatError(f"expected glTF JSON, got invalid JSON ({err.msg})", self.path,
                              err.lineno, err.colno) from None
        if not isinstance(raw, dict):
            raise self.error(f"expected a JSON object at the top, got {type(raw).__name__}")
        _check_schema(raw, _SCHEMA, "", self.error)
        version = raw["asset"]["version"]
        if not version.startswith("2."):
            raise self.error(f"asset.version: expected 2.x (glTF 2.0), got {version or 'none'!r}")
        try:
            self.doc = GLTF2.from_json(text, infer_missing=True)
        except Exception as err:  # dataclasses_json raises assorted types on bad schemas
            raise self.error(f"not a valid glTF 2.0 document: {err}") from None
        self.raw = raw
        self.buffers = [self._buffer(i, b, bin_chunk) for i, b in enumerate(self.doc.buffers)]
        self._cache: dict[int, np.ndarray] = {}

    def error(self, message: str) -> FormatError:
        return FormatError(message, self.path)

    def _glb_chunks(self, data: bytes) -> tuple[str, bytes | None]:
        if len(data) < 12:
            raise self.error(f"GLB header: expected 12 bytes, got {len(data)} (truncated)")
        _, version, length = struct.unpack_from("<4sII", data)
        if version != 2:
            raise self.error(f"GLB header: expected version 2, got {version}")
        if length > len(data):
            raise self.error(f"GLB header: expected {length} bytes, got {len(data)} (truncated)")
        pos, text, binary = 12, None, None
        while pos < length:
            if pos + 8 > length:
                raise self.error(f"GLB chunk at byte {pos}: expected an 8-byte chunk header, "
                                 f"got {length - pos} bytes (truncated)")
            size, kind = struct.unpack_from("<II", data, pos)
            start, end = pos + 8, pos + 8 + size
            if end > length:
                raise self.error(f"GLB chunk at byte {pos}: expected {size} bytes, got "
                                 f"{length - start} (truncated)")
            if kind == _CHUNK_JSON and text is None:
                try:
                    text = data[start:end].decode("utf-8")
                except UnicodeDecodeError:
                    raise self.error("GLB JSON chunk: expected UTF-8 text") from None
            elif kind == _CHUNK_BIN and binary is None:
                binary = data[start:end]
            pos = end + (-size % 4) if kind not in (_CHUNK_JSON, _CHUNK_BIN) else end
        if text is None:
            raise self.error("GLB: expected a JSON chunk first, got none")
        return text, binary

    def _buffer(self, i: int, buf, bin_chunk: bytes | None) -> bytes:
        where = f"buffers[{i}]"
        uri = buf.uri
        if uri is None:
            if i != 0 or bin_chunk is None:
                raise self.error(f"{where}: no uri and no GLB binary chunk to refer to")
            data = bin_chunk
        elif uri.startswith("data:"):
            head, sep, payload = uri.partition(",")
            if not sep or ";base64" not in head:
                raise self.error(f"{where}: expected a base64 data URI, got {uri[:40]!r}")
            try:
                data = base64.b64decode(payload, validate=False)
            except ValueError as err:
                raise self.error(f"{where}: bad base64 data ({err})") from None
        else:
            file = self.path.parent / unquote(uri)
            try:
                data = file.read_bytes()
            except OSError:
                raise self.error(f"{where}: buffer file {uri!r} not found beside the glTF "
                                 f"file") from None
        length = buf.byteLength
        if length is None or length < 0:
            raise self.error(f"{where}: expected a byteLength, got {length!r}")
        if len(data) < length:
            raise self.error(f"{where}: expected {length} bytes, got {len(data)} (truncated)")
        return data

    # -- accessors --------------------------------------------------------------------------
    def accessor(self, index: int | None, where: str) -> np.ndarray:
        """(count, components) array of accessor ``index``: float64 for float or normalized
        data, int64 for integers."""
        if index is None:
            raise self.error(f"{where}: expected an accessor index, got none")
        if not isinstance(index, int) or not 0 <= index < len(self.doc.accessors):
            raise self.error(f"{where}: accessor {index!r} out of range (the file has "
                             f"{len(self.doc.accessors)} accessors)")
        if index not in self._cache:
            arr = self._decode(index)
            arr.flags.writeable = False
            self._cache[index] = arr
        return self._cache[index]

    def rows(self, index: int | None, where: str, n: int, width: int, what: str) -> np.ndarray:
        """:meth:`accessor` ``index`` as ``(n, width)``, one VEC<width> per vertex; ``what``
        says what the rows are in messages (``"values like POSITION"``)."""
        arr = self.accessor(index, where)
        if arr.shape != (n, width):
            raise self.error(f"{where}: expected {n} VEC{width} {what}, got {arr.shape[0]} x "
                             f"{arr.shape[1]}")
        return arr

    def _decode(self, index: int) -> np.ndarray:
        acc = self.doc.accessors[index]
        where = f"accessors[{index}]"
        ctype = COMPONENT_TYPES.get(acc.componentType)
        if ctype is None:
            raise self.error(f"{where}: componentType: expected one of "
                             f"{sorted(COMPONENT_TYPES)}, got {acc.componentType!r}")
        ncomp = _NCOMP.get(acc.type)
        if ncomp is None:
            raise self.error(f"{where}: type: expected one of {', '.join(_NCOMP)}, got "
                             f"{acc.type!r}")
        count = acc.count
        if not isinstance(count, int) or count < 0:
            raise self.error(f"{where}: count: expected a whole number >= 0, got {count!r}")
        dtype = np.dtype(ctype).newbyteorder("<")
        if acc.bufferView is None:
            values = np.zeros((count, ncomp), dtype=dtype)
        else:
            values = self._view_elements(acc.bufferView, acc.byteOffset or 0, count, ncomp,
                                         dtype, where).copy()
        if acc.sparse is not None:
            sp = acc.sparse
            s = sp.count
            if not isinstance(s, int) or not 0 <= s <= count:
                raise self.error(f"{where}.sparse.count: expected 0..{count}, got {s!r}")
            itype = COMPONENT_TYPES.get(sp.indices.componentType)
            if itype not in (np.uint8, np.uint16, np.uint32):
                raise self.error(f"{where}.sparse.indices.componentType: expected 5121, 5123 "
                                 f"or 5125, got {sp.indices.componentType!r}")
            idx = self._view_elements(sp.indices.bufferView, sp.indices.byteOffset or 0, s, 1,
                                      np.dtype(itype).newbyteorder("<"),
                                      f"{where}.sparse.indices", packed=True)[:, 0]
            idx = idx.astype(np.int64)
            if s and (idx.max() >= count):
                raise self.error(f"{where}.sparse.indices: index {int(idx.max())} out of range "
                                 f"(count {count})")
            vals = self._view_elements(sp.values.bufferView, sp.values.byteOffset or 0, s,
                                       ncomp, dtype, f"{where}.sparse.values", packed=True)
            values[idx] = vals
        if np.issubdtype(dtype, np.floating):
            out = values.astype(np.float64)
            if not np.isfinite(out).all():
                raise self.error(f"{where}: expected finite numbers, got NaN or inf")
            return out
        if acc.normalized:
            info = np.iinfo(dtype)
            if info.min < 0:
                return np.maximum(values.astype(np.float64) / info.max, -1.0)
            return values.astype(np.float64) / info.max
        return values.astype(np.int64)

    def _view_elements(self, view_index, offset: int, count: int, ncomp: int, dtype,
                       where: str, packed: bool = False) -> np.ndarray:
        if not isinstance(view_index, int) or not 0 <= view_index < len(self.doc.bufferViews):
            raise self.error(f"{where}: bufferView {view_index!r} out of range (the file has "
                             f"{len(self.doc.bufferViews)})")
        view = self.doc.bufferViews[view_index]
        vwhere = f"bufferViews[{view_index}]"
        if not isinstance(view.buffer, int) or not 0 <= view.buffer < len(self.buffers):
            raise self.error(f"{vwhere}: buffer {view.buffer!r} out of range")
        buf = self.buffers[view.buffer]
        vstart = view.byteOffset or 0
        vlen = view.byteLength
        if vlen is None or vstart < 0 or vstart + vlen > len(buf):
            raise self.error(f"{vwhere}: bytes {vstart}..{vstart + (vlen or 0)} lie outside "
                             f"buffer {view.buffer} ({len(buf)} bytes)")
        elem = dtype.itemsize * ncomp
        stride = elem if packed or not view.byteStride else view.byteStride
        if stride < elem:
            raise self.error(f"{vwhere}: byteStride {stride} is smaller than an element "
                             f"({elem} bytes) of {where}")
        need = offset + (stride * (count - 1) + elem if count else 0)
        if offset < 0 or need > vlen:
            raise self.error(f"{where}: expected {need} bytes in {vwhere}, which has {vlen} "
                             f"(wrong count or offset, or a truncated file)")
        if count == 0:
            return np.zeros((0, ncomp), dtype=dtype)
        return np.ndarray((count, ncomp), dtype=dtype, buffer=buf, offset=vstart + offset,
                          strides=(stride, dtype.itemsize))


# ==========================================================================================
# reading
# ==========================================================================================
def _attr(obj, name: str):
    """Attribute ``name`` of a pygltflib Attributes object or of a plain dict (targets)."""
    if isinstance(obj, dict):
        return obj.get(name)
    return getattr(obj, name, None)


def _node_local(node, where: str, f: _File) -> np.ndarray:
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


def _scene_nodes(f: _File) -> list[tuple[int, np.ndarray]]:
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


def _triangles(indices: np.ndarray, mode: int, where: str, f: _File) -> np.ndarray:
    if mode == _TRIANGLES:
        if len(indices) % 3:
            raise f.error(f"{where}: expected a multiple of 3 indices for TRIANGLES, got "
                          f"{len(indices)}")
        return indices.reshape(-1, 3)
    if len(indices) < 3:
        return np.zeros((0, 3), dtype=np.int64)
    k = np.arange(len(indices) - 2)
    if mode == _STRIP:
        a, b, c = indices[k], indices[k + 1], indices[k + 2]
        odd = (k % 2) == 1
        a, b = np.where(odd, b, a), np.where(odd, a, b)  # keep the winding
        return np.stack([a, b, c], axis=1)
    return np.stack([np.full(len(k), indices[0]), indices[k + 1], indices[k + 2]], axis=1)


def _target_names(mesh, m: int, count: int, f: _File) -> list[str] | None:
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

    f = _File(path)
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
            mode = _TRIANGLES if prim.mode is None else prim.mode
            if mode not in (_TRIANGLES, _STRIP, _FAN):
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


def _read_animations(f: _File, mesh_names, instances, skipped: list[str]):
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


# ==========================================================================================
# writing
# ==========================================================================================
class _Builder:
    """Binary buffer, buffer views and accessors of one GLB, 4-byte aligned."""

    def __init__(self) -> None:
        self.blob = bytearray()
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def view(self, data: bytes, target: int | None = None) -> int:
        pad = -len(self.blob) % 4
        self.blob += b"\0" * pad
        view = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.blob += data
        self.views.append(view)
        return len(self.views) - 1

    def accessor(self, array: np.ndarray, kind: str, component: int, target: int | None = None,
                 bounds: bool = False) -> int:
        dtype = np.dtype(COMPONENT_TYPES[component]).newbyteorder("<")
        arr = np.ascontiguousarray(array, dtype=dtype)
        acc = {"bufferView": self.view(arr.tobytes(), target), "componentType": component,
               "count": int(arr.shape[0]), "type": kind}
        if bounds:
            flat = arr.reshape(len(arr), -1)
            acc["min"] = [_num(x) for x in flat.min(axis=0)] if len(arr) else [0.0] * flat.shape[1]
            acc["max"] = [_num(x) for x in flat.max(axis=0)] if len(arr) else [0.0] * flat.shape[1]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def sparse_vec3(self, n: int, indices: np.ndarray, values: np.ndarray,
                    bounds: bool = False) -> int:
        """A sparse float VEC3 accessor of ``n`` elements, zero but at ``indices`` (sorted)."""
        itype = 5121 if n <= 0xFF else 5123 if n <= 0xFFFF else 5125
        itemtype = np.dtype(COMPONENT_TYPES[itype]).newbyteorder("<")
        idx = np.ascontiguousarray(indices, dtype=itemtype)
        vals = np.ascontiguousarray(values, dtype="<f4")
        acc = {"componentType": 5126, "count": int(n), "type": "VEC3",
               "sparse": {"count": int(len(idx)),
                          "indices": {"bufferView": self.view(idx.tobytes()),
                                      "componentType": itype},
                          "values": {"bufferView": self.view(vals.tobytes())}}}
        if bounds:
            lo = vals.min(axis=0) if len(vals) else np.zeros(3, np.float32)
            hi = vals.max(axis=0) if len(vals) else np.zeros(3, np.float32)
            if len(vals) < n:  # the implicit zeros count too
                lo, hi = np.minimum(lo, 0), np.maximum(hi, 0)
            acc["min"] = [_num(x) for x in lo]
            acc["max"] = [_num(x) for x in hi]
        self.accessors.append(acc)
        return len(self.accessors) - 1


def _num(x) -> float | int:
    return int(x) if isinstance(x, (np.integer, int)) else float(x)


def _span_value_slope(ch, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Value and slope of channel ``ch`` at times inside its key range (not at stepped spans)."""
    times = ch.times
    j = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    h = times[j + 1] - times[j]
    u = (t - times[j]) / h
    a, b, c, d = ch.coefficients[j].T
    return ((a * u + b) * u + c) * u + d, ((3 * a * u + 2 * b) * u + c) / h


def _hermite_on_grid(ch, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(values, in-slopes, out-slopes) of ``ch`` at ``grid`` times (which contain its keys) so
    that the cubic Hermite spline through them is ``ch`` exactly; None when impossible."""
    k = len(ch)
    g = len(grid)
    if k == 0:
        return np.full(g, ch.default), np.zeros(g), np.zeros(g)
    t0, t1 = ch.span
    before, after = grid < t0, grid > t1
    modes = ch.extrapolate
    for side, mask, mode in (("before", before, modes[0]), ("after", after, modes[1])):
        if mask.any() and mode not in ("constant", "linear"):
            return None
    if k > 1 and ch.stepped.any():
        return None
    values = np.empty(g)
    s_in = np.empty(g)
    s_out = np.empty(g)
    inside = ~(before | after)
    own = np.searchsorted(grid, ch.times)
    if k > 1:
        v, s = _span_value_slope(ch, grid[inside])
        values[inside], s_in[inside], s_out[inside] = v, s, s
    values[own] = ch.values
    s_in[own] = ch.slopes_in
    s_out[own] = ch.slopes_out
    for mask, end, mode in ((before, 0, modes[0]), (after, -1, modes[1])):
        slope = 0.0
        if mode == "linear":
            slope = float(ch.slopes_in[0] if end == 0 else ch.slopes_out[-1])
        if mask.any():
            values[mask] = ch.values[end] + slope * (grid[mask] - ch.times[end])
            s_in[mask] = s_out[mask] = slope
        # the key at the end meets the extrapolation with the extrapolation's slope
        if end == 0:
            s_in[own[0]] = slope
        else:
            s_out[own[-1]] = slope
    return values, s_in, s_out


def _curves(channels: Sequence, fps: float, name: str):
    """Sampler data for channels sharing one input: (interpolation, times (K,), output)."""
    keyed = [c for c in channels if len(c)]
    if not keyed:
        values = np.array([[c.default for c in channels]])
        return "STEP", np.zeros(1), values.reshape(-1)
    grid = np.unique(np.concatenate([c.times for c in keyed]))
    # STEP: every channel stepped throughout (or constant)
    if all(len(c) < 2 and c.extrapolate == ("constant", "constant") or
           (len(c) >= 2 and c.stepped.all()) for c in channels):
        values = np.stack([c.evaluate(grid) for c in channels], axis=1)
        return "STEP", grid, values.reshape(-1)
    data = [_hermite_on_grid(c, grid) for c in channels]
    if any(d is None for d in data):
        warnings.warn(f"animation {name!r}: a curve has a stepped span among smooth ones or "
                      f"cyclic extrapolation inside the animation; sampled at {fps:g} fps with "
                      "LINEAR keys (not exact between samples)", GltfWarning, stacklevel=3)
        t0, t1 = grid[0], grid[-1]
        dense = np.arange(t0, t1, 1.0 / fps) if t1 > t0 else np.array([t0])
        grid = np.unique(np.concatenate([dense, grid]))
        values = np.stack([c.evaluate(grid) for c in channels], axis=1)
        return "LINEAR", grid, values.reshape(-1)
    values = np.stack([d[0] for d in data], axis=1)       # (K, M)
    s_in = np.stack([d[1] for d in data], axis=1)
    s_out = np.stack([d[2] for d in data], axis=1)
    if len(grid) > 1:
        secant = np.diff(values, axis=0) / np.diff(grid)[:, None]
        scale = max(1.0, float(np.abs(secant).max()))
        if (np.allclose(s_out[:-1], secant, rtol=0, atol=1e-9 * scale)
                and np.allclose(s_in[1:], secant, rtol=0, atol=1e-9 * scale)):
            return "LINEAR", grid, values.reshape(-1)
    out = np.stack([s_in, values, s_out], axis=1)         # (K, 3, M): a_k, v_k, b_k
    return "CUBICSPLINE", grid, out.reshape(-1)


def weights_animation_from_samples(name: str, target_names: Sequence[str], times: np.ndarray,
                                   weights: np.ndarray) -> WeightsAnimation:
    """A :class:`WeightsAnimation` of sampled weights: ``times (T,)``, ``weights (T, M)``
    in ``target_names`` order, linear between samples (what a player produces)."""
    from facer.channel import Channel

    times = np.asarray(times, dtype=np.float64)
    weights = np.asarray(weights, dtype=np.float64)
    if weights.shape != (len(times), len(target_names)):
        from facer.errors import shape_error

        raise shape_error("sampled weights", f"shape ({len(times)}, {len(target_names)})",
                          weights.shape)
    return WeightsAnimation(name, {n: Channel.from_arrays(times, weights[:, j], "linear",
                                                          "linear", name=n)
                                   for j, n in enumerate(target_names)}, "LINEAR")


def clip_weights(character, clip, fps: float | None = None) -> WeightsAnimation:
    """The morph weights a :class:`~facer.clip.Clip` gives ``character``, sampled.

    Frames ``t0 + i / fps`` over the clip's range (its last time included), ``fps`` default
    the clip's; the rig is applied (groups, expressions, clamping, AU maps, the emotion
    plane), so any clip works. Linear between samples.
    """
    fps = clip.fps if fps is None else float(fps)
    t0, t1 = clip.range
    count = int(math.floor((t1 - t0) * fps + 1e-9)) + 1
    times = t0 + np.arange(count) / fps
    if times[-1] < t1 - 1e-9:
        times = np.append(times, t1)
    pose = clip.evaluate(times, character)
    weights = character.rig.morph_weights(character.pose_values(pose), character.morphs.names)
    return weights_animation_from_samples(clip.name or "clip", character.morphs.names, times,
                                          weights)


def write_glb(path: PathArg, character, animations: Iterable[WeightsAnimation]
              | Mapping[str, Mapping[str, object]] = (), *, fps: float = 60.0,
              sparse: bool | None = None) -> None:
    """Write ``character`` (its rest mesh and morph targets) and weights animations to a GLB.

    animations : :class:`WeightsAnimation` objects (written exactly, see the module
        docstring), :class:`~facer.clip.Clip` objects (sampled at their fps through the rig by
        :func:`clip_weights`), or ``{animation name: {target name: Channel}}``; targets a
        curve does not name hold their default weight.
    fps : sampling rate for curves no glTF sampler represents exactly (see the module
        docstring).
    sparse : write target deltas as sparse accessors: None decides per target (sparse when
        fewer than a third of the vertices move), True/False forces it.

    In-between shapes, combination correctives and per-vertex channels (wrinkle, blush) have
    no glTF equivalent and are not written (a warning says so); a skeleton is not written (the
    mesh is the rest pose). Written atomically.
    """
    from facer import __version__
    from facer.io.atomic import atomic_write_bytes

    mesh = character.mesh
    morphs = character.morphs
    lost = []
    if morphs.inbetweens:
        lost.append(f"{len(morphs.inbetweens)} in-between shape(s)")
    if morphs.combinations:
        lost.append(f"{len(morphs.combinations)} combination corrective(s)")
    if morphs.channel_names:
        lost.append(f"per-vertex channels ({', '.join(morphs.channel_names)})")
    if character.skeleton is not None:
        lost.append("the skeleton and skin (the rest pose is written)")
    if lost:
        warnings.warn(f"{path}: glTF has no place for {'; '.join(lost)}; not written",
                      GltfWarning, stacklevel=2)
    if isinstance(animations, Mapping):
        animations = [WeightsAnimation(k, dict(v)) for k, v in animations.items()]
    animations = [a if isinstance(a, WeightsAnimation) else clip_weights(character, a)
                  for a in animations]

    n = mesh.n_vertices
    b = _Builder()
    pos = b.accessor(mesh.points.astype(np.float32), "VEC3", 5126, _ARRAY_BUFFER, bounds=True)
    nrm = b.accessor(mesh.normals.astype(np.float32), "VEC3", 5126, _ARRAY_BUFFER)
    attributes = {"POSITION": pos, "NORMAL": nrm}
    if mesh.uv is not None:
        uv = np.column_stack([mesh.uv[:, 0], 1.0 - mesh.uv[:, 1]]).astype(np.float32)
        attributes["TEXCOORD_0"] = b.accessor(uv, "VEC2", 5126, _ARRAY_BUFFER)
    targets = []
    for t in morphs.targets:
        entry = {}
        use_sparse = (3 * len(t) < n) if sparse is None else sparse
        if use_sparse:
            entry["POSITION"] = b.sparse_vec3(n, t.indices, t.positions, bounds=True)
            if t.normals is not None:
                entry["NORMAL"] = b.sparse_vec3(n, t.indices, t.normals)
        else:
            entry["POSITION"] = b.accessor(t.dense_positions(n).astype(np.float32), "VEC3",
                                           5126, _ARRAY_BUFFER, bounds=True)
            if t.normals is not None:
                dense = np.zeros((n, 3))
                dense[t.indices] = t.normals
                entry["NORMAL"] = b.accessor(dense.astype(np.float32), "VEC3", 5126,
                                             _ARRAY_BUFFER)
        targets.append(entry)
    itype = 5121 if n <= 0xFF else 5123 if n <= 0xFFFF else 5125
    materials, primitives = [], []
    for part, tri_index in mesh.parts.items():
        tri = mesh.triangles[tri_index]
        if not len(tri):
            continue
        material = {"name": part, "pbrMetallicRoughness": {"metallicFactor": 0.0,
                                                           "roughnessFactor": 0.6}}
        color = mesh.materials.get(part, {}).get("color")
        if color is not None:
            rgba = [float(c) for c in color][:4]
            material["pbrMetallicRoughness"]["baseColorFactor"] = (rgba + [1.0])[:4]
        materials.append(material)
        prim = {"attributes": dict(attributes), "mode": _TRIANGLES, "material": len(materials) - 1,
                "indices": b.accessor(tri.reshape(-1, 1), "SCALAR", itype,
                                      _ELEMENT_ARRAY_BUFFER)}
        if targets:
            prim["targets"] = targets
        primitives.append(prim)
    target_names = list(morphs.names)
    rest = character.rig.morph_weights(character.pose_values(), target_names)[0]
    gl_mesh = {"name": character.name, "primitives": primitives}
    if target_names:
        gl_mesh["weights"] = [float(w) for w in rest]
        gl_mesh["extras"] = {"targetNames": target_names}
    identity = getattr(character, "identity", None)
    if identity is not None:  # who the built-in face is (facer.identity)
        gl_mesh.setdefault("extras", {})["identity"] = {"name": identity.name,
                                                        **identity.values}
    gl_anims = []
    for anim in animations:
        unknown = [k for k in anim.channels if k not in target_names]
        if unknown:
            raise UnknownNameError("morph target", unknown, target_names,
                                   f"animation {anim.name!r}")
        if not target_names:
            continue
        from facer.channel import Channel

        chans = [anim.channels.get(t) or Channel((), default=float(w), name=t)
                 for t, w in zip(target_names, rest)]
        interp, times, output = _curves(chans, fps, anim.name)
        inp = b.accessor(times.astype(np.float32).reshape(-1, 1), "SCALAR", 5126, bounds=True)
        out = b.accessor(output.astype(np.float32).reshape(-1, 1), "SCALAR", 5126)
        gl_anims.append({"name": anim.name,
                         "samplers": [{"input": inp, "output": out, "interpolation": interp}],
                         "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]})
    pad = -len(b.blob) % 4
    b.blob += b"\0" * pad
    doc = {
        "asset": {"version": "2.0", "generator": f"facer {__version__}"},
        "scene": 0,
        "scenes": [{"name": character.name, "nodes": [0]}],
        "nodes": [{"name": character.name, "mesh": 0}],
        "meshes": [gl_mesh],
        "materials": materials,
        "accessors": b.accessors,
        "bufferViews": b.views,
        "buffers": [{"byteLength": len(b.blob)}],
    }
    if gl_anims:
        doc["animations"] = gl_anims
    atomic_write_bytes(path, _glb_bytes(doc, bytes(b.blob)))


def _glb_bytes(doc: dict, blob: bytes) -> bytes:
    """The GLB container of ``doc`` and its binary buffer, framed by pygltflib (12-byte
    header, JSON chunk padded with spaces, BIN chunk padded with zeros, 4-byte aligned)."""
    from pygltflib import GLTF2

    gltf = GLTF2.from_json(json.dumps(doc), infer_missing=True)
    gltf.set_binary_blob(blob)
    return b"".join(gltf.save_to_bytes())
