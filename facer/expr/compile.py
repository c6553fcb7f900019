"""Tree to numpy: constant folding, and compilation of a tree into closures that evaluate it over
frames (arrays of DOF values) with the whitelist's functions."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from facer.errors import ExpressionError
from facer.expr.tree import (BoolOp, Call, Compare, Cond, MAX_EXPONENT, Neg, Node, Not, Num, Power,
                             Product, Ref, Sum, _children, _source)


# A closure takes R, the DOF values as rows: R[i] is the (T,) column of DOF i (a view of the
# (T, K) array's transpose), and returns a (T,) array or a float64 scalar.
_Fn = Callable[[np.ndarray], object]

_UNARY_FUNCS = {
    "sin": np.sin, "cos": np.cos, "tan": np.tan, "exp": np.exp, "log": np.log,
    "sqrt": np.sqrt, "abs": np.abs,
}
_COMPARE_FUNCS = {
    "<": np.less, "<=": np.less_equal, ">": np.greater, ">=": np.greater_equal,
    "==": np.equal, "!=": np.not_equal,
}
_ONE, _ZERO = np.float64(1.0), np.float64(0.0)


def _truth(x):
    return np.not_equal(x, 0.0)


def _as_float(b):
    """A boolean array or scalar as 1.0 / 0.0 float64."""
    return np.where(b, _ONE, _ZERO) if isinstance(b, np.ndarray) else (_ONE if b else _ZERO)


def _smoothstep(e0, e1, x):
    d = np.subtract(e1, e0)
    s = np.clip(np.divide(np.subtract(x, e0), d), 0.0, 1.0)
    smooth = s * s * (3.0 - 2.0 * s)
    step = _as_float(np.greater_equal(x, e0))
    return np.where(np.equal(e0, e1), step, smooth)  # e0 == e1 (also both inf): a step


def _build(node: Node, slot: Callable[[Ref], int] | None) -> _Fn:
    """Closure evaluating ``node``; ``slot`` maps a Ref to its row in R."""
    if isinstance(node, Num):
        value = np.float64(node.value)
        return lambda R: value
    if isinstance(node, Ref):
        if slot is None:
            raise TypeError("a DOF reference needs a slot map")
        i = slot(node)
        return lambda R: R[i]
    kids = [_build(c, slot) for c in _children(node)]
    if isinstance(node, Neg):
        (a,) = kids
        return lambda R: np.negative(a(R))
    if isinstance(node, Not):
        (a,) = kids
        return lambda R: _as_float(np.equal(a(R), 0.0))
    if isinstance(node, (Sum, Product)):
        ufuncs = {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide}
        first, rest = kids[0], list(zip([ufuncs[o] for o in node.ops[1:]], kids[1:]))
        if len(rest) == 1:
            (f, b), = rest
            return lambda R: f(first(R), b(R))

        def chain(R):
            acc = first(R)
            for f, b in rest:
                acc = f(acc, b(R))
            return acc
        return chain
    if isinstance(node, Power):
        a, b = kids
        return lambda R: np.power(a(R), b(R))
    if isinstance(node, Compare):
        a, b = kids
        f = _COMPARE_FUNCS[node.op]
        return lambda R: _as_float(f(a(R), b(R)))
    if isinstance(node, BoolOp):
        combine = np.logical_and if node.op == "and" else np.logical_or

        def boolop(R):
            acc = _truth(kids[0](R))
            for k in kids[1:]:
                acc = combine(acc, _truth(k(R)))
            return _as_float(acc)
        return boolop
    if isinstance(node, Cond):
        c, a, b = kids
        return lambda R: np.where(_truth(c(R)), a(R), b(R))
    if isinstance(node, Call):
        if node.func in _UNARY_FUNCS:
            (a,) = kids
            f = _UNARY_FUNCS[node.func]
            return lambda R: f(a(R))
        if node.func in ("min", "max"):
            f = np.minimum if node.func == "min" else np.maximum

            def reduce_(R):
                acc = kids[0](R)
                for k in kids[1:]:
                    acc = f(acc, k(R))
                return acc
            return reduce_
        if node.func == "clamp":
            x, lo, hi = kids
            return lambda R: np.minimum(np.maximum(x(R), lo(R)), hi(R))
        if node.func == "lerp":
            a, b, t = kids

            def lerp(R):
                av = a(R)
                return av + (b(R) - av) * t(R)
            return lerp
        if node.func == "smoothstep":
            e0, e1, x = kids
            return lambda R: _smoothstep(e0(R), e1(R), x(R))
    raise TypeError(f"cannot compile node {node!r}")


def _const_value(node: Node) -> float:
    with np.errstate(all="ignore"):
        return float(_build(node, None)(None))


def _fold(node: Node, text: str, where: str | None) -> Node:
    """Fold constant sub-trees to numbers; refuse non-finite constants and huge exponents."""
    if isinstance(node, (Num, Ref)):
        return node
    if isinstance(node, Neg):
        new = Neg(_fold(node.operand, text, where), node.col)
    elif isinstance(node, Not):
        new = Not(_fold(node.operand, text, where), node.col)
    elif isinstance(node, Sum):
        new = Sum(node.ops, tuple(_fold(t, text, where) for t in node.terms), node.col)
    elif isinstance(node, Product):
        new = Product(node.ops, tuple(_fold(f, text, where) for f in node.factors), node.col)
    elif isinstance(node, Power):
        exponent = _fold(node.exponent, text, where)
        if isinstance(exponent, Num) and abs(exponent.value) > MAX_EXPONENT:
            raise ExpressionError(
                f"exponent {exponent.value:g} is too large (|exponent| <= {MAX_EXPONENT:g})",
                text, exponent.col, where)
        new = Power(_fold(node.base, text, where), exponent, node.col)
    elif isinstance(node, Compare):
        new = Compare(node.op, _fold(node.left, text, where), _fold(node.right, text, where),
                      node.col)
    elif isinstance(node, BoolOp):
        new = BoolOp(node.op, tuple(_fold(o, text, where) for o in node.operands), node.col)
    elif isinstance(node, Call):
        new = Call(node.func, tuple(_fold(a, text, where) for a in node.args), node.col)
    elif isinstance(node, Cond):
        new = Cond(_fold(node.cond, text, where), _fold(node.then, text, where),
                   _fold(node.other, text, where), node.col)
    else:
        raise TypeError(f"not an expression node: {node!r}")
    if all(isinstance(c, Num) for c in _children(new)):
        value = _const_value(new)
        if not math.isfinite(value):
            raise ExpressionError(
                f"constant sub-expression {_source(new)[0]!r} evaluates to {value}", text,
                node.col, where)
        return Num(value, node.col)
    return new
