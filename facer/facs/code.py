"""FACS codes in and out: ``1C+2C+5B+26`` -> ``{AU key: intensity}`` with every error at its
column (:class:`CodeError`), and back (:func:`format_code`)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from os import PathLike

import numpy as np

from facer.errors import EXCERPT_CHARS, FormatError, excerpt
from facer.facs.catalogue import AU_CATALOGUE, _key_order, au_key, split_key
from facer.facs.letters import LetterTable, _DEFAULT_LETTERS
from facer.numbers import is_float_text


class CodeError(FormatError):
    """A FACS code is refused. ``code`` is the text, ``column`` the 1-based column in it.

    Without a file the message shows the code with a caret under the column; with a file
    (``path``, ``line``, ``col`` of the code's first character) it reads ``path:line:col:``.
    """

    def __init__(self, message: str, code: str, column: int, path: str | None = None,
                 line: int | None = None, col: int | None = None) -> None:
        self.code = code
        self.column = column
        if path is None and line is None:
            lo = max(0, min(column - 1 - EXCERPT_CHARS // 2, len(code) - EXCERPT_CHARS))
            shown = ("..." if lo else "") + code[lo:lo + EXCERPT_CHARS] + (
                "..." if lo + EXCERPT_CHARS < len(code) else "")
            text = (f"FACS code {excerpt(code)}, column {column}: {message}\n    {shown}\n    "
                    + " " * (column - 1 - lo + (3 if lo else 0)) + "^")
            super().__init__(text)
        else:
            c = None if col is None else col + column - 1
            super().__init__(f"{message} (in FACS code {excerpt(code)}, column {column})", path,
                             line, c)


@dataclass(frozen=True)
class _Term:
    number: int
    side: str
    value: float
    column: int


def _parse_term(text: str, start: int, code: str, letters: LetterTable, err) -> _Term:
    """Parse one term ``text`` whose first character is at 1-based ``start`` in ``code``."""
    i, n = 0, len(text)
    side = ""

    def col() -> int:
        return start + i

    if i < n and text[i] in "LRlr":
        side = text[i].upper()
        i += 1
    if text[i:i + 2].upper() == "AU":
        i += 2
    j = i
    while i < n and text[i] in "0123456789":   # ASCII digits (str.isdigit takes '²')
        i += 1
    if i == j:
        got = repr(text[i]) if i < n else "the end of the term"
        raise err("expected an AU number (like 12, L12, AU12L, 5B)"
                  f", got {got}", col())
    if i - j > 3:
        raise err(f"expected an AU number of at most 3 digits, got {i - j} digits", start + j)
    number = int(text[j:i])
    number_col = start + j
    if number not in AU_CATALOGUE:
        known = " ".join(str(k) for k in AU_CATALOGUE)
        raise err(f"unknown AU {number}; known: {known}", number_col)
    if i < n and text[i] in "LRlr":
        if side:
            raise err(f"AU{number}: the side is given twice", col())
        side = text[i].upper()
        i += 1
    if side and not AU_CATALOGUE[number].sided:
        sided = " ".join(str(a.number) for a in AU_CATALOGUE.values() if a.sided)
        raise err(f"AU{number} ({AU_CATALOGUE[number].name}) has no sides in FACS; "
                  f"one-sided AUs: {sided}", number_col)
    value = 1.0
    rest = text[i:]
    if not rest:
        pass
    elif rest[0] == ":" or rest.lstrip().startswith(":"):
        k = i + rest.index(":") + 1
        num = text[k:].strip()
        num_col = start + k + (len(text[k:]) - len(text[k:].lstrip()))
        if not is_float_text(num):
            raise err(f"AU{number}{side}: expected a number after ':', got {excerpt(num)}",
                      num_col)
        value = float(num)
        if not math.isfinite(value) or not 0.0 <= value <= 1.0:
            raise err(f"AU{number}{side}: expected an intensity in 0..1, got {num}", num_col)
    elif rest[0].isalpha() and len(rest.rstrip()) == 1:
        letter = rest[0].upper()
        if letter not in LetterTable.LETTERS:
            raise err(f"unknown intensity letter {excerpt(rest[0])}; letters: {letters.describe()}",
                      col())
        value = letters[letter]
    else:
        raise err(f"after AU{number}{side}: expected an intensity letter A-E, ':value', "
                  f"'+' or the end, got {excerpt(rest)}", col())
    return _Term(number, side, value, start)


def parse_code(code: str, letters: LetterTable | Mapping[str, float] | None = None, *,
               path: str | PathLike[str] | None = None, line: int | None = None,
               col: int | None = None) -> dict[str, float]:
    """Parse a FACS code into ``{AU key: intensity}``.

    ``parse_code("1C+2C+5B+26") -> {"AU1": 0.55, "AU2": 0.55, "AU5": 0.35, "AU26": 1.0}``;
    ``parse_code("R12A+R14A") -> {"AU12R": 0.15, "AU14R": 0.15}``;
    ``parse_code("AU12L:0.4") -> {"AU12L": 0.4}``. See the module docstring for the grammar.

    ``letters`` : the letter table (default A 0.15 ... E 0.95).
    ``path, line, col`` : where the code sits in a file, for error messages.
    Raises :class:`CodeError` naming the column of the offending term.
    """
    if not isinstance(code, str):
        raise TypeError(f"FACS code: expected a string, got {type(code).__name__}")
    table = _DEFAULT_LETTERS if letters is None else (
        letters if isinstance(letters, LetterTable) else LetterTable(letters))
    where = None if path is None else str(path)

    def err(message: str, column: int) -> CodeError:
        return CodeError(message, code, column, where, line, col)

    if code.strip() in ("", "0"):
        return {}
    out: dict[str, float] = {}
    seen: dict[int, tuple[str, int]] = {}  # number -> (side form, column)
    pos = 0
    for part in code.split("+"):
        stripped = part.strip()
        start = pos + (len(part) - len(part.lstrip())) + 1
        if not stripped:
            raise err("expected an AU term between '+' signs, got nothing", start)
        term = _parse_term(stripped, start, code, table, err)
        key = au_key(term.number, term.side)
        if term.number in seen:
            prev_side, prev_col = seen[term.number]
            if term.side == prev_side or "" in (term.side, prev_side):
                what = (f"AU{term.number}{term.side} is scored twice" if term.side == prev_side
                        else f"AU{term.number} is scored both bilaterally and on one side")
                raise err(f"{what} (first at column {prev_col})", term.column)
        other = AU_CATALOGUE[term.number].excludes
        if other is not None and other in seen:
            raise err(f"AU{term.number} ({AU_CATALOGUE[term.number].name}) excludes "
                      f"AU{other} ({AU_CATALOGUE[other].name}), scored at column "
                      f"{seen[other][1]}", term.column)
        seen[term.number] = (term.side, term.column)
        out[key] = term.value
        pos += len(part) + 1
    return out


def _format_value(v: float) -> str:
    text = repr(float(v))
    return text[:-2] if text.endswith(".0") else text


def format_code(au: Mapping[str, float], letters: LetterTable | Mapping[str, float] | None = None,
                exact: bool = True) -> str:
    """``{AU key: intensity}`` -> FACS code, ordered by AU number (bilateral, L, R).

    An intensity of 1.0 is a bare number; one equal to a letter's value is that letter; any
    other is ``:value`` when ``exact`` (so ``parse_code(format_code(x)) == x``), otherwise the
    nearest letter. Zero intensities are left out; ``{}`` gives ``"0"`` (neutral).
    """
    table = _DEFAULT_LETTERS if letters is None else (
        letters if isinstance(letters, LetterTable) else LetterTable(letters))
    by_value = {v: k for k, v in table.items()}
    terms = []
    for key in sorted(au, key=_key_order):
        number, side = split_key(key)
        value = au[key]
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                             np.integer)):
            raise TypeError(f"format_code: {key}: expected a number, got {excerpt(value)}")
        value = float(value)
        if not math.isfinite(value) or not 0.0 <= value <= 1.0:
            raise ValueError(f"format_code: {key}: expected an intensity in 0..1, got {value}")
        if value == 0.0:
            continue
        head = f"{side}{number}"
        if value == 1.0:
            terms.append(head)
        elif value in by_value:
            terms.append(head + by_value[value])
        elif exact:
            terms.append(f"{head}:{_format_value(value)}")
        else:
            terms.append(head + table.nearest(value))
    return "+".join(terms) if terms else "0"
