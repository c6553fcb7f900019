"""Packed morph storage and the two blend kernels behind :class:`facer.morph.MorphSet`.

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
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

if TYPE_CHECKING:  # pragma: no cover
    from facer.morph import MorphTarget


_SUB_FRAMES = (128, 64, 32, 16)   # frames (rows) per BLAS sub-product, largest that fits
SERIAL_MNK = 1 << 18      # OpenBLAS keeps a gemm with M*N*K <= 2**18 on the calling thread
TILE_FRAMES = 128         # frames per tile: a block's tile (<= 400 KB of normals) stays in L2
_CHUNK = 32                # vertex granularity of the block partition
_MAX_BLOCK = 256           # vertices per block at most
_MERGE_SLACK = 2048        # a block's fixed cost, in (shape x vertex) products per frame
_MIN_DENSITY = 0.05        # a block sparser than this keeps CSR rows, not a dense matrix
BLOCKED_MIN_FRAMES = 16   # fewer frames: one whole-mesh CSR product per attribute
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
    M*N*K <= SERIAL_MNK: the most frames with whole rows, else the fewest pieces of 16."""
    for tc in _SUB_FRAMES:
        if tc * m * k <= SERIAL_MNK:
            return tc, 1
    tc = _SUB_FRAMES[-1]
    for nc in range(2, m + 1):
        if m % nc == 0 and tc * (m // nc) * k <= SERIAL_MNK:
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


class Attribute:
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
             planar: bool = False) -> Attribute:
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
        tile = max(t, 1) if post is None else TILE_FRAMES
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


def threads() -> int:
    """Worker threads for the blocked kernel: the CPUs this process may use (at most 8)."""
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        n = os.cpu_count() or 1
    return max(1, min(8, n))


def run_tasks(tasks: list) -> None:
    """Run the callables, on the worker threads when there are several."""
    global _POOL
    if len(tasks) <= 1 or threads() == 1:
        for task in tasks:
            task()
        return
    if _POOL is None or _POOL[0] != os.getpid():    # a forked child needs threads of its own
        _POOL = (os.getpid(), ThreadPoolExecutor(max_workers=threads(),
                                                 thread_name_prefix="facer-morph"))
    for future in [_POOL[1].submit(task) for task in tasks]:
        future.result()
