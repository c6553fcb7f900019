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

import math
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from facer.errors import ExpressionError, UnknownNameError, shape_error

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


# ---------------------------------------------------------------------------------------------
# tree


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


# ---------------------------------------------------------------------------------------------
# source text of a tree (canonical form; parses back to the same tree)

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


# ---------------------------------------------------------------------------------------------
# tokenizer

_NUMBER = re.compile(r"(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z0-9_]+)*", re.ASCII)
_WORDISH = re.compile(r"[A-Za-z0-9_.]*", re.ASCII)
_OPERATORS = ("**", "<=", ">=", "==", "!=", "<", ">", "=", "+", "-", "*", "/", "^",
              "(", ")", "[", "]", ",")
_HINTS = {
    "&": "use 'and'",
    "|": "use 'or'",
    "!": "use 'not'",
    "%": "the modulo operator is not part of the language",
    "'": "strings are not part of the language",
    '"': "strings are not part of the language",
    "{": "only ( ) group", "}": "only ( ) group",
    ";": "one expression per text",
    ":": "use 'a if cond else b'",
    "?": "use 'a if cond else b'",
    "@": "matrix products are not part of the language",
    "~": "use 'not'",
}


@dataclass(frozen=True)
class _Tok:
    kind: str  # "num" | "name" | "op" | "end"
    text: str
    col: int
    value: float = 0.0


def _tokenize(text: str, where: str | None) -> Iterator[_Tok]:
    """Tokens of ``text``, produced lazily so errors are reported in source order."""

    def fail(message: str, col: int):
        raise ExpressionError(message, text, col, where)

    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        if ch in " \t":
            i += 1
            continue
        col = i + 1
        if ch.isdigit() or (ch == "." and i + 1 < n and text[i + 1].isdigit()):
            m = _NUMBER.match(text, i)
            if m is None:  # a non-ASCII digit
                fail(f"unexpected character {ch!r}", col)
            end = m.end()
            rest = _WORDISH.match(text, end)
            if rest.end() > end:
                fail(f"malformed number {text[i:rest.end()]!r}", col)
            value = float(m.group())
            if not math.isfinite(value):
                fail(f"number {m.group()!r} is out of range", col)
            yield _Tok("num", m.group(), col, value)
            i = end
            continue
        m = _NAME.match(text, i)
        if m is not None:
            end = m.end()
            if end < n and text[end] == ".":
                fail(f"malformed name {text[i:_WORDISH.match(text, end).end()]!r}", col)
            yield _Tok("name", m.group(), col)
            i = end
            continue
        if ch == ".":
            if i + 1 < n and (text[i + 1].isalpha() or text[i + 1] == "_"):
                fail("attribute access is not allowed", col)
            fail("unexpected character '.'", col)
        for op in _OPERATORS:
            if text.startswith(op, i):
                yield _Tok("op", op, col)
                i += len(op)
                break
        else:
            hint = _HINTS.get(ch)
            fail(f"unexpected character {ch!r}" + (f" ({hint})" if hint else ""), col)
    yield _Tok("end", "", n + 1)


# ---------------------------------------------------------------------------------------------
# parser


class _Parser:
    def __init__(self, text: str, where: str | None) -> None:
        self.text = text
        self.where = where
        if len(text) > MAX_LENGTH:
            self.fail(f"expression longer than {MAX_LENGTH} characters ({len(text)})",
                      MAX_LENGTH + 1)
        self._tokens = _tokenize(text, where)
        self.toks: list[_Tok] = []
        self.pos = 0
        self.depth = 0

    # -- helpers ---------------------------------------------------------------------------
    def fail(self, message: str, col: int):
        raise ExpressionError(message, self.text, col, self.where)

    def peek(self, ahead: int = 0) -> _Tok:
        while len(self.toks) <= self.pos + ahead:
            if self.toks and self.toks[-1].kind == "end":
                return self.toks[-1]
            self.toks.append(next(self._tokens))
        return self.toks[self.pos + ahead]

    @property
    def tok(self) -> _Tok:
        return self.peek(0)

    def describe(self, tok: _Tok) -> str:
        return "the end of the expression" if tok.kind == "end" else repr(tok.text)

    def at(self, *texts: str) -> bool:
        t = self.tok
        return t.kind in ("op", "name") and t.text in texts

    def at_keyword(self, word: str) -> bool:
        return self.tok.kind == "name" and self.tok.text == word

    def take(self) -> _Tok:
        t = self.peek(0)
        self.pos += 1
        return t

    def expect(self, text: str, what: str) -> _Tok:
        if self.tok.kind == "op" and self.tok.text == text:
            return self.take()
        self.fail(f"expected {what}, got {self.describe(self.tok)}", self.tok.col)

    def nest(self, tok: _Tok) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.fail(f"nesting deeper than {MAX_DEPTH} levels", tok.col)

    def unnest(self) -> None:
        self.depth -= 1

    def finish(self) -> None:
        t = self.tok
        if t.kind != "end":
            if t.kind == "op" and t.text == "=":
                self.fail("unexpected '=' (use '==' to compare; a statement is 'target = expr')",
                          t.col)
            if t.kind == "op" and t.text == ")":
                self.fail("unbalanced ')'", t.col)
            self.fail(f"expected an operator or the end of the expression, got {self.describe(t)}",
                      t.col)

    # -- grammar ---------------------------------------------------------------------------
    def statement(self) -> tuple[Ref, Node, int]:
        t = self.tok
        if t.kind != "name" or t.text in _KEYWORDS:
            self.fail("expected a target DOF (a name or DOF[i]) before '=', got "
                      f"{self.describe(t)}", t.col)
        if t.text == "DOF" and self.peek(1).text == "[":
            target = self.dof_index()
        else:
            self.take()
            target = Ref(name=t.text, col=t.col)
        eq = self.tok
        if not (eq.kind == "op" and eq.text == "="):
            self.fail(f"expected '=' after the target {str(target)!r}, got {self.describe(eq)}",
                      eq.col)
        self.take()
        if self.tok.kind == "end":
            self.fail("expected an expression after '='", self.tok.col)
        start = self.tok.col
        node = self.expr()
        self.finish()
        return target, node, start

    def expression(self) -> Node:
        if self.tok.kind == "end":
            self.fail("empty expression", 1)
        node = self.expr()
        self.finish()
        return node

    def expr(self) -> Node:
        start = self.tok
        node = self.or_()
        if self.at_keyword("if"):
            kw = self.take()
            self.nest(kw)
            cond = self.or_()
            if not self.at_keyword("else"):
                self.fail(f"expected 'else' in 'a if cond else b', got {self.describe(self.tok)}",
                          self.tok.col)
            self.take()
            other = self.expr()
            self.unnest()
            node = Cond(cond, node, other, start.col)
        return node

    def or_(self) -> Node:
        start = self.tok
        operands = [self.and_()]
        while self.at_keyword("or"):
            self.take()
            operands.append(self.and_())
        return operands[0] if len(operands) == 1 else BoolOp("or", tuple(operands), start.col)

    def and_(self) -> Node:
        start = self.tok
        operands = [self.not_()]
        while self.at_keyword("and"):
            self.take()
            operands.append(self.not_())
        return operands[0] if len(operands) == 1 else BoolOp("and", tuple(operands), start.col)

    def not_(self) -> Node:
        if self.at_keyword("not"):
            kw = self.take()
            self.nest(kw)
            node = Not(self.not_(), kw.col)
            self.unnest()
            return node
        return self.comparison()

    def comparison(self) -> Node:
        start = self.tok
        left = self.sum()
        if self.tok.kind == "op" and self.tok.text in _COMPARISONS:
            op = self.take().text
            right = self.sum()
            if self.tok.kind == "op" and self.tok.text in _COMPARISONS:
                self.fail("chained comparisons are not allowed (use 'and')", self.tok.col)
            return Compare(op, left, right, start.col)
        return left

    def sum(self) -> Node:
        start = self.tok
        ops, terms = ["+"], [self.product()]
        while self.tok.kind == "op" and self.tok.text in ("+", "-"):
            ops.append(self.take().text)
            terms.append(self.product())
        return terms[0] if len(terms) == 1 else Sum(tuple(ops), tuple(terms), start.col)

    def product(self) -> Node:
        start = self.tok
        ops, factors = ["*"], [self.unary()]
        while self.tok.kind == "op" and self.tok.text in ("*", "/"):
            ops.append(self.take().text)
            factors.append(self.unary())
        return factors[0] if len(factors) == 1 else Product(tuple(ops), tuple(factors), start.col)

    def unary(self) -> Node:
        t = self.tok
        if t.kind == "op" and t.text in ("-", "+"):
            self.take()
            self.nest(t)
            operand = self.unary()
            self.unnest()
            return Neg(operand, t.col) if t.text == "-" else operand
        return self.power()

    def power(self) -> Node:
        start = self.tok
        base = self.primary()
        if self.tok.kind == "op" and self.tok.text in ("^", "**"):
            op = self.take()
            self.nest(op)
            exponent = self.unary()
            self.unnest()
            return Power(base, exponent, start.col)
        return base

    def dof_index(self) -> Ref:
        t = self.take()  # 'DOF'
        self.take()  # '['
        idx = self.tok
        if idx.kind != "num" or not re.fullmatch(r"[0-9]+", idx.text):
            self.fail(f"DOF index must be a non-negative integer, got {self.describe(idx)}",
                      idx.col)
        self.take()
        self.expect("]", "']' after the DOF index")
        return Ref(index=int(idx.text), col=t.col)

    def primary(self) -> Node:
        t = self.tok
        if t.kind == "num":
            self.take()
            return Num(t.value, t.col)
        if t.kind == "op" and t.text == "(":
            self.take()
            self.nest(t)
            node = self.expr()
            self.unnest()
            if not (self.tok.kind == "op" and self.tok.text == ")"):
                self.fail(f"expected ')' to close the '(' at column {t.col}, got "
                          f"{self.describe(self.tok)}", self.tok.col)
            self.take()
            return self.after_value(node)
        if t.kind == "name":
            nxt = self.peek(1)
            if t.text == "DOF" and nxt.kind == "op" and nxt.text == "[":
                return self.after_value(self.dof_index())
            if t.text in ("not", "and", "or", "else"):
                hint = (" (it binds looser than arithmetic: write (not x))"
                        if t.text == "not" else "")
                self.fail(f"expected a value, got the keyword {t.text!r}{hint}", t.col)
            if nxt.kind == "op" and nxt.text == "(":
                return self.after_value(self.call())
            if t.text in _KEYWORDS:
                self.fail(f"expected a value, got the keyword {t.text!r}", t.col)
            self.take()
            return self.after_value(Ref(name=t.text, col=t.col))
        if t.kind == "end":
            self.fail("unexpected end of the expression (expected a value)", t.col)
        if t.kind == "op" and t.text == "=":
            self.fail("unexpected '=' (use '==' to compare)", t.col)
        self.fail(f"expected a value, got {self.describe(t)}", t.col)

    def after_value(self, node: Node) -> Node:
        t = self.tok
        if t.kind == "op" and t.text == "[":
            self.fail("indexing is only allowed as DOF[i]", t.col)
        if t.kind == "op" and t.text == "(":
            self.fail("only the whitelisted functions can be called", t.col)
        return node

    def call(self) -> Node:
        name = self.take()
        paren = self.take()  # '('
        if name.text != "if" and name.text not in FUNCTIONS:
            allowed = " ".join(FUNCTIONS)
            self.fail(f"call to {name.text!r} is not allowed; the functions are: {allowed}, "
                      f"and if(cond, a, b)", name.col)
        self.nest(paren)
        args: list[Node] = []
        if not (self.tok.kind == "op" and self.tok.text == ")"):
            args.append(self.expr())
            while self.tok.kind == "op" and self.tok.text == ",":
                self.take()
                args.append(self.expr())
        if not (self.tok.kind == "op" and self.tok.text == ")"):
            self.fail(f"expected ',' or ')' in the call to {name.text!r}, got "
                      f"{self.describe(self.tok)}", self.tok.col)
        self.take()
        self.unnest()
        lo, hi = (3, 3) if name.text == "if" else FUNCTIONS[name.text]
        if len(args) < lo or (hi is not None and len(args) > hi):
            want = f"{lo}" if lo == hi else f"at least {lo}" if hi is None else f"{lo} to {hi}"
            self.fail(f"{name.text}() takes {want} argument{'s' if want != '1' else ''}, "
                      f"got {len(args)}", name.col)
        if name.text == "if":
            return Cond(args[0], args[1], args[2], name.col)
        return Call(name.text, tuple(args), name.col)


# ---------------------------------------------------------------------------------------------
# compilation to numpy closures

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


# ---------------------------------------------------------------------------------------------
# public API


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
