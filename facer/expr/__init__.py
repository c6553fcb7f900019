"""The safe DOF expression language: parse once to a tree, evaluate vectorised over frames.

A rig computes some DOFs from others at run time, e.g.::

    DOF[27] = DOF[3]*6.0 - sin(DOF[2]) + DOF[14]
    jaw_open = 0.5*smile + clamp(surprise, 0, 1)

The text is tokenised and parsed by hand (recursive descent) into a small tree; nothing is ever
handed to Python's ``eval``/``compile``. The tree is compiled once into numpy closures that map
the ``(T, K)`` value array of all frames to a ``(T,)`` result with no per-frame Python loop.

Grammar (lowest precedence first; every operator is left-associative unless noted)::

    statement  := target '=' expr
    target     := NAME | 'DOF' '[' INT ']'
    expr       := or [ 'if' or 'else' expr ]           # a if cond else b   (right-assoc.)
    or         := and { 'or' and }
    and        := not { 'and' not }
    not        := 'not' not | comparison
    comparison := sum [ ('<' | '<=' | '>' | '>=' | '==' | '!=') sum ]   # not chained
    sum        := product { ('+' | '-') product }
    product    := unary { ('*' | '/') unary }
    unary      := ('-' | '+') unary | power
    power      := primary [ ('^' | '**') unary ]       # right-assoc.; -a^b == -(a^b)
    primary    := NUMBER | NAME | 'DOF' '[' INT ']' | FUNC '(' expr { ',' expr } ')'
                | 'if' '(' expr ',' expr ',' expr ')' | '(' expr ')'

* NUMBER: ``12``, ``1.5``, ``.5``, ``3.``, ``1e-3``, ``2.5E+2``.
* NAME: a DOF name, ``[A-Za-z_][A-Za-z0-9_]*`` segments joined by ``.`` (``jaw.rx``,
  ``eye_L.ry``); looked up whole. ``DOF[i]`` is column ``i`` of the rig's DOFSet (0-based).
* Comparisons, ``and``, ``or``, ``not`` give 1.0 (true) or 0.0 (false); a value is true when it
  is non-zero. ``a if c else b`` and ``if(c, a, b)`` are the same conditional, chosen per frame.
* Functions (the whole whitelist, with their arity)::

      sin cos tan exp log sqrt abs (x)       log is the natural logarithm
      min max (x, y, ...)                    two or more arguments
      clamp(x, lo, hi) = min(max(x, lo), hi)
      lerp(a, b, t)    = a + (b - a) t
      smoothstep(e0, e1, x) = s^2 (3 - 2 s),  s = clamp((x - e0) / (e1 - e0), 0, 1)
                              (a step, x >= e0, when e0 == e1)

Refused with :class:`~facer.errors.ExpressionError` (message, the text, the 1-based column):
empty input, characters outside the grammar (strings, ``%``, ``&``, ...), malformed numbers,
attribute access (``(x).real``, ``smile.__class__``), calls to anything outside the whitelist,
wrong arity, names that are no DOF (the known DOFs are listed), ``DOF[i]`` out of range,
chained comparisons, trailing text, text longer than :data:`MAX_LENGTH` characters, nesting
deeper than :data:`MAX_DEPTH` levels (parentheses, calls, unary operators, powers, conditionals),
and a constant exponent whose magnitude exceeds :data:`MAX_EXPONENT`.

Numbers and domain errors. All arithmetic is IEEE float64. Constant sub-expressions are folded
when parsed; one that is not finite (``1/0``, ``log(0)``, ``1e308*10``) is refused with its
column. At run time, domain errors follow IEEE: ``log`` of a negative number and ``sqrt`` of a
negative number give NaN, ``x/0`` gives +-inf (or NaN for ``0/0``), overflow gives inf. They are
not guarded; the rig rejects a non-finite result with :class:`~facer.errors.NonFiniteError`
naming the DOF, its expression and the frame. A conditional selects per frame, so
``log(x) if x > 0 else 0`` is a guard that works. Exponents that depend on DOFs are allowed;
their overflow is such a run-time inf.
"""

from __future__ import annotations

from facer.expr.expression import (CompiledExpression, Expression, Statement, parse, parse_many,
                                   parse_statement)
from facer.expr.tree import (FUNCTIONS, MAX_DEPTH, MAX_EXPONENT, MAX_LENGTH, BoolOp, Call, Compare,
                             Cond, Neg, Node, Not, Num, Power, Product, Ref, Sum)

__all__ = [
    "MAX_LENGTH",
    "MAX_DEPTH",
    "MAX_EXPONENT",
    "FUNCTIONS",
    "Expression",
    "Statement",
    "CompiledExpression",
    "parse",
    "parse_statement",
    "parse_many",
    # tree nodes
    "Node",
    "Num",
    "Ref",
    "Neg",
    "Not",
    "Sum",
    "Product",
    "Power",
    "Compare",
    "BoolOp",
    "Call",
    "Cond",
]
