"""Sparse morph targets and their packed, batched blend.

A morph target stores only the vertices it moves: indices ``i`` (s,), position deltas
``dp`` (s, 3), normal deltas ``dn`` (s, 3) and deltas of any per-vertex channel (wrinkle, blush,
alpha, colour, uv ...). Blending is additive in bind space::

    p(w) = p0 + sum_k a_k(w) dp_k            n(w) = normalize(n0 + sum_k a_k(w) dn_k)
    c(w) = clamp(c0 + sum_k a_k(w) dc_k, 0, 1)

where the activations ``a(w)`` are the weights themselves for plain targets, and

* **in-betweens**: a target with in-between shapes S_1..S_m at weights 0 < w_1 < ... < w_m < 1
  follows the piecewise-linear path (0, 0) -> (w_1, S_1) -> ... -> (1, S): each shape's
  activation is a hat function of the target's weight (the last segment extends past 1, the
  first below 0), as Maya's in-between targets do;
* **combination correctives** switch on with the product (or the minimum) of their driver
  weights, as Maya's combinationShape does.

Packing: all shapes (targets, in-betweens, combinations) and the base are stacked once per
attribute into a matrix ``P`` of shape (W n, S + 1) (W = 3 for positions and normals, C for
channels) whose last column is the base, so a batch is ``Y = [a(w), 1] @ P^T`` of shape
(T, W n): each row is one frame, C-contiguous, (T, n, W) without a copy. Two kernels compute it,
with one result:

* **csr** (fewer than 16 frames): one scipy CSR product per attribute over the whole mesh; its
  cost is reading the packed deltas once, which dominates a single frame.
* **blocked** (16 frames or more): the vertices are cut into ranges of up to 256 consecutive
  vertices, grown while a range's shapes stay few (a density-adaptive partition); each range
  stores a dense (k, W w) matrix over only the k shapes touching it, or keeps its CSR rows when
  that matrix would be under 5 % full. A range is one BLAS gemm ``a[:, cols] @ D`` written
  straight into its columns of the output, split into sub-products that BLAS runs on the
  calling thread (OpenBLAS threads a gemm above 2**18 multiply-adds, and its threads stall
  for milliseconds per call when the machine is busy). Normals are computed into a tile of
  component planes (<= 128 frames, L2-sized), normalised there (``n / max(|n|, 1e-12)``) and
  written once; channels are clamped while their tile is in cache. The ranges are shared out
  to one thread per CPU. Built on the first batch; it takes ~1.8x the bytes of the CSR
  matrices for regional targets (the built-in face: 8.7 MB) and ~4x for targets scattered at
  random.

Outputs are fresh C-contiguous float32 arrays.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from facer.errors import DuplicateNameError, ShapeError, UnknownNameError, shape_error

__all__ = ["MorphTarget", "InBetween", "Combination", "MorphSet", "Blend"]


def _points(what: str, a: object, rows: int | None = None) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3 or (rows is not None and arr.shape[0] != rows):
        expected = f"shape ({'s' if rows is None else rows}, 3)"
        raise shape_error(what, expected, arr.shape)
    if not np.isfinite(arr).all():
        raise ShapeError(f"{what}: expected finite values, got NaN or inf")
    return arr


@dataclass(frozen=True, eq=False)
class MorphTarget:
    """A sparse morph target (deltas from the base).

    Parameters
    ----------
    name : str
    indices : (s,) int, vertex indices into the base, unique (stored sorted).
    positions : (s, 3) float, position deltas.
    normals : (s, 3) float or None, normal deltas (None: the target leaves normals alone).
    channels : {channel name: (s,) float}, per-vertex channel deltas.
    """

    name: str
    indices: np.ndarray
    positions: np.ndarray
    normals: np.ndarray | None = None
    channels: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        where = f"morph target {self.name!r}"
        idx = np.asarray(self.indices)
        if idx.ndim != 1 or not (idx.size == 0 or np.issubdtype(idx.dtype, np.integer)):
            raise shape_error(f"{where} indices", "a (s,) integer array",
                              f"{idx.dtype} {idx.shape}")
        idx = idx.astype(np.int64)
        s = idx.shape[0]
        pos = _points(f"{where} positions", self.positions, s)
        nrm = None if self.normals is None else _points(f"{where} normals", self.normals, s)
        chans = {}
        for cname, values in dict(self.channels).items():
            v = np.asarray(values, dtype=np.float64)
            if v.shape != (s,):
                raise shape_error(f"{where} channel {cname!r}", f"shape ({s},)", v.shape)
            if not np.isfinite(v).all():
                raise ShapeError(f"{where} channel {cname!r}: expected finite values")
            chans[cname] = v
        if s and idx.min() < 0:
            raise ShapeError(f"{where} indices: expected >= 0, got {int(idx.min())}")
        if s < 2 or (np.diff(idx) > 0).all():          # sorted and unique already: copies
            order = slice(None)
            idx = idx.copy() if idx is self.indices else idx
            pos = pos.copy() if pos is self.positions else pos
            nrm = nrm.copy() if nrm is not None and nrm is self.normals else nrm
            chans = {k: v.copy() if v is self.channels[k] else v for k, v in chans.items()}
        else:
            order = np.argsort(idx, kind="stable")
            idx = idx[order]
            if (np.diff(idx) == 0).any():
                dup = int(idx[1:][np.diff(idx) == 0][0])
                raise ShapeError(f"{where} indices: vertex {dup} appears more than once")
        object.__setattr__(self, "indices", idx)
        object.__setattr__(self, "positions", pos[order])
        object.__setattr__(self, "normals", None if nrm is None else nrm[order])
        object.__setattr__(self, "channels", {k: v[order] for k, v in chans.items()})

    def __len__(self) -> int:
        return self.indices.shape[0]

    def __repr__(self) -> str:
        extra = f", channels={sorted(self.channels)}" if self.channels else ""
        return f"MorphTarget({self.name!r}, {len(self)} vertices{extra})"

    @classmethod
    def from_dense(cls, name: str, base_points: np.ndarray, target_points: np.ndarray,
                   base_normals: np.ndarray | None = None,
                   target_normals: np.ndarray | None = None,
                   channels: Mapping[str, np.ndarray] | None = None,
                   tol: float = 1e-6) -> MorphTarget:
        """Sparse target from a dense target shape.

        base_points, target_points : (n, 3); base_normals, target_normals : (n, 3) or None;
        channels : {name: (n,) dense channel *deltas*}. A vertex is kept when any of its
        position, normal or channel deltas exceeds ``tol`` in absolute value.
        """
        base = _points(f"{name}: base points", base_points)
        n = base.shape[0]
        dp = _points(f"{name}: target points", target_points, n) - base
        keep = (np.abs(dp) > tol).any(axis=1)
        dn = None
        if (base_normals is None) != (target_normals is None):
            raise ShapeError(f"{name}: give both base and target normals, or neither")
        if base_normals is not None:
            dn = _points(f"{name}: target normals", target_normals, n) - _points(
                f"{name}: base normals", base_normals, n)
            keep |= (np.abs(dn) > tol).any(axis=1)
        dense_channels = {}
        for cname, values in (channels or {}).items():
            v = np.asarray(values, dtype=np.float64)
            if v.shape != (n,):
                raise shape_error(f"{name}: channel {cname!r}", f"shape ({n},)", v.shape)
            dense_channels[cname] = v
            keep |= np.abs(v) > tol
        idx = np.flatnonzero(keep)
        return cls(name, idx, dp[idx], None if dn is None else dn[idx],
                   {k: v[idx] for k, v in dense_channels.items()})

    def dense_positions(self, n: int) -> np.ndarray:
        """(n, 3) dense position deltas."""
        out = np.zeros((n, 3))
        out[self.indices] = self.positions
        return out


@dataclass(frozen=True, eq=False)
class InBetween:
    """``target`` passes through ``shape`` (deltas from the base) at ``weight`` in (0, 1)."""

    target: str
    weight: float
    shape: MorphTarget


@dataclass(frozen=True, eq=False)
class Combination:
    """A corrective ``shape`` active with the product (or minimum) of its drivers' weights."""

    name: str
    drivers: tuple[str, ...]
    shape: MorphTarget
    mode: str = "product"

    def __post_init__(self) -> None:
        object.__setattr__(self, "drivers", tuple(self.drivers))
        if self.mode not in ("product", "min"):
            raise ValueError(f"combination {self.name!r}: mode must be 'product' or 'min', "
                             f"got {self.mode!r}")
        if len(self.drivers) < 2:
            raise ValueError(f"combination {self.name!r}: expected at least 2 drivers, "
                             f"got {len(self.drivers)}")


@dataclass(frozen=True)
class Blend:
    """Result of :meth:`MorphSet.blend` (bind space).

    points : (T, n, 3) float32; normals : (T, n, 3) float32, unit length;
    channels : (T, n, C) float32 in 0..1, columns named by ``channel_names``.
    All three are C-contiguous arrays of their own (each frame ``points[i]`` is contiguous).
    """

    points: np.ndarray
    normals: np.ndarray
    channels: np.ndarray
    channel_names: tuple[str, ...]


class MorphSet:
    """A base mesh and its morph targets, packed once for fast batched blending.

    Parameters
    ----------
    base_points : (n, 3); base_normals : (n, 3) (normalised on construction)
    targets : sequence of MorphTarget; their names are the weight order (``.names``)
    base_channels : {name: (n,)} base values of per-vertex channels (0..1); every channel a
        target carries must be named here
    inbetweens : sequence of InBetween; combinations : sequence of Combination
    packed : the :meth:`packed_arrays` of a MorphSet made from these same arguments (a cache
        of its packing, e.g. on disk): used instead of packing the targets again. Their
        shapes are checked, their values are trusted.
    """

    def __init__(self, base_points: np.ndarray, base_normals: np.ndarray,
                 targets: Sequence[MorphTarget] = (),
                 base_channels: Mapping[str, np.ndarray] | None = None,
                 inbetweens: Sequence[InBetween] = (),
                 combinations: Sequence[Combination] = (), *,
                 packed: Mapping[str, np.ndarray] | None = None) -> None:
        self.base_points = _points("base points", base_points)
        n = self.n_vertices = self.base_points.shape[0]
        bn = _points("base normals", base_normals, n)
        length = np.linalg.norm(bn, axis=1, keepdims=True)
        if (length < 1e-12).any():
            bad = int(np.flatnonzero(length[:, 0] < 1e-12)[0])
            raise ShapeError(f"base normals: vertex {bad} has a zero-length normal")
        self.base_normals = bn / length
        self.channel_names = tuple(base_channels or {})
        self.base_channels = np.zeros((n, len(self.channel_names)))
        for c, (cname, values) in enumerate((base_channels or {}).items()):
            v = np.asarray(values, dtype=np.float64)
            if v.shape != (n,):
                raise shape_error(f"base channel {cname!r}", f"shape ({n},)", v.shape)
            self.base_channels[:, c] = v

        self.targets = tuple(targets)
        self.names = tuple(t.name for t in self.targets)
        seen: set[str] = set()
        for name in self.names:
            if name in seen:
                raise DuplicateNameError(f"MorphSet: target name {name!r} appears twice")
            seen.add(name)
        self._index = {name: i for i, name in enumerate(self.names)}
        self.inbetweens = tuple(inbetweens)
        self.combinations = tuple(combinations)

        shapes = list(self.targets)
        for ib in self.inbetweens:
            if ib.target not in self._index:
                raise UnknownNameError("morph target", [ib.target], self.names,
                                       f"in-between of {ib.shape.name!r}")
            if not 0.0 < ib.weight < 1.0:
                raise ValueError(f"in-between {ib.shape.name!r} of {ib.target!r}: weight must "
                                 f"be in (0, 1), got {ib.weight}")
            shapes.append(ib.shape)
        for combo in self.combinations:
            unknown = [d for d in combo.drivers if d not in self._index]
            if unknown:
                raise UnknownNameError("morph target", unknown, self.names,
                                       f"combination {combo.name!r}")
            shapes.append(combo.shape)
        for shape in shapes:
            self._check(shape)
        self.n_shapes = len(shapes)
        self._build_activation()
        if packed is None:
            self._pack(shapes)
        else:
            self._unpack(packed)

    # -- construction -------------------------------------------------------------------
    def _check(self, t: MorphTarget) -> None:
        if len(t) and t.indices[-1] >= self.n_vertices:
            raise ShapeError(f"morph target {t.name!r}: vertex index {int(t.indices[-1])} out of "
                             f"range for a base of {self.n_vertices} vertices")
        unknown = [c for c in t.channels if c not in self.channel_names]
        if unknown:
            raise UnknownNameError("channel", unknown, self.channel_names,
                                   f"morph target {t.name!r}")

    def _build_activation(self) -> None:
        """Precompute the hat-function knots of in-between chains and combination drivers."""
        k = len(self.targets)
        chains: dict[int, list[tuple[float, int]]] = {}
        for j, ib in enumerate(self.inbetweens):
            chains.setdefault(self._index[ib.target], []).append((ib.weight, k + j))
        self._chains = []
        for target, items in chains.items():
            items.sort()
            weights = [w for w, _ in items]
            if len(set(weights)) != len(weights):
                raise ValueError(f"in-betweens of {self.names[target]!r}: two at one weight")
            knots = np.array([0.0, *weights, 1.0])
            columns = np.array([c for _, c in items] + [target])
            self._chains.append((target, knots, columns))
        base = k + len(self.inbetweens)
        self._combos = [
            (base + j, np.array([self._index[d] for d in c.drivers]), c.mode)
            for j, c in enumerate(self.combinations)
        ]

    def _pack(self, shapes: Sequence[MorphTarget]) -> None:
        n, c = self.n_vertices, len(self.channel_names)

        def channel_deltas(t: MorphTarget) -> np.ndarray | None:
            if not t.channels:
                return None
            out = np.zeros((len(t), c))
            for name, v in t.channels.items():
                out[:, self.channel_names.index(name)] = v
            return out

        self._P = _Attribute.pack(shapes, lambda t: t.positions, self.base_points, n, 3)
        self._N = _Attribute.pack(shapes, lambda t: t.normals, self.base_normals, n, 3,
                                  planar=True)
        self._C = _Attribute.pack(shapes, channel_deltas, self.base_channels, n, c)

    _ATTRIBUTES = (("P", 3, False), ("N", 3, True), ("C", None, False))

    def packed_arrays(self) -> dict[str, np.ndarray]:
        """The packed targets, ``{"P_data", "P_indices", "P_indptr", "N_...", "C_..."}``:
        per attribute (positions, normals, channels) the CSR arrays of its (W*n, S+1) matrix
        (S shapes and the base; W = 3, 3, C). ``MorphSet(..., packed=these)`` rebuilds the set
        without packing."""
        out = {}
        for key, _w, _planar in self._ATTRIBUTES:
            csr = getattr(self, f"_{key}").csr
            out[f"{key}_data"], out[f"{key}_indices"] = csr.data, csr.indices
            out[f"{key}_indptr"] = csr.indptr
        return out

    def _unpack(self, packed: Mapping[str, np.ndarray]) -> None:
        n = self.n_vertices
        for key, width, planar in self._ATTRIBUTES:
            width = len(self.channel_names) if width is None else width
            try:
                data, indices, indptr = (np.asarray(packed[f"{key}_{part}"])
                                         for part in ("data", "indices", "indptr"))
            except KeyError as exc:
                raise ShapeError(f"packed morph set: expected array {exc.args[0]!r}, got "
                                 f"only {sorted(packed)}") from None
            rows = n * width
            if (indptr.ndim != 1 or indptr.size != rows + 1 or data.shape != indices.shape
                    or data.ndim != 1 or indptr[-1] != data.size or data.dtype != np.float32
                    or (rows and (np.diff(indptr) < 1).any())
                    or (rows and (indices[indptr[1:] - 1] != self.n_shapes).any())):
                # each row ends with its base value, in the last column
                raise shape_error(f"packed morph set {key}",
                                  f"float32 CSR arrays of a ({rows}, {self.n_shapes + 1}) "
                                  f"matrix ending each row in column {self.n_shapes}",
                                  f"data {data.dtype} {data.shape}, indices {indices.shape}"
                                  f" (up to column {indices.max() if indices.size else '-'}),"
                                  f" indptr {indptr.shape}")
            csr = sp.csr_matrix((data, indices, indptr), shape=(rows, self.n_shapes + 1))
            setattr(self, f"_{key}", _Attribute(csr, n, width, planar))

    # -- evaluation ---------------------------------------------------------------------
    def activations(self, weights: np.ndarray) -> np.ndarray:
        """(T, K) target weights -> (T, S) shape activations (targets, in-betweens, combos)."""
        w = np.asarray(weights, dtype=np.float64)
        if w.ndim == 1:
            w = w[None, :]
        if w.ndim != 2 or w.shape[1] != len(self.names):
            raise shape_error("morph weights", f"shape (T, {len(self.names)})", w.shape)
        if not (self._chains or self._combos):
            return w
        a = np.zeros((w.shape[0], self.n_shapes))
        a[:, : w.shape[1]] = w
        for target, knots, columns in self._chains:
            x = w[:, target]
            # segment of each x (extending the first below 0 and the last past 1)
            seg = np.clip(np.searchsorted(knots, x, side="right") - 1, 0, len(knots) - 2)
            u = (x - knots[seg]) / (knots[seg + 1] - knots[seg])
            a[:, target] = 0.0
            # knot j+1 (shape columns[j]) gets u on segment j and (1 - u) on segment j+1
            rows = np.arange(x.shape[0])
            hi = columns[seg]  # the shape at the upper knot of the segment
            a[rows, hi] += u
            lo_ok = seg > 0
            a[rows[lo_ok], columns[seg[lo_ok] - 1]] += 1.0 - u[lo_ok]
        for column, drivers, mode in self._combos:
            d = w[:, drivers]
            a[:, column] = d.prod(axis=1) if mode == "product" else d.min(axis=1)
        return a

    def blend(self, weights: np.ndarray) -> Blend:
        """Blend target weights.

        weights : (T, K) or (K,) float, columns in ``self.names`` order.
        Returns a :class:`Blend` with C-contiguous float32 points (T, n, 3), normals (T, n, 3)
        and channels (T, n, C).
        """
        a = self.activations(weights)
        return self._blend(a, "blocked" if a.shape[0] >= _BLOCKED_MIN_FRAMES else "csr")

    def _blend(self, a: np.ndarray, kernel: str) -> Blend:
        """Blend (T, S) activations with ``kernel`` "csr" or "blocked" (same result)."""
        t, n, c = a.shape[0], self.n_vertices, len(self.channel_names)
        x = np.empty((t, self.n_shapes + 1), dtype=np.float32)
        x[:, :-1] = a
        x[:, -1] = 1.0
        points = np.empty((t, n, 3), dtype=np.float32)
        normals = np.empty((t, n, 3), dtype=np.float32)
        channels = np.empty((t, n, c), dtype=np.float32)
        if kernel == "csr":
            xt = np.ascontiguousarray(x.T)
            self._P.csr_into(xt, points, None)
            self._N.csr_into(xt, normals, "normalise")
            self._C.csr_into(xt, channels, "clamp")
        elif kernel == "blocked":
            pieces = _threads()
            _run_tasks(self._P.blocked_tasks(x, points, None, pieces)
                       + self._N.blocked_tasks(x, normals, "normalise", pieces)
                       + self._C.blocked_tasks(x, channels, "clamp", pieces))
        else:
            raise ValueError(f"blend kernel: expected 'csr' or 'blocked', got {kernel!r}")
        return Blend(points, normals, channels, self.channel_names)

    def index(self, name: str) -> int:
        """Weight column of target ``name``."""
        try:
            return self._index[name]
        except KeyError:
            raise UnknownNameError("morph target", [name], self.names) from None

    def __len__(self) -> int:
        return len(self.targets)

    def __repr__(self) -> str:
        return (f"MorphSet({self.n_vertices} vertices, {len(self.targets)} targets, "
                f"{len(self.inbetweens)} in-betweens, {len(self.combinations)} combinations, "
                f"channels={list(self.channel_names)})")


# -- packed storage and the two blend kernels ---------------------------------------------

_SUB_FRAMES = (128, 64, 32, 16)   # frames (rows) per BLAS sub-product, largest that fits
_SERIAL_MNK = 1 << 18      # OpenBLAS keeps a gemm with M*N*K <= 2**18 on the calling thread
_TILE_FRAMES = 128         # frames per tile: a block's tile (<= 400 KB of normals) stays in L2
_CHUNK = 32                # vertex granularity of the block partition
_MAX_BLOCK = 256           # vertices per block at most
_MERGE_SLACK = 2048        # a block's fixed cost, in (shape x vertex) products per frame
_MIN_DENSITY = 0.05        # a block sparser than this keeps CSR rows, not a dense matrix
_BLOCKED_MIN_FRAMES = 16   # fewer frames: one whole-mesh CSR product per attribute
_EPS2 = np.float32(1e-24)  # squared normal lengths are clamped here (lengths at 1e-12)
_ZERO, _ONE = np.float32(0.0), np.float32(1.0)   # channel bounds (float32: no casting)


class _Block:
    """Vertex range [v0, v1) of a packed attribute of width W.

    Dense: ``cols`` (k,) the shape columns touching the range (the base last), ``d``
    (k, W*w) float32 (columns vertex-major, or component-major for normals) and ``d4`` its
    (1, nc, k, W*w/nc) view for (tc, k) @ (k, W*w/nc) sub-products that BLAS runs on the
    calling thread; ``full`` when ``cols`` is every column. Sparse: ``csr`` (W*w, S+1), rows
    ordered like ``d``'s columns.
    """

    __slots__ = ("v0", "v1", "cols", "d", "d4", "tc", "nc", "full", "goff", "csr")

    def __init__(self, v0: int, v1: int, *, cols: np.ndarray | None = None,
                 d: np.ndarray | None = None, n_columns: int = 0, goff: int = 0,
                 csr: sp.csr_matrix | None = None) -> None:
        self.v0, self.v1, self.cols, self.d, self.goff, self.csr = v0, v1, cols, d, goff, csr
        self.full = d is not None and len(cols) == n_columns
        self.tc, self.nc, self.d4 = _SUB_FRAMES[-1], 1, None
        if d is not None:
            k, m = d.shape
            self.tc, self.nc = _split(m, k)
            self.d4 = d.reshape(k, self.nc, m // self.nc).transpose(1, 0, 2)[None]


def _split(m: int, k: int) -> tuple[int, int]:
    """Frames tc and column pieces nc (dividing m) of (tc, k) @ (k, m / nc) sub-products with
    M*N*K <= _SERIAL_MNK: the most frames with whole rows, else the fewest pieces of 16."""
    for tc in _SUB_FRAMES:
        if tc * m * k <= _SERIAL_MNK:
            return tc, 1
    tc = _SUB_FRAMES[-1]
    for nc in range(2, m + 1):
        if m % nc == 0 and tc * (m // nc) * k <= _SERIAL_MNK:
            return tc, nc
    return tc, m


def _gemm_into(a: np.ndarray, blk: _Block, out: np.ndarray) -> None:
    """out (t, W*w) = a (t, k) @ blk.d, as sub-products of at most ``blk.tc`` frames.

    ``a`` and ``out`` may be strided views whose rows are contiguous; one numpy call runs
    all the sub-products of the frames (reshaping only splits axes, so ``out`` stays a view).
    """
    t = a.shape[0]
    k, m = blk.d.shape
    if k == 1:      # no shape touches the range: its one column is the base, activation 1
        np.copyto(out, blk.d)               # (numpy's K = 1 matmul is ~50x slower)
        return
    tc, nc = blk.tc, blk.nc
    main = t - t % tc
    if main:
        q = main // tc
        np.matmul(a[:main].reshape(q, 1, tc, k), blk.d4,
                  out=out[:main].reshape(q, tc, nc, m // nc).transpose(0, 2, 1, 3))
    if t > main:
        r = t - main
        np.matmul(a[main:].reshape(1, 1, r, k), blk.d4,
                  out=out[main:].reshape(1, r, nc, m // nc).transpose(0, 2, 1, 3))


def _normalise_planar(s: np.ndarray, out: np.ndarray, q: np.ndarray) -> None:
    """out (t, w, 3) = s / |s| for s (t, 3, w) component planes; q (t, w) scratch."""
    np.einsum("tjv,tjv->tv", s, s, out=q)
    np.maximum(q, _EPS2, out=q)
    np.sqrt(q, out=q)
    np.reciprocal(q, out=q)
    for j in range(3):
        np.multiply(s[:, j], q, out=out[:, :, j])


class _Attribute:
    """One blended attribute (positions, normals or channels: W values per vertex).

    ``csr`` (W*n, S+1) float32, row ``v*W + j`` for vertex v, component j; the base is the
    last column. ``blocks()`` is the density-adaptive layout, built on first use.
    """

    def __init__(self, csr: sp.csr_matrix, n: int, width: int, planar: bool) -> None:
        self.csr, self.n, self.width, self.planar = csr, n, width, planar
        self._blocks: list[_Block] | None = None
        self._gather = np.zeros(0, dtype=np.int64)

    @classmethod
    def pack(cls, shapes: Sequence[MorphTarget], get, base: np.ndarray, n: int, width: int,
             planar: bool = False) -> _Attribute:
        """Stack each shape's (s, width) deltas ``get(shape)`` (None: none) and the base.

        Built column by column (one column per shape, its rows already sorted because target
        indices are) as CSC with 32-bit indices where they fit, then turned into CSR: about
        16 bytes per stored value at the peak, so a set of many dense shapes (identity
        shapes move every vertex) packs in a fraction of its float64 size.
        """
        s = len(shapes)
        itype = np.int32 if n * width < 2**31 - 1 else np.int64
        indptr = np.zeros(s + 2, dtype=np.int64)
        rows, vals = [], []
        lane = np.arange(width, dtype=itype)
        for j, shape in enumerate(shapes):
            data = get(shape)
            if data is not None and len(shape):
                data = np.asarray(data, dtype=np.float64).reshape(len(shape), width)
                nz = data != 0.0
                r = (shape.indices.astype(itype)[:, None] * width + lane)[nz]
                rows.append(r)
                vals.append(data[nz].astype(np.float32))
            indptr[j + 1] = indptr[j] + (rows[-1].size if data is not None and len(shape)
                                         else 0)
        rows.append(np.arange(n * width, dtype=itype))
        vals.append(np.asarray(base, dtype=np.float64).reshape(-1).astype(np.float32))
        indptr[s + 1] = indptr[s] + n * width
        if indptr[-1] < 2**31 - 1:
            indptr = indptr.astype(np.int32)
        csc = sp.csc_matrix((np.concatenate(vals), np.concatenate(rows), indptr),
                            shape=(n * width, s + 1))
        del rows, vals
        csr = csc.tocsr()
        del csc
        csr.sum_duplicates()
        return cls(csr, n, width, planar)

    @property
    def nnz(self) -> int:
        """Stored values (shape deltas and the base)."""
        return self.csr.nnz

    # -- few frames: one sparse product ---------------------------------------------------
    def csr_into(self, xt: np.ndarray, out: np.ndarray, post: str | None) -> None:
        """out (T, n, W) <- blend of xt (S+1, T) activations; post None/"clamp"/"normalise"."""
        if self.width == 0 or self.n == 0:
            return
        t = xt.shape[1]
        y = self.csr @ xt                                     # (W*n, T)
        if post == "normalise":
            y = y.reshape(self.n, 3, t)
            q = y[:, 0] * y[:, 0]
            q += y[:, 1] * y[:, 1]
            q += y[:, 2] * y[:, 2]
            np.maximum(q, _EPS2, out=q)
            np.sqrt(q, out=q)
            np.reciprocal(q, out=q)
            for j in range(3):
                np.multiply(y[:, j], q, out=out[:, :, j].T)
            return
        np.copyto(out.reshape(t, -1), y.T)
        if post == "clamp":
            np.clip(out, _ZERO, _ONE, out=out)

    # -- many frames: dense blocks ---------------------------------------------------------
    def blocks(self) -> list[_Block]:
        """Partition the vertices into ranges, each dense over the shapes touching it.

        A range grows by _CHUNK vertices while the merge wastes fewer products (shapes that
        touch only one side, times its width) than _MERGE_SLACK, up to _MAX_BLOCK vertices.
        A range whose dense matrix would be less than _MIN_DENSITY full keeps CSR rows.
        """
        if self._blocks is not None:
            return self._blocks
        n, wd, s1 = self.n, self.width, self.csr.shape[1]
        if n == 0 or wd == 0:
            self._blocks = []
            return self._blocks
        coo = self.csr.tocoo()
        vert = coo.row.astype(np.int64) // wd
        comp = coo.row.astype(np.int64) % wd
        col = coo.col.astype(np.int64)
        n_chunks = -(-n // _CHUNK)
        touch = np.zeros((n_chunks, s1), dtype=bool)
        touch[vert // _CHUNK, col] = True
        counts = touch.sum(axis=1)
        starts = [0]
        union, k_u, width = touch[0].copy(), int(counts[0]), min(_CHUNK, n)
        for c in range(1, n_chunks):
            w_c = min(_CHUNK, n - c * _CHUNK)
            merged = union | touch[c]
            k_m = int(np.count_nonzero(merged))
            if (width + w_c <= _MAX_BLOCK
                    and k_m * (width + w_c) <= k_u * width + int(counts[c]) * w_c + _MERGE_SLACK):
                union, k_u, width = merged, k_m, width + w_c
            else:
                starts.append(c)
                union, k_u, width = touch[c].copy(), int(counts[c]), w_c
        starts_a = np.array(starts + [n_chunks])
        v0 = starts_a[:-1] * _CHUNK
        v1 = np.minimum(starts_a[1:] * _CHUNK, n)
        wv = v1 - v0
        nb = len(v0)
        eb = np.repeat(np.arange(nb), np.diff(starts_a))[vert // _CHUNK]   # entry -> block
        bmask = np.zeros((nb, s1), dtype=bool)
        bmask[eb, col] = True
        bmask[:, -1] = True                      # the base column, in every block
        k = bmask.sum(axis=1)
        nnz = np.bincount(eb, minlength=nb)
        dense = nnz >= _MIN_DENSITY * k * wd * wv
        # the dense blocks share one float32 buffer; block b is (k_b, W*w_b) at off[b]
        off = np.concatenate([[0], np.cumsum(np.where(dense, k * wd * wv, 0))])
        rank = np.cumsum(bmask, axis=1) - 1
        lv = vert - v0[eb]
        inner = comp * wv[eb] + lv if self.planar else lv * wd + comp
        keep = dense[eb]
        flat = np.zeros(int(off[-1]), dtype=np.float32)
        flat[(off[eb] + rank[eb, col] * (wd * wv[eb]) + inner)[keep]] = coo.data[keep]
        blocks, gather, goff = [], [], 0
        for b in range(nb):
            a, z = int(v0[b]), int(v1[b])
            if dense[b]:
                cols = np.flatnonzero(bmask[b])
                d = flat[off[b]:off[b + 1]].reshape(len(cols), wd * (z - a))
                blk = _Block(a, z, cols=cols, d=d, n_columns=s1, goff=goff)
                if not blk.full:
                    gather.append(cols)
                    goff += len(cols)
                blocks.append(blk)
            else:
                rows = self.csr[a * wd:z * wd]
                if self.planar:
                    j, v = np.divmod(np.arange(wd * (z - a)), z - a)
                    rows = rows[v * wd + j]
                blocks.append(_Block(a, z, csr=sp.csr_matrix(rows)))
        if gather:
            self._gather = np.concatenate(gather)
        self._blocks = blocks
        return blocks

    def blocked_tasks(self, x: np.ndarray, out: np.ndarray, post: str | None,
                      pieces: int) -> list:
        """Callables that together write out (T, n, W) <- blend of x (T, S+1) activations.

        The blocks are split into ``pieces`` runs of consecutive blocks of about equal work,
        which touch disjoint columns of ``out`` (so they may run on different threads).
        """
        blocks = self.blocks()
        if not blocks:
            return []
        xg = x[:, self._gather] if self._gather.size else x
        xt = np.ascontiguousarray(x.T) if any(b.d is None for b in blocks) else None
        cost = np.array([b.d.size if b.d is not None else 8 * b.csr.nnz for b in blocks],
                        dtype=np.float64) + 4096.0
        edges = np.searchsorted(np.cumsum(cost), np.linspace(0, cost.sum(), pieces + 1)[1:-1])
        bounds = [0, *sorted(set(int(e) + 1 for e in edges)), len(blocks)]
        return [(lambda a=a, z=z: self._run(blocks[a:z], x, xg, xt, out, post))
                for a, z in zip(bounds, bounds[1:]) if z > a]

    def _run(self, blocks: list[_Block], x: np.ndarray, xg: np.ndarray, xt: np.ndarray | None,
             out: np.ndarray, post: str | None) -> None:
        """Blend ``blocks`` into ``out``: each block's product is written straight into its
        columns (one pass over the output); normals go through an L2-sized tile of component
        planes, normalised there and written once; channels are clamped while in cache."""
        t, wd = x.shape[0], self.width
        out2 = out.reshape(t, wd * self.n)
        tile = max(t, 1) if post is None else _TILE_FRAMES
        if post == "normalise":
            m = min(tile, t) * _MAX_BLOCK
            scratch = np.empty(3 * m, dtype=np.float32)
            q = np.empty(m, dtype=np.float32)
        for blk in blocks:
            v0, v1 = blk.v0, blk.v1
            w = v1 - v0
            if blk.d is not None:
                a = x if blk.full else xg[:, blk.goff:blk.goff + len(blk.cols)]
            else:
                y = blk.csr @ xt                                   # (W*w, T)
            for t0 in range(0, t, tile):
                t1 = min(t, t0 + tile)
                tt = t1 - t0
                if post == "normalise":
                    s = scratch[:tt * 3 * w].reshape(tt, 3 * w)
                    if blk.d is not None:
                        _gemm_into(a[t0:t1], blk, s)
                    else:
                        np.copyto(s, y[:, t0:t1].T)
                    _normalise_planar(s.reshape(tt, 3, w), out[t0:t1, v0:v1],
                                      q[:tt * w].reshape(tt, w))
                    continue
                o = out2[t0:t1, wd * v0:wd * v1]
                if blk.d is not None:
                    _gemm_into(a[t0:t1], blk, o)
                else:
                    np.copyto(o, y[:, t0:t1].T)
                if post == "clamp":
                    np.clip(o, _ZERO, _ONE, out=o)


_POOL: tuple[int, ThreadPoolExecutor] | None = None   # (owning process id, pool)


def _threads() -> int:
    """Worker threads for the blocked kernel: the CPUs this process may use (at most 8)."""
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        n = os.cpu_count() or 1
    return max(1, min(8, n))


def _run_tasks(tasks: list) -> None:
    """Run the callables, on the worker threads when there are several."""
    global _POOL
    if len(tasks) <= 1 or _threads() == 1:
        for task in tasks:
            task()
        return
    if _POOL is None or _POOL[0] != os.getpid():    # a forked child needs threads of its own
        _POOL = (os.getpid(), ThreadPoolExecutor(max_workers=_threads(),
                                                 thread_name_prefix="facer-morph"))
    for future in [_POOL[1].submit(task) for task in tasks]:
        future.result()
