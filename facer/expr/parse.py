"""Text to tree: the tokenizer and the recursive-descent parser, with the limits of
:mod:`facer.expr.tree` checked as they are met and every error at its column."""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from dataclasses import dataclass


from facer.errors import ExpressionError
from facer.expr.tree import (BoolOp, Call, Compare, Cond, FUNCTIONS, MAX_DEPTH, MAX_LENGTH, Neg,
                             Node, Not, Num, Power, Product, Ref, Sum, _COMPARISONS, _KEYWORDS)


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
