"""facer batch: items per second on 1 and 2 local workers and on Dask with 2 workers (writing
into the output folder as pool workers do, and with ``--gather``: the bytes sent back to the
client, which writes them while it shares the cores with the workers), what an
item costs inside a pool worker and inside a Dask worker, the per-item cost against one bare
in-process render, and the face resolution matched to the image against the default one
(picture difference and speed).

    python bench/batch.py [--items 48] [--size 256]

Every figure comes from this one run. "steady" rates leave out the workers' start-up (process
start, imports, building the face and its scene): they count the items finished after the
first quarter; "wall" rates include it. On a machine other work shares, rates move with the
load from one run to the next; the CPU an item costs inside a worker (all its threads: the
rendering one, Mesa's rasteriser threads, and for Dask its event loop) moves much less, and
tells the engines apart.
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


def run(sweep, engine: str, workers: int, root: Path,
        gather: bool = False) -> tuple[float, float]:
    """(wall, steady) items per second; ``gather``: the bytes return to this process, which
    writes them (it then shares the cores with the workers)."""
    from facer.batch.run import run_batch

    clock = Clock()
    out = root / f"{engine}-{workers}{'-gather' if gather else ''}"
    t0 = time.perf_counter()
    run_batch(sweep, out, engine=engine, workers=workers, gather=gather, progress=clock)
    t1 = time.perf_counter()
    n = len(clock.times)
    wall = n / (t1 - t0)
    k = n // 4  # after the first quarter of the items every worker is warm
    span = clock.times[-1] - clock.times[k]
    steady = (n - 1 - k) / span if span > 0 else float("nan")
    return wall, steady


def worker_cost(sweep, items, warm: int = 4) -> dict:
    """In a worker process, render ``items`` in turn: per item after the first ``warm``, the
    median wall time and the mean CPU time of the whole process and of its threads other
    than this one and Mesa's rasteriser threads (for a Dask worker: its event loop), in ms.
    Thread times come from /proc (Linux); without it that figure is NaN."""
    import glob
    import os
    import threading

    import numpy as np

    from facer.batch import worker

    def threads_cpu() -> dict[tuple[int, str], float]:
        out = {}
        for task in glob.glob("/proc/self/task/*"):
            try:
                with open(f"{task}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
                with open(f"{task}/comm") as f:
                    comm = f.read().strip()
            except OSError:
                continue
            ticks = int(fields[11]) + int(fields[12])          # utime + stime
            out[(int(task.rsplit("/", 1)[1]), comm)] = ticks / os.sysconf("SC_CLK_TCK")
        return out

    me = threading.get_native_id()
    walls, c0, s0 = [], 0.0, {}
    for k, it in enumerate(items):
        if k == warm:
            c0, s0 = time.process_time(), threads_cpu()
        start = time.perf_counter()
        worker.render_item(sweep, it)
        if k >= warm:
            walls.append(time.perf_counter() - start)
    n = max(1, len(items) - warm)
    cpu = (time.process_time() - c0) / n
    s1 = threads_cpu()
    other = sum(v - s0.get(key, 0.0) for key, v in s1.items()
                if key[0] != me and not key[1].startswith("llvmpipe"))
    return {"wall": 1000 * float(np.median(walls)), "cpu": 1000 * cpu,
            "other": 1000 * other / n if s1 else float("nan"),
            "thread": threading.current_thread().name}


def engine_costs(sweep, items) -> dict[str, list[dict]]:
    """:func:`worker_cost` in each of 2 pool workers (started as the local engine starts
    them) and in each of 2 Dask workers of the engine's LocalCluster, and of one started with
    Dask's own worker settings (profiler, 20 ms tick) for comparison."""
    import multiprocessing

    from facer.batch import engines

    out: dict[str, list[dict]] = {}
    ctx = multiprocessing.get_context("spawn")
    with engines.worker_environment(2):
        pool = ctx.Pool(2)
    try:
        jobs = [pool.apply_async(worker_cost, (sweep, items)) for _ in range(2)]
        out["local pool"] = [j.get() for j in jobs]
    finally:
        pool.terminate()
        pool.join()
    try:
        from dask.distributed import Client
    except ImportError:
        return out
    lean = dict(engines.WORKER_CONFIG)
    for name, config in (("dask, facer's settings", lean), ("dask, Dask's defaults", {})):
        engines.WORKER_CONFIG.clear()
        engines.WORKER_CONFIG.update(config)
        try:
            with engines.local_cluster(2) as cluster, Client(cluster) as client:
                names = list(client.scheduler_info()["workers"])
                futures = [client.submit(worker_cost, sweep, items, pure=False, workers=[w])
                           for w in names]
                out[name] = client.gather(futures)
        finally:
            engines.WORKER_CONFIG.clear()
            engines.WORKER_CONFIG.update(lean)
    return out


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
        for engine, workers, gather in (("local", 1, False), ("local", 2, False),
                                        ("dask", 2, False), ("dask", 2, True)):
            key = (engine, workers) if not gather else (engine, workers, "gather")
            try:
                rates[key] = run(sweep, engine, workers, root, gather)
            except Exception as err:  # noqa: BLE001  (a missing extra: say so, go on)
                print(f"  {engine} x{workers}: not run ({err})")
                continue
            wall, steady = rates[key]
            name = f"{engine} x{workers}" + (" --gather" if gather else "")
            print(f"  {name:16s}: {wall:5.2f} items/s wall, {steady:5.2f} items/s steady")
        if ("local", 1) in rates and ("local", 2) in rates:
            w1, s1 = rates[("local", 1)]
            w2, s2 = rates[("local", 2)]
            print(f"  2 local workers / 1: {w2 / w1:.2f}x wall, {s2 / s1:.2f}x steady")
            for key, name in ((("dask", 2), "dask x2"),
                              (("dask", 2, "gather"), "dask x2 --gather")):
                if key in rates:
                    wd, sd = rates[key]
                    print(f"  {name} / local x2: {wd / w2:.2f}x wall, {sd / s2:.2f}x steady")
        costs = engine_costs(sweep, expand(sweep)[:28])
        print("  per item inside a worker, 2 workers at once (wall median; CPU of the process; "
              "CPU of its other threads, not the rasteriser's):")
        for name, rows in costs.items():
            print(f"    {name:24s} " + "; ".join(
                f"{r['wall']:4.0f} ms wall, {r['cpu']:4.0f} ms CPU, {r['other']:4.1f} ms other"
                for r in rows))
        if "local pool" in costs and "dask, facer's settings" in costs:
            base = sum(r["cpu"] for r in costs["local pool"])
            for name in ("dask, facer's settings", "dask, Dask's defaults"):
                if name in costs:
                    print(f"    CPU per item, {name} / local pool: "
                          f"{sum(r['cpu'] for r in costs[name]) / base:.2f}x")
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
