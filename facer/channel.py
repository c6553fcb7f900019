"""Keyframe channels: tangent rules, cubic Hermite spans, extrapolation (one channel).

A channel is a list of keys ``(t_i, p_i, tangent_in_i, tangent_out_i)`` with strictly
increasing times. It is evaluated as the CSE169 course teaches, plus two tangent rules
(``step``, ``clamped``) and vectorised over any array of times.

Tangents (slopes ``v``, value per second), per key ``i`` of ``K`` keys, with the secants
``δ_j = (p_{j+1} − p_j) / (t_{j+1} − t_j)``:

* ``flat``: ``v = 0``.
* ``linear``: in-tangent ``δ_{i−1}``, out-tangent ``δ_i`` (the slope to the neighbour on that
  side).
* ``smooth``: ``v = (p_{i+1} − p_{i−1}) / (t_{i+1} − t_{i−1})`` (Catmull–Rom).
* a number: used as is.
* ``step``: a stepped span. A span ``[t_i, t_{i+1})`` is stepped when key ``i``'s out-tangent or
  key ``i+1``'s in-tangent is ``step``: it holds ``p_i`` and jumps to ``p_{i+1}`` at
  ``t_{i+1}``. Its slope (used by linear extrapolation) is 0.
* ``clamped``: the smooth tangent limited so that no span between two clamped tangents
  overshoots its end values (Fritsch–Carlson): ``v = 0`` at a local extremum or beside a flat
  span (``δ_{i−1} · δ_i ≤ 0``), otherwise
  ``v = sign(δ_i) · min(|smooth|, 3|δ_{i−1}|, 3|δ_i|)``. With ``α = v_0/δ`` and ``β = v_1/δ``
  both in ``[0, 3]`` a Hermite span is monotone, so its values stay between ``p_i`` and
  ``p_{i+1}``.

At the first and last key, ``linear``, ``smooth`` and ``clamped`` use the secant toward the one
neighbour. With a single key every word means slope 0 (a number is kept). With no keys the
channel is the constant ``default``.

Spans. Each span ``[t0, t1]`` (``h = t1 − t0``) is a cubic in ``u = (t − t0) / h``::

    [a b c d]ᵀ = H · [p0, p1, h·v0, h·v1]ᵀ,
    H = [[ 2, −2,  1,  1],
         [−3,  3, −2, −1],
         [ 0,  0,  1,  0],
         [ 1,  0,  0,  0]],
    x(u) = ((a·u + b)·u + c)·u + d

where ``v0`` is the out-tangent of the span's first key and ``v1`` the in-tangent of its last.
The coefficients are computed once, at construction.

Extrapolation, separately before the first key (``extrapolate[0]``) and after the last
(``extrapolate[1]``), with ``P = t_last − t_first``:

* ``constant``: hold the end value.
* ``linear``: continue along the end tangent: the first key's in-tangent before, the last
  key's out-tangent after (``x = p_end + v_end · (t − t_end)``).
* ``cycle``: ``x(t) = x(t_first + ((t − t_first) mod P))``.
* ``cycle_offset``: with ``n = floor((t − t_first) / P)``,
  ``x(t) = x(t − n·P) + n · (p_last − p_first)``.
* ``bounce``: like cycle, but every odd period ``n`` is mirrored:
  ``x(t) = x(t_first + P − r)`` with ``r = (t − t_first) − n·P``.

With a single key (``P = 0``) the cyclic modes hold the key's value.

Evaluation. :class:`Channel` evaluates through a one-channel
:class:`~facer.channelset.ChannelSet` (many channels evaluated together, in
:mod:`facer.channelset`; importable from here too), so both share one code path.
:meth:`Channel.value_at` is the textbook one-time-at-a-time algorithm in plain Python, kept as
the readable reference.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from facer.errors import FacerError, NonFiniteError, ShapeError, UnknownNameError
from facer.numbers import MAX_MAGNITUDE

if TYPE_CHECKING:
    from facer.channelset import ChannelSet

#: Key times and values are at most MAX_MAGNITUDE (1e15) in magnitude, resolved slopes at
#: most MAX_SLOPE (value per second): every span, extrapolation and sum stays finite.
MAX_SLOPE = 1e30

__all__ = [
    "TANGENT_RULES",
    "EXTRAPOLATION_MODES",
    "Key",
    "Channel",
    "ChannelSet",
    "ChannelKeyError",
]

TANGENT_RULES = ("flat", "linear", "smooth", "step", "clamped")
EXTRAPOLATION_MODES = ("constant", "linear", "cycle", "cycle_offset", "bounce")

# tangent codes in the packed arrays; numeric slopes use _NUMBER
_FLAT, _LINEAR, _SMOOTH, _STEP, _CLAMPED, _NUMBER = range(6)
_TANGENT_CODE = {name: code for code, name in enumerate(TANGENT_RULES)}
_CONSTANT, _XLINEAR, _CYCLE, _CYCLE_OFFSET, _BOUNCE = range(5)
_MODE_CODE = {name: code for code, name in enumerate(EXTRAPOLATION_MODES)}

_H = np.array([[2.0, -2.0, 1.0, 1.0],
               [-3.0, 3.0, -2.0, -1.0],
               [0.0, 0.0, 1.0, 0.0],
               [1.0, 0.0, 0.0, 0.0]])


class ChannelKeyError(FacerError, ValueError):
    """A key is refused (order, duplicate time, non-finite number, tangent word).

    ``index`` is the 0-based key index (``None`` when the problem is not one key's), ``field``
    the part of the key at fault: ``"time"``, ``"value"``, ``"tangent_in"``, ``"tangent_out"``.
    Readers use both to point at the file line of the key.
    """

    def __init__(self, message: str, index: int | None = None, field: str | None = None,
                 where: str | None = None) -> None:
        self.message = message
        self.index = index
        self.field = field
        self.where = where
        super().__init__(f"{where}: {message}" if where else message)


def _is_number(x: object) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def _check_tangent(tangent: object, side: str, index: int | None = None) -> str | float:
    """A tangent word (lower-cased) or a finite float; anything else raises."""
    if isinstance(tangent, str):
        word = tangent.strip().lower()
        if word in _TANGENT_CODE:
            return word
        try:
            tangent = float(word)
        except ValueError:
            err = UnknownNameError("tangent rule", [tangent], [*TANGENT_RULES, "a number"])
            raise ChannelKeyError(str(err), index, side) from None
    if _is_number(tangent):
        value = float(tangent)
        if not math.isfinite(value):
            raise ChannelKeyError(f"{side}: expected a finite slope, got {value}", index, side)
        return value
    raise ChannelKeyError(
        f"{side}: expected one of {', '.join(TANGENT_RULES)} or a number, got {tangent!r}",
        index, side)


@dataclass(frozen=True)
class Key:
    """One key: ``time`` (s), ``value``, and the rule or slope (value/s) on each side.

    Tangents are ``"flat" | "linear" | "smooth" | "step" | "clamped"`` or a number.
    """

    time: float
    value: float
    tangent_in: str | float = "smooth"
    tangent_out: str | float = "smooth"

    def __post_init__(self) -> None:
        for field in ("time", "value"):
            x = getattr(self, field)
            if not _is_number(x):
                raise ChannelKeyError(f"key {field}: expected a number, got {x!r}", None, field)
            if not (math.isfinite(float(x)) and abs(float(x)) <= MAX_MAGNITUDE):
                raise ChannelKeyError(f"key {field}: expected a finite number of magnitude at "
                                      f"most {MAX_MAGNITUDE:g}, got {x}", None, field)
            object.__setattr__(self, field, float(x))
        object.__setattr__(self, "tangent_in", _check_tangent(self.tangent_in, "tangent_in"))
        object.__setattr__(self, "tangent_out", _check_tangent(self.tangent_out, "tangent_out"))


def _mode_pair(extrapolate: str | Sequence[str]) -> tuple[str, str]:
    if isinstance(extrapolate, str):
        extrapolate = (extrapolate, extrapolate)
    pair = tuple(extrapolate)
    if len(pair) != 2:
        raise ShapeError(f"extrapolate: expected a mode or a pair (before, after), got {pair!r}")
    out = []
    for mode in pair:
        word = mode.strip().lower() if isinstance(mode, str) else mode
        if word not in _MODE_CODE:
            raise UnknownNameError("extrapolation mode", [str(mode)], EXTRAPOLATION_MODES)
        out.append(word)
    return out[0], out[1]


def _encode_tangents(tangents: Sequence[str | float] | str | float, k: int,
                     side: str) -> tuple[np.ndarray, np.ndarray]:
    """(K,) int8 codes and (K,) float slopes (used where code == _NUMBER)."""
    if isinstance(tangents, str) or _is_number(tangents):
        tangents = [tangents] * k
    if len(tangents) != k:
        raise ShapeError(f"{side}: expected {k} tangents, got {len(tangents)}")
    codes = np.empty(k, np.int8)
    slopes = np.zeros(k)
    for i, tan in enumerate(tangents):
        tan = _check_tangent(tan, side, i)
        if isinstance(tan, str):
            codes[i] = _TANGENT_CODE[tan]
        else:
            codes[i] = _NUMBER
            slopes[i] = tan
    return codes, slopes


def _resolve_slopes(t: np.ndarray, p: np.ndarray, codes_in: np.ndarray, num_in: np.ndarray,
                    codes_out: np.ndarray, num_out: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Numeric in/out slopes (K,) per the tangent rules in the module docstring."""
    k = len(t)
    if k < 2:
        return (np.where(codes_in == _NUMBER, num_in, 0.0),
                np.where(codes_out == _NUMBER, num_out, 0.0))
    sec = np.diff(p) / np.diff(t)                         # (K-1,) secants
    left = np.concatenate([sec[:1], sec])                 # secant to the left (end: the only one)
    right = np.concatenate([sec, sec[-1:]])               # secant to the right
    smooth = np.empty(k)
    smooth[1:-1] = (p[2:] - p[:-2]) / (t[2:] - t[:-2])
    smooth[0], smooth[-1] = sec[0], sec[-1]
    clamped = np.sign(right) * np.minimum(np.abs(smooth),
                                          3.0 * np.minimum(np.abs(left), np.abs(right)))
    clamped[1:-1] = np.where(left[1:-1] * right[1:-1] > 0.0, clamped[1:-1], 0.0)

    def pick(codes: np.ndarray, numbers_: np.ndarray, linear: np.ndarray) -> np.ndarray:
        table = np.stack([np.zeros(k), linear, smooth, np.zeros(k), clamped, numbers_])
        return table[codes.astype(np.intp), np.arange(k)]

    return pick(codes_in, num_in, left), pick(codes_out, num_out, right)


class Channel:
    """A keyframe channel: keys, tangent rules, extrapolation before and after.

    Parameters
    ----------
    keys : iterable of :class:`Key` (or ``(time, value[, tangent_in[, tangent_out]])``
        tuples), strictly increasing in time. May be empty.
    extrapolate : a mode, or ``(before, after)``; modes are ``constant``, ``linear``,
        ``cycle``, ``cycle_offset``, ``bounce``.
    default : the value of a channel with no keys.
    name : optional label (the target a clip binds it to).

    Attributes
    ----------
    times, values : (K,) float64 key times and values.
    slopes_in, slopes_out : (K,) float64 resolved tangents (value per second).
    stepped : (K-1,) bool, the stepped spans.
    coefficients : (K-1, 4) float64, ``[a, b, c, d]`` of each span in ``u``.
    """

    def __init__(self, keys: Iterable[Key | Sequence] = (), extrapolate: str | Sequence[str]
                 = "constant", default: float = 0.0, name: str | None = None) -> None:
        keys = [k if isinstance(k, Key) else self._key_from_tuple(k, i)
                for i, k in enumerate(keys)]
        times = np.array([k.time for k in keys], dtype=np.float64)
        values = np.array([k.value for k in keys], dtype=np.float64)
        self._build(times, values, [k.tangent_in for k in keys],
                    [k.tangent_out for k in keys], extrapolate, default, name)

    @staticmethod
    def _key_from_tuple(item: Sequence, index: int) -> Key:
        if isinstance(item, (str, bytes)) or not 2 <= len(item) <= 4:
            raise ChannelKeyError(
                f"key {index}: expected (time, value[, tangent_in[, tangent_out]]), got {item!r}",
                index)
        try:
            return Key(*item)
        except ChannelKeyError as err:
            raise ChannelKeyError(f"key {index}: {err.message}", index, err.field) from None

    @classmethod
    def from_arrays(cls, times: np.ndarray, values: np.ndarray,
                    tangent_in: str | float | Sequence[str | float] = "smooth",
                    tangent_out: str | float | Sequence[str | float] = "smooth",
                    extrapolate: str | Sequence[str] = "constant", default: float = 0.0,
                    name: str | None = None) -> Channel:
        """A channel from ``times (K,)`` and ``values (K,)`` with one rule for all keys or
        one per key: the fast way to make channels of sampled data (captures)."""
        self = cls.__new__(cls)
        times = np.asarray(times, dtype=np.float64)
        values = np.asarray(values, dtype=np.float64)
        if times.ndim != 1 or values.shape != times.shape:
            raise ShapeError(f"Channel.from_arrays: expected times (K,) and values (K,), got "
                             f"{times.shape} and {values.shape}")
        self._build(times, values, tangent_in, tangent_out, extrapolate, default, name)
        return self

    def _build(self, times: np.ndarray, values: np.ndarray, tangent_in, tangent_out,
               extrapolate, default: float, name: str | None) -> None:
        k = len(times)
        for field, arr in (("time", times), ("value", values)):
            bad = np.flatnonzero(~(np.abs(arr) <= MAX_MAGNITUDE))     # NaN fails too
            if bad.size:
                i = int(bad[0])
                raise ChannelKeyError(f"key {i}: expected a finite {field} of magnitude at most "
                                      f"{MAX_MAGNITUDE:g}, got {arr[i]}", i, field)
        if k > 1:
            dt = np.diff(times)
            bad = np.flatnonzero(dt <= 0.0)
            if bad.size:
                i = int(bad[0]) + 1
                if dt[i - 1] == 0.0:
                    msg = (f"key {i}: duplicate time {times[i]:g} (key {i - 1} has the same "
                           "time); key times must be strictly increasing")
                else:
                    msg = (f"key {i}: time {times[i]:g} comes before key {i - 1}'s "
                           f"{times[i - 1]:g}; keys must be in increasing time order")
                raise ChannelKeyError(msg, i, "time")
        if not _is_number(default) or not math.isfinite(float(default)):
            raise NonFiniteError(f"Channel default: expected a finite number, got {default!r}")
        self.name = name
        self.default = float(default)
        self.extrapolate = _mode_pair(extrapolate)
        self.times = times
        self.values = values
        self._codes_in, self._num_in = _encode_tangents(tangent_in, k, "tangent_in")
        self._codes_out, self._num_out = _encode_tangents(tangent_out, k, "tangent_out")
        with np.errstate(over="ignore", invalid="ignore"):     # checked just below
            self.slopes_in, self.slopes_out = _resolve_slopes(
                times, values, self._codes_in, self._num_in, self._codes_out, self._num_out)
        for field, arr in (("tangent_in", self.slopes_in), ("tangent_out", self.slopes_out)):
            bad = np.flatnonzero(~(np.abs(arr) <= MAX_SLOPE))
            if bad.size:
                i = int(bad[0])
                raise ChannelKeyError(f"key {i}: expected a slope of magnitude at most "
                                      f"{MAX_SLOPE:g}, got {arr[i]:g} (keys too close in time "
                                      "for the change of value, or a steep tangent)", i, field)
        self.stepped = (self._codes_out[:-1] == _STEP) | (self._codes_in[1:] == _STEP)
        if k > 1:
            h = np.diff(times)
            geometry = np.stack([values[:-1], values[1:], h * self.slopes_out[:-1],
                                 h * self.slopes_in[1:]])          # (4, K-1)
            coef = (_H @ geometry).T                                # (K-1, 4)
            coef[self.stepped] = 0.0
            coef[self.stepped, 3] = values[:-1][self.stepped]
        else:
            coef = np.zeros((0, 4))
        self.coefficients = coef
        for a in (self.times, self.values, self.slopes_in, self.slopes_out, self.stepped,
                  self.coefficients):
            a.flags.writeable = False
        self._set: ChannelSet | None = None

    # -- keys ------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.times)

    def _tangent(self, codes: np.ndarray, numbers_: np.ndarray, i: int) -> str | float:
        c = int(codes[i])
        return float(numbers_[i]) if c == _NUMBER else TANGENT_RULES[c]

    @property
    def keys(self) -> tuple[Key, ...]:
        """The keys as given (tangent words kept, not resolved)."""
        return tuple(Key(float(self.times[i]), float(self.values[i]),
                         self._tangent(self._codes_in, self._num_in, i),
                         self._tangent(self._codes_out, self._num_out, i))
                     for i in range(len(self)))

    @property
    def span(self) -> tuple[float, float]:
        """``(t_first, t_last)``; ``(0, 0)`` with no keys."""
        if not len(self):
            return (0.0, 0.0)
        return (float(self.times[0]), float(self.times[-1]))

    def __repr__(self) -> str:
        label = f"{self.name!r}, " if self.name else ""
        t0, t1 = self.span
        return (f"Channel({label}{len(self)} keys over [{t0:g}, {t1:g}] s, "
                f"extrapolate={self.extrapolate})")

    # -- evaluation ------------------------------------------------------------------------
    def evaluate(self, t: np.ndarray | float) -> np.ndarray:
        """Values at times ``t`` (any shape; (T,) -> (T,)), float64."""
        if self._set is None:
            from facer.channelset import ChannelSet

            self._set = ChannelSet([self])
        return self._set.evaluate(t)[..., 0]

    __call__ = evaluate

    def value_at(self, t: float) -> float:
        """The value at one time, by the textbook algorithm in plain Python (slow; the
        readable reference that :meth:`evaluate` is tested against)."""
        t = float(t)
        k = len(self)
        if k == 0:
            return self.default
        times, values = self.times.tolist(), self.values.tolist()
        t_first, t_last = times[0], times[-1]
        period = t_last - t_first
        offset = 0.0
        if t < t_first or t > t_last:
            before = t < t_first
            mode = self.extrapolate[0 if before else 1]
            if mode == "constant" or (mode != "linear" and period == 0.0):
                return values[0] if before else values[-1]
            if mode == "linear":
                if before:
                    return values[0] + float(self.slopes_in[0]) * (t - t_first)
                return values[-1] + float(self.slopes_out[-1]) * (t - t_last)
            n = math.floor((t - t_first) / period)
            r = min(max((t - t_first) - n * period, 0.0), period)
            if mode == "bounce" and n % 2:
                r = period - r
            if mode == "cycle_offset":
                offset = n * (values[-1] - values[0])
            t = t_first + r
        if k == 1:
            return values[0] + offset
        i = 0
        while i < k - 2 and t >= times[i + 1]:
            i += 1
        t0, t1 = times[i], times[i + 1]
        p0, p1 = values[i], values[i + 1]
        if bool(self.stepped[i]) and t < t1:
            return p0 + offset
        h = t1 - t0
        v0, v1 = float(self.slopes_out[i]), float(self.slopes_in[i + 1])
        a, b, c, d = (_H @ np.array([p0, p1, h * v0, h * v1])).tolist()
        u = (t - t0) / h
        return a * u ** 3 + b * u ** 2 + c * u + d + offset


def __getattr__(name: str):
    # ChannelSet lives in facer.channelset (which imports this module); it is served from here
    # on first use so that ``from facer.channel import ChannelSet`` keeps working
    if name == "ChannelSet":
        from facer.channelset import ChannelSet

        globals()["ChannelSet"] = ChannelSet
        return ChannelSet
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted({*globals(), *__all__})
