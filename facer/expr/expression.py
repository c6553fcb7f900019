"""The public objects: :class:`Expression` (parsed and folded), :class:`CompiledExpression`
(bound to DOF slots), :class:`Statement` (``target = expression``) and the parse functions."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from facer.errors import ExpressionError, UnknownNameError, shape_error
from facer.expr.compile import _build, _fold
from facer.expr.parse import _Parser
from facer.expr.tree import FUNCTIONS, Node, Num, Ref, _map_refs, _refs, _source


def _unknown_names_message(unknown: Sequence[str], names: Sequence[str]) -> str:
    message = str(UnknownNameError("DOF", unknown, names))
    for name in unknown:
        head = name.split(".")[0]
        if "." in name and (head in names or head in FUNCTIONS):
            what = "a DOF" if head in names else "a function"
            return (f"attribute access is not allowed ({head!r} is {what}; dotted names are "
                    f"looked up whole): " + message)
    return message


class Expression:
    """A parsed, constant-folded expression. Build with :func:`parse`.

    Attributes
    ----------
    text : the source text the columns refer to (for a statement, the whole statement).
    tree : the root :class:`Node`.
    dependencies : the DOFs read, in order of first use, without repeats: ``str`` for a name,
        ``int`` for ``DOF[i]``.
    """

    __slots__ = ("text", "tree", "where", "dependencies")

    def __init__(self, text: str, tree: Node, where: str | None = None) -> None:
        self.text = text
        self.tree = tree
        self.where = where
        seen: dict[str | int, None] = {}
        for r in _refs(tree):
            seen.setdefault(r.key, None)
        self.dependencies: tuple[str | int, ...] = tuple(seen)

    @property
    def is_constant(self) -> bool:
        return isinstance(self.tree, Num)

    def source(self) -> str:
        """Canonical text of the tree (parses back to an equal tree)."""
        return _source(self.tree)[0]

    def __str__(self) -> str:
        return self.source()

    def __repr__(self) -> str:
        return f"Expression({self.source()!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Expression) and self.tree == other.tree

    def __hash__(self) -> int:
        return hash(self.tree)

    def dependency_names(self, names: Sequence[str],
                         index_names: Sequence[str] | None = None) -> tuple[str, ...]:
        """Dependencies as DOF names; ``DOF[i]`` is ``index_names[i]`` (default ``names``)."""
        return self.compile(names, index_names).dependency_names

    def named(self, index_names: Sequence[str] | object) -> Expression:
        """The same expression with every ``DOF[i]`` replaced by the name ``index_names[i]``.

        Columns and the source text are kept, so errors still point into the original text.
        """
        index_names = tuple(getattr(index_names, "names", index_names))

        def rename(ref: Ref) -> Ref:
            if ref.index is None:
                return ref
            if ref.index >= len(index_names):
                raise ExpressionError(
                    f"DOF[{ref.index}] is out of range: the rig has {len(index_names)} DOFs",
                    self.text, ref.col, self.where)
            return Ref(name=index_names[ref.index], col=ref.col)

        return Expression(self.text, _map_refs(self.tree, rename), self.where)

    def compile(self, names: Sequence[str] | object,
                index_names: Sequence[str] | object | None = None) -> CompiledExpression:
        """Bind the references to columns of a ``(T, K)`` array whose columns are ``names``.

        ``names`` is a sequence of DOF names or anything with ``.names`` (a DOFSet).
        ``DOF[i]`` means ``index_names[i]`` (default: ``names`` itself); this lets a rig written
        against its own DOF order run on a character whose DOFs are ordered differently.
        Unknown names and out-of-range indices raise :class:`ExpressionError` with the column.
        """
        return CompiledExpression(self, names, index_names)

    def evaluate(self, values: np.ndarray, names: Sequence[str] | object) -> np.ndarray:
        """One-off ``compile(names)(values)``: (T, K) -> (T,)."""
        return self.compile(names)(values)


class CompiledExpression:
    """An :class:`Expression` bound to a column order. Call it on (T, K) values.

    Attributes
    ----------
    expression : the Expression.
    names : the K column names.
    dependencies : (d,) int columns read, in first-use order.
    dependency_names : the same as names.
    """

    def __init__(self, expression: Expression, names, index_names=None) -> None:
        names = tuple(getattr(names, "names", names))
        index_names = names if index_names is None else tuple(getattr(index_names, "names",
                                                                      index_names))
        col = {n: i for i, n in enumerate(names)}
        text, where = expression.text, expression.where

        def slot(ref: Ref) -> int:
            if ref.index is not None:
                if ref.index >= len(index_names):
                    raise ExpressionError(
                        f"DOF[{ref.index}] is out of range: the rig has {len(index_names)} DOFs "
                        f"(DOF[0] to DOF[{len(index_names) - 1}])" if index_names else
                        f"DOF[{ref.index}] is out of range: the rig has no DOFs",
                        text, ref.col, where)
                name = index_names[ref.index]
                if name not in col:
                    raise ExpressionError(
                        f"DOF[{ref.index}] is {name!r}, which is not among the DOFs here: "
                        + str(UnknownNameError("DOF", [name], names)), text, ref.col, where)
                return col[name]
            return col[ref.name]

        refs = _refs(expression.tree)
        unknown = [r for r in refs if r.name is not None and r.name not in col]
        if unknown:
            listed = list(dict.fromkeys(r.name for r in unknown))
            raise ExpressionError(_unknown_names_message(listed, names), text, unknown[0].col,
                                  where)
        self.expression = expression
        self.names = names
        slots: dict[int, None] = {}
        for r in refs:
            slots.setdefault(slot(r), None)
        self.dependencies = np.fromiter(slots, dtype=np.intp, count=len(slots))
        self.dependency_names = tuple(names[i] for i in slots)
        self._fn = _build(expression.tree, slot)

    def rows(self, R: np.ndarray) -> np.ndarray:
        """Evaluate on DOF rows: ``R`` (K, T) -> (T,) float64 (a new array)."""
        with np.errstate(all="ignore"):
            return self.rows_unguarded(R)

    def rows_unguarded(self, R: np.ndarray) -> np.ndarray:
        """:meth:`rows` without silencing numpy's floating-point warnings (the caller does)."""
        out = self._fn(R)
        shape = R.shape[1:]
        if type(out) is np.ndarray and out.shape == shape and out.dtype == np.float64:
            # a fresh result of a numpy operation is returned as is; a view of R is copied
            return out if out.base is None else out.copy()
        return np.full(shape, out, dtype=np.float64)

    def __call__(self, values: np.ndarray) -> np.ndarray:
        """values : (T, K) or (K,) float -> (T,) float64 (a float for (K,))."""
        values = np.asarray(values, dtype=np.float64)
        if values.ndim not in (1, 2) or values.shape[-1] != len(self.names):
            k = len(self.names)
            raise shape_error(f"values for expression {self.expression.text!r}",
                              f"shape (T, {k}) or ({k},)", values.shape)
        if values.ndim == 1:
            return float(self.rows(values[:, None])[0])
        return self.rows(values.T)

    def __repr__(self) -> str:
        return f"CompiledExpression({self.expression.source()!r} over {len(self.names)} DOFs)"


@dataclass(frozen=True, eq=False)
class Statement:
    """``target = expression``. ``target`` is a DOF name (str) or a ``DOF[i]`` index (int)."""

    target: str | int
    expression: Expression
    text: str
    target_col: int = 1

    def target_name(self, index_names: Sequence[str] | object) -> str:
        """The target as a name; ``DOF[i]`` is ``index_names[i]``."""
        if isinstance(self.target, str):
            return self.target
        index_names = tuple(getattr(index_names, "names", index_names))
        if self.target >= len(index_names):
            raise ExpressionError(
                f"target DOF[{self.target}] is out of range: the rig has {len(index_names)} DOFs",
                self.text, self.target_col, self.expression.where)
        return index_names[self.target]

    def __str__(self) -> str:
        target = self.target if isinstance(self.target, str) else f"DOF[{self.target}]"
        return f"{target} = {self.expression.source()}"

    def __repr__(self) -> str:
        return f"Statement({str(self)!r})"


def _check_text(text: object, where: str | None) -> str:
    if not isinstance(text, str):
        raise ExpressionError(f"expected the expression as text, got {type(text).__name__}",
                              repr(text), None, where)
    return text


def parse(text: str, names: Sequence[str] | object | None = None,
          where: str | None = None) -> Expression:
    """Parse an expression. With ``names`` (or a DOFSet) the references are checked too."""
    text = _check_text(text, where)
    parser = _Parser(text, where)
    tree = _fold(parser.expression(), text, where)
    expr = Expression(text, tree, where)
    if names is not None:
        expr.compile(names)
    return expr


def parse_statement(text: str, names: Sequence[str] | object | None = None,
                    where: str | None = None) -> Statement:
    """Parse ``target = expression``; columns refer to the whole statement text."""
    text = _check_text(text, where)
    parser = _Parser(text, where)
    if parser.tok.kind == "end":
        parser.fail("empty statement (expected 'target = expression')", 1)
    target, node, _ = parser.statement()
    tree = _fold(node, text, where)
    expr = Expression(text, tree, where)
    stmt = Statement(target.key, expr, text, target.col)
    if names is not None:
        stmt.target_name(names)
        expr.compile(names)
    return stmt


_DOF_TARGET = re.compile(r"\s*DOF\s*\[\s*([0-9]+)\s*\]\s*", re.ASCII)


def parse_many(statements: Mapping[str, str | Expression] | Sequence[str | Statement],
               where: str | None = None) -> list[Statement]:
    """Statements from ``{target: expression}`` or a sequence of ``"target = expr"``.

    A mapping's key is a DOF name or ``"DOF[i]"``; its value is expression text or an
    :class:`Expression`. Sequence items are statement texts or :class:`Statement` objects.
    """
    out: list[Statement] = []
    if isinstance(statements, Mapping):
        for target, value in statements.items():
            m = _DOF_TARGET.fullmatch(target) if isinstance(target, str) else None
            key: str | int = int(m.group(1)) if m else target
            if not isinstance(key, (str, int)) or isinstance(key, bool):
                raise ExpressionError(f"expected a DOF name or DOF[i] as the target, got "
                                      f"{target!r}", str(value), None, where)
            expr = value if isinstance(value, Expression) else parse(value, where=where)
            out.append(Statement(key, expr, expr.text))
    else:
        if isinstance(statements, str):
            statements = [statements]
        for item in statements:
            out.append(item if isinstance(item, Statement) else parse_statement(item, where=where))
    return out
