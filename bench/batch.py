"""facer batch: items per second on 1 and 2 local workers and on Dask with 2 workers, the
per-item cost against one bare in-process render, and the face resolution matched to the
image against the default one (picture difference and speed).

    python bench/batch.py [--items 48] [--size 256]

Every figure comes from this one run. "steady" rates leave out the workers' start-up (process
start, imports, building the face and its scene): they count the items finished after the
first quarter; "wall" rates include it.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path


class Clock:
    """A progress sink that notes when each item finished."""

    def __init__(self) -> None:
        self.times: list[float] = []

    def update(self, n: int = 1) -> None:
        self.times.extend([time.perf_counter()] * n)


def sweep_text(items: int, size: int, masks: bool = True) -> str:
    return (f'name = "bench"\nsize = [{size}, {size}]\nmasks = {str(masks).lower()}\n'
            f'[sample]\ncount = {items}\nseed = 1\n'
            'aus = { AU1 = [0, 1], AU4 = [0, 1], AU12 = [0, 1], AU26 = [0, 1] }\n'
            'camera = { azimuth = [-40, 40], elevation = [-10, 15] }\n')


def run(sweep, engine: str, workers: int, root: Path) -> tuple[float, float]:
    from facer.batch.run import run_batch

    clock = Clock()
    out = root / f"{engine}-{workers}"
    t0 = time.perf_counter()
    run_batch(sweep, out, engine=engine, workers=workers, gather=engine == "dask",
              progress=clock)
    t1 = time.perf_counter()
    n = len(clock.times)
    wall = n / (t1 - t0)
    k = n // 4  # after the first quarter of the items every worker is warm
    span = clock.times[-1] - clock.times[k]
    steady = (n - 1 - k) / span if span > 0 else float("nan")
    return wall, steady


def bare_render_ms(sweep, items, repeats: int = 1,
                   plain=None) -> tuple[float, float, float]:
    """(bare ms, batch item ms), in this process, interleaved: a bare render is what
    ``facer render`` does once the face and scene exist (evaluate, render, PNG at the sweep's
    compression); a batch item
    is :func:`facer.batch.worker.render_item` (that plus mask, labels, JSON); ``plain`` the
    same sweep with ``masks = false`` (labels only)."""
    import io

    import numpy as np
    from PIL import Image

    from facer.batch import worker
    from facer.facs import parse_code
    from facer.render.options import parse_camera

    kept, _ = worker._kept(sweep, "builtin")
    face = kept.face
    scene, _ = worker._scene(sweep, kept, sweep.size)
    bare, full, labels_only = [], [], []
    for it in items:
        for _ in range(repeats):
            t0 = time.perf_counter()
            scene.set_camera(parse_camera(it.camera))
            frame = face.evaluate(face.au_map.to_values(parse_code(it.expression[4:]),
                                                        face.dofs))
            image = scene.render(frame)
            Image.fromarray(np.ascontiguousarray(image)).save(
                io.BytesIO(), format="PNG", compress_level=sweep.png_compression)
            t1 = time.perf_counter()
            worker.render_item(sweep, it)
            t2 = time.perf_counter()
            worker.render_item(plain, it)
            t3 = time.perf_counter()
            bare.append(t1 - t0)
            full.append(t2 - t1)
            labels_only.append(t3 - t2)
    return tuple(1000 * float(np.median(x)) for x in (bare, full, labels_only))


def resolution_check(size: int, repeats: int = 9) -> None:
    """The built-in face at the resolution matched to ``size`` against the default one:
    build time, frame time (the two scenes' renders interleaved) and picture difference."""
    import numpy as np

    from facer.batch.worker import auto_resolution
    from facer.face import DEFAULT_RESOLUTION
    from facer.face.build import build_face
    from facer.render.scene import Scene

    res = auto_resolution((size, size))
    faces, builds = [], []
    for r in (res, DEFAULT_RESOLUTION):
        t0 = time.perf_counter()
        faces.append(build_face(r))  # not the cached copy: the build is timed
        builds.append(time.perf_counter() - t0)
    scenes = [Scene(f, camera="three-quarter", size=(size, size), aa="ssaa") for f in faces]
    values = [f.au_map.to_values({"AU6": 0.6, "AU12": 0.8, "AU25": 0.5}, f.dofs) for f in faces]
    times: list[list[float]] = [[], []]
    images = [None, None]
    for _ in range(repeats):
        for k in (0, 1):
            t0 = time.perf_counter()
            images[k] = scenes[k].render(faces[k].evaluate(values[k]))
            times[k].append(time.perf_counter() - t0)
    for sc in scenes:
        sc.close()
    t_low, t_def = (1000 * float(np.median(t)) for t in times)
    diff = np.abs(images[0].astype(int) - images[1].astype(int))
    m0, m1 = (len(f.mesh.triangles) for f in faces)
    print(f"face resolution at {size}x{size} (ssaa): {res} skin vertices ({m0} triangles) vs "
          f"the default {DEFAULT_RESOLUTION} ({m1}): build {builds[0]:.1f} s vs "
          f"{builds[1]:.1f} s, frame {t_low:.0f} ms vs {t_def:.0f} ms "
          f"({t_def / t_low:.2f}x faster); picture difference: mean {diff.mean():.2f}, "
          f"99th percentile {np.percentile(diff.max(axis=2), 99):.0f}, max {diff.max()} "
          f"levels of 255")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--items", type=int, default=48)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--only-resolution", action="store_true",
                    help="only the face-resolution comparison")
    args = ap.parse_args()
    if args.only_resolution:
        resolution_check(args.size)
        return 0
    from facer.batch.items import expand
    from facer.batch.sweep import parse_text

    with tempfile.TemporaryDirectory(prefix="facer-bench-") as tmp:
        root = Path(tmp)
        sweep = parse_text(sweep_text(args.items, args.size), root, "bench.toml")
        import os

        print(f"facer batch: {args.items} stills {args.size}x{args.size}, ssaa, sampled AUs "
              f"and cameras, built-in face; {os.cpu_count()} cores, load average "
              f"{os.getloadavg()[0]:.1f} (other work on the machine lowers every figure)")
        rates = {}
        for engine, workers in (("local", 1), ("local", 2), ("dask", 2)):
            try:
                rates[(engine, workers)] = run(sweep, engine, workers, root)
            except Exception as err:  # noqa: BLE001  (a missing extra: say so, go on)
                print(f"  {engine} x{workers}: not run ({err})")
                continue
            wall, steady = rates[(engine, workers)]
            print(f"  {engine:5s} x{workers}: {wall:5.2f} items/s wall, {steady:5.2f} items/s "
                  f"steady")
        if ("local", 1) in rates and ("local", 2) in rates:
            w1, s1 = rates[("local", 1)]
            w2, s2 = rates[("local", 2)]
            print(f"  2 local workers / 1: {w2 / w1:.2f}x wall, {s2 / s1:.2f}x steady")
            if ("dask", 2) in rates:
                wd, sd = rates[("dask", 2)]
                print(f"  dask x2 / local x2: {wd / w2:.2f}x wall, {sd / s2:.2f}x steady")
        items = expand(sweep)[:8]
        plain = parse_text(sweep_text(args.items, args.size, masks=False), root, "plain.toml")
        bare, full, only = bare_render_ms(sweep, items, plain=plain)
        print(f"  per item in one process: bare render {bare:.0f} ms (evaluate, render, PNG); "
              f"batch item {full:.0f} ms with mask and labels ({100 * (full / bare - 1):+.0f} %), "
              f"{only:.0f} ms with labels only, masks = false ({100 * (only / bare - 1):+.0f} %)")
        if ("local", 1) in rates:
            print(f"  per item on 1 local worker (steady): {1000 / rates[('local', 1)][1]:.0f} ms")
    resolution_check(args.size)
    return 0


if __name__ == "__main__":
    sys.exit(main())
