"""Wavefront OBJ meshes: one ``.obj`` file -> :class:`ObjMesh`, its vertex order kept.

Reading keeps the file's vertex order: vertex ``i`` is the ``i``-th ``v`` line. Nothing is
split at UV or normal seams (libraries that do so break the correspondence between the neutral
and its shapes). Per-vertex attributes are gathered from the face corners:

* ``f`` corners may be ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn``; indices are 1-based, negative
  ones count back from the last element defined before that line (``-1`` is the latest);
* polygons with more than three corners are triangulated as a fan ``(0, i, i + 1)``;
* normals: where corners give ``vn``, a vertex's normal is the normalised mean of the normals
  its corners name (a hard edge becomes a smooth one); with no ``vn`` at all, area-weighted
  face normals are used; a file whose ``vn`` count equals its ``v`` count and whose faces name
  none is read one-to-one;
* texture coordinates: the first ``vt`` a vertex's corners name (a vertex on a UV seam has
  several; the others are dropped with a warning saying how many);
* ``usemtl NAME`` starts a part: the triangles after it belong to part ``NAME``
  (``Mesh.parts``); ``g``/``o``/``s``/``mtllib``/``l``/``p`` are accepted and ignored.

Blendshape sets are read by :mod:`facer.io.objset`.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from os import PathLike

import numpy as np

from facer.errors import FormatError
from facer.io.text import read_text

__all__ = ["ObjMesh", "ObjWarning", "parse_obj", "read_obj", "read_obj_points", "vertex_normals"]

_IGNORED = {"g", "o", "s", "mtllib", "l", "p", "vp", "cstype", "deg", "bmat", "step", "curv",
            "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con", "mg", "bevel",
            "c_interp", "d_interp", "lod", "shadow_obj", "trace_obj", "ctech", "stech"}

PathArg = str | PathLike[str]


class ObjWarning(UserWarning):
    """Something in an OBJ file was dropped or ignored (message starts with file:line)."""


@dataclass(frozen=True)
class ObjMesh:
    """An OBJ mesh in file vertex order.

    points : (n, 3) float64, the ``v`` lines in order
    normals : (n, 3) float64 unit per-vertex normals (from ``vn`` or computed, see
        ``normals_from``)
    uv : (n, 2) float64 or None when the faces name no ``vt``
    triangles : (m, 3) int64
    parts : {material name: (m_p,) triangle indices} from ``usemtl`` (empty when none)
    normals_from : ``"file"`` or ``"faces"``
    face_count : number of ``f`` lines (polygons before triangulation)
    mtllibs : the ``mtllib`` file names as written (relative to the OBJ's folder)
    """

    points: np.ndarray
    normals: np.ndarray
    uv: np.ndarray | None
    triangles: np.ndarray
    parts: dict[str, np.ndarray] = field(default_factory=dict)
    normals_from: str = "faces"
    face_count: int = 0
    path: str | None = None
    mtllibs: tuple[str, ...] = ()


def _err(path, line, message, col=None) -> FormatError:
    return FormatError(message, path, line, col)


def _split_lines(text: str) -> list[str]:
    """Lines ended by LF, CRLF, CR CR LF or a bare CR."""
    return re.split(r"\r*\n|\r", text)


def _logical_lines(text: str):
    """``(line number, text)`` of each logical line: a line ending in a backslash continues on
    the next (joined with a space), numbered by its first physical line."""
    lines = _split_lines(text)
    i = 0
    while i < len(lines):
        raw = lines[i]
        lineno = i + 1
        i += 1
        while raw.endswith("\\") and i < len(lines):
            raw = raw[:-1] + " " + lines[i]
            i += 1
        yield lineno, raw


def _floats(parts: list[str], lo: int, hi: int, path, line: int, what: str, raw: str):
    vals = parts[1:]
    if not lo <= len(vals) <= hi:
        expected = f"{lo}" if lo == hi else f"{lo} to {hi}"
        raise _err(path, line, f"expected {expected} numbers after '{what}', got {len(vals)}")
    try:
        out = [float(v) for v in vals]
        if all(map(math.isfinite, out)):
            return out
    except ValueError:
        pass
    out = []  # a bad number: find it for the message
    for m in list(re.finditer(r"\S+", raw))[1:len(vals) + 1]:
        try:
            x = float(m.group())
        except ValueError:
            x = math.nan
        if not math.isfinite(x):
            raise _err(path, line, f"expected a finite number after '{what}', got "
                       f"{m.group()!r}", m.start() + 1)
        out.append(x)
    return out


def _corners(corners: list[str], cv: list[int], ct: list[int], cn: list[int]
             ) -> tuple[bool, bool]:
    """Append one face's ``v/vt/vn`` corners (0 where a field is absent); its form
    ``(has vt, has vn)``. Raises ValueError on a malformed corner or mixed forms."""
    form = None
    for c in corners:
        fields = c.split("/")
        if len(fields) > 3 or fields[0] == "":
            raise ValueError(c)
        t = fields[1] if len(fields) > 1 else ""
        nn = fields[2] if len(fields) > 2 else ""
        this = (t != "", nn != "")
        if form is None:
            form = this
        elif this != form:
            raise ValueError(c)
        cv.append(int(fields[0]))
        ct.append(int(t) if t else 0)
        cn.append(int(nn) if nn else 0)
    return form


def _corner_error(raw: str, path, line: int):
    """Raise the FormatError for the first malformed corner of face line ``raw``."""
    form = None
    for m in list(re.finditer(r"\S+", raw))[1:]:
        c = m.group()
        fields = c.split("/")
        if len(fields) > 3 or fields[0] == "":
            raise _err(path, line, f"expected a corner 'v', 'v/vt', 'v//vn' or 'v/vt/vn', got "
                                   f"{c!r}", m.start() + 1)
        try:
            [int(x) for x in fields if x]
        except ValueError:
            raise _err(path, line, f"expected whole-number indices in corner {c!r}",
                       m.start() + 1) from None
        this = (len(fields) > 1 and fields[1] != "", len(fields) > 2 and fields[2] != "")
        if form is not None and this != form:
            raise _err(path, line, "expected every corner of a face to have the same form "
                                   "(all with vt or none, all with vn or none)", m.start() + 1)
        form = this
    raise _err(path, line, "expected face corners")  # not reached: the caller saw an error


def parse_obj(text: str, path: PathArg | None = None, _fast: bool = True) -> ObjMesh:
    """Parse OBJ text into an :class:`ObjMesh` (see the module docstring for the rules).

    ``v``/``vt``/``vn`` lines of plain files are read by numpy (:mod:`facer.io.objparse`);
    the rest, and every line of a file that is not plain, by a loop over the lines.
    """
    from facer.io.objparse import fast_arrays

    path = None if path is None else str(path)
    fast = fast_arrays(text) if _fast else None
    counts = [0, 0, 0]                      # v, vt, vn lines so far
    v: list[list[float]] = []
    vt: list[list[float]] = []
    vn: list[list[float]] = []
    # faces: corner indices as written, resolved and checked at the end, all at once
    cv: list[int] = []
    ct: list[int] = []
    cn: list[int] = []
    f_line: list[int] = []
    f_raw: list[str] = []
    f_corners: list[int] = []
    f_counts: list[tuple[int, int, int]] = []
    f_form: list[tuple[bool, bool]] = []
    f_part: list[int] = []
    part_names: list[str] = []
    part = -1
    unknown: dict[str, int] = {}
    mtllibs: list[str] = []
    for lineno, raw in _logical_lines(text):
        if fast is not None and raw[:1] == "v":          # read by numpy: only counted
            kind = {" ": 0, "\t": 0, "t": 1, "n": 2}.get(raw[1:2])
            if kind is not None and (kind == 0 or raw[2:3] in (" ", "\t")):
                counts[kind] += 1
                continue
        hash_at = raw.find("#")
        if hash_at >= 0:
            raw = raw[:hash_at]
        parts = raw.split()
        if not parts:
            continue
        kw = parts[0]
        if kw == "v":
            counts[0] += 1
            vals = _floats(parts, 3, 7, path, lineno, "v", raw)
            if len(vals) not in (3, 4, 6, 7):
                raise _err(path, lineno, f"expected 'v x y z [w]' or 'v x y z r g b', got "
                                         f"{len(vals)} numbers")
            v.append(vals[:3])
        elif kw == "vn":
            counts[2] += 1
            vn.append(_floats(parts, 3, 3, path, lineno, "vn", raw))
        elif kw == "vt":
            counts[1] += 1
            uvw = _floats(parts, 1, 3, path, lineno, "vt", raw)
            vt.append((uvw + [0.0])[:2])
        elif kw == "f":
            corners = parts[1:]
            if len(corners) < 3:
                raise _err(path, lineno, f"expected at least 3 corners after 'f', got "
                                         f"{len(corners)}")
            try:
                if "/" not in raw:
                    cv.extend(map(int, corners))
                    form = (False, False)
                    ct.extend([0] * len(corners))
                    cn.extend([0] * len(corners))
                else:
                    form = _corners(corners, cv, ct, cn)
            except ValueError:
                _corner_error(raw, path, lineno)
            f_line.append(lineno)
            f_raw.append(raw)
            f_corners.append(len(corners))
            f_counts.append(tuple(counts))
            f_form.append(form)
            f_part.append(part)
        elif kw == "usemtl":
            name = " ".join(parts[1:]) or "default"
            if name not in part_names:
                part_names.append(name)
            part = part_names.index(name)
        elif kw == "mtllib":
            mtllibs.append(raw.split(None, 1)[1].strip() if len(parts) > 1 else "")
        elif kw in _IGNORED:
            continue
        else:
            unknown.setdefault(kw, lineno)
    for kw, lineno in unknown.items():
        warnings.warn(f"{path or '<text>'}:{lineno}: unknown OBJ keyword {kw!r} ignored",
                      ObjWarning, stacklevel=2)
    if fast is not None:
        if (len(fast["v"]), len(fast["vt"]), len(fast["vn"])) != tuple(counts) or v or vt or vn:
            return parse_obj(text, path, _fast=False)   # a line numpy did not see alike
        v, vt, vn = fast["v"], fast["vt"], fast["vn"]
    if not counts[0]:  # located at the end of the text, where a 'v' line was still awaited
        raise FormatError("expected 'v' lines, got none (empty or not an OBJ file)", path,
                          text.count("\n") + 1)
    points = np.array(v, dtype=np.float64).reshape(-1, 3)
    n = len(points)
    faces = len(f_line)
    m = np.array(f_corners, dtype=np.int64)
    counts = np.array(f_counts, dtype=np.int64).reshape(-1, 3)
    forms = np.array(f_form, dtype=bool).reshape(-1, 2)
    have_t = bool(faces) and bool(forms[:, 0].all())
    have_n = bool(faces) and bool(forms[:, 1].all())
    resolved = []
    for k, (raw_idx, what) in enumerate(((cv, "vertex"), (ct, "texture"), (cn, "normal"))):
        try:
            c = np.array(raw_idx, dtype=np.int64)
        except OverflowError:           # an index beyond int64: out of range by any count
            c = np.array([x if -2**62 < x < 2**62 else 2**62 for x in raw_idx], dtype=np.int64)
        count = np.repeat(counts[:, k], m)
        given = np.ones(len(c), bool) if k == 0 else np.repeat(forms[:, k - 1], m)
        r = np.where(c > 0, c - 1, count + c)
        bad = given & ((c == 0) | (r < 0) | (r >= count))
        if bad.any():
            corner = int(np.flatnonzero(bad)[0])
            face = int(np.searchsorted(np.cumsum(m), corner, side="right"))
            within = corner - int(np.cumsum(m)[face] - m[face])
            token = list(re.finditer(r"\S+", f_raw[face]))[1 + within]
            total = int(count[corner])
            raise _err(path, f_line[face],
                       f"{what} index out of range in corner {token.group()!r}: expected "
                       f"1..{total} or -{total}..-1 ({total} defined so far), got "
                       f"{raw_idx[corner]}", token.start() + 1)
        resolved.append(np.where(given, r, -1))
    # fan triangulation (0, i, i + 1) of every polygon, vectorised
    per_face = m - 2
    tri_face = np.repeat(np.arange(faces), per_face)
    first = np.concatenate([[0], np.cumsum(m)[:-1]]) if faces else np.zeros(0, np.int64)
    step = np.arange(len(tri_face)) - np.repeat(np.cumsum(per_face) - per_face, per_face) + 1
    base = first[tri_face]
    corner_index = np.stack([base, base + step, base + step + 1], axis=1)
    triangles = resolved[0][corner_index].reshape(-1, 3)
    tri_t = resolved[1][corner_index] if have_t else None
    tri_n = resolved[2][corner_index] if have_n else None
    tri_part = np.array(f_part, dtype=np.int64)[tri_face]
    # normals
    normals_from = "faces"
    normals = None
    if len(vn) and tri_n is not None and len(tri_n):
        tn = tri_n.reshape(-1)
        acc = np.zeros((n, 3))
        np.add.at(acc, triangles.reshape(-1), np.asarray(vn, dtype=np.float64)[tn])
        length = np.linalg.norm(acc, axis=1)
        missing = length < 1e-12
        used = np.zeros(n, bool)
        used[triangles.reshape(-1)] = True
        if (missing & used).any():
            normals = None  # corner normals cancel out: fall back to face normals below
        else:
            normals = acc / np.where(missing, 1.0, length)[:, None]
            normals_from = "file"
    elif len(vn) and len(vn) == n and not forms[:, 1].any():
        normals = np.asarray(vn, dtype=np.float64)
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = normals / np.where(length < 1e-12, 1.0, length)
        normals_from = "file"
    if normals is None:
        normals = vertex_normals(points, triangles)
    # texture coordinates
    uv = None
    if len(vt) and tri_t is not None and len(tri_t):
        tt = tri_t.reshape(-1)
        corners_v = triangles.reshape(-1)
        uvs = np.asarray(vt, dtype=np.float64)[:, :2]
        uv = np.zeros((n, 2))
        first = np.full(n, -1, dtype=np.int64)
        order = np.arange(len(corners_v))[::-1]
        first[corners_v[order]] = tt[order]  # the last write is the first corner
        has = first >= 0
        uv[has] = uvs[first[has]]
        seams = np.unique(np.stack([corners_v, tt], 1), axis=0)
        extra = len(seams) - int(has.sum())
        if extra:
            warnings.warn(f"{path or '<text>'}: {extra} extra texture coordinate(s) on UV seams "
                          "dropped (vertex order is kept; each vertex keeps its first vt)",
                          ObjWarning, stacklevel=2)
    parts_out: dict[str, np.ndarray] = {}
    if part_names:
        tp = tri_part
        if (tp < 0).any():
            parts_out["default"] = np.flatnonzero(tp < 0)
        for k, name in enumerate(part_names):
            sel = np.flatnonzero(tp == k)
            if sel.size:
                parts_out[name] = sel
    return ObjMesh(points, normals, uv, triangles, parts_out, normals_from, faces, path,
                   tuple(m for m in mtllibs if m))


def vertex_normals(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(n, 3) unit area-weighted vertex normals; vertices in no triangle get (0, 0, 1).

    points : (n, 3); triangles : (m, 3) int.
    """
    points = np.asarray(points, dtype=np.float64)
    acc = np.zeros_like(points)
    if len(triangles):
        a, b, c = (points[triangles[:, k]] for k in range(3))
        fn = np.cross(b - a, c - a)  # length = 2 * area: area weighting for free
        corners = triangles.reshape(-1)
        for axis in range(3):
            acc[:, axis] = np.bincount(corners, np.repeat(fn[:, axis], 3), len(points))
    length = np.linalg.norm(acc, axis=1)
    out = np.zeros_like(points)
    ok = length > 1e-20
    out[ok] = acc[ok] / length[ok, None]
    out[~ok] = (0.0, 0.0, 1.0)
    return out


def read_obj(path: PathArg) -> ObjMesh:
    """Read an OBJ file; see :func:`parse_obj`."""
    return parse_obj(read_text(path, "OBJ file"), path)


def read_obj_points(path: PathArg) -> tuple[np.ndarray, np.ndarray | None, bytes | None, int]:
    """A fast read of a blendshape set's shape: ``(points, normals, faces, face_count)``.

    points : (n, 3), the ``v`` lines in order; normals : (n, 3) when there is one ``vn`` per
    vertex and no face names them, else None; faces : the bytes from the first ``f`` line on
    (topology is compared as bytes first and parsed only when they differ; None when the
    file uses line continuations); face_count : number of ``f`` lines. Faces are not parsed.
    Numbers are parsed by numpy (:mod:`facer.io.objparse`); a file whose vertex lines are not
    plain is read line by line, and a bad number is reported at its file:line:col.
    """
    from facer.io.objparse import read_obj_points as fast

    return fast(path, line_parser=_vertex_lines_exactly)


def _vertex_lines_exactly(path: PathArg) -> tuple[np.ndarray, np.ndarray | None]:
    """``(points (n, 3), normals (k, 3) or None)`` of the ``v`` and ``vn`` lines, read line by
    line (continuations joined, comments dropped); a bad line raises its located error."""
    v: list[list[float]] = []
    vn: list[list[float]] = []
    for lineno, raw in _logical_lines(read_text(path, "OBJ file")):
        parts = raw.split("#", 1)[0].split()
        if not parts:
            continue
        if parts[0] == "v":
            vals = _floats(parts, 3, 7, path, lineno, "v", raw)
            if len(vals) not in (3, 4, 6, 7):
                raise _err(path, lineno, f"expected 'v x y z [w]' or 'v x y z r g b', got "
                                         f"{len(vals)} numbers")
            v.append(vals[:3])
        elif parts[0] == "vn":
            vn.append(_floats(parts, 3, 3, path, lineno, "vn", raw))
    points = np.array(v, dtype=np.float64).reshape(-1, 3)
    return points, (np.array(vn, dtype=np.float64) if vn else None)
