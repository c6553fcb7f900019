"""CSE169 tokens: whitespace-separated words and ``{ }`` with their lines and columns, the
readers' shared limits and warning class, and the cursor every reader walks (:class:`_Tokens`)."""

from __future__ import annotations

import bisect
import re
import warnings
from os import PathLike
from typing import NamedTuple

import numpy as np

from facer.errors import FormatError, excerpt
from facer.numbers import MAX_MAGNITUDE, is_float_text


PathArg = str | PathLike[str]


class CSE169Warning(UserWarning):
    """Something in a CSE169 file was skipped or adjusted (message starts with file:line:col)."""


class Token(NamedTuple):
    """One token: its text and where it starts (1-based line and column)."""

    text: str
    line: int
    col: int


_TOKEN_RE = re.compile(r"[{}]|[^\s{}]+")

#: Limits of every reader here (stated in docs/reliability.md): numbers are at most
#: MAX_MAGNITUDE in magnitude, joints nest at most MAX_JOINT_DEPTH deep, a vertex has at most
#: MAX_INFLUENCES skin weights, and a declared count never exceeds what the file can hold.
MAX_JOINT_DEPTH = 256
MAX_INFLUENCES = 256
_BREAK_RE = re.compile(r"\r*\n|\r")


class _Tokens:
    """Token texts plus start offsets; line/col are computed only where needed (errors)."""

    __slots__ = ("path", "text", "texts", "_starts", "_line_starts", "pos")

    def __init__(self, text: str, path: PathArg | None) -> None:
        self.path = None if path is None else str(path)
        self.text = text
        # str.split splits on exactly the characters the regex's \s matches (str.isspace)
        self.texts = text.replace("{", " { ").replace("}", " } ").split()
        self._starts: list[int] | None = None
        self._line_starts: list[int] | None = None
        self.pos = 0

    # -- locations ------------------------------------------------------------------------
    def where(self, i: int) -> tuple[int, int]:
        """(line, col) of token ``i``; past the end: the end of the text."""
        if self._starts is None:  # computed on the first error or warning only
            self._starts = [m.start() for m in _TOKEN_RE.finditer(self.text)]
            self._line_starts = [0] + [m.end() for m in _BREAK_RE.finditer(self.text)]
        if i < len(self._starts):
            offset = self._starts[i]
        else:
            offset = self._starts[-1] + len(self.texts[-1]) if self.texts else 0
        line = bisect.bisect_right(self._line_starts, offset)
        return line, offset - self._line_starts[line - 1] + 1

    def token(self, i: int) -> Token:
        line, col = self.where(i)
        return Token(self.texts[i], line, col)

    def error(self, message: str, i: int | None = None) -> FormatError:
        i = self.pos if i is None else i
        line, col = self.where(i)
        return FormatError(message, self.path, line, col)

    def warn(self, message: str, i: int) -> None:
        line, col = self.where(i)
        warnings.warn(f"{self.path or '<text>'}:{line}:{col}: {message}", CSE169Warning,
                      stacklevel=4)

    # -- reading --------------------------------------------------------------------------
    def at_end(self) -> bool:
        return self.pos >= len(self.texts)

    def peek(self, k: int = 0) -> str | None:
        i = self.pos + k
        return self.texts[i] if i < len(self.texts) else None

    def got(self, i: int | None = None) -> str:
        i = self.pos if i is None else i
        return excerpt(self.texts[i]) if i < len(self.texts) else "the end of the file (truncated?)"

    def next(self, what: str) -> str:
        if self.pos >= len(self.texts):
            raise self.error(f"expected {what}, got the end of the file (truncated?)")
        self.pos += 1
        return self.texts[self.pos - 1]

    def expect(self, text: str, after: str) -> None:
        if self.peek() != text:
            raise self.error(f"expected '{text}' after {after}, got {self.got()}")
        self.pos += 1

    def number(self, after: str) -> float:
        i = self.pos
        t = self.next(f"a number after {after}")
        if not is_float_text(t):
            word = t.lower().lstrip("+-")
            if word in ("nan", "inf", "infinity"):
                raise self.error(f"expected a finite number after {after}, got {excerpt(t)}", i)
            raise self.error(f"expected a number after {after}, got {excerpt(t)}", i)
        value = float(t)
        if not abs(value) <= MAX_MAGNITUDE:
            raise self.error(f"expected a finite number of magnitude at most {MAX_MAGNITUDE:g} "
                             f"after {after}, got {excerpt(t)}", i)
        return value

    def count(self, after: str) -> int:
        """A count, checked against the tokens left in the file before anything is allocated
        for it (every counted item takes at least one token), so memory stays proportional
        to the file's size whatever count it declares."""
        i = self.pos
        t = self.next(f"a count after {after}")
        if not t.isascii() or not t.isdigit() or len(t) > 18:
            if t.isascii() and t.startswith("-") and t[1:].isdigit():
                raise self.error(f"expected a count >= 0 after {after}, got {excerpt(t)}", i)
            raise self.error(f"expected a count (a whole number >= 0) after {after}, got "
                             f"{excerpt(t)}", i)
        n = int(t)
        left = len(self.texts) - self.pos
        if n > left:
            raise self.error(f"expected a count the file can hold after {after}, got {n} "
                             f"with {left} tokens left in the file (is the count right? "
                             "truncated?)", i)
        return n

    def numbers(self, n: int, after: str) -> np.ndarray:
        """(n,) float64 from the next n tokens, converted at C speed."""
        i0 = self.pos
        chunk = self.texts[i0:i0 + n]
        try:
            values = np.array(chunk, dtype=np.float64)
        except ValueError:
            values = None
        if values is None or len(chunk) < n:
            for k, t in enumerate(chunk):
                try:
                    float(t)
                except ValueError:
                    raise self.error(f"expected a number in {after} (value {k + 1} of {n}), "
                                     f"got {excerpt(t)}", i0 + k) from None
            self.pos = len(self.texts)
            raise self.error(f"expected {n} numbers in {after}, got {len(chunk)} before the end "
                             "of the file (truncated?)")
        bad = np.flatnonzero(~(np.abs(values) <= MAX_MAGNITUDE))      # NaN and inf fail too
        if bad.size:
            k = int(bad[0])
            raise self.error(f"expected a finite number of magnitude at most "
                             f"{MAX_MAGNITUDE:g} in {after}, got {excerpt(chunk[k])}", i0 + k)
        odd = [k for k, t in enumerate(chunk) if not t.isascii() or "_" in t]
        if odd:   # Python's float() takes Unicode digits and underscores; the format does not
            raise self.error(f"expected a number in {after} (value {odd[0] + 1} of {n}), got "
                             f"{excerpt(chunk[odd[0]])}", i0 + odd[0])
        self.pos += n
        return values

    def is_number(self, k: int = 0) -> bool:
        t = self.peek(k)
        return t is not None and is_float_text(t)

    def skip_block(self) -> None:
        """Skip a balanced ``{ ... }`` starting at the current token."""
        start = self.pos
        depth = 0
        while self.pos < len(self.texts):
            t = self.texts[self.pos]
            self.pos += 1
            if t == "{":
                depth += 1
            elif t == "}":
                depth -= 1
                if depth == 0:
                    return
        raise self.error("expected '}' closing this block, got the end of the file", start)

    def skip_unknown(self, context: str) -> None:
        """Skip an unknown keyword with its numbers, or its optional name and ``{ }`` block."""
        i = self.pos
        word = self.texts[i]
        self.pos += 1
        skipped = 0
        while self.is_number():
            self.pos += 1
            skipped += 1
        what = f"{skipped} number(s)" if skipped else ""
        if self.peek() not in (None, "{", "}") and self.peek(1) == "{":
            self.pos += 1
            what = (what + " and " if what else "") + "a name"
        if self.peek() == "{":
            self.skip_block()
            what = (what + " and " if what else "") + "a block"
        self.warn(f"unknown keyword {excerpt(word)} in {context} skipped"
                  + (f" (with {what})" if what else ""), i)


def tokenize(text: str, path: PathArg | None = None) -> list[Token]:
    """Split CSE169 text into tokens with 1-based line and column.

    ``\\r`` is whitespace; ``\\n``, ``\\r\\n``, ``\\r\\r\\n`` and a lone ``\\r`` each end one line.
    ``{`` and ``}`` are always tokens of their own, glued or not. ``path`` is kept for symmetry
    with the readers (errors name it).
    """
    toks = _Tokens(text, path)
    return [toks.token(i) for i in range(len(toks.texts))]


def _end_block(toks: _Tokens, context: str, start: int) -> None:
    if toks.at_end():
        raise toks.error(f"expected '}}' closing {context} (opened at "
                         f"{':'.join(map(str, toks.where(start)))}), got the end of the file "
                         "(truncated?)")


def _rows(toks: _Tokens, word: str, per: int, after: str) -> tuple[np.ndarray, int]:
    """The block ``<word> n { ... }`` of n rows of ``per`` numbers, read from just after
    ``word``: ``((n, per) float64, token index of its first number)``. ``after`` names the
    numbers in messages, ``{n}`` standing for the count."""
    n = toks.count(f"'{word}'")
    toks.expect("{", f"'{word} {n}'")
    i0 = toks.pos
    rows = toks.numbers(per * n, after.format(n=n)).reshape(n, per)
    _close(toks, word, n, per)
    return rows, i0


def _close(toks: _Tokens, word: str, n: int, per: int) -> None:
    if toks.peek() != "}":
        extra = ""
        if toks.is_number():
            extra = f" (more values than {word} {n} x {per}: is the count right?)"
        raise toks.error(f"expected '}}' closing '{word} {n}', got {toks.got()}{extra}")
    toks.pos += 1


def _integers(toks: _Tokens, values: np.ndarray, i0: int, what: str, stride: int = 1) -> None:
    """Refuse a value that is not whole; value k was read from token ``i0 + stride * k``."""
    bad = np.flatnonzero(values != np.round(values))
    if bad.size:
        i = i0 + stride * int(bad[0])
        raise toks.error(f"expected whole numbers for {what}, got {excerpt(toks.texts[i])}", i)
