"""The facer error family.

Every error facer raises on bad input is a :class:`FacerError`. Messages say what was
expected, what was got and where (a file:line:col, a DOF name, an expression column), e.g.::

    head.skin:4012:7: expected a number after 'positions', got '{'
    offsets: expected shape (s, 3), got (12, 2)
    unknown DOF 'jwa_open'; known: blink_L, blink_R, jaw_open, ...

Subclasses also derive from the matching builtin (ValueError, TypeError, RuntimeError), so code
that catches the builtin keeps working.
"""

from __future__ import annotations

from collections.abc import Iterable
from os import PathLike

__all__ = [
    "name_list",
    "FacerError",
    "ShapeError",
    "FormatError",
    "UnknownNameError",
    "DuplicateNameError",
    "ExpressionError",
    "CycleError",
    "NonFiniteError",
    "RenderError",
    "shape_error",
    "excerpt",
]

EXCERPT_CHARS = 60
MAX_MESSAGE = 1000      # a FormatError's message is cut to about this length


def excerpt(value: object, limit: int = EXCERPT_CHARS) -> str:
    """``repr(value)`` cut to about ``limit`` characters (``'abc...' (1048576 characters)``):
    what every message quotes of its input, so a huge input never makes a huge message."""
    if isinstance(value, str) and len(value) > limit:
        return f"{value[:limit]!r}... ({len(value)} characters)"
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 200:
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    text = repr(value)
    if len(text) > limit + 2:
        return f"{text[:limit]}... ({len(text)} characters)"
    return text


class FacerError(Exception):
    """Base class of every error facer raises on purpose."""


class ShapeError(FacerError, ValueError):
    """An array has the wrong shape, dtype or value range."""


def shape_error(what: str, expected: str, got: object) -> ShapeError:
    """``ShapeError("offsets: expected shape (s, 3), got (12, 2)")``."""
    return ShapeError(f"{what}: expected {expected}, got {got}")


class FormatError(FacerError, ValueError):
    """A file (or a string given in place of one) does not follow its format.

    ``str(err)`` is ``"path:line:col: message"``, leaving out the parts that are unknown.
    Messages quote their input through :func:`excerpt`; one longer than :data:`MAX_MESSAGE`
    all the same is cut in the middle.
    """

    def __init__(
        self,
        message: str,
        path: str | PathLike[str] | None = None,
        line: int | None = None,
        col: int | None = None,
    ) -> None:
        message = _bounded(message)
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        self.col = col
        super().__init__(self._format())

    def _format(self) -> str:
        where = [p for p in (self.path, self.line, self.col) if p is not None]
        prefix = ":".join(str(p) for p in where)
        return f"{prefix}: {self.message}" if prefix else self.message


def name_list(names: Iterable[str], limit: int = 6) -> str:
    """Names for a message: all of them when there are ``limit`` or fewer, else the first
    ``limit`` and the count (``"a.obj, b.obj, ... (158 in all)"``)."""
    names = list(names)
    if len(names) <= limit:
        return ", ".join(names) or "(none)"
    return ", ".join(names[:limit]) + f", ... ({len(names)} in all)"


def _bounded(message: str) -> str:
    """``message`` cut in the middle when longer than :data:`MAX_MESSAGE` (a quote of input
    that did not go through :func:`excerpt`): both ends kept."""
    if len(message) <= MAX_MESSAGE:
        return message
    return (f"{message[:MAX_MESSAGE // 2]} ... ({len(message)} characters) ... "
            f"{message[-MAX_MESSAGE // 4:]}")


def _known_list(known: Iterable[str], limit: int = 40) -> str:
    known = [k if len(str(k)) <= EXCERPT_CHARS else f"{str(k)[:EXCERPT_CHARS]}..."
             for k in known]
    shown = ", ".join(map(str, known[:limit]))
    if len(known) > limit:
        shown += f", ... ({len(known) - limit} more)"
    return shown or "(none)"


class UnknownNameError(FacerError, ValueError):
    """A name (DOF, target, joint, AU, preset, channel ...) is not known.

    The message lists the unknown names beside the known ones, closest matches first.
    """

    def __init__(
        self,
        kind: str,
        unknown: Iterable[str],
        known: Iterable[str],
        where: str | None = None,
    ) -> None:
        import difflib

        self.kind = kind
        self.unknown = list(unknown)
        self.known = list(known)
        self.where = where
        hints = []
        for name in self.unknown[:10]:
            if not isinstance(name, str) or len(name) > 2 * EXCERPT_CHARS:
                continue  # too long to be a misspelling (and difflib is quadratic)
            close = difflib.get_close_matches(name, self.known, n=3)
            if close:
                hints.append(f"{excerpt(name)}: did you mean {', '.join(close)}?")
        names = ", ".join(excerpt(u) for u in self.unknown[:10])
        if len(self.unknown) > 10:
            names += f", ... ({len(self.unknown) - 10} more)"
        plural = "s" if len(self.unknown) != 1 else ""
        msg = f"unknown {kind}{plural} {names}"
        if hints:
            msg += " (" + "; ".join(hints) + ")"
        msg += f"; known: {_known_list(self.known)}"
        if where:
            msg = f"{where}: {msg}"
        super().__init__(msg)


class DuplicateNameError(FacerError, ValueError):
    """A name that must be unique appears twice."""


class ExpressionError(FacerError, ValueError):
    """A DOF expression is refused. Carries the expression text and the 1-based column."""

    def __init__(self, message: str, expression: str, column: int | None = None,
                 where: str | None = None) -> None:
        message = _bounded(message)
        self.message = message
        self.expression = expression
        self.column = column
        self.where = where
        text = f"{message} in expression {excerpt(expression)}"
        if column is not None:
            # a window of the expression around the column, so a long one stays one screen
            lo = max(0, min(column - 1 - EXCERPT_CHARS // 2, len(expression) - EXCERPT_CHARS))
            hi = lo + EXCERPT_CHARS
            shown = ("..." if lo else "") + expression[lo:hi] + (
                "..." if hi < len(expression) else "")
            caret = column - 1 - lo + (3 if lo else 0)
            text += f" at column {column}"
            text += "\n    " + shown + "\n    " + " " * caret + "^"
        if where:
            text = f"{where}: {text}"
        super().__init__(text)


class CycleError(FacerError, ValueError):
    """Dependencies (expressions, groups, joints) form a cycle; ``cycle`` lists its members."""

    def __init__(self, kind: str, cycle: Iterable[str]) -> None:
        self.cycle = list(cycle)
        super().__init__(f"{kind} form a cycle: {' -> '.join(self.cycle + self.cycle[:1])}")


class NonFiniteError(FacerError, ValueError):
    """A value is NaN or infinite where a finite number is needed; names the DOF or array."""


class RenderError(FacerError, RuntimeError):
    """Offscreen rendering is not possible here, or a render/encode step failed."""
