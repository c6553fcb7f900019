"""Wavefront OBJ meshes and OBJ blendshape sets (a neutral OBJ plus one OBJ per expression).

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

Blendshape sets (:func:`read_obj_set`)::

    face/neutral.obj          the neutral (its stem names the rule below)
    face/jawOpen.obj          one OBJ per expression, same vertex order
    face/mouthSmile_L.obj

The neutral is the OBJ whose stem holds one of the words ``neutral``, ``base``, ``basis``,
``rest`` or ``default`` (without case; words are separated by ``_``, ``-``, ``.``, blanks and
lower-to-upper case changes): ``neutral.obj``, ``head_neutral.obj``,
``generic_neutral_mesh.obj``, ``headNeutral.obj``. When several stems match, the one with the
word earliest in that list wins (``neutral`` before ``base``); a tie is refused, and
``neutral=`` names the file outright. When the word ends the stem, the part before it
(``head_``) is a prefix removed from the shape names (``head_jawOpen.obj`` -> ``jawOpen``).
Every shape must have the neutral's vertex count; when it has faces they must be the
neutral's. Deltas ``shape - neutral`` are kept where they exceed ``tol``.

Identity shapes (:data:`IDENTITY_RULE`): a shape whose name starts with ``identity`` (without
case: ``identity000.obj``, ``Identity_12.obj``) changes who the face is, not what it does. It
is kept apart from the expressions (``ObjSet.identity``), loaded as a DOF of kind
``"identity"`` (range -3..3, 1 is the shape as published) that no AU map, preset or emotion
drives, and listed on its own by ``facer info``.

Parts and transparency: ``usemtl`` names become parts by :func:`canonical_part`. A
``mtllib`` file beside the OBJ gives each material's opacity (``d``, else ``1 - Tr``) and
diffuse colour (``Kd``); without them, the transparent layers of published eye rigs are known
by name (:data:`TRANSPARENT_PARTS`: cornea, tear film / lacrimal fluid, eye blend, eye
occlusion, eyelash cards) and drawn see-through, so none of them hides an iris.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

import numpy as np

from facer.errors import FormatError
from facer.io.text import read_text

__all__ = [
    "ObjMesh",
    "ObjWarning",
    "parse_obj",
    "read_obj",
    "read_obj_points",
    "ObjSet",
    "read_obj_set",
    "find_neutral",
    "vertex_normals",
    "canonical_part",
    "shape_names",
    "load_obj_set",
    "NEUTRAL_WORDS",
    "IDENTITY_RULE",
    "TRANSPARENT_PARTS",
]

NEUTRAL_WORDS = ("neutral", "base", "basis", "rest", "default")
#: a shape is an identity shape when its name matches this (case ignored)
IDENTITY_RULE = re.compile(r"identity", re.I)
#: see-through layers known by name: part -> (opacity, sRGB colour 0..1)
TRANSPARENT_PARTS = {
    "cornea": (0.15, (1.0, 1.0, 1.0)),
    "tear_film": (0.1, (0.9, 0.9, 0.95)),
    "eye_blend": (0.2, (0.8, 0.7, 0.68)),
    "eye_occlusion": (0.25, (0.35, 0.25, 0.22)),
    "eyelashes": (0.55, (0.08, 0.06, 0.05)),
}
_WORD_RE = re.compile(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|[0-9]+")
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


# ==========================================================================================
# blendshape sets
# ==========================================================================================
@dataclass(frozen=True)
class ObjSet:
    """A neutral mesh and its expression shapes (dense, file vertex order).

    neutral : the neutral :class:`ObjMesh`
    names : shape names in order (file stems with the set's prefix removed)
    points : {name: (n, 3) float64}; normals : {name: (n, 3) or None}
    paths : {name: file}
    identity : the names (among ``names``) of identity shapes (:data:`IDENTITY_RULE`)
    """

    neutral: ObjMesh
    names: tuple[str, ...]
    points: dict[str, np.ndarray]
    normals: dict[str, np.ndarray | None]
    paths: dict[str, str]
    identity: tuple[str, ...] = ()

    def targets(self, tol: float = 1e-6, release: bool = False):
        """Sparse :class:`~facer.morph.MorphTarget` per shape (deltas above ``tol``);
        ``release=True`` drops each dense shape from ``points`` once its target is made (a
        set's dense shapes and its targets need not be held at once).

        Normal deltas: when the neutral's normals come from its file and the shape has one
        ``vn`` per vertex, ``shape vn - neutral normal``; otherwise the difference of the
        area-weighted normals of the shape and of the neutral over the neutral's triangles
        (so shading follows the shape).
        """
        from facer.morph import MorphTarget

        base = self.neutral
        tris = base.triangles
        geometric_base = None
        out = []
        for name in self.names:
            pts = self.points[name]
            nrm = self.normals[name]
            if nrm is not None and base.normals_from == "file":
                length = np.linalg.norm(nrm, axis=1, keepdims=True)
                nrm = nrm / np.where(length < 1e-12, 1.0, length)
                base_n = base.normals
            else:
                if geometric_base is None:
                    geometric_base = vertex_normals(base.points, tris)
                nrm = vertex_normals(pts, tris)
                base_n = geometric_base
            out.append(MorphTarget.from_dense(name, base.points, pts, base_n, nrm, tol=tol))
            if release:
                del self.points[name], pts
                self.normals[name] = None
        return out


def _stem_words(stem: str) -> list[str]:
    """Lower-case words of a file stem: split at ``_ - .`` and blanks, and at case changes."""
    return [w.lower() for part in re.split(r"[_\-.\s]+", stem) for w in _WORD_RE.findall(part)]


def find_neutral(paths: Sequence[PathArg]) -> tuple[Path, str]:
    """The neutral among OBJ ``paths`` and the prefix to strip from shape names.

    See the module docstring for the rule; raises :class:`FormatError` naming the first few
    files and their count when none or several match.
    """
    from facer.errors import name_list

    folders = {Path(p).parent for p in paths}
    where = folders.pop() if len(folders) == 1 else None
    best: dict[int, list[Path]] = {}
    for p in map(Path, paths):
        words = _stem_words(p.stem)
        ranks = [NEUTRAL_WORDS.index(w) for w in words if w in NEUTRAL_WORDS]
        if ranks:
            best.setdefault(min(ranks), []).append(p)
    if not best:
        names = name_list(sorted(Path(p).name for p in paths))
        raise FormatError(f"expected a neutral OBJ (a stem with the word "
                          f"{', '.join(NEUTRAL_WORDS)}: neutral.obj, head_neutral.obj, "
                          f"generic_neutral_mesh.obj), got none among {names}; pass --neutral "
                          f"FILE to name it", where)
    hits = best[min(best)]
    if len(hits) > 1:
        raise FormatError(f"expected one neutral OBJ, got several: "
                          f"{name_list(sorted(h.name for h in hits))}; pass --neutral FILE to "
                          f"choose", where)
    return hits[0], _prefix(hits[0])


def _prefix(neutral: Path) -> str:
    """The shape-name prefix a neutral's stem gives: what comes before a final neutral word
    (``head_`` of ``head_neutral``), else none."""
    stem = neutral.stem
    low = stem.lower()
    for word in NEUTRAL_WORDS:
        if low.endswith(word) and len(stem) > len(word):
            before = stem[:-len(word)]
            if before[-1] in "_-." or (before[-1].islower() and stem[-len(word)].isupper()):
                return before
    return ""


def read_obj_set(source: PathArg | Iterable[PathArg], neutral: PathArg | None = None,
                 ) -> ObjSet:
    """Read a blendshape set: a folder of OBJs, or a list of OBJ files.

    ``neutral`` names the neutral file explicitly (then every other OBJ is a shape);
    otherwise it is found by :func:`find_neutral`. Shapes are read in name order.
    """
    if isinstance(source, (str, PathLike)):
        folder = Path(source)
        if not folder.is_dir():
            raise FormatError("expected a folder of OBJ files, got no such folder", folder)
        files = sorted(p for p in folder.iterdir() if p.suffix.lower() == ".obj"
                       and not p.name.startswith("."))
    else:
        files = [Path(p) for p in source]
        folder = None
    if neutral is not None:
        neutral_path = Path(neutral)
        if folder is not None and not neutral_path.is_absolute() and not neutral_path.exists():
            neutral_path = folder / neutral_path
        prefix = _prefix(neutral_path)
    else:
        if not files:
            raise FormatError("expected OBJ files in the folder, got none", folder)
        neutral_path, prefix = find_neutral(files)
    shapes = [p for p in files if p.resolve() != neutral_path.resolve()]
    base = read_obj(neutral_path)
    names: list[str] = []
    points: dict[str, np.ndarray] = {}
    normals: dict[str, np.ndarray | None] = {}
    paths: dict[str, str] = {}
    base_faces = None
    for p in shapes:
        name = p.stem[len(prefix):] if prefix and p.stem.startswith(prefix) else p.stem
        if not name:
            raise FormatError("expected a shape name after the prefix, got an empty one", p)
        if name in points:
            raise FormatError(f"two shapes are named {name!r}: {paths[name]} and {p}")
        pts, nrm, faces, face_count = read_obj_points(p)
        if len(pts) != len(base.points):
            raise FormatError(f"shape {name!r}: mismatched topology: expected "
                              f"{len(base.points)} vertices like the neutral "
                              f"{neutral_path.name}, got {len(pts)}", p)
        if face_count:
            if base_faces is None:
                base_faces = read_obj_points(neutral_path)[2]
            if faces is None or faces != base_faces:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", ObjWarning)
                    tris = read_obj(p).triangles
                if tris.shape != base.triangles.shape or not np.array_equal(
                        tris, base.triangles):
                    raise FormatError(
                        f"shape {name!r}: mismatched topology: expected the neutral's "
                        f"{base.face_count} faces ({len(base.triangles)} triangles), got "
                        f"{face_count} faces ({len(tris)} triangles) with other vertices",
                        p)
        names.append(name)
        points[name] = pts
        normals[name] = nrm
        paths[name] = str(p)
    identity = tuple(n for n in names if IDENTITY_RULE.match(n))
    return ObjSet(base, tuple(names), points, normals, paths, identity)


# ==========================================================================================
# blendshape set -> Character
# ==========================================================================================
_PART_WORDS = (
    ("occlusion", "eye_occlusion"), ("lacrimal", "tear_film"), ("tear", "tear_film"),
    ("eyeblend", "eye_blend"), ("eye_blend", "eye_blend"), ("eye blend", "eye_blend"),
    ("pupil", "pupil"), ("iris", "iris"), ("cornea", "cornea"), ("lash", "eyelashes"),
    ("brow", "brows"), ("sclera", "sclera"), ("eyeball", "sclera"), ("eye", "sclera"),
    ("teeth", "teeth"), ("tooth", "teeth"), ("gum", "gums"), ("tongue", "tongue"),
    ("lip", "lips"), ("mouth", "mouth"), ("oral", "mouth"), ("hair", "hair"),
)


def canonical_part(material: str) -> str:
    """The mesh part of a material name, in the renderer's vocabulary.

    Matched by words in the name, ignoring case, first match wins: occlusion (eye_occlusion),
    lacrimal / tear (tear_film), eye blend (eye_blend), pupil, iris, cornea,
    lash (eyelashes), brow (brows), sclera / eyeball / eye (sclera), teeth / tooth, gum (gums),
    tongue, lip (lips), mouth / oral (mouth), hair; anything else (``Material.001``, ``head``)
    is skin. ``Eye_L_Mat`` -> sclera, ``EyebrowMat`` -> brows, ``teethLower`` -> teeth.
    """
    low = material.lower()
    for word, part in _PART_WORDS:
        if word in low:
            return part
    return "skin"


def shape_names(names: Sequence[str]) -> dict[str, str]:
    """``{file shape name: target name}``: ARKit spellings become ARKit names.

    ``mouthSmile_L`` -> ``mouthSmileLeft``; a half of a whole ARKit shape keeps its side in the
    ARKit style (``browInnerUp_L`` -> ``browInnerUpLeft``); other names are kept. Two names
    that normalise to one target raise :class:`FormatError` naming both.
    """
    from facer.io.arkit import arkit_name

    out: dict[str, str] = {}
    seen: dict[str, str] = {}
    for name in names:
        hit = arkit_name(name)
        if hit is None:
            target = name
        else:
            arkit, side = hit
            target = arkit if side is None else arkit + ("Left" if side == "L" else "Right")
        if target in seen:
            raise FormatError(f"shapes {seen[target]!r} and {name!r} both name the target "
                              f"{target!r}; keep one")
        seen[target] = name
        out[name] = target
    return out


def load_obj_set(source: PathArg | Iterable[PathArg], neutral: PathArg | None = None,
                 tol: float = 1e-6, name: str | None = None, cache: bool = True):
    """A :class:`~facer.character.Character` from an OBJ blendshape set; see
    :func:`facer.io.objload.load_obj_set` (parts, transparency, identity DOFs, the cache)."""
    from facer.io.objload import load_obj_set as load

    return load(source, neutral, tol=tol, name=name, cache=cache)
