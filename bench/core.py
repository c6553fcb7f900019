"""Morph blend benchmark: facer against the per-target loop and against memory bandwidth.

Two layouts of 50k vertices and 60 targets, each target moving 10 % of the vertices, with
position, normal and two channel (wrinkle, blush) deltas:

* ``random``: each target's vertices drawn at random from the whole mesh -- no locality at
  all, the worst case for any blocked layout (every block of vertices is touched by nearly
  every target, so a dense block is only ~10 % full);
* ``regions``: a UV sphere whose vertices are numbered ring by ring (row-major latitude x
  longitude, the order of the built-in face's grid); each target moves the 10 % of the
  vertices nearest a random point of the sphere (a spherical cap), as face targets move one
  region each. Blocks of consecutive vertices are thin latitude bands, so a block still
  meets several caps; nothing is reordered for the benchmark.

For each layout it prints per-frame times measured in this one run:

* the straightforward per-target loop (float64, one frame at a time: p[idx] += w * dp ...),
* facer for one frame (T = 1), for a batch of 300 frames and for the player's 32-frame chunk,
* the memory floor: the bytes the blend must touch per frame (every output value written once,
  the sparse deltas -- value + index -- read once per batch) divided by the copy bandwidth
  numpy reaches here,
* the write floor: the time numpy takes merely to allocate the output arrays and fill them once
  (``np.empty(...).fill``), what any blend that returns fresh arrays pays at least,

and the ratios. Times are medians of interleaved repeats (the machine may be shared), wall
clock and, beside it, the CPU time of all threads (facer's blocked kernel runs on every CPU;
on a busy machine the wall time includes waiting for one); nothing here is pass/fail.

    .venv/bin/python bench/core.py [--vertices 50000] [--targets 60] [--frames 300]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from facer.morph import MorphSet, MorphTarget
from facer.morphpack import threads


def measure(fns: dict, repeats: int) -> tuple[dict, dict]:
    """Median wall and CPU (all threads) seconds of each function; repeats interleaved so
    load drifts hit all alike."""
    for fn in fns.values():
        fn()
    wall: dict = {k: [] for k in fns}
    cpu: dict = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            wall[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
    return ({k: statistics.median(v) for k, v in wall.items()},
            {k: statistics.median(v) for k, v in cpu.items()})


COPY_BYTES = 256 << 20


def copy_buffers(nbytes: int = COPY_BYTES):
    """A large float32 source and destination for measuring numpy's copy bandwidth."""
    src = np.ones(nbytes // 4, dtype=np.float32)
    return src, np.ones_like(src)


def random_targets(rng, n: int, k: int, s: int):
    base = rng.normal(size=(n, 3))
    normals = rng.normal(size=(n, 3))
    return base, normals, [rng.choice(n, s, replace=False) for _ in range(k)]


def region_targets(rng, n: int, k: int, s: int):
    nu = max(8, int(round(np.sqrt(2 * n))))
    nv = -(-n // nu)
    theta = (np.arange(nv) + 0.5) / nv * np.pi
    phi = np.arange(nu) / nu * 2 * np.pi
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    sphere = np.stack([np.sin(th) * np.cos(ph), np.cos(th), np.sin(th) * np.sin(ph)], -1)
    base = sphere.reshape(-1, 3)[:n]
    centres = rng.normal(size=(k, 3))
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    # the s vertices nearest each centre (largest dot product), in index order
    regions = [np.sort(np.argpartition(-(base @ c), s)[:s]) for c in centres]
    return base, base.copy(), regions


def run(layout: str, n: int, k: int, frames: int, fraction: float, copy) -> None:
    rng = np.random.default_rng(0)
    s = int(n * fraction)
    make = random_targets if layout == "random" else region_targets
    base, normals, regions = make(rng, n, k, s)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    targets = [MorphTarget(f"t{i}", idx, rng.normal(size=(s, 3)) * 0.01,
                           rng.normal(size=(s, 3)) * 0.01,
                           {"wrinkle": rng.random(s), "blush": rng.random(s)})
               for i, idx in enumerate(regions)]
    t0 = time.perf_counter()
    morphs = MorphSet(base, normals, targets, {"wrinkle": np.zeros(n), "blush": np.zeros(n)})
    pack = time.perf_counter() - t0
    w1 = rng.random(k)
    wb = rng.random((frames, k))
    wc = wb[:32]
    t0 = time.perf_counter()
    morphs.blend(wb[:16])                     # the first batch builds the blocked layout
    layout_build = time.perf_counter() - t0

    def loop():
        p = base.copy()
        nn = normals.copy()
        ch = np.zeros((n, 2))
        for j, t in enumerate(targets):
            p[t.indices] += w1[j] * t.positions
            nn[t.indices] += w1[j] * t.normals
            ch[t.indices, 0] += w1[j] * t.channels["wrinkle"]
            ch[t.indices, 1] += w1[j] * t.channels["blush"]
        nn /= np.linalg.norm(nn, axis=1, keepdims=True)
        np.clip(ch, 0, 1, out=ch)
        return p, nn, ch

    def fresh_outputs(t: int):
        for width in (3, 3, 2):
            np.empty((t, n, width), dtype=np.float32).fill(1.0)

    one, one_cpu = measure({"loop": loop, "one": lambda: morphs.blend(w1)}, 7)
    src, dst = copy
    batch, batch_cpu = measure({"batch": lambda: morphs.blend(wb),
                                "write": lambda: fresh_outputs(frames),
                                "chunk": lambda: morphs.blend(wc),
                                "write32": lambda: fresh_outputs(32),
                                "copy": lambda: np.copyto(dst, src)}, 5)
    bw = 2 * src.nbytes / batch["copy"]                   # read + write, bytes per second
    t_loop, t_one = one["loop"], one["one"]
    t_batch, t_write = batch["batch"] / frames, batch["write"] / frames
    t_chunk, t_write32 = batch["chunk"] / 32, batch["write32"] / 32

    out_bytes = n * (3 + 3 + 2) * 4                                  # float32 outputs
    in_bytes = sum(8 * a.nnz for a in (morphs._P, morphs._N, morphs._C))  # value + index
    floor_one = (out_bytes + in_bytes) / bw
    floor_batch = (out_bytes + in_bytes / frames) / bw

    blocks = morphs._P.blocks()
    dense = [b for b in blocks if b.d is not None]
    fill = (np.mean([b.d.astype(bool).mean() for b in dense]) if dense else 0.0)
    print(f"\n[{layout}] {n} vertices, {k} targets x {s} vertices, 2 channels; "
          f"packed in {pack * 1e3:.0f} ms, blocked layout built in {layout_build * 1e3:.0f} ms")
    print(f"  copy bandwidth (numpy, read+write, measured with the batches): {bw / 1e9:.1f} GB/s")
    print(f"  positions: {len(blocks)} blocks ({len(blocks) - len(dense)} sparse), "
          f"{np.mean([len(b.cols) - 1 for b in dense]) if dense else 0:.1f} of {k} targets "
          f"per dense block, {100 * fill:.0f} % of a dense block non-zero")
    print(f"  {'':36s}{'ms/frame':>10s}{'cpu ms/frame':>14s}")
    rows = [("per-target loop (float64)", t_loop, one_cpu["loop"]),
            ("facer, one frame", t_one, one_cpu["one"]),
            (f"facer, batch of {frames}", t_batch, batch_cpu["batch"] / frames),
            ("facer, chunk of 32", t_chunk, batch_cpu["chunk"] / 32),
            ("memory floor, one frame", floor_one, None),
            ("memory floor, batch", floor_batch, None),
            (f"write floor, {frames} fresh frames", t_write, batch_cpu["write"] / frames),
            ("write floor, 32 fresh frames", t_write32, batch_cpu["write32"] / 32)]
    for label, t, c in rows:
        print(f"  {label:36s}{t * 1e3:10.3f}" + ("" if c is None else f"{c * 1e3:14.3f}"))
    print(f"  one frame: {t_loop / t_one:.1f}x faster than the loop (aim >= 3x)")
    print(f"  batch: {t_loop / t_batch:.1f}x faster than the loop; "
          f"{t_batch / floor_batch:.1f}x the memory floor (aim <= 2x); "
          f"{t_batch / t_write:.1f}x the write floor")
    print(f"  chunk of 32: {t_chunk / floor_batch:.1f}x the memory floor; "
          f"{t_chunk / t_write32:.1f}x its write floor")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vertices", type=int, default=50_000)
    ap.add_argument("--targets", type=int, default=60)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--fraction", type=float, default=0.10)
    ap.add_argument("--layout", choices=("random", "regions", "both"), default="both")
    args = ap.parse_args()
    copy = copy_buffers()
    print(f"{args.vertices} vertices, {args.targets} targets; {threads()} CPUs for facer's "
          f"blocked kernel")
    for layout in (("random", "regions") if args.layout == "both" else (args.layout,)):
        run(layout, args.vertices, args.targets, args.frames, args.fraction, copy)


if __name__ == "__main__":
    main()
