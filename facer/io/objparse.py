"""Fast reading of OBJ vertex lines: numbers parsed by numpy over the file's bytes.

:func:`read_obj_points` reads what a blendshape set needs of a shape file (its ``v`` lines, its
``vn`` lines when there is one per vertex, and its face text for a topology check) without a
Python loop over lines. :func:`parse_numbers` turns whitespace-separated decimal numbers into
float64 with array operations only:

* the bytes are classified once (digit, sign, ``.``, ``e``/``E``, separator);
* each token's digits form an integer mantissa (int64, up to 18 significant digits) and a
  power of ten (the exponent minus the digits after the point);
* the value is ``mantissa * 10**k`` or ``mantissa / 10**-k``: correctly rounded, as ``float()``
  is, whenever the mantissa is below 2**53 and ``|k| <= 22`` (the common case; other tokens are
  converted by ``float()`` one by one).

Anything else — a character that is not part of a decimal number, a malformed token (``1.2.3``,
``--1``, ``1e``), a line whose number count differs from the others, a comment or a line
continuation inside a ``v`` line — is left to the line parser of :mod:`facer.io.obj`, which
reads it exactly and reports a bad number at its ``file:line:col``.
"""

from __future__ import annotations

from os import PathLike

import re

import numpy as np

from facer.errors import FormatError
from facer.io.text import read_bytes

__all__ = ["parse_numbers", "read_obj_points", "vertex_lines"]

PathArg = str | PathLike[str]

_DIGIT0, _DOT, _MINUS, _PLUS, _E, _E_UP = 48, 46, 45, 43, 101, 69
_NL, _CR, _SPACE, _TAB = 10, 13, 32, 9
_POW10 = 10.0 ** np.arange(23)
_CORNER_NORMAL_RE = re.compile(rb"/[^\s/]*/")



def parse_numbers(buf: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Decimal numbers in ``buf`` ((B,) uint8: digits, signs, ``.``, ``e``, blanks and line
    ends) -> ``(values (N,) float64, token_line (N,) int64)`` (the line of each number,
    counted by LF from 0), or None when a token is not a plain decimal number (the caller
    then parses the text line by line, which finds and locates the bad one).

    Three passes over the bytes (blank or not, digit or not, token edges); the few bytes that
    are not digits (signs, points, exponents) are checked token by token with array
    operations; mantissas are summed per token layout (tokens of one length with the point
    at one place form one block, whose digits times their place values is one matrix-vector
    product). No Python loop but over the layouts, and over tokens of 16 or more significant
    digits or exponents beyond 10**22 (converted by ``float()``).
    """
    if buf.size == 0:
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    sep = buf <= 32
    if (buf < 9).any() or ((buf > 13) & (buf < 32)).any() or (buf > 127).any():
        return None
    dig = buf - np.uint8(_DIGIT0)              # wraps: digits are 0..9
    is_digit = dig <= 9
    edge = np.flatnonzero(np.diff(np.concatenate(([1], sep.view(np.int8), [1]))))
    starts, ends = edge[0::2], edge[1::2]      # token i is buf[starts[i]:ends[i]]
    n = starts.size
    if n == 0:
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    lines = np.searchsorted(np.flatnonzero(buf == _NL), starts)
    odd = np.flatnonzero(~(is_digit | sep))    # signs, points, exponent letters
    ch = buf[odd]
    otok = np.searchsorted(starts, odd, side="right") - 1
    is_e = (ch == _E) | (ch == _E_UP)
    is_dot = ch == _DOT
    is_sign = (ch == _MINUS) | (ch == _PLUS)
    if not (is_e | is_dot | is_sign).all():
        return None
    end_m = ends.copy()                        # end of the mantissa (the 'e' or the end)
    expo = np.zeros(n, dtype=np.int64)
    e_pos, e_tok = odd[is_e], otok[is_e]
    if e_pos.size:
        if (np.diff(e_tok) == 0).any():
            return None
        end_m[e_tok] = e_pos
        width = ends[e_tok] - e_pos - 1        # bytes after the 'e'
        if (width < 1).any() or (width > 4).any():
            return None
        pad = np.append(buf, np.zeros(5, np.uint8))
        tail = np.stack([pad[e_pos + 1 + i] for i in range(4)], 1)     # (E, 4)
        cols = np.arange(4)
        inside = cols < width[:, None]
        lead = (tail[:, 0] == _MINUS) | (tail[:, 0] == _PLUS)
        digit_at = inside & ~(lead[:, None] & (cols == 0))
        tail_digit = (tail - np.uint8(_DIGIT0)) <= 9
        if (digit_at & ~tail_digit).any() or not digit_at.any(1).all():
            return None
        place = np.cumsum(digit_at[:, ::-1], 1)[:, ::-1] - 1          # rank from the right
        dv = np.where(digit_at, tail.astype(np.int64) - _DIGIT0, 0)
        e_val = (dv * 10 ** np.clip(place, 0, 3)).sum(1)
        expo[e_tok] = np.where(tail[:, 0] == _MINUS, -e_val, e_val)
    # signs: at a token's start, or right after its 'e'
    s_pos, s_tok = odd[is_sign], otok[is_sign]
    after_e = np.zeros(buf.size + 1, dtype=bool)
    after_e[e_pos + 1] = True
    if not ((s_pos == starts[s_tok]) | after_e[s_pos]).all():
        return None
    signed = np.zeros(n, dtype=bool)
    lead_sign = s_pos == starts[s_tok]
    signed[s_tok[lead_sign]] = True
    negative = signed & (buf[starts] == _MINUS)
    # the point: one at most, in the mantissa
    d_pos, d_tok = odd[is_dot], otok[is_dot]
    if (np.diff(d_tok) == 0).any() or (d_pos >= end_m[d_tok]).any():
        return None
    m_start = starts + signed
    dot_off = np.full(n, -1, dtype=np.int64)   # the point's place in the mantissa, -1: none
    dot_off[d_tok] = d_pos - m_start[d_tok]
    has_dot = dot_off >= 0
    m_len = end_m - m_start
    n_digits = m_len - has_dot
    if (n_digits < 1).any():
        return None
    frac = np.where(has_dot, m_len - dot_off - 1, 0)
    # mantissas: one block per layout (length, place of the point)
    mant = np.zeros(n)
    short = np.flatnonzero(m_len <= 40)        # longer ones are converted by float()
    layout = m_len[short] * 64 + dot_off[short] + 1
    kinds, inverse = np.unique(layout, return_inverse=True)
    order = np.argsort(inverse, kind="stable")
    bounds = np.searchsorted(inverse[order], np.arange(kinds.size + 1))
    for g, key in enumerate(kinds):
        length, point = int(key // 64), int(key % 64) - 1
        which = short[order[bounds[g]:bounds[g + 1]]]
        digits_right = np.arange(length)[::-1] - (np.arange(length) < point)
        weights = np.where(np.arange(length) == point, 0.0,
                           10.0 ** np.maximum(digits_right, 0))
        block = dig[m_start[which, None] + np.arange(length)]
        if point >= 0:
            block[:, point] = 0
        mant[which] = block.astype(np.float64) @ weights
    k = expo - frac
    kk = np.abs(np.clip(k, -22, 22))
    values = np.where(k >= 0, mant * _POW10[kk], mant / _POW10[kk])
    slow = np.flatnonzero((n_digits > 15) | (np.abs(k) > 22) | (m_len > 40))
    for t in slow:                             # rare: 16+ digits or a large exponent
        values[t] = abs(float(bytes(buf[starts[t]:ends[t]])))
    return np.where(negative, -values, values), lines


def vertex_lines(data: bytes, keyword: bytes) -> tuple[np.ndarray, int] | None:
    """The numbers of every ``keyword`` line (``b"v"``, ``b"vn"``) of OBJ bytes.

    Returns ``(rows (L, w) float64, L)`` with ``w`` the count of numbers on each such line
    (all lines alike), or None when the lines are not plain (a comment, a continuation, a
    line starting with a blank, lines of different widths, a token that is not a decimal
    number): then the caller parses the text line by line.
    """
    b = np.frombuffer(data, dtype=np.uint8)
    if b.size == 0:
        return np.zeros((0, 3)), 0
    nl = np.flatnonzero(b == _NL)
    starts = np.concatenate([[0], nl + 1])
    ends = np.concatenate([nl, [b.size]])
    starts, ends = starts[starts < b.size], ends[starts < b.size]
    k = len(keyword)
    ok_len = ends - starts > k
    cand = starts[ok_len]
    match = np.ones(cand.size, dtype=bool)
    for i, ch in enumerate(keyword):
        match &= b[cand + i] == ch
    after = b[cand + k]
    match &= (after == _SPACE) | (after == _TAB)
    sel_start = cand[match] + k
    sel_end = ends[ok_len][match]
    if sel_start.size == 0:
        return np.zeros((0, 3)), 0
    first_bytes = b[starts]
    if ((first_bytes == _SPACE) | (first_bytes == _TAB)).any():
        return None                    # an indented line: let the line parser decide
    if (sel_start[1:] - k - 1 == sel_end[:-1]).all():   # one block of such lines: a slice
        buf = b[sel_start[0]:sel_end[-1]].copy()
        buf[sel_start[1:] - k - sel_start[0] + np.arange(k)[:, None]] = _SPACE
    else:
        lengths = sel_end - sel_start + 1  # with the line's LF (or one byte past the end)
        offs = np.repeat(sel_start - np.concatenate([[0], np.cumsum(lengths)[:-1]]), lengths)
        buf = np.append(b, np.uint8(_NL))[np.arange(int(lengths.sum())) + offs]
        buf[np.cumsum(lengths) - 1] = _NL
    parsed = parse_numbers(buf)
    if parsed is None:
        return None
    values, line = parsed
    counts = np.bincount(line, minlength=sel_start.size)
    widths = set(np.unique(counts).tolist())
    if len(widths) != 1:
        return None
    w = widths.pop()
    return values.reshape(-1, w), sel_start.size


def read_obj_points(path: PathArg, line_parser=None):
    """A fast read of a blendshape set's shape: ``(points, normals, faces, face_count)``.

    points : (n, 3) float64, the ``v`` lines in order; normals : (n, 3) when there is one
    ``vn`` per vertex and no face names them, else None; faces : the bytes from the first
    ``f`` line on, line endings as LF (topology is compared as bytes first and parsed only
    when they differ; None when the file uses line continuations); face_count : number of
    ``f`` lines. Faces are not parsed here.

    ``line_parser(path) -> (points, normals)`` reads the vertex lines exactly where they are
    not plain (see :func:`vertex_lines`); it raises the located error for a bad number.
    """
    data = read_bytes(path, "OBJ file")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    split = 0 if data.startswith((b"f ", b"f\t")) else data.find(b"\nf ") + 1
    tab = data.find(b"\nf\t") + 1
    if tab and (not split or tab < split):
        split = tab
    if not split and not data.startswith((b"f ", b"f\t")):
        split = len(data)
    head, tail = data[:split], data[split:]
    late = b"\nv " in tail or b"\nv\t" in tail or b"\nvn " in tail
    if late:
        head = data
    face_count = tail.count(b"\nf ") + tail.count(b"\nf\t") + (1 if tail[:2] in (b"f ", b"f\t")
                                                              else 0)
    faces = None if b"\\\n" in data else tail
    rows = vertex_lines(head, b"v")
    normals_rows = vertex_lines(head, b"vn") if b"\nvn" in head or head.startswith(b"vn") else (
        np.zeros((0, 3)), 0)
    plain = (rows is not None and normals_rows is not None and rows[0].shape[1] in (3, 4, 6, 7)
             and rows[1] > 0 and (normals_rows[1] == 0 or normals_rows[0].shape[1] == 3)
             and np.isfinite(rows[0]).all() and np.isfinite(normals_rows[0]).all())
    if not plain:
        if line_parser is None:
            raise FormatError("expected plain 'v x y z' lines", path)
        points, vn = line_parser(path)
    else:
        points = np.ascontiguousarray(rows[0][:, :3])
        vn = normals_rows[0] if normals_rows[1] else None
    if not len(points):
        raise FormatError("expected 'v' lines, got none (empty or not an OBJ file)", path)
    normals = None
    if vn is not None and len(vn) == len(points) and not _names_normals(tail):
        normals = vn
    return points, normals, faces, face_count


def _names_normals(tail: bytes) -> bool:
    """Whether face corners name normals (``v//vn`` or ``v/vt/vn``)."""
    return _CORNER_NORMAL_RE.search(tail) is not None
