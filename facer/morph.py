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

Packing and the two blend kernels are :mod:`facer.morphpack`'s.

Outputs are fresh C-contiguous float32 arrays.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from facer.errors import DuplicateNameError, ShapeError, UnknownNameError, shape_error

from facer import morphpack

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

        self._P = morphpack.Attribute.pack(shapes, lambda t: t.positions, self.base_points, n, 3)
        self._N = morphpack.Attribute.pack(shapes, lambda t: t.normals, self.base_normals, n, 3,
                                  planar=True)
        self._C = morphpack.Attribute.pack(shapes, channel_deltas, self.base_channels, n, c)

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
            setattr(self, f"_{key}", morphpack.Attribute(csr, n, width, planar))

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
        return self._blend(a, "blocked" if a.shape[0] >= morphpack.BLOCKED_MIN_FRAMES else "csr")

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
            pieces = morphpack.threads()
            morphpack.run_tasks(self._P.blocked_tasks(x, points, None, pieces)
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
