"""One number parser for every reader: text or TOML/JSON values to bounded, finite numbers.

Every number facer reads from a file or a command line goes through this module, so every
reader has the same rules and the same messages::

    parse_float("1e400", "fps", at=("c.csv", 4, 7))
    # FormatError: c.csv:4:7: fps: expected a finite number of magnitude at most 1e+15, got '1e400'
    parse_int("1²", "AU number")     # refused: ASCII digits only (str.isdigit accepts '²')
    to_float(10**400, "fps", at=pos.at(("fps",), value=True))   # a TOML integer: refused

Rules:

* Text: ASCII only (``[+-]digits[.digits][e[+-]digits]``, integers ``[+-]digits``), at most
  :data:`MAX_CHARS` (64) characters; ``nan``, ``inf`` and overflowing exponents are refused.
  Python's own ``int``/``float`` accept Unicode digits, underscores and spaces; these do not.
* Values (a TOML or JSON number, already parsed): booleans are not numbers; an integer too
  large for a float (``10**400``) and NaN/inf are refused.
* Range: every number is within ``[lo, hi]``, by default ``±`` :data:`MAX_MAGNITUDE` (1e15):
  large enough for any coordinate, time or gain a face file holds, small enough that sums,
  products and float32 frames of such numbers stay finite.
* Arrays: :func:`check_array` refuses the first non-finite or out-of-range element.

Errors are :class:`~facer.errors.FormatError` located by ``at``: ``(path, line, col)``, any of
which may be None, and quote the offending text bounded by :func:`facer.errors.excerpt`.
The module imports the standard library and numpy only and belongs to no single layer.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

import numpy as np

from facer.errors import FormatError, excerpt

__all__ = ["MAX_CHARS", "MAX_MAGNITUDE", "parse_float", "parse_int", "to_float", "to_int",
           "is_number", "check_array", "is_float_text"]

MAX_CHARS = 64
MAX_MAGNITUDE = 1e15

_FLOAT = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_INT = re.compile(r"[+-]?[0-9]+")

At = tuple | None


def _error(message: str, at: At) -> FormatError:
    path, line, col = (tuple(at) + (None, None, None))[:3] if at else (None, None, None)
    return FormatError(message, path, line, col)


def _range(lo: float, hi: float) -> str:
    if lo == -hi:
        return f"of magnitude at most {hi:g}"
    return f"from {lo:g} to {hi:g}"


def is_number(value: object) -> bool:
    """True for an int or float that is not a bool (a TOML/JSON number)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_))


def is_float_text(text: str) -> bool:
    """True if ``text`` (stripped of blanks) is a number :func:`parse_float` reads."""
    text = text.strip()
    return len(text) <= MAX_CHARS and _FLOAT.fullmatch(text) is not None


def parse_float(text: str, what: str, at: At = None, lo: float = -MAX_MAGNITUDE,
                hi: float = MAX_MAGNITUDE) -> float:
    """The float written in ``text`` (blanks around it ignored), within ``[lo, hi]``."""
    s = text.strip()
    if len(s) > MAX_CHARS or _FLOAT.fullmatch(s) is None:
        raise _error(f"{what}: expected a number (ASCII digits, at most {MAX_CHARS} "
                     f"characters), got {excerpt(text)}", at)
    value = float(s)
    if not (math.isfinite(value) and lo <= value <= hi):
        raise _error(f"{what}: expected a finite number {_range(lo, hi)}, got {excerpt(s)}", at)
    return value


def parse_int(text: str, what: str, at: At = None, lo: int = -(2**53),
              hi: int = 2**53) -> int:
    """The integer written in ``text`` (ASCII digits, blanks around it ignored), within
    ``[lo, hi]`` (by default what a float64 holds exactly)."""
    s = text.strip()
    if len(s) > MAX_CHARS or _INT.fullmatch(s) is None:
        raise _error(f"{what}: expected an integer (ASCII digits, at most {MAX_CHARS} "
                     f"characters), got {excerpt(text)}", at)
    value = int(s)
    if not lo <= value <= hi:
        raise _error(f"{what}: expected an integer from {lo} to {hi}, got {excerpt(s)}", at)
    return value


def to_float(value: object, what: str, at: At = None, lo: float = -MAX_MAGNITUDE,
             hi: float = MAX_MAGNITUDE) -> float:
    """A parsed number (TOML, JSON, Python) as a float within ``[lo, hi]``; booleans, strings,
    NaN, inf and integers too large for a float are refused."""
    if not is_number(value):
        raise _error(f"{what}: expected a number, got {excerpt(value)}", at)
    try:
        f = float(value)
    except OverflowError:
        f = math.inf
    if not (math.isfinite(f) and lo <= f <= hi):
        raise _error(f"{what}: expected a finite number {_range(lo, hi)}, got "
                     f"{excerpt(value)}", at)
    return f


def to_int(value: object, what: str, at: At = None, lo: int = -(2**53),
           hi: int = 2**53) -> int:
    """A parsed integer (TOML, JSON, Python; a float with no fraction is accepted) within
    ``[lo, hi]``."""
    if isinstance(value, (float, np.floating)) and not isinstance(value, bool):
        if not (math.isfinite(value) and float(value).is_integer()):
            raise _error(f"{what}: expected an integer, got {excerpt(value)}", at)
        value = int(value)
    if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
        raise _error(f"{what}: expected an integer, got {excerpt(value)}", at)
    if not lo <= int(value) <= hi:
        raise _error(f"{what}: expected an integer from {lo} to {hi}, got {excerpt(value)}",
                     at)
    return int(value)


def check_array(values: np.ndarray, what: str, at: At = None, lo: float = -MAX_MAGNITUDE,
                hi: float = MAX_MAGNITUDE, rows: Sequence[int] | None = None) -> np.ndarray:
    """``values`` (any shape, float) unchanged if every element is finite and within
    ``[lo, hi]``; else a FormatError naming the first bad element (its flat index, or
    ``rows[i]`` as the line when given: the file line of each first-axis entry)."""
    arr = np.asarray(values)
    bad = ~(np.isfinite(arr) & (arr >= lo) & (arr <= hi))
    if bad.any():
        flat = int(np.flatnonzero(bad)[0])
        idx = np.unravel_index(flat, arr.shape) if arr.ndim else ()
        where = list(at) if at else [None, None, None]
        where += [None] * (3 - len(where))
        if rows is not None and arr.ndim:
            where[1], where[2] = rows[idx[0]], None
        shown = f" at index {tuple(int(i) for i in idx)}" if rows is None and arr.ndim else ""
        raise _error(f"{what}: expected finite numbers {_range(lo, hi)}, got "
                     f"{arr[idx]!r}{shown}", tuple(where))
    return arr
