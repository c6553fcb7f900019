"""Identity build and cached-load times at the default resolution, measured in one run.

    python bench/identity.py [--resolution N] [--count K] [--frames F]

Prints, for K random identities: the time to build each new identity over the (already built)
face, the time to load it again from the on-disk cache (a fresh in-memory cache), and their
ratio; the time of a 30-frame evaluation of the built-in face and of an identity face, and
of rendering frames of the built-in face and of three identities (identity never slows
evaluation or rendering: the ratios should be about 1); the time to build a scene for a new
identity with the open-edge rings computed (no topology cache), read from the disk cache (a
new process) and kept in memory (a batch worker's next identity), and their ratios. Times are
wall-clock seconds on this machine, now; compare the ratios, not the absolute numbers.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", type=int, default=None)
    ap.add_argument("--count", type=int, default=3)
    ap.add_argument("--frames", type=int, default=20,
                    help="frames rendered per face (built-in and three identities; 0: none)")
    args = ap.parse_args()
    os.environ["FACER_CACHE_DIR"] = tempfile.mkdtemp(prefix="facer-bench-identity-")
    import numpy as np

    from facer.face import DEFAULT_RESOLUTION, builtin_face
    from facer.identity import cache, random_identity
    from facer.identity.appearance import colours_for

    res = args.resolution or DEFAULT_RESOLUTION
    t = time.perf_counter()
    base = builtin_face(res)
    t_base = time.perf_counter() - t
    t = time.perf_counter()
    colours_for(random_identity(10_000))      # the colour tables, once per machine
    t_tables = time.perf_counter() - t
    print(f"built-in face at {res}: built in {t_base:.2f} s; colour tables {t_tables:.2f} s "
          f"(once per machine)")
    builds, loads = [], []
    for seed in range(args.count):
        identity = random_identity(seed)
        cache.clear_memory()
        t = time.perf_counter()
        face = cache.identity_face(identity, res)
        builds.append(time.perf_counter() - t)
        cache.clear_memory()
        t = time.perf_counter()
        cache.identity_face(identity, res)
        loads.append(time.perf_counter() - t)
        print(f"random:{seed}: new {builds[-1]:.3f} s, cached {loads[-1]:.3f} s, "
              f"new / cached {builds[-1] / loads[-1]:.1f}x")
    print(f"median: new {np.median(builds):.3f} s, cached {np.median(loads):.3f} s")
    pose = {"AU12": np.linspace(0, 1, 30), "AU26": np.linspace(0, 0.6, 30)}
    runs: dict[int, list[float]] = {0: [], 1: []}
    for f in (base, face):
        f.evaluate(pose)
    for _ in range(5):                          # interleaved rounds, the best of each
        for k, f in enumerate((base, face)):
            t = time.perf_counter()
            f.evaluate(pose)
            runs[k].append(time.perf_counter() - t)
    timings = [min(runs[0]), min(runs[1])]
    print(f"30-frame evaluation: built-in {timings[0] * 1e3:.1f} ms, identity "
          f"{timings[1] * 1e3:.1f} ms, identity / built-in {timings[1] / timings[0]:.2f}")
    if args.frames:
        from facer.render import Scene

        faces = [("built-in", base)] + [(f"random:{s}", cache.identity_face(random_identity(s),
                                                                             res))
                                        for s in range(3)]
        frames = base.evaluate({"AU12": np.linspace(0, 1, args.frames)})
        per = {}
        for r in range(2):                      # interleaved rounds, the order reversed
            for name, f in (faces if r == 0 else faces[::-1]):
                frames = f.evaluate({"AU12": np.linspace(0, 1, args.frames)})
                with Scene(f, size=(320, 240), aa="none") as scene:
                    scene.render(frames[0])
                    t = time.perf_counter()
                    for i in range(len(frames)):
                        scene.render(frames[i])
                    per.setdefault(name, []).append((time.perf_counter() - t) / len(frames))
        ref = min(per["built-in"])
        for name, ts in per.items():
            print(f"render 320x240 {name}: {min(ts) * 1e3:.1f} ms/frame, / built-in "
                  f"{min(ts) / ref:.2f}")
    scene_costs(base, res, args.count)
    return 0


def scene_costs(base, res: int, count: int) -> None:
    """A new identity's scene (320x240): open-edge rings uncached, from disk, in memory."""
    import functools

    import numpy as np

    from facer.identity import cache, random_identity
    from facer.render import scene as scene_mod
    from facer.render import topology
    from facer.render.scene import Scene

    faces = [cache.identity_face(random_identity(100 + s), res) for s in range(max(count, 2))]
    for face in faces:                          # crease maps, colour tables, rings: on disk
        with Scene(face, size=(320, 240), aa="none"):
            pass
    cached = scene_mod.near_open_edges
    uncached = functools.partial(topology.near_open_edges, cache=False)
    times: dict[str, list[float]] = {"uncached": [], "disk": [], "memory": []}
    for r, face in enumerate(faces * 2):        # interleaved rounds, the order turned
        order = ("uncached", "disk", "memory") if r % 2 == 0 else ("memory", "disk", "uncached")
        for how in order:
            scene_mod.near_open_edges = uncached if how == "uncached" else cached
            if how == "disk":
                topology.clear_memory()
            elif how == "memory":               # the previous identity's scene: its rings
                with Scene(faces[(r - 1) % len(faces)], size=(320, 240), aa="none"):
                    pass
            t = time.perf_counter()
            with Scene(face, size=(320, 240), aa="none"):
                pass
            times[how].append(time.perf_counter() - t)
    scene_mod.near_open_edges = cached
    med = {how: float(np.median(ts)) for how, ts in times.items()}
    print(f"new identity's scene 320x240 (median of {len(faces * 2)}): open-edge rings "
          f"uncached {med['uncached']:.3f} s, from disk {med['disk']:.3f} s "
          f"({med['uncached'] / med['disk']:.2f}x faster), in memory {med['memory']:.3f} s "
          f"({med['uncached'] / med['memory']:.2f}x faster)")


if __name__ == "__main__":
    sys.exit(main())
