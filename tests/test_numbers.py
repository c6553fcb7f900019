"""facer.numbers: one parser for every reader (ASCII, bounded length, finite, in range), and
errors.excerpt: bounded quotes of input in messages."""

import math

import numpy as np
import pytest

from facer.errors import ExpressionError, FormatError, UnknownNameError, excerpt
from facer.numbers import (
    MAX_MAGNITUDE,
    check_array,
    is_float_text,
    parse_float,
    parse_int,
    to_float,
    to_int,
)


@pytest.mark.parametrize("text, value", [("1", 1.0), (" -2.5e3 ", -2500.0), (".5", 0.5),
                                         ("+7.", 7.0), ("1e15", 1e15)])
def test_parse_float_accepts_ascii_numbers(text, value):
    assert parse_float(text, "x") == value and is_float_text(text)


@pytest.mark.parametrize("text", ["1\u00b2", "\u0661\u0662", "1_000", "nan", "inf", "-Infinity",
                                  "1e400", "0x10", "", "1 2", "9" * 65, "1e16"])
def test_parse_float_refuses_what_float_would_take_or_overflow(text):
    with pytest.raises(FormatError) as err:
        parse_float(text, "fps", at=("c.csv", 4, 7))
    assert str(err.value).startswith("c.csv:4:7: fps: expected")
    assert len(str(err.value)) < 300


def test_parse_int_digits_length_and_range():
    assert parse_int(" 42 ", "n", lo=0, hi=100) == 42
    for bad in ("1\u00b2", "9" * 5000, "4.0", "-1"):
        with pytest.raises(FormatError, match="n: expected an integer"):
            parse_int(bad, "n", lo=0, hi=100)


def test_to_float_refuses_bools_huge_integers_and_non_finite():
    assert to_float(3, "gain") == 3.0 and to_float(np.float32(0.5), "gain") == 0.5
    for bad in (True, "1", 10**400, math.inf, math.nan, 2e15):
        with pytest.raises(FormatError, match="gain: expected"):
            to_float(bad, "gain", ("m.toml", 3, 9))
    with pytest.raises(FormatError) as err:
        to_float(10**400, "gain")
    assert "digits" in str(err.value) and len(str(err.value)) < 200
    assert to_float(0.5, "w", lo=0.0, hi=1.0) == 0.5
    with pytest.raises(FormatError, match=r"from 0 to 1"):
        to_float(1.5, "w", lo=0.0, hi=1.0)


def test_to_int_and_check_array():
    assert to_int(3.0, "n") == 3
    for bad in (3.5, True, 2**60, "3"):
        with pytest.raises(FormatError):
            to_int(bad, "n")
    check_array(np.ones((3, 2)), "points")
    with pytest.raises(FormatError, match=r"f\.skin:12: points: expected finite") as err:
        check_array(np.array([[0, 1.0], [np.inf, 0]]), "points", ("f.skin",), rows=[11, 12])
    assert err.value.line == 12
    with pytest.raises(FormatError, match=r"index \(0, 1\)"):
        check_array(np.array([[0, 2 * MAX_MAGNITUDE]]), "points")


def test_excerpt_bounds_what_messages_quote():
    assert excerpt("abc") == "'abc'"
    long = excerpt("x" * 1_000_000)
    assert len(long) < 100 and "1000000 characters" in long
    assert "digits" in excerpt(10**5000) and len(excerpt(10**5000)) < 60
    assert len(excerpt(list(range(100000)))) < 120


def test_messages_that_quote_input_stay_short():
    err = UnknownNameError("DOF", ["x" * 1_000_000, "jwa"], ["jaw", "brow"])
    assert len(str(err)) < 400 and "did you mean jaw" in str(err)
    expr = "a + " * 250_000 + "?"
    err = ExpressionError("unexpected '?'", expr, column=len(expr))
    assert len(str(err)) < 400 and str(err).rstrip().endswith("^")
    # the caret still points at the column within the shown window
    lines = str(err).splitlines()
    assert lines[-2][lines[-1].index("^")] == "?"
