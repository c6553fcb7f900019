"""FACS intensity letters A-E and the DOF-scale value each stands for (:class:`LetterTable`)."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, MutableMapping

import numpy as np

from facer.errors import excerpt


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
