"""Keyframe channels: tangent rules, Hermite spans, extrapolation, packed evaluation."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from facer.channel import (
    EXTRAPOLATION_MODES,
    TANGENT_RULES,
    Channel,
    ChannelKeyError,
    ChannelSet,
    Key,
)
from facer.errors import NonFiniteError, UnknownNameError


def hermite(p0, p1, m0, m1, u):
    """Cubic Hermite basis form (independent of the H-matrix form in the module)."""
    h00 = 2 * u**3 - 3 * u**2 + 1
    h10 = u**3 - 2 * u**2 + u
    h01 = -2 * u**3 + 3 * u**2
    h11 = u**3 - u**2
    return h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1


# -- hand-computed values ------------------------------------------------------------------

def test_numeric_tangents_scaled_by_span_length():
    # h = 2, v0 = 1, v1 = 3: [a b c d] = H [0, 4, 2, 6] = [0, 2, 2, 0] -> x(u) = 2u^2 + 2u
    ch = Channel([Key(0.0, 0.0, 0.0, 1.0), Key(2.0, 4.0, 3.0, 0.0)])
    np.testing.assert_allclose(ch.coefficients, [[0.0, 2.0, 2.0, 0.0]])
    np.testing.assert_allclose(ch.evaluate([0.0, 1.0, 2.0, 0.5]),
                               [0.0, 1.5, 4.0, 2 * 0.0625 + 2 * 0.25])


def test_smooth_tangents_catmull_rom_and_end_secants():
    ch = Channel([(0.0, 0.0), (1.0, 1.0), (3.0, 5.0)])          # smooth by default
    np.testing.assert_allclose(ch.slopes_out, [1.0, 5 / 3, 2.0])
    np.testing.assert_allclose(ch.slopes_in, [1.0, 5 / 3, 2.0])
    # span 0: p 0 -> 1, h = 1, m0 = 1, m1 = 5/3; at u = 0.5
    assert ch.evaluate(0.5) == pytest.approx(0.125 + 0.5 - 0.125 * 5 / 3)
    # span 1: p 1 -> 5, h = 2, m0 = 2 * 5/3, m1 = 2 * 2; at t = 2.5 (u = 0.75)
    assert ch.evaluate(2.5) == pytest.approx(hermite(1.0, 5.0, 10 / 3, 4.0, 0.75))


def test_linear_tangents_give_straight_lines():
    ch = Channel([(0, 0, "linear", "linear"), (1, 2, "linear", "linear"),
                  (3, 1, "linear", "linear")])
    t = np.array([0.25, 0.5, 1.0, 2.0, 2.5])
    np.testing.assert_allclose(ch.evaluate(t), [0.5, 1.0, 2.0, 1.5, 1.25], atol=1e-15)
    np.testing.assert_allclose(ch.slopes_in, [2.0, 2.0, -0.5])
    np.testing.assert_allclose(ch.slopes_out, [2.0, -0.5, -0.5])


def test_flat_tangents_smoothstep():
    ch = Channel([(1.0, 2.0, "flat", "flat"), (3.0, 4.0, "flat", "flat")])
    u = np.linspace(0, 1, 11)
    np.testing.assert_allclose(ch.evaluate(1.0 + 2.0 * u), 2.0 + 2.0 * (3 * u**2 - 2 * u**3))


def test_step_holds_then_jumps():
    ch = Channel([(0, 1.0, "flat", "step"), (1, 3.0, "smooth", "smooth"),
                  (2, 0.0, "step", "flat")])
    np.testing.assert_allclose(ch.evaluate([0.0, 0.5, 0.999, 1.0]), [1.0, 1.0, 1.0, 3.0])
    # key 2's in-tangent is step: the span [1, 2) holds 3, then 0 at t = 2 exactly
    np.testing.assert_allclose(ch.evaluate([1.5, 1.9999, 2.0, 5.0]), [3.0, 3.0, 0.0, 0.0])
    assert ch.stepped.tolist() == [True, True]
    # linear extrapolation along a step tangent is flat
    ch2 = Channel([(0, 1.0, "step", "step"), (1, 2.0, "step", "step")], "linear")
    np.testing.assert_allclose(ch2.evaluate([-1.0, 2.0]), [1.0, 2.0])


def test_clamped_stops_overshoot_that_smooth_has():
    keys = [(0, 0.0), (1, 0.0), (2, 1.0), (3, 1.0)]
    smooth = Channel(keys)
    clamped = Channel([(t, v, "clamped", "clamped") for t, v in keys])
    t = np.linspace(0, 3, 301)
    assert smooth.evaluate(t).min() < -1e-3 and smooth.evaluate(t).max() > 1 + 1e-3
    v = clamped.evaluate(t)
    assert v.min() >= 0.0 and v.max() <= 1.0
    assert np.all(np.diff(v) >= -1e-12)            # monotone data stays monotone
    # extremum and flat neighbours: slope 0; the ramp key keeps a limited slope
    np.testing.assert_allclose(clamped.slopes_out, [0.0, 0.0, 0.0, 0.0])
    ramp = Channel([(0, 0.0, "clamped", "clamped"), (1, 0.1, "clamped", "clamped"),
                    (2, 3.0, "clamped", "clamped")])
    # smooth would be 1.5; 3 * |secant left| = 0.3 limits it
    assert ramp.slopes_out[1] == pytest.approx(0.3)
    assert ramp.slopes_out[0] == pytest.approx(0.1)   # end: the secant


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-5, 5, allow_nan=False), min_size=2, max_size=10),
       st.lists(st.floats(0.05, 2.0), min_size=9, max_size=9))
def test_clamped_never_leaves_the_span_values(values, gaps):
    times = np.concatenate([[0.0], np.cumsum(gaps[:len(values) - 1])])
    ch = Channel.from_arrays(times, values, "clamped", "clamped")
    for i in range(len(values) - 1):
        t = np.linspace(times[i], times[i + 1], 41)
        v = ch.evaluate(t)
        lo, hi = min(values[i], values[i + 1]), max(values[i], values[i + 1])
        assert v.min() >= lo - 1e-9 and v.max() <= hi + 1e-9


# -- extrapolation ---------------------------------------------------------------------------

KEYS = [(0.5, 1.0, "smooth", "smooth"), (1.0, 3.0, "linear", "flat"),
        (2.0, 2.0, 0.5, "clamped"), (2.5, 4.0, "smooth", "smooth")]
P = 2.0  # t_last - t_first


def test_constant_holds_end_values():
    ch = Channel(KEYS, "constant")
    np.testing.assert_allclose(ch.evaluate([-10.0, 0.5, 2.5, 99.0]), [1.0, 1.0, 4.0, 4.0])


def test_linear_follows_end_tangents():
    ch = Channel(KEYS, "linear")
    v_in, v_out = ch.slopes_in[0], ch.slopes_out[-1]
    assert v_in == pytest.approx(4.0) and v_out == pytest.approx(4.0)
    np.testing.assert_allclose(ch.evaluate([0.0, 3.0]), [1.0 - 0.5 * v_in, 4.0 + 0.5 * v_out])


def test_cycle_is_periodic():
    ch = Channel(KEYS, "cycle")
    t = np.linspace(0.5, 2.5, 57)[1:-1]           # t_last itself is inside: p_last
    base = ch.evaluate(t)
    for n in (-3, -1, 1, 2, 5):
        np.testing.assert_allclose(ch.evaluate(t + n * P), base, atol=1e-12)
    # the period starts over at p_first: t_last + P maps to t_first
    assert ch.evaluate(2.5 + P) == pytest.approx(1.0)


def test_cycle_offset_adds_the_rise_per_period():
    ch = Channel(KEYS, "cycle_offset")
    t = np.linspace(0.5, 2.5, 57)[1:-1]
    base = ch.evaluate(t)
    rise = 4.0 - 1.0
    for n in (-2, -1, 1, 3):
        np.testing.assert_allclose(ch.evaluate(t + n * P), base + n * rise, atol=1e-12)


def test_bounce_mirrors_every_other_period():
    ch = Channel(KEYS, "bounce")
    s = np.linspace(0.0, P, 41)
    np.testing.assert_allclose(ch.evaluate(2.5 + s), ch.evaluate(2.5 - s), atol=1e-12)
    np.testing.assert_allclose(ch.evaluate(0.5 - s), ch.evaluate(0.5 + s), atol=1e-12)
    # two periods on, forward again
    np.testing.assert_allclose(ch.evaluate(0.5 + 2 * P + s[:-1]), ch.evaluate(0.5 + s[:-1]),
                               atol=1e-12)


def test_before_and_after_modes_are_independent():
    ch = Channel(KEYS, ("constant", "cycle"))
    assert ch.evaluate(-5.0) == pytest.approx(1.0)
    assert ch.evaluate(2.5 + 0.25) == pytest.approx(float(ch.evaluate(0.75)))


# -- one key, no keys ----------------------------------------------------------------------

def test_one_key():
    for mode in EXTRAPOLATION_MODES:
        ch = Channel([(1.0, 2.5)], mode)
        np.testing.assert_allclose(ch.evaluate([-3.0, 1.0, 7.0]), 2.5)
    sloped = Channel([Key(1.0, 2.0, 0.5, -1.0)], "linear")
    np.testing.assert_allclose(sloped.evaluate([0.0, 1.0, 3.0]), [1.5, 2.0, 0.0])


def test_no_keys_is_the_default():
    ch = Channel([], "cycle", default=0.25)
    np.testing.assert_allclose(ch.evaluate(np.linspace(-5, 5, 7)), 0.25)
    assert ch.value_at(3.0) == 0.25
    assert len(ch) == 0 and ch.span == (0.0, 0.0)


# -- refusals ------------------------------------------------------------------------------

def test_keys_out_of_order_and_duplicates():
    with pytest.raises(ChannelKeyError, match="key 2: time 0.5 comes before") as err:
        Channel([(0, 0), (1, 1), (0.5, 2)])
    assert err.value.index == 2 and err.value.field == "time"
    with pytest.raises(ChannelKeyError, match="key 1: duplicate time 0") as err:
        Channel([(0, 0), (0, 1)])
    assert err.value.index == 1


def test_bad_tangent_words_list_the_known():
    with pytest.raises(ChannelKeyError, match="smoth.*smooth") as err:
        Channel([(0, 0, "smoth", "flat"), (1, 1)])
    assert err.value.index == 0 and err.value.field == "tangent_in"
    for rule in TANGENT_RULES:
        assert rule in str(err.value)
    with pytest.raises(ChannelKeyError):
        Key(0.0, 1.0, "flat", math.inf)
    with pytest.raises(ChannelKeyError, match="finite"):
        Channel.from_arrays([0.0, 1.0], [0.0, math.nan])
    with pytest.raises(ChannelKeyError, match="expected a number"):
        Key(0.0, True)


def test_bad_extrapolation_mode():
    with pytest.raises(UnknownNameError, match="cycle_offset"):
        Channel([(0, 0)], ("cycle", "loop"))


def test_non_finite_times_refused():
    with pytest.raises(NonFiniteError):
        Channel([(0, 0), (1, 1)]).evaluate([0.0, math.nan])


# -- vectorised == scalar, packed == single ---------------------------------------------------

tangent = st.one_of(st.sampled_from(TANGENT_RULES), st.floats(-3, 3))


@st.composite
def channels(draw):
    k = draw(st.integers(0, 6))
    gaps = draw(st.lists(st.floats(0.05, 1.5), min_size=k, max_size=k))
    times = np.cumsum(gaps) - draw(st.floats(0, 2))
    values = draw(st.lists(st.floats(-3, 3), min_size=k, max_size=k))
    tin = draw(st.lists(tangent, min_size=k, max_size=k))
    tout = draw(st.lists(tangent, min_size=k, max_size=k))
    modes = (draw(st.sampled_from(EXTRAPOLATION_MODES)),
             draw(st.sampled_from(EXTRAPOLATION_MODES)))
    return Channel.from_arrays(times, np.array(values, float), tin, tout, modes,
                               default=draw(st.floats(-1, 1)))


@settings(max_examples=80, deadline=None)
@given(channels(), st.lists(st.floats(-12, 12), min_size=1, max_size=30))
def test_vectorised_equals_scalar(ch, times):
    times = np.array(times)
    if len(ch):                                   # the key times and their periodic images
        period = ch.times[-1] - ch.times[0]
        times = np.concatenate([times, ch.times, ch.times + period, ch.times - 2 * period])
    expected = np.array([ch.value_at(t) for t in times])
    np.testing.assert_allclose(ch.evaluate(times), expected, rtol=1e-9, atol=1e-9)
    order = np.argsort(times)                     # the sorted-times path
    np.testing.assert_allclose(ch.evaluate(times[order]), expected[order], rtol=1e-9, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.lists(channels(), min_size=1, max_size=6),
       st.lists(st.floats(-10, 10), min_size=1, max_size=25), st.booleans())
def test_channel_set_equals_each_channel(chs, times, sort):
    times = np.sort(times) if sort else np.array(times)
    packed = ChannelSet(chs).evaluate(times)
    assert packed.shape == (len(times), len(chs))
    for c, ch in enumerate(chs):
        np.testing.assert_allclose(packed[:, c], ch.evaluate(times), rtol=1e-12, atol=1e-12)


def test_exact_at_key_times_far_from_zero():
    # many channels side by side; stepped spans must switch exactly at their key times
    rng = np.random.default_rng(5)
    chs = []
    for i in range(50):
        times = 1e5 + np.cumsum(rng.uniform(1e-3, 0.5, 8) * rng.choice([1e-4, 1.0], 8))
        values = rng.normal(size=8)
        chs.append(Channel.from_arrays(times, values, "step", "step"))
    cset = ChannelSet(chs)
    for c, ch in enumerate(chs):
        got = cset.evaluate(ch.times)[:, c]                       # sorted: counting path
        np.testing.assert_array_equal(got, ch.values)
        before = np.nextafter(ch.times[1:], -np.inf)
        np.testing.assert_array_equal(cset.evaluate(before)[:, c], ch.values[:-1])
        order = rng.permutation(len(ch.times))                    # unsorted: grid search
        np.testing.assert_array_equal(cset.evaluate(ch.times[order])[:, c], ch.values[order])
        order = rng.permutation(len(before))
        np.testing.assert_array_equal(cset.evaluate(before[order])[:, c],
                                      ch.values[:-1][order])


def test_shapes():
    ch = Channel([(0, 0, "linear", "linear"), (1, 1, "linear", "linear")])
    assert ch.evaluate(0.5).shape == ()
    assert ch.evaluate(np.zeros((2, 3))).shape == (2, 3)
    cset = ChannelSet([ch, ch], names=["a", "b"])
    assert cset.evaluate(np.zeros(4)).shape == (4, 2)
    assert cset.evaluate(np.zeros(0)).shape == (0, 2)
    assert ChannelSet([]).evaluate(np.zeros(3)).shape == (3, 0)
    assert cset.names == ("a", "b")


def test_channel_set_is_one_class_whichever_module_is_imported_first():
    """ChannelSet lives in facer.channelset and facer.channel serves the same class, in a fresh
    interpreter that imports either module first."""
    for first in ("facer.channelset", "facer.channel"):
        code = (f"import {first}\n"
                "import facer.channel, facer.channelset\n"
                "from facer.channel import *\n"
                "assert ChannelSet is facer.channelset.ChannelSet is facer.channel.ChannelSet\n"
                "assert 'ChannelSet' in dir(facer.channel)\n"
                "print(ChannelSet([Channel([(0, 1), (1, 3)])]).evaluate([0.5]).tolist())\n")
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        assert out.returncode == 0, f"importing {first} first: {out.stderr}"
        assert out.stdout.strip() == "[[2.0]]"


def test_keys_round_trip():
    keys = [Key(0.0, 1.0, "flat", 2.0), Key(1.0, 0.0, "clamped", "step")]
    ch = Channel(keys, ("bounce", "linear"), name="x")
    assert ch.keys == tuple(keys)
    assert ch.extrapolate == ("bounce", "linear")
    assert "x" in repr(ch)
