"""Fast reading of OBJ vertex lines: only the ``v`` (and ``vn``) lines are parsed, over the
file's bytes, without a Python loop over lines.

:func:`read_obj_points` reads what a blendshape set needs of a shape file (its ``v`` lines, its
``vn`` lines when there is one per vertex, and its face text for a topology check):

* the bytes are read once; CR and CR LF line ends become LF;
* one numpy pass finds the line starts; each line's first bytes say whether it is a ``v``,
  ``vn`` or ``f`` line; the ``v`` lines are usually one block at the top of the file (one
  slice, no copy of lines), else the runs of them are joined;
* the block is split into tokens once (``bytes.split``); when every line holds exactly the
  keyword and three tokens, the numbers are converted by numpy from the bytes tokens, with
  the values of ``float()`` (NumPy raises on a token that is not a number); other blocks go
  to ``numpy.loadtxt`` (columns 1-3, ``#`` comments: ``w`` and vertex colours);
* the faces are not parsed: their bytes are compared with the neutral's.

Whatever the fast path does not take as plain -- a non-number, ``nan``/``inf``, a short line,
an indented ``v`` line, a line continuation -- is read again by the exact line parser of
:mod:`facer.io.obj`, which reports the bad number at its ``file:line:col``.
"""

from __future__ import annotations

import io
import re
from os import PathLike

import numpy as np

from facer.errors import FormatError
from facer.io.text import read_bytes

__all__ = ["read_obj_points", "vertex_block", "fast_arrays"]

PathArg = str | PathLike[str]

_CORNER_NORMAL_RE = re.compile(rb"/[^\s/]*/")           # v//vn or v/vt/vn
_INDENTED_V_RE = re.compile(rb"^[ \t]+vn?[ \t]", re.M)


def vertex_block(data: bytes, keyword: bytes) -> bytes:
    """The ``keyword`` lines (``b"v"``, ``b"vn"``) of LF-ended OBJ bytes, as one bytes block."""
    tag, tab = keyword + b" ", keyword + b"\t"
    found = [0 if data.startswith(t) else data.find(b"\n" + t) + 1 for t in (tag, tab)]
    found = [f for f, t in zip(found, (tag, tab)) if f > 0 or data.startswith(t)]
    if not found:
        return b""
    first = min(found)
    last = max(data.rfind(b"\n" + tag), data.rfind(b"\n" + tab))
    end = data.find(b"\n", last + 1) if last >= first else data.find(b"\n", first)
    end = len(data) if end < 0 else end + 1
    block = data[first:end]
    lines = block.count(b"\n") + (not block.endswith(b"\n"))
    if block.count(b"\n" + tag) + block.count(b"\n" + tab) + 1 == lines:
        return block                            # one block of such lines: a slice
    pattern = re.compile(rb"^" + re.escape(keyword) + rb"[ \t][^\n]*\n?", re.M)
    return b"".join(pattern.findall(block))


def _split_parse(block: bytes, keyword: bytes, lines: int) -> np.ndarray | None:
    """(lines, 3) numbers of a block of ``lines`` lines each starting with ``keyword``, or
    None unless every line is exactly ``keyword x y z``.

    The block is split into tokens once; the lines hold four tokens each exactly when every
    fourth token is the keyword (a keyword among the numbers fails to convert below). The
    number tokens are converted by ``float`` (numpy's conversion of a bytes token), so the
    values are those of the line parser.
    """
    tokens = block.split()
    if len(tokens) != 4 * lines or tokens[::4].count(keyword) != lines:
        return None
    del tokens[::4]
    try:
        rows = np.array(tokens, dtype=np.float64).reshape(lines, 3)
    except ValueError:
        return None
    return rows


def _parse_block(block: bytes, keyword: bytes = b"v", lines: int | None = None
                 ) -> np.ndarray | None:
    """(L, 3) numbers of ``v``/``vn`` lines, or None when the C readers refuse them."""
    if not block:
        return np.zeros((0, 3))
    rows = None
    if lines is not None:
        rows = _split_parse(block, keyword, lines)
    if rows is None:
        try:
            rows = np.loadtxt(io.BytesIO(block), usecols=(1, 2, 3), comments="#", ndmin=2,
                              dtype=np.float64)
        except ValueError:
            return None
    return rows if np.isfinite(rows).all() else None


def _lines_block(data: bytes, starts: np.ndarray, ends: np.ndarray, which: np.ndarray
                 ) -> bytes:
    """The lines ``which`` (indices into ``starts``/``ends``, in order) of ``data`` as one
    block: one slice when they are consecutive, else one slice per run of consecutive ones."""
    if not which.size:
        return b""
    if which[-1] - which[0] + 1 == which.size:
        return data[starts[which[0]]:ends[which[-1]]]
    cut = np.flatnonzero(np.diff(which) != 1) + 1
    first = np.concatenate(([which[0]], which[cut]))
    last = np.concatenate((which[cut - 1], [which[-1]]))
    return b"".join(data[a:b] for a, b in zip(starts[first].tolist(), ends[last].tolist()))


def read_obj_points(path: PathArg, line_parser=None):
    """A fast read of a blendshape set's shape: ``(points, normals, faces, face_count)``.

    points : (n, 3) float64, the ``v`` lines in order; normals : (n, 3) when there is one
    ``vn`` per vertex and no face names them, else None; faces : the bytes from the first
    ``f`` line on, line ends as LF (topology is compared as bytes first and parsed only when
    they differ; None when the file uses line continuations); face_count : number of ``f``
    lines. Faces are not parsed here.

    ``line_parser(path) -> (points, normals or None)`` reads the vertex lines exactly where
    they are not plain (see the module docstring); it raises the located error for a bad one.
    """
    data = read_bytes(path, "OBJ file")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    # one table of line starts; each line's first three bytes say what it is
    raw = np.frombuffer(data, dtype=np.uint8)
    starts = np.flatnonzero(raw == 10) + 1
    starts = np.concatenate(([0], starts[starts < len(data)]))
    ends = np.append(starts[1:], len(data))
    padded = np.zeros(len(data) + 3, dtype=np.uint8)
    padded[:len(data)] = raw
    c0, c1, c2 = padded[starts], padded[starts + 1], padded[starts + 2]
    blank1 = (c1 == 32) | (c1 == 9)
    is_v = (c0 == 118) & blank1
    is_vn = (c0 == 118) & (c1 == 110) & ((c2 == 32) | (c2 == 9))
    is_f = (c0 == 102) & blank1
    f_lines = np.flatnonzero(is_f)
    split = int(starts[f_lines[0]]) if f_lines.size else len(data)
    tail = data[split:]
    face_count = int(f_lines.size)
    continued = b"\\" in data and b"\\\n" in data       # a one-byte search first
    faces = None if continued else tail
    points = vn = None
    indented = bool(((c0 == 32) | (c0 == 9)).any()) and (
        _INDENTED_V_RE.search(data) is not None)
    if not continued and not indented:
        v_lines, vn_lines = np.flatnonzero(is_v), np.flatnonzero(is_vn)
        points = _parse_block(_lines_block(data, starts, ends, v_lines), b"v", v_lines.size)
        vn = _parse_block(_lines_block(data, starts, ends, vn_lines), b"vn", vn_lines.size)
    del raw, padded
    if points is None or vn is None:
        if line_parser is None:
            raise FormatError("expected plain 'v x y z' lines", path)
        points, vn = line_parser(path)
    elif not len(vn):
        vn = None
    if not len(points):  # located at the end of the file, where a 'v' line was still awaited
        raise FormatError("expected 'v' lines, got none (empty or not an OBJ file)", path,
                          data.count(b"\n") + 1)
    normals = None
    if vn is not None and len(vn) == len(points) and not _CORNER_NORMAL_RE.search(tail):
        normals = vn
    return points, normals, faces, face_count


def fast_arrays(text: str) -> dict[str, np.ndarray] | None:
    """``{"v": (n, 3), "vt": (t, 2), "vn": (k, 3)}`` of OBJ text read as above, or
    None when the text is not plain enough for it (the line loop of
    :func:`facer.io.obj.parse_obj` then reads everything)."""
    if "\\" in text:
        return None
    data = text.encode("utf-8", "surrogateescape")
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    if (b"\n " in data or b"\n\t" in data) and _INDENTED_V_RE.search(data):
        return None
    out = {}
    for key, cols in (("v", 3), ("vt", 2), ("vn", 3)):
        block = vertex_block(data, key.encode())
        if key == "vt" and block:
            try:
                rows = np.loadtxt(io.BytesIO(block), usecols=(1, 2),
                                  comments="#", ndmin=2)
            except ValueError:
                return None
            if not np.isfinite(rows).all():
                return None
        else:
            rows = _parse_block(block)
            if rows is None:
                return None
        out[key] = rows.reshape(-1, cols)
    return out
