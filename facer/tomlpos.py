"""Where things are in a TOML text: file:line:col for the errors of every TOML reader.

:mod:`tomllib` gives values, not where they are. Every reader of facer's TOML files (AU maps,
rigs, clips, emotion presets, the ARKit table) reads them through this module, so that a
problem found in a value is reported at the key or value that holds it::

    data, pos = read_toml("smile.toml", "preset")   # syntax errors: file:line:col
    raise pos.error("fps: expected a positive number, got -1", ("fps",), value=True)
    # smile.toml:3:7: fps: expected a positive number, got -1

* :class:`TomlPositions` scans the text once: ``{key path: (line, col)}`` of every key and
  value, 1-based. :meth:`TomlPositions.find` gives the position of a key path, or of the
  nearest enclosing key it has (a problem is never left unlocated when its table is known).
* :func:`toml_error` turns a :class:`tomllib.TOMLDecodeError` into a located
  :class:`~facer.errors.FormatError`, also for the errors tomllib reports "at end of document"
  (located just after the last non-blank character: where the missing text belongs).
* :func:`loads` and :func:`read_toml` parse text / a file and return ``(data, positions)``.
* :func:`guard` checks a text against the limits below in one linear pass before
  :mod:`tomllib` sees it (tomllib recurses per nesting level, takes quadratic time over dotted
  key parts and raises ValueError on integers past Python's digit limit): a text over a limit
  is refused at the line and column where it goes over.

Limits (module constants, the same for every TOML file facer reads): at most
:data:`MAX_BYTES` (8 MiB) of text, arrays and inline tables nested at most :data:`MAX_DEPTH`
(32) deep, keys of at most :data:`MAX_KEY_PARTS` (32) dotted parts, numbers of at most
:data:`MAX_NUMBER_CHARS` (100) characters.

TOML files are UTF-8 (the TOML specification); other bytes are refused at their line and
column. This module uses the standard library only and belongs to no single layer.
"""

from __future__ import annotations

import bisect
import re
import tomllib
from collections.abc import Sequence
from os import PathLike
from typing import Any

from facer.errors import FormatError

__all__ = ["TomlPositions", "toml_error", "loads", "read_toml", "guard",
           "MAX_BYTES", "MAX_DEPTH", "MAX_KEY_PARTS", "MAX_NUMBER_CHARS"]

PathArg = str | PathLike[str]
Position = tuple[int, int]

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_NEWLINE = re.compile(r"\r\n|\n|\r")
_TOML_ERR_AT = re.compile(r"\(at line (\d+), column (\d+)\)")

MAX_BYTES = 8 * 2**20
MAX_DEPTH = 32
MAX_KEY_PARTS = 32
MAX_NUMBER_CHARS = 100

# One token of the guard's scan: strings (all four kinds; an unterminated one ends at its line
# end or the text's end, and tomllib reports it), comments, bare words (keys, numbers, dates,
# booleans), a dot, blanks, and any other single character.
_GUARD_TOKEN = re.compile(r'''
    (?P<s>"""(?:[^"\\]|\\[\s\S]|"(?!""))*(?:"{3,5})?
        | \'\'\'(?:[^']|'(?!''))*(?:'{3,5})?
        | "(?:[^"\\\r\n]|\\.)*"?
        | '[^'\r\n]*'?)
  | (?P<c>\#[^\r\n]*)
  | (?P<w>[A-Za-z0-9_+:-]+)
  | (?P<d>\.)
  | (?P<b>[ \t]+)
  | (?P<o>[\s\S])
''', re.VERBOSE)


# ------------------------------------------------------------------------------------------
# Reading
# ------------------------------------------------------------------------------------------

def loads(text: str, path: PathArg | None = "<text>") -> tuple[dict[str, Any], TomlPositions]:
    """Parse TOML ``text``: ``(data, positions)``; a syntax error raises a located
    :class:`FormatError`. ``path`` names the text in messages (None: line:col alone)."""
    guard(text, path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise toml_error(err, path, text) from None
    return data, TomlPositions(text, path)


def guard(text: str, path: PathArg | None = "<text>") -> None:
    """Refuse ``text`` when it goes over a limit of the module docstring: a
    :class:`FormatError` at the line and column where it does. One linear pass."""
    if len(text) > MAX_BYTES:
        raise FormatError(f"expected a TOML text of at most {MAX_BYTES} characters, got "
                          f"{len(text)}", path)
    depth = 0
    parts = 0          # dotted parts of the key (or number, date) being read
    dotted = False     # the last significant token was a dot after a part
    run_start = 0
    for m in _GUARD_TOKEN.finditer(text):
        kind = m.lastgroup
        if kind == "b":
            continue
        if kind in ("s", "w"):
            size = m.end() - m.start()
            if kind == "w" and size > MAX_NUMBER_CHARS and text[m.start()] in "0123456789+-":
                raise FormatError(f"expected a number of at most {MAX_NUMBER_CHARS} "
                                  f"characters, got {size}", path, *_line_col(text, m.start()))
            if dotted:
                parts += 1
                if parts > MAX_KEY_PARTS:
                    raise FormatError(f"expected a key of at most {MAX_KEY_PARTS} dotted "
                                      "parts, got more", path, *_line_col(text, run_start))
            else:
                parts, run_start = 1, m.start()
            dotted = False
            continue
        if kind == "d":
            dotted = parts > 0 and not dotted
            if not dotted:
                parts = 0
            continue
        parts, dotted = 0, False
        if kind == "o":
            c = text[m.start()]
            if c in "[{":
                depth += 1
                if depth > MAX_DEPTH:
                    raise FormatError(f"expected arrays and inline tables nested at most "
                                      f"{MAX_DEPTH} deep, got deeper", path,
                                      *_line_col(text, m.start()))
            elif c in "]}":
                depth = max(depth - 1, 0)


def read_toml(path: PathArg, what: str = "TOML file") -> tuple[dict[str, Any], TomlPositions]:
    """Read and parse a TOML file: ``(data, positions)``.

    Every problem is a :class:`FormatError` naming the file: not found, a folder, unreadable
    (``what`` names the file's role: ``"cannot read AU map: Permission denied"``), not UTF-8
    (at the line and column of the first bad byte), invalid TOML (at tomllib's position).
    These are the rules of :func:`facer.io.text.read_text` with ``fallback=None``; the core
    (AU maps, rigs) reads TOML too and imports nothing from ``io/``, hence this reader.
    """
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_BYTES + 1)
    except FileNotFoundError:
        raise FormatError("file not found", path) from None
    except IsADirectoryError:
        raise FormatError(f"expected a file ({what}), got a folder", path) from None
    except OSError as err:
        raise FormatError(f"cannot read {what}: {err.strerror or err}", path) from None
    if len(raw) > MAX_BYTES:
        raise FormatError(f"expected a TOML file of at most {MAX_BYTES} bytes, got more", path)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        good = raw[:err.start].decode("utf-8")
        line, col = _line_col(good, len(good))
        raise FormatError(f"expected UTF-8 text (a TOML file), got byte {raw[err.start]:#04x}",
                          path, line, col) from None
    return loads(text, path)


def _line_col(text: str, index: int) -> Position:
    """1-based (line, col) of character ``index`` of ``text`` (``\\n``, ``\\r\\n``, ``\\r``
    end lines)."""
    starts = [m.end() for m in _NEWLINE.finditer(text, 0, index)]
    start = starts[-1] if starts else 0
    return len(starts) + 1, index - start + 1


# ------------------------------------------------------------------------------------------
# Syntax errors
# ------------------------------------------------------------------------------------------

def toml_error(err: tomllib.TOMLDecodeError, path: PathArg | None, text: str) -> FormatError:
    """A :class:`FormatError` with file:line:col from a :class:`tomllib.TOMLDecodeError`.

    An error "at end of document" (an unclosed array or string, a missing value) is located
    just after the last non-blank character of ``text``, the document that failed to parse.
    """
    message = str(err)
    line = col = None
    if "end of document" in message:
        body = text.rstrip()
        line, col = _line_col(body, len(body))
    if line is None:
        line, col = getattr(err, "lineno", None), getattr(err, "colno", None)
    m = _TOML_ERR_AT.search(message)
    if m and line is None:
        line, col = int(m.group(1)), int(m.group(2))
    message = getattr(err, "msg", None) or re.sub(r"\s*\(at [^)]*\)", "", message).strip()
    return FormatError(f"invalid TOML: {message}", path, line, col)


# ------------------------------------------------------------------------------------------
# Positions
# ------------------------------------------------------------------------------------------

class TomlPositions:
    """Where each key and value of a TOML document is: ``{key path: (line, col)}``, 1-based.

    A key path is a tuple: ``("variants", "open")`` for ``open = ...`` under ``[variants]``,
    ``("at", 1)`` for the second item of ``at = [...]``, ``("t", 0, "k")`` for ``k`` in the
    first ``[[t]]``. Dotted keys, quoted keys, inline tables, arrays and multi-line strings
    are followed. Use on text that :mod:`tomllib` has accepted (it does not re-validate).

    ``pos.key(path)`` is where the key starts, ``pos.value(path)`` where its value starts;
    ``pos.string_column(path, i)`` is the column of character ``i`` (0-based) of a string value.
    ``path`` (optional) names the document in :meth:`at`, :meth:`label` and :meth:`error`.
    """

    def __init__(self, text: str, path: PathArg | None = None) -> None:
        self.text = text
        self.path = None if path is None else str(path)
        self._line_starts = [0] + [m.end() for m in _NEWLINE.finditer(text)]
        self.keys: dict[tuple, Position] = {}
        self.values: dict[tuple, Position] = {}
        self._value_index: dict[tuple, int] = {}
        self._aot: dict[tuple, int] = {}
        self._scan()

    # -- lookups ------------------------------------------------------------------------
    def key(self, path: Sequence) -> Position | None:
        return self.keys.get(tuple(path))

    def value(self, path: Sequence) -> Position | None:
        return self.values.get(tuple(path))

    def line(self, path: Sequence) -> int | None:
        """The line of a key (or of the value, for array items)."""
        where = self.keys.get(tuple(path)) or self.values.get(tuple(path))
        return None if where is None else where[0]

    def find(self, path: Sequence, value: bool = False) -> Position | None:
        """(line, col) of the key at ``path`` (``value=True``: of its value), the other when
        that one is missing (array items have values only), else of the nearest enclosing
        key path that is in the document; None when none is."""
        first, second = (self.values, self.keys) if value else (self.keys, self.values)
        p = tuple(path)
        while p:
            where = first.get(p) or second.get(p)
            if where is not None:
                return where
            p = p[:-1]
        return None

    def at(self, path: Sequence, value: bool = False) -> tuple[str | None, int | None, int | None]:
        """``(file, line, col)`` of :meth:`find`: the location arguments of a FormatError."""
        return (self.path, *(self.find(path, value) or (None, None)))

    def end(self) -> Position:
        """(line, col) just after the last non-blank character of the document: where a
        missing section belongs."""
        body = self.text.rstrip()
        return self._lc(len(body)) if body else (1, 1)

    def label(self, path: Sequence, value: bool = False) -> str | None:
        """``"file:line:col"`` of :meth:`find` (as much of it as is known; None without a
        file name)."""
        if self.path is None:
            return None
        return ":".join(str(p) for p in self.at(path, value) if p is not None)

    def error(self, message: str, path: Sequence, value: bool = False) -> FormatError:
        """A :class:`FormatError` at :meth:`find` of ``path``."""
        return FormatError(message, *self.at(path, value))

    def string_column(self, path: Sequence, index: int) -> Position | None:
        """(line, col) of character ``index`` of the string value at ``path``.

        Exact for single-line strings without escapes before ``index``; otherwise the
        position of the opening quote.
        """
        path = tuple(path)
        start = self._value_index.get(path)
        if start is None:
            return None
        line, col = self.values[path]
        quote = self.text[start:start + 3]
        if quote in ('"""', "'''"):
            return line, col
        q = self.text[start]
        if q not in "\"'":
            return line, col
        end = start + 1
        while end < len(self.text) and self.text[end] != q and self.text[end] not in "\r\n":
            if q == '"' and self.text[end] == "\\":
                return (line, col) if end - start - 1 < index else (line, col + 1 + index)
            end += 1
        return line, col + 1 + index

    # -- scanner ------------------------------------------------------------------------
    def _lc(self, i: int) -> Position:
        row = bisect.bisect_right(self._line_starts, i) - 1
        return row + 1, i - self._line_starts[row] + 1

    def _scan(self) -> None:
        t = self.text
        i, n = 0, len(t)
        table: tuple = ()
        while i < n:
            i = self._skip_space(i)
            if i >= n:
                break
            c = t[i]
            if c in "\r\n":
                i += 1
            elif c == "#":
                i = self._skip_comment(i)
            elif t.startswith("[[", i):
                start = i
                parts, i = self._key(self._skip_space(i + 2))
                path = self._resolve(tuple(parts))
                idx = self._aot.get(path, -1) + 1
                self._aot[path] = idx
                table = (*path, idx)
                self.keys.setdefault(path, self._lc(start))
                self.keys[table] = self._lc(start)
                i = self._skip_line(self._close(i, "]]"))
            elif c == "[":
                start = i
                parts, i = self._key(self._skip_space(i + 1))
                table = self._resolve(tuple(parts))
                self._prefixes(table, start)
                self.keys[table] = self._lc(start)
                i = self._skip_line(self._close(i, "]"))
            else:
                j = self._key_value(i, table)
                i = j if j > i else self._skip_comment(i + 1)  # always make progress

    def _prefixes(self, path: tuple, start: int, first: int = 1) -> None:
        """The tables a dotted key or header implies (``[a.b]`` makes ``a``) are where the
        first key that implies them is."""
        for k in range(first, len(path)):
            self.keys.setdefault(path[:k], self._lc(start))

    def _close(self, i: int, bracket: str) -> int:
        i = self._skip_space(i)
        return i + len(bracket) if self.text.startswith(bracket, i) else i

    def _resolve(self, path: tuple) -> tuple:
        """Insert array-of-tables indices into a header path (``[t.sub]`` after ``[[t]]``)."""
        if not self._aot:       # no [[array of tables]] yet: nothing to insert
            return path
        out: list = []
        for k, part in enumerate(path):
            out.append(part)
            if k + 1 < len(path):
                key = tuple(out)
                if key in self._aot:
                    out.append(self._aot[key])
        return tuple(out)

    def _key_value(self, i: int, table: tuple) -> int:
        start = i
        parts, i = self._key(i)
        if not parts:
            return start
        path = (*table, *parts)
        self._prefixes(path, start, len(table) + 1)
        self.keys[path] = self._lc(start)
        i = self._skip_space(i)
        if i < len(self.text) and self.text[i] == "=":
            i = self._skip_space(i + 1)
        i = self._value(i, path)
        return self._skip_line(i)

    def _key(self, i: int) -> tuple[list[str], int]:
        t = self.text
        parts: list[str] = []
        while i < len(t):
            i = self._skip_space(i)
            if i < len(t) and t[i] in "\"'":
                end = self._string_end(i)
                parts.append(tomllib.loads("k = " + t[i:end])["k"])
                i = end
            else:
                m = _BARE_KEY.match(t, i)
                if not m:
                    break
                parts.append(m.group(0))
                i = m.end()
            j = self._skip_space(i)
            if j < len(t) and t[j] == ".":
                i = j + 1
                continue
            i = j
            break
        return parts, i

    def _value(self, i: int, path: tuple) -> int:
        t = self.text
        self.values[path] = self._lc(i)
        self._value_index[path] = i
        if i >= len(t):
            return i
        c = t[i]
        if c in "\"'":
            return self._string_end(i)
        if c == "[":
            i += 1
            k = 0
            while i < len(t):
                i = self._skip_blank(i)
                if i >= len(t) or t[i] == "]":
                    return i + 1
                i = self._value(i, (*path, k))
                k += 1
                i = self._skip_blank(i)
                if i < len(t) and t[i] == ",":
                    i += 1
            return i
        if c == "{":
            i += 1
            while i < len(t):
                i = self._skip_space(i)
                if i >= len(t) or t[i] == "}":
                    return i + 1
                start = i
                parts, i = self._key(i)
                sub = (*path, *parts)
                self.keys[sub] = self._lc(start)
                i = self._skip_space(i)
                if i < len(t) and t[i] == "=":
                    i = self._skip_space(i + 1)
                i = self._value(i, sub)
                i = self._skip_space(i)
                if i < len(t) and t[i] == ",":
                    i += 1
            return i
        while i < len(t) and t[i] not in ",]}#\r\n":
            i += 1
        return i

    def _string_end(self, i: int) -> int:
        t = self.text
        for q in ('"""', "'''"):
            if t.startswith(q, i):
                j = i + 3
                while j < len(t):
                    if q == '"""' and t[j] == "\\":
                        j += 2
                        continue
                    if t.startswith(q, j):
                        j += 3
                        while j < len(t) and t[j] == q[0]:  # up to two quotes may end it
                            j += 1
                        return j
                    j += 1
                return j
        q = t[i]
        j = i + 1
        while j < len(t) and t[j] != q:
            if q == '"' and t[j] == "\\":
                j += 1
            j += 1
        return j + 1

    def _skip_space(self, i: int) -> int:
        while i < len(self.text) and self.text[i] in " \t":
            i += 1
        return i

    def _skip_comment(self, i: int) -> int:
        while i < len(self.text) and self.text[i] not in "\r\n":
            i += 1
        return i

    def _skip_blank(self, i: int) -> int:
        """Spaces, newlines and comments (inside arrays)."""
        t = self.text
        while i < len(t):
            if t[i] in " \t\r\n":
                i += 1
            elif t[i] == "#":
                i = self._skip_comment(i)
            else:
                break
        return i

    def _skip_line(self, i: int) -> int:
        i = self._skip_space(i)
        if i < len(self.text) and self.text[i] == "#":
            i = self._skip_comment(i)
        return i
