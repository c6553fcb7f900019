"""The glTF container: the JSON guard, the schema facer reads, GLB chunks, buffers, accessors.

:class:`GltfFile` parses a ``.glb`` or ``.gltf`` once. Before :func:`json.loads` the JSON text
is guarded (:func:`guarded_json`): nesting deeper than :data:`MAX_DEPTH` arrays/objects and
integers longer than :data:`MAX_INT_DIGITS` digits are refused with a located error, ``NaN`` and
``Infinity`` are refused, so a hostile file ends in a :class:`~facer.errors.FormatError` naming
the file (and line:col, or the JSON path) instead of a ``RecursionError`` or ``ValueError``.
The fields facer reads are then checked against a schema (types, required fields, the length of
``translation``/``rotation``/``scale``/``matrix``), errors naming the JSON path
(``nodes[3].scale: expected 3 numbers, got 2``). Accessors of any component type,
``normalized`` integers, strided buffer views and ``sparse`` accessors are decoded to numpy.
"""

from __future__ import annotations

import base64
import json
import math
import re
import struct
from os import PathLike
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from facer.errors import FormatError
from facer.io.text import read_bytes

__all__ = ["GltfFile", "GltfWarning", "COMPONENT_TYPES", "guarded_json", "MAX_DEPTH",
           "MAX_INT_DIGITS"]

PathArg = str | PathLike[str]

COMPONENT_TYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16,
                   5125: np.uint32, 5126: np.float32}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
GLB_MAGIC = b"glTF"
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942
ARRAY_BUFFER = 34962
ELEMENT_ARRAY_BUFFER = 34963
TRIANGLES, STRIP, FAN = 4, 5, 6
#: glTF metres per facer centimetre (glTF's unit is the metre, facer's the centimetre).
METRES_PER_UNIT = 0.01

#: Deepest nesting of JSON arrays and objects accepted (real glTF files nest about 8 deep).
MAX_DEPTH = 64
#: Longest integer accepted in glTF JSON (indices and counts fit in 16 digits).
MAX_INT_DIGITS = 20

_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.S)
_LONG_INT = re.compile(r"(?<![\w.])-?\d{%d,}" % (MAX_INT_DIGITS + 1))


class GltfWarning(UserWarning):
    """Something in a glTF file was skipped, or an export was not exact."""


def _line_col(text: str, pos: int) -> tuple[int, int]:
    line = text.count("\n", 0, pos) + 1
    return line, pos - (text.rfind("\n", 0, pos) + 1) + 1


def guarded_json(text: str, path: PathArg | None):
    """``json.loads(text)`` with the limits of the module docstring; errors are FormatErrors
    naming ``path`` and line:col."""
    # strings blanked (same length) so brackets and digits inside them do not count
    bare = _STRING.sub(lambda m: '"' + " " * (len(m.group()) - 2) + '"', text)
    codes = np.frombuffer(bare.encode("utf-32-le"), dtype=np.uint32) if bare else np.zeros(0)
    step = np.zeros(len(codes), dtype=np.int32)
    step[(codes == ord("[")) | (codes == ord("{"))] = 1
    step[(codes == ord("]")) | (codes == ord("}"))] = -1
    if len(step):
        depth = np.cumsum(step)
        if depth.max() > MAX_DEPTH:
            pos = int(np.argmax(depth > MAX_DEPTH))
            raise FormatError(f"expected JSON nested at most {MAX_DEPTH} deep, got deeper",
                              path, *_line_col(text, pos))
    long_int = _LONG_INT.search(bare)
    if long_int is not None:
        raise FormatError(f"expected a number of at most {MAX_INT_DIGITS} digits, got one of "
                          f"{len(long_int.group().lstrip('-'))} digits", path,
                          *_line_col(text, long_int.start()))

    def constant(name: str):
        raise ValueError(f"expected a finite number, got {name}")

    try:
        return json.loads(text, parse_constant=constant)
    except json.JSONDecodeError as err:
        raise FormatError(f"expected glTF JSON, got invalid JSON ({err.msg})", path,
                          err.lineno, err.colno) from None
    except (ValueError, RecursionError) as err:
        raise FormatError(f"expected glTF JSON, got {err}", path) from None


# The parts of the glTF 2.0 JSON schema facer reads: field -> spec. A spec is a type tag
# ("index": int >= 0, "int", "number", "string", "bool", "any"), a dict (an object), or a
# list of one spec (an array of it). A trailing "!" marks a required field.
_IDX, _INT, _NUM, _STR, _BOOL, _ANY = "index", "int", "number", "string", "bool", "any"
_VEC3, _QUAT, _MAT4 = (_NUM, 3), (_NUM, 4), (_NUM, 16)
_SPARSE = {"count!": _INT, "indices!": {"bufferView!": _IDX, "byteOffset": _INT,
                                         "componentType!": _INT},
           "values!": {"bufferView!": _IDX, "byteOffset": _INT}}
_SCHEMA = {
    "asset!": {"version!": _STR},
    "scene": _IDX,
    "scenes": [{"nodes": [_IDX], "name": _STR, "extras": _ANY}],
    "nodes": [{"mesh": _IDX, "skin": _IDX, "children": [_IDX], "matrix": _MAT4,
               "rotation": _QUAT, "scale": _VEC3, "translation": _VEC3,
               "weights": [_NUM], "name": _STR}],
    "meshes": [{"primitives!": [{"attributes!": {"*": _IDX}, "indices": _IDX,
                                 "material": _IDX, "mode": _INT,
                                 "targets": [{"*": _IDX}], "extras": _ANY}],
                "weights": [_NUM], "name": _STR, "extras": _ANY}],
    "materials": [{"name": _STR, "pbrMetallicRoughness": {
        "baseColorFactor": _QUAT, "baseColorTexture": {"index!": _IDX, "texCoord": _INT},
        "metallicFactor": _NUM, "roughnessFactor": _NUM}, "extras": _ANY}],
    "textures": [{"source": _IDX, "sampler": _IDX}],
    "images": [{"uri": _STR, "bufferView": _IDX, "mimeType": _STR}],
    "skins": [{"joints!": [_IDX], "inverseBindMatrices": _IDX, "skeleton": _IDX,
               "name": _STR}],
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
    if isinstance(spec, tuple):
        tag, size = spec
        if not isinstance(value, list) or len(value) != size:
            got = f"{len(value)}" if isinstance(value, list) else json.dumps(value)[:40]
            raise fail(f"{where}: expected {size} numbers, got {got}")
        for i, item in enumerate(value):
            _check_schema(item, tag, f"{where}[{i}]", fail)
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


_TOP_LISTS = {"scenes", "nodes", "meshes", "materials", "accessors", "bufferViews", "buffers",
              "animations", "skins", "textures", "images", "samplers", "cameras"}


class _Node:
    """Attribute access to a checked JSON object: ``doc.nodes[3].mesh``; a missing field is
    None (an empty list for the document's top-level arrays)."""

    __slots__ = ("_data", "_top", "_cache")

    def __init__(self, data: dict, top: bool = False) -> None:
        self._data = data
        self._top = top
        self._cache: dict = {}

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)
        if name in self._cache:
            return self._cache[name]
        value = self._data.get(name)
        if value is None and self._top and name in _TOP_LISTS:
            value = []
        out = self._cache[name] = _wrap(value)
        return out


def _wrap(value):
    if isinstance(value, dict):
        return _Node(value)
    if isinstance(value, list) and value and isinstance(value[0], dict):
        return [_wrap(v) for v in value]
    return value


class GltfFile:
    """A parsed glTF document with its buffers, and accessor decoding."""

    def __init__(self, path: PathArg) -> None:
        self.path = Path(path)
        data = read_bytes(self.path, "glTF file")
        bin_chunk = None
        if data[:4] == GLB_MAGIC:
            text, bin_chunk = self._glb_chunks(data)
        else:
            try:
                text = data.decode("utf-8-sig")
            except UnicodeDecodeError:
                raise self.error("expected glTF JSON (UTF-8) or a GLB container, got binary "
                                 "data") from None
        raw = guarded_json(text, self.path)
        if not isinstance(raw, dict):
            raise self.error(f"expected a JSON object at the top, got {type(raw).__name__}")
        _check_schema(raw, _SCHEMA, "", self.error)
        version = raw["asset"]["version"]
        if not version.startswith("2."):
            raise self.error(f"asset.version: expected 2.x (glTF 2.0), got {version or 'none'!r}")
        self.doc = _Node(raw, top=True)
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
            if kind == CHUNK_JSON and text is None:
                try:
                    text = data[start:end].decode("utf-8")
                except UnicodeDecodeError:
                    raise self.error("GLB JSON chunk: expected UTF-8 text") from None
            elif kind == CHUNK_BIN and binary is None:
                binary = data[start:end]
            pos = end + (-size % 4) if kind not in (CHUNK_JSON, CHUNK_BIN) else end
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
        else:
            data = self.uri_bytes(uri, where)
        length = buf.byteLength
        if length is None or length < 0:
            raise self.error(f"{where}: expected a byteLength, got {length!r}")
        if len(data) < length:
            raise self.error(f"{where}: expected {length} bytes, got {len(data)} (truncated)")
        return data

    def uri_bytes(self, uri: str, where: str) -> bytes:
        """The bytes a buffer or image ``uri`` names: a base64 ``data:`` URI or a file beside
        the glTF file."""
        if uri.startswith("data:"):
            head, sep, payload = uri.partition(",")
            if not sep or ";base64" not in head:
                raise self.error(f"{where}: expected a base64 data URI, got {uri[:40]!r}")
            try:
                return base64.b64decode(payload, validate=False)
            except ValueError as err:
                raise self.error(f"{where}: bad base64 data ({err})") from None
        file = self.path.parent / unquote(uri)
        try:
            return file.read_bytes()
        except OSError:
            raise self.error(f"{where}: file {uri[:80]!r} not found beside the glTF "
                             f"file") from None

    def view_bytes(self, view_index: int, where: str) -> bytes:
        """The bytes of buffer view ``view_index`` (an image's, say)."""
        arr = self._view_elements(view_index, 0, 0, 1, np.dtype(np.uint8), where, packed=True)
        view = self.doc.bufferViews[view_index]
        start = view.byteOffset or 0
        del arr
        return bytes(self.buffers[view.buffer][start:start + view.byteLength])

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
        ncomp = NCOMP.get(acc.type)
        if ncomp is None:
            raise self.error(f"{where}: type: expected one of {', '.join(NCOMP)}, got "
                             f"{acc.type!r}")
        count = acc.count
        if not isinstance(count, int) or count < 0:
            raise self.error(f"{where}: count: expected a whole number >= 0, got {count!r}")
        dtype = np.dtype(ctype).newbyteorder("<")
        if acc.bufferView is None:
            # zeros: a real file's count matches an attribute stored somewhere, so a count
            # beyond the bytes of all buffers is refused before allocating
            held = sum(len(b) for b in self.buffers)
            if count > max(held, 1):
                raise self.error(f"{where}: count {count} of an accessor without a buffer view "
                                 f"exceeds the {held} bytes the file's buffers hold")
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
            with np.errstate(invalid="ignore"):  # NaN payloads: refused just below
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


