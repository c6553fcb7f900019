"""CSE169 ``.anim`` keys: ``range``, ``numchannels`` and ``channel`` blocks of keys with tangent
rules and extrapolation, as written (:class:`AnimData`); ``facer.io.anim`` makes channels of
them."""

from __future__ import annotations

import math
from dataclasses import dataclass


from facer.errors import excerpt
from facer.io.cse169.tokens import PathArg, _Tokens, _end_block
from facer.io.text import read_text

EXTRAPOLATIONS = ("constant", "linear", "cycle", "cycle_offset", "bounce")
TANGENT_WORDS = ("flat", "linear", "smooth")


@dataclass(frozen=True)
class AnimChannel:
    """One ``channel`` block as written.

    extrapolate : (in, out), each one of :data:`EXTRAPOLATIONS`
    keys : tuple of ``(time, value, tan_in, tan_out)``; time and value are floats, a tangent
        is one of :data:`TANGENT_WORDS` (lower case) or a float slope (value per second)
    index : the number written after ``channel`` (``channel 3 {``), or None
    line : line of the ``channel`` keyword
    """

    extrapolate: tuple[str, str]
    keys: tuple[tuple[float, float, str | float, str | float], ...]
    index: int | None = None
    line: int | None = None


@dataclass(frozen=True)
class AnimData:
    """An ``.anim`` file as read: raw channels, nothing evaluated.

    range : (t_start, t_end), the intended playback range (need not match the key times)
    channels : tuple of :class:`AnimChannel` in file order; by the course's convention channel
        0..2 are the root translation x, y, z and channel 3 + 3j + a is joint j's rotation about
        axis a (x, y, z), so ``len(channels) == 3 + 3 * joints``
    path : the file read (for messages)
    line : the line of ``range`` (or of ``animation`` without one), for messages

    Keys within a channel have strictly increasing times (checked on read).
    """

    range: tuple[float, float]
    channels: tuple[AnimChannel, ...]
    path: str | None = None
    line: int | None = None


def parse_anim(text: str, path: PathArg | None = None) -> AnimData:
    """Parse ``.anim`` text; see :class:`AnimData`."""
    toks = _Tokens(text, path)
    while not toks.at_end() and toks.peek() != "animation":
        if toks.peek() in ("{", "}"):
            raise toks.error(f"expected 'animation', got {toks.got()}")
        toks.skip_unknown("the top level")
    if toks.at_end():
        raise toks.error("expected an 'animation' block, got none", len(toks.texts))
    toks.pos += 1
    toks.expect("{", "'animation'")
    open_at = toks.pos - 1
    trange = None
    range_at = open_at - 1              # the "animation" keyword until a range is read
    declared = None
    declared_at = 0
    channels: list[AnimChannel] = []
    while True:
        _end_block(toks, "'animation'", open_at)
        word = toks.peek()
        if word == "}":
            toks.pos += 1
            break
        if word == "range":
            range_at = toks.pos
            toks.pos += 1
            t0, t1 = toks.numbers(2, "'range'")
            if t1 < t0:
                raise toks.error(f"expected t_start <= t_end in 'range', got {t0:g} {t1:g}",
                                 range_at)
            trange = (float(t0), float(t1))
        elif word == "numchannels":
            declared_at = toks.pos
            toks.pos += 1
            declared = toks.count("'numchannels'")
        elif word == "channel":
            channels.append(_parse_channel(toks, len(channels)))
        elif word == "{":
            raise toks.error("expected a keyword in 'animation', got '{'")
        else:
            toks.skip_unknown("'animation'")
    while not toks.at_end():
        if toks.peek() in ("{", "}"):
            raise toks.error(f"expected the end of the file after the 'animation' block, got "
                             f"{toks.got()}")
        toks.skip_unknown("the top level")
    if declared is not None and declared != len(channels):
        raise toks.error(f"expected {declared} channels (numchannels), got {len(channels)}",
                         declared_at + 1)
    if trange is None:
        times = [k[0] for c in channels for k in c.keys]
        trange = (min(times), max(times)) if times else (0.0, 0.0)
    return AnimData(trange, tuple(channels), toks.path, toks.where(range_at)[0])


def _parse_channel(toks: _Tokens, number: int) -> AnimChannel:
    line = toks.where(toks.pos)[0]
    toks.pos += 1
    index = None
    if toks.peek() != "{":
        i = toks.pos
        t = toks.next("'{' after 'channel'")
        try:
            index = int(t)
        except ValueError:
            raise toks.error(f"expected '{{' or a channel number after 'channel', got {excerpt(t)}",
                             i) from None
    toks.expect("{", "'channel'")
    open_at = toks.pos - 1
    extrap = ("constant", "constant")
    keys: tuple = ()
    what = f"channel {number}"
    while True:
        _end_block(toks, what, open_at)
        word = toks.peek()
        if word == "}":
            toks.pos += 1
            break
        if word == "extrapolate":
            toks.pos += 1
            pair = []
            for side in ("in", "out"):
                i = toks.pos
                w = toks.next(f"an extrapolation ({side}) after 'extrapolate'")
                if w.lower() not in EXTRAPOLATIONS:
                    raise toks.error(f"expected an extrapolation ({', '.join(EXTRAPOLATIONS)}) "
                                     f"for {side} in {what}, got {excerpt(w)}", i)
                pair.append(w.lower())
            extrap = (pair[0], pair[1])
        elif word == "keys":
            toks.pos += 1
            keys = _parse_keys(toks, what)
        elif word == "{":
            raise toks.error(f"expected a keyword in {what}, got '{{'")
        else:
            toks.skip_unknown(what)
    return AnimChannel(extrap, keys, index, line)


def _tangent(toks: _Tokens, what: str) -> str | float:
    i = toks.pos
    t = toks.next(f"a tangent ({', '.join(TANGENT_WORDS)} or a number) in {what}")
    if t.lower() in TANGENT_WORDS:
        return t.lower()
    try:
        v = float(t)
    except ValueError:
        raise toks.error(f"expected a tangent ({', '.join(TANGENT_WORDS)} or a number) in "
                         f"{what}, got {excerpt(t)}", i) from None
    if not math.isfinite(v):
        raise toks.error(f"expected a finite tangent in {what}, got {excerpt(t)}", i)
    return v


def _parse_keys(toks: _Tokens, what: str):
    n = toks.count("'keys'")
    toks.expect("{", f"'keys {n}'")
    keys = []
    prev = -math.inf
    for k in range(n):
        if toks.peek() == "}":
            raise toks.error(f"expected {n} keys in {what}, got {k} (is the count right?)")
        i = toks.pos
        kw = f"key {k} of {what}"
        t = toks.number(f"the time of {kw}")
        v = toks.number(f"the value of {kw}")
        if not (math.isfinite(t) and math.isfinite(v)):
            raise toks.error(f"expected a finite time and value for {kw}, got {t} {v}", i)
        if t <= prev:
            raise toks.error(f"expected key times to increase in {what}, got {t:g} after "
                             f"{prev:g}", i)
        prev = t
        keys.append((t, v, _tangent(toks, kw), _tangent(toks, kw)))
    if toks.peek() != "}":
        raise toks.error(f"expected '}}' after {n} keys in {what}, got {toks.got()} (more keys "
                         "than the count?)")
    toks.pos += 1
    return tuple(keys)


def read_anim(path: PathArg) -> AnimData:
    """Read an ``.anim`` file into raw channels; see :class:`AnimData`."""
    return parse_anim(read_text(path, ".anim file"), path)
