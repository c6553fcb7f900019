"""OBJ reading benchmark: facer's vertex reader (the ``v`` block split into tokens once, the
numbers converted by numpy as ``float`` does) against a plain Python line loop and against
``numpy.loadtxt``, then a whole published-size blendshape set, first and cached load.

A synthetic set is written to a temporary folder (never the checkout): one neutral
``generic_neutral_mesh.obj`` and ``--shapes`` more OBJs (default 157: 53 expressions and 104
identity shapes, the size of the widely used open ARKit face set), each with ``--vertices``
``v`` lines, as many ``vt`` lines and quad faces ``f v/vt ...`` (about 2.45 MB per file at the
defaults: 387 MB in all). Everything is measured in this one run; nothing is pass/fail:

* MB/s of OBJ text (whole files) for the three vertex readers on the same files, by wall
  clock and by CPU time (on a busy machine the wall clock includes waiting), and ratios;
* the set through ``facer.io.objload.load_obj_set`` in a child process (its own peak memory, from
  ``getrusage``): first load with an empty cache, then the second (cached) load.

    .venv/bin/python bench/io.py [--shapes 157] [--vertices 25400] [--keep]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from facer.io.obj import read_obj_points

EXPRESSIONS = 53


def _mesh_text(points: np.ndarray, tail: bytes) -> bytes:
    head = "".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in points.tolist())
    return head.encode() + tail


def write_set(folder: Path, shapes: int, vertices: int, seed: int = 0) -> list[Path]:
    rng = np.random.default_rng(seed)
    base = rng.normal(size=(vertices, 3)) * 8.0
    uv = rng.random((vertices, 2))
    quads = rng.integers(1, vertices + 1, size=(int(vertices * 0.95), 4))
    tail = "".join(f"vt {u:.6f} {v:.6f}\n" for u, v in uv.tolist())
    tail += "".join(f"f {a}/{a} {b}/{b} {c}/{c} {d}/{d}\n" for a, b, c, d in quads.tolist())
    tail_b = tail.encode()
    files = [folder / "generic_neutral_mesh.obj"]
    files[0].write_bytes(_mesh_text(base, tail_b))
    for i in range(shapes):
        name = f"expression{i:02d}" if i < EXPRESSIONS else f"identity{i - EXPRESSIONS:03d}"
        moved = base.copy()
        sel = rng.integers(0, vertices, size=vertices // 10)
        moved[sel] += rng.normal(size=(sel.size, 3)) * 0.3
        files.append(folder / f"{name}.obj")
        files[-1].write_bytes(_mesh_text(moved, tail_b))
    return files


def python_loop(path: Path) -> np.ndarray:
    rows = []
    with open(path) as fh:
        for line in fh:
            if line.startswith("v "):
                _, x, y, z = line.split()[:4]
                rows.append((float(x), float(y), float(z)))
    return np.array(rows)


def numpy_loadtxt(path: Path) -> np.ndarray:
    with open(path) as fh:
        return np.loadtxt((ln for ln in fh if ln.startswith("v ")), usecols=(1, 2, 3))


def facer_numpy(path: Path) -> np.ndarray:
    return read_obj_points(path)[0]


CHILD = """
import json, resource, sys, time
t0 = time.perf_counter()
import facer.character, facer.facs, facer.io.objload, facer.morph, facer.rig
from facer.io.objload import load_obj_set
t1, c1 = time.perf_counter(), time.process_time()
face = load_obj_set(sys.argv[1])
dt, dc = time.perf_counter() - t1, time.process_time() - c1
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"seconds": dt, "cpu": dc, "imports": t1 - t0, "peak_mb": peak,
                  "targets": len(face.morphs.names),
                  "identity": sum(d.kind == "identity" for d in face.dofs)}))
"""


def load_in_child(folder: Path, cache: Path) -> dict:
    env = dict(os.environ, FACER_CACHE_DIR=str(cache))
    out = subprocess.run([sys.executable, "-c", CHILD, str(folder)], env=env, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--shapes", type=int, default=157)
    ap.add_argument("--vertices", type=int, default=25400)
    ap.add_argument("--sample", type=int, default=4, help="files timed per reader")
    ap.add_argument("--keep", action="store_true", help="keep the generated set")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="facer-bench-io-"))
    try:
        folder = tmp / "set"
        folder.mkdir()
        t0 = time.perf_counter()
        files = write_set(folder, args.shapes, args.vertices)
        total = sum(p.stat().st_size for p in files)
        print(f"set: {len(files)} OBJs, {total / 1e6:.0f} MB of text, {args.vertices} vertices "
              f"each (written in {time.perf_counter() - t0:.1f} s to {folder})")
        sample = files[1:1 + args.sample]
        size = sum(p.stat().st_size for p in sample)
        ref = [python_loop(p) for p in sample]
        rates, cpu_rates = {}, {}
        readers = (("python line loop", python_loop), ("numpy.loadtxt", numpy_loadtxt),
                   ("facer (split + float)", facer_numpy))
        best = {name: float("inf") for name, _ in readers}
        best_cpu = dict(best)
        for _ in range(3):                        # interleaved, best of 3: a shared machine
            for name, fn in readers:
                t, c = time.perf_counter(), time.process_time()
                got = [fn(p) for p in sample]
                best[name] = min(best[name], time.perf_counter() - t)
                best_cpu[name] = min(best_cpu[name], time.process_time() - c)
                assert all(np.array_equal(a, b) for a, b in zip(got, ref)), name
        for name, _ in readers:
            rates[name] = size / best[name] / 1e6
            cpu_rates[name] = size / best_cpu[name] / 1e6
            print(f"  {name:26s} {rates[name]:8.1f} MB/s of OBJ text (wall), "
                  f"{cpu_rates[name]:8.1f} MB/s (CPU time)")
        f = "facer (split + float)"
        print(f"  facer / python loop  {rates[f] / rates['python line loop']:.1f}x;  facer / "
              f"loadtxt {rates[f] / rates['numpy.loadtxt']:.1f}x  (wall clock)")
        cache = tmp / "cache"
        first = load_in_child(folder, cache)
        second = load_in_child(folder, cache)
        print(f"whole set via load_obj_set ({first['targets']} targets, {first['identity']} "
              f"identity):")
        for label, r in (("first load ", first), ("cached load", second)):
            print(f"  {label} {r['seconds']:6.2f} s wall, {r['cpu']:6.2f} s CPU, "
                  f"{total / r['seconds'] / 1e6:6.0f} MB/s of OBJ text, peak {r['peak_mb']:.0f} MB"
                  f" (after {r['imports']:.1f} s of imports)")
        print(f"  cached / first: {first['seconds'] / second['seconds']:.0f}x faster")
    finally:
        if args.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
