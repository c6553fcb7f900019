"""FACS: the action-unit catalogue, FACS codes in and out, and AU maps (AU -> DOFs with gains).

Action units (Ekman & Friesen, FACS 2002 numbering) are the vocabulary of the emotion layer.
An AU is a *group* of DOFs, morph and joint alike: an :class:`AUMap` gives, for each AU key,
the DOFs it moves and by how much per unit of intensity. With intensities ``I`` (T, A) over
AU keys and gains ``G`` (A, K) over a character's DOFs::

    values = clamp(defaults + I @ G)                       (T, K)

AU keys
-------
``"AU<n>"`` is a midline or both-sides action, ``"AU<n>L"`` / ``"AU<n>R"`` one side of it
(the subject's own left / right). An AU map serves a key it does not define by this rule:

* ``"AU12"`` from the halves: ``G[AU12] = G[AU12L] + G[AU12R]`` when both halves are defined;
* ``"AU12L"`` from a bilateral-only map: ``G[AU12L] = G[AU12] / 2``, so that
  ``L12X + R12X`` is exactly ``12X`` (a face without separate sides shows a one-sided action
  as a symmetric one at half strength).

A map may split any AU into halves (a rig may have a left and a right blink shape); FACS codes
follow the catalogue and give a side only to the AUs FACS scores one-sidedly.

FACS codes
----------
``1C+2C+5B+26``, ``R12A+R14A``, ``L12``, ``AU12L:0.4``: terms joined by ``+`` (whitespace
around terms is ignored). A term is ``[L|R][AU]<number>[L|R]`` followed by an intensity letter
A-E (looked up in a :class:`LetterTable`), ``:value`` (0..1), or nothing. **A bare number is
full intensity, 1.0** (FACS writes an unscored AU as a bare number; for a rig "present and
unscored" is the AU at its full designed extent). ``0`` or an empty code is the neutral face.
An AU may appear once per code (its bilateral form or its sides, not both), and the FACS
exclusive pairs (51/52, ..., 65/66) may not appear together.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Iterator, Mapping, MutableMapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from facer.errors import (EXCERPT_CHARS, FormatError, NonFiniteError, ShapeError, UnknownNameError,
                          excerpt)
from facer.numbers import is_float_text, to_float
from facer.tomlpos import TomlPositions, read_toml, toml_error  # noqa: F401 (re-export)

if TYPE_CHECKING:  # pragma: no cover
    from facer.dof import DOFSet, Pose

__all__ = [
    "AU",
    "AU_CATALOGUE",
    "EXCLUSIVE_PAIRS",
    "LetterTable",
    "CodeError",
    "parse_code",
    "format_code",
    "au_key",
    "split_key",
    "AUMap",
]


# ------------------------------------------------------------------------------------------
# The catalogue
# ------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class AU:
    """One action unit of the catalogue.

    number : FACS number.      name : FACS name ("lip corner puller").
    muscles : muscular basis ("" for movements without a single muscle).
    sided : FACS scores it one-sidedly (``L12``, ``R12A``).
    excludes : the number of the AU it cannot occur with (head/eye direction pairs), or None.
    """

    number: int
    name: str
    muscles: str
    sided: bool
    excludes: int | None = None

    @property
    def key(self) -> str:
        return f"AU{self.number}"


#: FACS exclusive pairs: the two directions of one head or eye movement.
EXCLUSIVE_PAIRS: tuple[tuple[int, int], ...] = (
    (51, 52), (53, 54), (55, 56), (57, 58), (61, 62), (63, 64), (65, 66),
)

# number, name, muscular basis, sided  (source: Ekman & Friesen, FACS 2002; see docs/facs.md)
_CATALOGUE_ROWS: tuple[tuple[int, str, str, bool], ...] = (
    (1, "inner brow raiser", "frontalis, pars medialis", True),
    (2, "outer brow raiser", "frontalis, pars lateralis", True),
    (4, "brow lowerer", "corrugator supercilii, depressor supercilii, procerus", True),
    (5, "upper lid raiser", "levator palpebrae superioris", True),
    (6, "cheek raiser", "orbicularis oculi, pars orbitalis", True),
    (7, "lid tightener", "orbicularis oculi, pars palpebralis", True),
    (8, "lips toward each other", "orbicularis oris", False),
    (9, "nose wrinkler", "levator labii superioris alaeque nasi", True),
    (10, "upper lip raiser", "levator labii superioris", True),
    (11, "nasolabial deepener", "zygomaticus minor", True),
    (12, "lip corner puller", "zygomaticus major", True),
    (13, "sharp lip puller", "levator anguli oris (caninus)", True),
    (14, "dimpler", "buccinator", True),
    (15, "lip corner depressor", "depressor anguli oris (triangularis)", True),
    (16, "lower lip depressor", "depressor labii inferioris", True),
    (17, "chin raiser", "mentalis", False),
    (18, "lip pucker", "incisivii labii superioris and inferioris", False),
    (19, "tongue show", "", False),
    (20, "lip stretcher", "risorius with platysma", True),
    (21, "neck tightener", "platysma", False),
    (22, "lip funneler", "orbicularis oris", False),
    (23, "lip tightener", "orbicularis oris", False),
    (24, "lip pressor", "orbicularis oris", False),
    (25, "lips part", "depressor labii inferioris, or relaxed mentalis / orbicularis oris", False),
    (26, "jaw drop", "masseter; relaxed temporalis and internal pterygoid", False),
    (27, "mouth stretch", "pterygoids, digastric", False),
    (28, "lip suck", "orbicularis oris", False),
    (29, "jaw thrust", "", False),
    (30, "jaw sideways", "", True),
    (31, "jaw clencher", "masseter", False),
    (32, "lip bite", "", False),
    (33, "cheek blow", "", False),
    (34, "cheek puff", "", True),
    (35, "cheek suck", "", False),
    (38, "nostril dilator", "nasalis, pars alaris", False),
    (39, "nostril compressor", "nasalis, pars transversa; depressor septi nasi", False),
    (41, "lid droop", "relaxed levator palpebrae superioris", True),
    (42, "slit", "orbicularis oculi", True),
    (43, "eyes closed", "relaxed levator palpebrae superioris", True),
    (44, "squint", "orbicularis oculi, pars palpebralis", True),
    (45, "blink", "relaxed levator palpebrae + orbicularis oculi", False),
    (46, "wink", "orbicularis oculi", True),
    (51, "head turn left", "", False),
    (52, "head turn right", "", False),
    (53, "head up", "", False),
    (54, "head down", "", False),
    (55, "head tilt left", "", False),
    (56, "head tilt right", "", False),
    (57, "head forward", "", False),
    (58, "head back", "", False),
    (61, "eyes turn left", "lateral and medial recti", False),
    (62, "eyes turn right", "lateral and medial recti", False),
    (63, "eyes up", "superior / inferior recti and obliques", False),
    (64, "eyes down", "superior / inferior recti and obliques", False),
    (65, "walleye", "lateral recti", False),
    (66, "cross-eye", "medial recti", False),
)


def _build_catalogue() -> dict[int, AU]:
    partner = {a: b for a, b in EXCLUSIVE_PAIRS} | {b: a for a, b in EXCLUSIVE_PAIRS}
    return {n: AU(n, name, muscles, sided, partner.get(n))
            for n, name, muscles, sided in _CATALOGUE_ROWS}


#: FACS number -> :class:`AU`, in number order.
AU_CATALOGUE: Mapping[int, AU] = _build_catalogue()

_KEY_RE = re.compile(r"AU([0-9]{1,3})([LR]?)")  # ASCII digits; AU numbers < 1000


def au_key(number: int, side: str = "") -> str:
    """``au_key(12, "L") -> "AU12L"``; ``side`` is ``""``, ``"L"`` or ``"R"``."""
    if side not in ("", "L", "R"):
        raise ValueError(f"AU side: expected '', 'L' or 'R', got {excerpt(side)}")
    return f"AU{int(number)}{side}"


def split_key(key: str, where: str | None = None) -> tuple[int, str]:
    """``"AU12L" -> (12, "L")``. The number must be in :data:`AU_CATALOGUE`."""
    m = _KEY_RE.fullmatch(key) if isinstance(key, str) else None
    prefix = f"{where}: " if where else ""
    if m is None:
        raise FormatError(f"{prefix}expected an AU key like 'AU12', 'AU12L' or 'AU12R', "
                          f"got {excerpt(key)}")
    number = int(m.group(1))
    if number not in AU_CATALOGUE:
        raise UnknownNameError("AU", [key], [a.key for a in AU_CATALOGUE.values()], where)
    return number, m.group(2)


def _key_order(key: str) -> tuple[int, int]:
    number, side = split_key(key)
    return number, ("", "L", "R").index(side)


# ------------------------------------------------------------------------------------------
# Intensity letters
# ------------------------------------------------------------------------------------------

class LetterTable(MutableMapping[str, float]):
    """FACS intensity letters A-E and the DOF-scale value (0..1] each stands for.

    Default A 0.15 (trace), B 0.35 (slight), C 0.55 (marked), D 0.75 (severe), E 0.95 (maximum).
    Editable: ``table["C"] = 0.6`` or ``LetterTable(C=0.6)``; values must stay in (0, 1] and
    strictly increase from A to E. ``table.nearest(0.5) -> "C"`` goes back.
    """

    LETTERS = ("A", "B", "C", "D", "E")
    DEFAULT = {"A": 0.15, "B": 0.35, "C": 0.55, "D": 0.75, "E": 0.95}

    def __init__(self, values: Mapping[str, float] | None = None, **edits: float) -> None:
        self._values = dict(self.DEFAULT)
        merged = {**(dict(values) if values else {}), **edits}
        for letter, value in merged.items():
            self._values[self._letter(letter)] = self._value(letter, value)
        self._check_order()

    # -- mapping protocol ---------------------------------------------------------------
    def __getitem__(self, letter: str) -> float:
        return self._values[self._letter(letter)]

    def __setitem__(self, letter: str, value: float) -> None:
        letter = self._letter(letter)
        old = self._values[letter]
        self._values[letter] = self._value(letter, value)
        try:
            self._check_order()
        except ValueError:
            self._values[letter] = old
            raise

    def __delitem__(self, letter: str) -> None:
        raise TypeError("LetterTable: the letters A-E cannot be removed, only given new values")

    def __iter__(self) -> Iterator[str]:
        return iter(self.LETTERS)

    def __len__(self) -> int:
        return len(self.LETTERS)

    def __repr__(self) -> str:
        return "LetterTable(" + ", ".join(f"{k}={v:g}" for k, v in self._values.items()) + ")"

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Mapping):
            return dict(self.items()) == dict(other.items())
        return NotImplemented

    def copy(self) -> LetterTable:
        return LetterTable(self._values)

    @property
    def is_default(self) -> bool:
        return self._values == self.DEFAULT

    # -- conversions --------------------------------------------------------------------
    def nearest(self, value: float) -> str:
        """The letter whose value is nearest to ``value`` (ties go to the lower letter)."""
        return str(self.nearest_many(np.asarray([value], dtype=np.float64))[0])

    def nearest_many(self, values: np.ndarray) -> np.ndarray:
        """(n,) values -> (n,) letters (``<U1`` array), vectorised."""
        values = np.asarray(values, dtype=np.float64)
        table = np.array([self._values[k] for k in self.LETTERS])
        mids = 0.5 * (table[1:] + table[:-1])
        return np.array(self.LETTERS)[np.searchsorted(mids, values, side="left")]

    def describe(self) -> str:
        """``"A 0.15, B 0.35, C 0.55, D 0.75, E 0.95"``."""
        return ", ".join(f"{k} {v:g}" for k, v in self._values.items())

    # -- checks -------------------------------------------------------------------------
    def _letter(self, letter: str) -> str:
        if not isinstance(letter, str) or letter.upper() not in self.LETTERS:
            raise KeyError(f"intensity letter: expected one of A B C D E, got {excerpt(letter)}")
        return letter.upper()

    @staticmethod
    def _value(letter: str, value: float) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
            raise TypeError(f"intensity letter {letter}: expected a number, got {excerpt(value)}")
        value = float(value)
        if not (0.0 < value <= 1.0):
            raise ValueError(f"intensity letter {letter}: expected a value in (0, 1], got {value}")
        return value

    def _check_order(self) -> None:
        vals = [self._values[k] for k in self.LETTERS]
        for (a, va), (b, vb) in zip(zip(self.LETTERS, vals), zip(self.LETTERS[1:], vals[1:])):
            if not va < vb:
                raise ValueError(f"intensity letters must increase from A to E; got "
                                 f"{a} {va:g} >= {b} {vb:g}")


_DEFAULT_LETTERS = LetterTable()


# ------------------------------------------------------------------------------------------
# FACS codes
# ------------------------------------------------------------------------------------------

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


# ------------------------------------------------------------------------------------------
# AU maps
# ------------------------------------------------------------------------------------------

def _caller_level() -> int:
    """``stacklevel`` for a warning that points at the first caller outside facer."""
    import sys

    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_globals.get("__name__", "").startswith("facer."):
        frame, level = frame.f_back, level + 1
    return level


def _is_number(v: object) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float, np.floating, np.integer))


class AUMap:
    """AU key -> {DOF name: gain}: which DOFs an AU moves, per unit of intensity.

    ``AUMap({"AU12L": {"smile_L": 1.0}, "AU26": {"jaw_open": 0.35, "lips_part": 0.2}})``.
    An AU may move morph and joint DOFs alike (a gain on a joint DOF is radians per unit).
    Missing keys are served by the side rule of the module docstring.

    TOML form (``presets/au/*.toml``)::

        name = "builtin"
        description = "AU map of the built-in face"
        [AU12L]
        smile_L = 1.0
        cheek_L = 0.2
        [AU26]
        jaw_open = 0.35       # radians at full intensity

    Attributes: ``name``, ``description``, ``path`` (file it came from or None), ``keys``
    (AU keys defined, in number order), ``entries`` (the gains, read-only copies).
    """

    def __init__(self, entries: Mapping[str, Mapping[str, float]], name: str = "",
                 description: str = "", *, path: str | PathLike[str] | None = None,
                 positions: TomlPositions | None = None) -> None:
        self.name = name
        self.description = description
        self.path = None if path is None else str(path)
        self._pos = positions
        clean: dict[str, dict[str, float]] = {}
        for key, gains in entries.items():
            where = self._where((key,))
            if not isinstance(key, str) or _KEY_RE.fullmatch(key) is None:
                raise FormatError(f"expected an AU key like 'AU12', 'AU12L' or 'AU12R', got "
                                  f"{excerpt(key)}", *self._loc((key,)))
            split_key(key, where)
            if not isinstance(gains, Mapping):
                raise FormatError(f"AU map {key}: expected a table of DOF = gain, got "
                                  f"{type(gains).__name__}", *self._loc((key,)))
            row: dict[str, float] = {}
            for dof, gain in gains.items():
                if not _is_number(gain):
                    raise FormatError(f"AU map {key}.{dof}: expected a number (gain), got "
                                      f"{excerpt(gain)}", *self._loc((key, dof), value=True))
                if isinstance(gain, float) and not math.isfinite(gain):
                    raise NonFiniteError(f"{self._where((key, dof)) or 'AU map'}: {key}.{dof}: "
                                         f"expected a finite gain, got {gain}")
                row[str(dof)] = to_float(gain, f"AU map {key}.{dof}: gain",
                                         self._loc((key, dof), value=True))
            clean[key] = row
        self._entries = {k: clean[k] for k in sorted(clean, key=_key_order)}
        self.keys: tuple[str, ...] = tuple(self._entries)

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_toml(cls, path: str | PathLike[str]) -> AUMap:
        """Read an AU map from TOML (format in the class docstring); errors say file:line."""
        path = Path(path)
        data, pos = read_toml(path, "AU map")
        name = data.pop("name", path.stem)
        description = data.pop("description", "")
        for field, value in (("name", name), ("description", description)):
            if not isinstance(value, str):
                raise pos.error(f"{field}: expected a string, got {excerpt(value)}", (field,),
                                value=True)
        for key, value in data.items():
            if not isinstance(value, dict):
                raise pos.error(f"{excerpt(key)}: expected a table [AU key] of DOF = gain (or "
                                f"the string keys name, description), got {excerpt(value)}",
                                (key,))
        return cls(data, name=name, description=description, path=path, positions=pos)

    # -- lookups ------------------------------------------------------------------------
    @property
    def entries(self) -> dict[str, dict[str, float]]:
        return {k: dict(v) for k, v in self._entries.items()}

    def __contains__(self, key: object) -> bool:
        if not isinstance(key, str) or _KEY_RE.fullmatch(key) is None:
            return False
        if int(key[2:].rstrip("LR")) not in AU_CATALOGUE:
            return False
        return self.gains(key, missing="ignore") is not None

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"AUMap({excerpt(self.name)}, {len(self)} AUs: {', '.join(self.keys[:8])}" + (
            ", ...)" if len(self) > 8 else ")")

    @property
    def dof_names(self) -> tuple[str, ...]:
        """Every DOF some AU moves, in first-use order."""
        seen: dict[str, None] = {}
        for row in self._entries.values():
            seen.update(dict.fromkeys(row))
        return tuple(seen)

    def gains(self, key: str, missing: str = "error") -> dict[str, float] | None:
        """``{DOF: gain}`` of AU ``key``, by the side rule; None if missing and not "error"."""
        number, side = split_key(key)
        if key in self._entries:
            return dict(self._entries[key])
        if side == "":
            left, right = self._entries.get(f"AU{number}L"), self._entries.get(f"AU{number}R")
            if left is not None and right is not None:
                out = dict(left)
                for dof, g in right.items():
                    out[dof] = out.get(dof, 0.0) + g
                return out
        else:
            both = self._entries.get(f"AU{number}")
            if both is not None:
                return {dof: 0.5 * g for dof, g in both.items()}
        if missing == "error":
            raise UnknownNameError("AU", [key], self.keys,
                                   f"AU map {self.name or self.path or ''}".rstrip())
        return None

    # -- validation and evaluation --------------------------------------------------------
    def validate(self, dofs: DOFSet) -> None:
        """Every DOF the map names must be in ``dofs``; all unknown ones are listed at once,
        with the file:line:col of the first (when the map came from a file)."""
        unknown: list[str] = []
        first: tuple[str, str] | None = None
        for key, row in self._entries.items():
            for dof in row:
                if dof not in dofs:
                    if dof not in unknown:
                        unknown.append(dof)
                    first = first or (key, dof)
        if unknown and first is not None:
            where = self._where(first) or f"AU map {self.name}".rstrip()
            raise UnknownNameError("DOF", unknown, dofs.names,
                                   f"{where}: in [{first[0]}]")
        for key, row in self._entries.items():
            for dof in row:
                if dofs[dof].kind == "identity":
                    where = self._where((key, dof)) or f"AU map {self.name}".rstrip()
                    raise FormatError(f"{where}: in [{key}]: {dof!r} is an identity DOF (it "
                                      f"changes who the face is); expected expression DOFs")

    def matrix(self, au_keys: Sequence[str], dofs: DOFSet, missing: str = "error") -> np.ndarray:
        """Gains ``(A, K)`` float64: row ``a`` holds AU ``au_keys[a]``'s gains over ``dofs``.

        ``missing``: what an AU the map cannot serve does: ``"error"`` (UnknownNameError),
        ``"warn"`` (a zero row and a warning naming the AUs) or ``"ignore"`` (a zero row).
        """
        if missing not in ("error", "warn", "ignore"):
            raise ValueError(f"missing: expected 'error', 'warn' or 'ignore', got {excerpt(missing)}")
        self.validate(dofs)
        out = np.zeros((len(au_keys), len(dofs)), dtype=np.float64)
        absent = []
        for a, key in enumerate(au_keys):
            row = self.gains(key, missing="error" if missing == "error" else "ignore")
            if row is None:
                absent.append(key)
                continue
            if row:
                out[a, dofs.indices(row.keys())] = list(row.values())
        if absent and missing == "warn":
            warnings.warn(f"AU map {self.name or self.path or ''}: no entries for "
                          f"{', '.join(sorted(absent, key=_key_order))}; they move nothing (known: "
                          f"{', '.join(self.keys)})", stacklevel=_caller_level())
        return out

    def to_values(self, au: Mapping[str, float | np.ndarray] | str, dofs: DOFSet,
                  missing: str = "error") -> np.ndarray:
        """Absolute DOF values ``(T, K)``: ``clamp(defaults + Σ gain · intensity)``.

        ``au`` : ``{AU key: intensity or (T,) array}`` or a FACS code string. Scalars
        broadcast; with scalars only, T = 1. NaN/inf intensities raise naming the AU.
        """
        if isinstance(au, str):
            au = parse_code(au)
        keys = list(au)
        for key in keys:
            split_key(key)
        arrays = [np.asarray(au[k], dtype=np.float64) for k in keys]
        lengths = set()
        for key, arr in zip(keys, arrays):
            if arr.ndim > 1:
                raise ShapeError(f"intensity of {key}: expected a scalar or (T,) array, got "
                                 f"shape {arr.shape}")
            if arr.ndim == 1:
                lengths.add(arr.shape[0])
            if not np.all(np.isfinite(arr)):
                raise NonFiniteError(f"intensity of {key}: expected finite values, got "
                                     f"{arr[~np.isfinite(arr)].ravel()[0]}")
        if len(lengths) > 1:
            raise ShapeError(f"AU intensities: arrays have different lengths {sorted(lengths)}")
        t = lengths.pop() if lengths else 1
        intens = np.empty((t, len(keys)), dtype=np.float64)
        for a, arr in enumerate(arrays):
            intens[:, a] = arr
        gains = self.matrix(keys, dofs, missing=missing)
        return dofs.clamp(dofs.defaults + intens @ gains)

    def to_pose(self, au: Mapping[str, float | np.ndarray] | str, dofs: DOFSet,
                missing: str = "error") -> Pose:
        """:meth:`to_values` as a :class:`~facer.dof.Pose` over ``dofs.names``."""
        from facer.dof import Pose

        return Pose(dofs.names, self.to_values(au, dofs, missing))

    # -- helpers ------------------------------------------------------------------------
    def _loc(self, keypath: tuple, value: bool = False) -> tuple:
        """``(file, line, col)`` of an entry (FormatError arguments; positions when read
        from a file)."""
        where = self._pos.find(keypath, value) if self._pos is not None else None
        return (self.path, *(where or (None, None)))

    def _where(self, keypath: tuple) -> str | None:
        """``"file:line:col"`` of an entry, or None for a map not read from a file."""
        if self.path is None:
            return None
        return ":".join(str(p) for p in self._loc(keypath) if p is not None)


def no_au_map_error(character, needed_for: str):
    """The :class:`~facer.errors.FacerError` for a face without an AU map: what it has
    instead (targets, joints) and how to give one (``--au-map FILE``)."""
    from facer.errors import FacerError

    morphs = getattr(character, "morphs", None)
    names = list(getattr(morphs, "names", ()))
    skeleton = getattr(character, "skeleton", None)
    joints = list(getattr(skeleton, "names", ())) if skeleton is not None else []
    shown = ", ".join(names[:12]) + (f", ... ({len(names) - 12} more)" if len(names) > 12 else "")
    has = f"{len(names)} morph targets ({shown or 'none'}) not ARKit-named"
    if joints:
        has += f", {len(joints)} joints ({', '.join(joints[:8])}{', ...' * (len(joints) > 8)})"
    return FacerError(f"face {getattr(character, 'name', '')!r} has no AU map, which "
                      f"{needed_for}; it has {has}. Give one with --au-map FILE (a TOML table "
                      "per AU of dof = gain, like presets/au/builtin.toml)")
