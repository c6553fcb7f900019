"""The expression language's definition: its limits, the whitelist of functions, the tree nodes
(numbers, DOF references, operators, calls, conditionals), their traversal, and the canonical
source text of a tree (which parses back to the same tree)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field


MAX_LENGTH = 4096
"""Longest expression or statement text accepted, in characters."""

MAX_DEPTH = 32
"""Deepest nesting accepted: parentheses, call arguments, unary operators, powers, conditionals."""

MAX_EXPONENT = 64.0
"""Largest magnitude of a constant exponent (``x^65`` and ``x^-65`` are refused)."""

# name -> (minimum arity, maximum arity or None for "no maximum")
FUNCTIONS: dict[str, tuple[int, int | None]] = {
    "sin": (1, 1),
    "cos": (1, 1),
    "tan": (1, 1),
    "exp": (1, 1),
    "log": (1, 1),
    "sqrt": (1, 1),
    "abs": (1, 1),
    "min": (2, None),
    "max": (2, None),
    "clamp": (3, 3),
    "lerp": (3, 3),
    "smoothstep": (3, 3),
}
"""The whitelist of functions with their (min, max) arity; nothing else can be called."""

_KEYWORDS = frozenset({"if", "else", "and", "or", "not"})
_COMPARISONS = ("<=", ">=", "==", "!=", "<", ">")


@dataclass(frozen=True)
class Node:
    """A node of an expression tree. ``col`` is its 1-based column in the source text."""


@dataclass(frozen=True)
class Num(Node):
    value: float
    col: int = field(default=0, compare=False)


@dataclass(frozen=True)
class Ref(Node):
    """A DOF reference: by ``name`` (a bare name) or by ``index`` (``DOF[i]``)."""

    name: str | None = None
    index: int | None = None
    col: int = field(default=0, compare=False)

    @property
    def key(self) -> str | int:
        return self.name if self.name is not None else self.index  # type: ignore[return-value]

    def __str__(self) -> str:
        return self.name if self.name is not None else f"DOF[{self.index}]"


@dataclass(frozen=True)
class Neg(Node):
    operand: Node
    col: int = field(default=0, compare=False)


@dataclass(frozen=True)
class Not(Node):
    operand: Node
    col: int = field(default=0, compare=False)


@dataclass(frozen=True)
class Sum(Node):
    """``t0 op1 t1 op2 t2 ...`` with ops ``+``/``-``; ``ops[0]`` is always ``+``."""

    ops: tuple[str, ...]
    terms: tuple[Node, ...]
    col: int = field(default=0, compare=False)


@dataclass(frozen=True)
class Product(Node):
    """``f0 op1 f1 ...`` with ops ``*``/``/``; ``ops[0]`` is always ``*``."""

    ops: tuple[str, ...]
    factors: tuple[Node, ...]
    col: int = field(default=0, compare=False)


@dataclass(frozen=True)
class Power(Node):
    base: Node
    exponent: Node
    col: int = field(default=0, compare=False)


@dataclass(frozen=True)
class Compare(Node):
    op: str
    left: Node
    right: Node
    col: int = field(default=0, compare=False)


@dataclass(frozen=True)
class BoolOp(Node):
    """``and`` / ``or`` over two or more operands."""

    op: str
    operands: tuple[Node, ...]
    col: int = field(default=0, compare=False)


@dataclass(frozen=True)
class Call(Node):
    func: str
    args: tuple[Node, ...]
    col: int = field(default=0, compare=False)


@dataclass(frozen=True)
class Cond(Node):
    """``then if cond else other`` (also written ``if(cond, then, other)``)."""

    cond: Node
    then: Node
    other: Node
    col: int = field(default=0, compare=False)


def _children(node: Node) -> tuple[Node, ...]:
    if isinstance(node, (Num, Ref)):
        return ()
    if isinstance(node, (Neg, Not)):
        return (node.operand,)
    if isinstance(node, Sum):
        return node.terms
    if isinstance(node, Product):
        return node.factors
    if isinstance(node, Power):
        return (node.base, node.exponent)
    if isinstance(node, Compare):
        return (node.left, node.right)
    if isinstance(node, BoolOp):
        return node.operands
    if isinstance(node, Call):
        return node.args
    if isinstance(node, Cond):
        return (node.cond, node.then, node.other)
    raise TypeError(f"not an expression node: {node!r}")


def _refs(node: Node) -> list[Ref]:
    """Every Ref of the tree, in source order."""
    out: list[Ref] = []
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, Ref):
            out.append(n)
        else:
            stack.extend(reversed(_children(n)))
    return out


def _map_refs(node: Node, f: Callable[[Ref], Ref]) -> Node:
    """A copy of the tree with every Ref replaced by ``f(ref)``."""
    if isinstance(node, Ref):
        return f(node)
    if isinstance(node, Num):
        return node
    if isinstance(node, (Neg, Not)):
        return type(node)(_map_refs(node.operand, f), node.col)
    if isinstance(node, Sum):
        return Sum(node.ops, tuple(_map_refs(t, f) for t in node.terms), node.col)
    if isinstance(node, Product):
        return Product(node.ops, tuple(_map_refs(t, f) for t in node.factors), node.col)
    if isinstance(node, Power):
        return Power(_map_refs(node.base, f), _map_refs(node.exponent, f), node.col)
    if isinstance(node, Compare):
        return Compare(node.op, _map_refs(node.left, f), _map_refs(node.right, f), node.col)
    if isinstance(node, BoolOp):
        return BoolOp(node.op, tuple(_map_refs(o, f) for o in node.operands), node.col)
    if isinstance(node, Call):
        return Call(node.func, tuple(_map_refs(a, f) for a in node.args), node.col)
    if isinstance(node, Cond):
        return Cond(_map_refs(node.cond, f), _map_refs(node.then, f), _map_refs(node.other, f),
                    node.col)
    raise TypeError(f"not an expression node: {node!r}")


_P_COND, _P_OR, _P_AND, _P_NOT, _P_CMP, _P_SUM, _P_PROD, _P_UNARY, _P_POW, _P_ATOM = range(1, 11)


def _num_text(value: float) -> str:
    return repr(float(value))  # the shortest text that reads back to the same float


def _source(node: Node) -> tuple[str, int]:
    """(text, precedence) of ``node``."""

    def sub(child: Node, min_prec: int) -> str:
        text, prec = _source(child)
        return text if prec >= min_prec else f"({text})"

    if isinstance(node, Num):
        negative = math.copysign(1.0, node.value) < 0  # -0.0 too
        return _num_text(node.value), (_P_UNARY if negative else _P_ATOM)
    if isinstance(node, Ref):
        return str(node), _P_ATOM
    if isinstance(node, Neg):
        return "-" + sub(node.operand, _P_UNARY), _P_UNARY
    if isinstance(node, Not):
        return "not " + sub(node.operand, _P_NOT), _P_NOT
    if isinstance(node, Power):
        return f"{sub(node.base, _P_ATOM)}^{sub(node.exponent, _P_UNARY)}", _P_POW
    if isinstance(node, Product):
        parts = [sub(node.factors[0], _P_UNARY)]
        for op, f in zip(node.ops[1:], node.factors[1:]):
            parts.append(f"{op}{sub(f, _P_UNARY)}")
        return "".join(parts), _P_PROD
    if isinstance(node, Sum):
        parts = [sub(node.terms[0], _P_PROD)]
        for op, t in zip(node.ops[1:], node.terms[1:]):
            parts.append(f" {op} {sub(t, _P_PROD)}")
        return "".join(parts), _P_SUM
    if isinstance(node, Compare):
        return f"{sub(node.left, _P_SUM)} {node.op} {sub(node.right, _P_SUM)}", _P_CMP
    if isinstance(node, BoolOp):
        prec = _P_AND if node.op == "and" else _P_OR
        return f" {node.op} ".join(sub(o, prec + 1) for o in node.operands), prec
    if isinstance(node, Call):
        return f"{node.func}({', '.join(sub(a, _P_COND) for a in node.args)})", _P_ATOM
    if isinstance(node, Cond):
        text = f"{sub(node.then, _P_OR)} if {sub(node.cond, _P_OR)} else {sub(node.other, _P_COND)}"
        return text, _P_COND
    raise TypeError(f"not an expression node: {node!r}")
