"""Many keyframe channels evaluated together, vectorised over times and channels.

Evaluation. :class:`ChannelSet` packs the spans of many channels into flat arrays once. For
times ``t (T,)`` and ``C`` channels it maps each of the ``T·C`` (time, channel) pairs into its
channel's key range (extrapolation), finds the span of every pair with one
``np.searchsorted`` over all channels' span starts laid end to end on one axis, and evaluates
the Horner form: no Python loop over channels, keys or times. The keys, tangent rules, spans
and extrapolation modes it evaluates are defined in :mod:`facer.channel`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from facer.channel import _BOUNCE, _CYCLE, _CYCLE_OFFSET, _MODE_CODE, _XLINEAR, Channel
from facer.errors import NonFiniteError, ShapeError

__all__ = ["ChannelSet"]


class ChannelSet:
    """Many channels packed for evaluation together.

    Parameters
    ----------
    channels : sequence of C :class:`Channel`.
    names : C names (default: each channel's ``name``, else ``"channel<i>"``).

    ``evaluate(t (T,)) -> (T, C)``: see the module docstring for the algorithm.
    """

    def __init__(self, channels: Sequence[Channel], names: Sequence[str] | None = None) -> None:
        channels = list(channels)
        for ch in channels:
            if not isinstance(ch, Channel):
                raise TypeError(f"ChannelSet: expected Channel items, got {type(ch).__name__}")
        if names is None:
            names = [ch.name if ch.name else f"channel{i}" for i, ch in enumerate(channels)]
        names = tuple(names)
        if len(names) != len(channels):
            raise ShapeError(f"ChannelSet: expected {len(channels)} names, got {len(names)}")
        self.channels = tuple(channels)
        self.names = names
        c = len(channels)

        starts, inv_h, coefs = [], [], []
        lo = np.zeros(c, np.intp)
        n_spans = np.zeros(c, np.intp)
        self.t_first = np.zeros(c)
        self.t_last = np.zeros(c)
        p_first = np.zeros(c)
        p_last = np.zeros(c)
        self.slope_before = np.zeros(c)
        self.slope_after = np.zeros(c)
        self.mode_before = np.zeros(c, np.int8)
        self.mode_after = np.zeros(c, np.int8)
        count = 0
        for j, ch in enumerate(channels):
            k = len(ch)
            self.mode_before[j] = _MODE_CODE[ch.extrapolate[0]]
            self.mode_after[j] = _MODE_CODE[ch.extrapolate[1]]
            # the spans, then a terminal piece of zero length holding the last value
            # (what t == t_last finds, so a stepped last span still ends on p_last)
            if k == 0:
                st, ih, cf = np.zeros(1), np.zeros(1), np.array([[0, 0, 0, ch.default]], float)
                p_first[j] = p_last[j] = ch.default
            else:
                st = ch.times
                ih = np.append(1.0 / np.diff(ch.times), 0.0)
                cf = np.vstack([ch.coefficients, [[0.0, 0.0, 0.0, ch.values[-1]]]])
            if k:
                self.t_first[j], self.t_last[j] = ch.times[0], ch.times[-1]
                p_first[j], p_last[j] = ch.values[0], ch.values[-1]
                self.slope_before[j] = ch.slopes_in[0]
                self.slope_after[j] = ch.slopes_out[-1]
            lo[j] = count
            n_spans[j] = len(st)
            count += len(st)
            starts.append(st)
            inv_h.append(ih)
            coefs.append(cf)
        self._lo = lo
        self._hi = lo + n_spans - 1
        self.period = self.t_last - self.t_first
        self.step_per_period = p_last - p_first
        if c:
            self._start = np.concatenate(starts)
            self._inv_h = np.concatenate(inv_h)
            coef = np.concatenate(coefs)
        else:
            self._start = np.zeros(0)
            self._inv_h = np.zeros(0)
            coef = np.zeros((0, 4))
        # the cubic in s = t − start (not u): a/h³, b/h², c/h, d; the terminal piece has 1/h = 0
        inv_h = self._inv_h
        self._a = coef[:, 0] * inv_h ** 3
        self._b = coef[:, 1] * inv_h ** 2
        self._c = coef[:, 2] * inv_h
        self._d = coef[:, 3].copy()
        # the start of the next piece of the same channel (+inf after the terminal piece)
        self._next = np.append(self._start[1:], np.inf)
        self._next[self._hi] = np.inf
        # a uniform grid over each channel's key range: cell g of channel j holds the piece
        # at the cell's start; cells are no longer than the channel's shortest span (up to
        # 8 cells per key), so a time's piece is its cell's or a few after it
        grids, self._grid_off = [], np.zeros(c, np.intp)
        self._grid_last = np.zeros(c, np.intp)
        self._grid_scale = np.zeros(c)
        offset_ = 0
        for j in range(c):
            starts = self._start[lo[j]:lo[j] + n_spans[j]]
            period = self.t_last[j] - self.t_first[j]
            cells = 1
            if period > 0.0 and len(starts) > 1:
                shortest = float(np.min(np.diff(starts)))
                cells = int(min(math.ceil(period / shortest) + 1, 8 * len(starts) + 8))
                self._grid_scale[j] = cells / period
            at = self.t_first[j] + np.arange(cells) * (period / cells)
            grid = lo[j] + np.searchsorted(starts, at, side="right") - 1
            grids.append(np.clip(grid, lo[j], lo[j] + n_spans[j] - 1))
            self._grid_off[j] = offset_
            self._grid_last[j] = cells - 1
            offset_ += cells
        self._grid = np.concatenate(grids) if grids else np.zeros(0, np.intp)
        # the starts of every piece but each channel's first (the counting path, sorted times)
        self._inner = np.ones(len(self._start), bool)
        self._inner[self._lo] = False
        self._inner_start = self._start[self._inner]
        self._dp_before = np.where(self.mode_before == _CYCLE_OFFSET, self.step_per_period, 0.0)
        self._dp_after = np.where(self.mode_after == _CYCLE_OFFSET, self.step_per_period, 0.0)
        self._lin_before = np.where(self.mode_before == _XLINEAR, self.slope_before, 0.0)
        self._lin_after = np.where(self.mode_after == _XLINEAR, self.slope_after, 0.0)

    def __len__(self) -> int:
        return len(self.channels)

    def __repr__(self) -> str:
        return f"ChannelSet({len(self)} channels, {len(self._start)} spans)"

    def evaluate(self, t: np.ndarray | float) -> np.ndarray:
        """Values of all channels at times ``t``: ``t (T,)`` -> ``(T, C)`` float64
        (any shape ``S`` -> ``S + (C,)``)."""
        t = np.asarray(t, dtype=np.float64)
        shape = t.shape
        flat = t.reshape(-1)
        if not np.all(np.isfinite(flat)):
            bad = flat[~np.isfinite(flat)][0]
            raise NonFiniteError(f"channel evaluation: expected finite times, got {bad}")
        c = len(self)
        out = np.empty((flat.size, c))
        step = max(1, self.BLOCK // max(c, 1))
        for lo in range(0, flat.size, step):
            out[lo:lo + step] = self._evaluate_rows(flat[lo:lo + step]).T
        return out.reshape(shape + (c,))

    #: (time, channel) pairs per block: a block's temporaries stay in cache. Blocks are not
    #: channels or times: each block is evaluated by whole-array operations.
    BLOCK = 1 << 16

    def _evaluate_rows(self, t: np.ndarray) -> np.ndarray:
        """(C, T) values at finite times ``t (T,)``, channel-major."""
        c, n = len(self), t.size
        if not (c and n):
            return np.zeros((c, n))
        col = slice(None), None
        # local time τ (C, T) inside each channel's key range, and the offset that linear and
        # cycle_offset extrapolation add
        tau = np.clip(t[None, :], self.t_first[col], self.t_last[col])
        offset = None
        folded = np.zeros(0, np.intp)
        lo_t, hi_t = float(t.min()), float(t.max())
        early, late = lo_t < self.t_first, hi_t > self.t_last
        linear = np.flatnonzero((early & (self._lin_before != 0.0))
                                | (late & (self._lin_after != 0.0)))
        if linear.size:
            offset = np.zeros((c, n))
            d = t[None, :] - tau[linear]
            offset[linear] = (np.minimum(d, 0.0) * self._lin_before[linear][col]
                              + np.maximum(d, 0.0) * self._lin_after[linear][col])
        folded = np.flatnonzero(((early & (self.mode_before >= _CYCLE))
                                 | (late & (self.mode_after >= _CYCLE))) & (self.period > 0.0))
        if folded.size:
            if offset is None and (np.any(self._dp_before[folded] != 0.0)
                                   or np.any(self._dp_after[folded] != 0.0)):
                offset = np.zeros((c, n))
            self._fold(t, folded, tau, offset)
        gather = self._gatherer(t, tau, folded)
        s = tau - gather(self._start)
        out = gather(self._a)
        out *= s
        out += gather(self._b)
        out *= s
        out += gather(self._c)
        out *= s
        out += gather(self._d)
        if offset is not None:
            out += offset
        return out

    def _gatherer(self, t: np.ndarray, tau: np.ndarray, folded: np.ndarray):
        """A function mapping a per-piece array (N,) to its (C, T) values at ``tau``.

        Sorted times, rows not folded: each channel's pieces follow one another along the
        times, so the values are runs: count the times per piece (one searchsorted of the
        piece starts into ``t``) and ``np.repeat``. Folded rows and unsorted times (and every
        row when most are folded): the piece of every (channel, τ) pair by :meth:`_search`,
        then ``take``.
        """
        c, n = tau.shape
        if 2 * folded.size <= c and (n < 2 or bool(np.all(t[1:] >= t[:-1]))):
            # first time index of each piece, then run lengths
            first = np.zeros(len(self._start), np.intp)
            first[self._inner] = np.searchsorted(t, self._inner_start, side="left")
            end = np.empty_like(first)
            end[:-1] = first[1:]
            end[self._hi] = n
            counts = end - first
            rows = folded
        else:
            counts = None
            rows = np.arange(c)
        idx = self._search(rows, tau[rows]).reshape(-1) if rows.size else None

        def gather(per_piece: np.ndarray) -> np.ndarray:
            if counts is None:
                return per_piece.take(idx).reshape(c, n)
            out = np.repeat(per_piece, counts).reshape(c, n)
            if idx is not None:
                out[rows] = per_piece.take(idx).reshape(rows.size, n)
            return out

        return gather

    def _search(self, rows: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """(r, T) piece index of local times ``tau`` (r, T) of channels ``rows``.

        The grid cell of each time gives a first guess; it is then settled on the channel's
        own piece starts (up while ``τ >= next start``, down while ``τ < start``), so the
        result is exact whatever the rounding of the cell.
        """
        col = slice(None), None
        cell = tau - self.t_first[rows][col]
        cell *= self._grid_scale[rows][col]
        cell = cell.astype(np.intp)
        np.clip(cell, 0, self._grid_last[rows][col], out=cell)
        cell += self._grid_off[rows][col]
        idx = self._grid.take(cell)
        while True:
            up = tau >= self._next.take(idx)
            if not up.any():
                break
            idx += up
        while True:
            down = tau < self._start.take(idx)
            if not down.any():
                break
            idx -= down
        return idx

    def _fold(self, t: np.ndarray, rows: np.ndarray, tau: np.ndarray,
              offset: np.ndarray | None) -> None:
        """Cyclic extrapolation of channels ``rows`` (period > 0), in place on ``tau`` and
        ``offset`` (C, T): fold into [t_first, t_last], mirror odd periods (bounce), add
        n·(p_last − p_first) (cycle_offset)."""
        col = slice(None), None
        every = rows.size == len(self)
        tf, tl = self.t_first[rows][col], self.t_last[rows][col]
        period = self.period[rows][col]
        mb, ma = self.mode_before[rows][col], self.mode_after[rows][col]
        tt = t[None, :]
        s = tt - tf
        k = s / period
        np.floor(k, out=k)                      # the period number n
        fold = (tt < tf) & (mb >= _CYCLE)
        fold |= (tt > tl) & (ma >= _CYCLE)
        k *= fold                               # n = 0 where the time is not folded
        r = k * period
        np.subtract(s, r, out=r)
        np.clip(r, 0.0, period, out=r)          # r = (t − t_first) mod P
        bounce_b, bounce_a = mb == _BOUNCE, ma == _BOUNCE
        if bounce_b.any() or bounce_a.any():
            odd = np.floor(0.5 * k)
            odd *= -2.0
            odd += k                            # n mod 2, as 0.0 / 1.0
            if not (bounce_b.all() and bounce_a.all()):
                odd *= np.where(k < 0.0, bounce_b, bounce_a)
            odd *= period - 2.0 * r
            r += odd                            # r -> P − r on odd bounce periods
        r += tf
        np.minimum(r, tl, out=r)
        if every:
            np.copyto(tau, r, where=fold)
        else:
            sub = tau[rows]
            np.copyto(sub, r, where=fold)
            tau[rows] = sub
        if offset is not None:
            dpb, dpa = self._dp_before[rows][col], self._dp_after[rows][col]
            if np.array_equal(dpb, dpa):
                k *= dpb
            else:
                k *= np.where(k < 0.0, dpb, dpa)
            if every:
                offset += k
            else:
                offset[rows] += k
