"""Rendering a clip to mp4: facer's path against the straightforward pyvista loop.

Both render the same face, the same frames, at the same size (640x480 by default) into
H.264 mp4, offscreen, in one run:

* facer: what ``facer play`` runs -- ``render_clip(scene, player.chunks(1), ...)``: the rig
  evaluated in a thread a couple of frames ahead, one VTK scene updated in place (points,
  the rig's normals, blush colours through the LUT, the wrinkle attribute; pixels read
  straight from the window), frames queued to a writer thread that pipes them to ffmpeg,
  which encodes in its own process;
* straightforward: per frame ``character.evaluate(pose)``, ``mesh.points[:] = ...``, normals
  set, then pyvista's ``Plotter.write_frame()`` into ``Plotter.open_movie()`` (its defaults:
  anti-aliasing, screenshot through ``vtkWindowToImageFilter``, imageio's writer). It draws
  one plain material, without blush or creases: less work than facer's picture.

Printed: frames per second (wall) of each and their ratio; CPU time per frame -- this
process (all its threads: the rig, Python, VTK, llvmpipe's rasteriser threads) plus the
ffmpeg child -- and its ratio, which is what the shared machine does not blur; the frame rate
that CPU time allows when the cores are the run's alone (cores x 1000 / CPU ms: an upper
bound); and where facer's CPU time goes, measured stage by stage on the same frames. The
paths run in interleaved rounds, so a change in the machine's load hits both alike; scene
set-up and the first render (shader compilation) are timed apart. Hypervisor steal time
during the run is shown: it slows wall time, not CPU time.

    .venv/bin/python bench/render.py [--size 640x480] [--frames 60] [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def face_and_clip(frames: int, fps: float):
    """The built-in face (or the test rig if it is not available) and a clip moving it."""
    from facer.channel import Channel, Key
    from facer.clip import Clip

    try:
        from facer.face import builtin_face

        face, label = builtin_face(), "built-in face"
    except (ImportError, AttributeError) as err:  # the face module may not be built yet
        from facer.testrig import test_rig

        face, label = test_rig(100), f"test rig (built-in face unavailable: {err})"
    duration = (frames - 1) / fps
    names = face.dofs.names
    # up to eight DOFs in motion, each on its own rhythm, plus the channels' carriers
    wanted = [n for n in names if any(k in n.lower() for k in
                                      ("jaw", "smile", "brow", "blush", "flush", "au12", "au1",
                                       "head.ry", "head.rx"))][:8] or list(names[:8])
    channels = {}
    for j, name in enumerate(wanted):
        d = face.dofs[name]
        lo = d.min if np.isfinite(d.min) else -0.3
        hi = d.max if np.isfinite(d.max) else 0.3
        amp = 0.6 * (hi - lo) if "." not in name else min(0.3, 0.6 * (hi - lo))
        base = d.default
        keys = [Key(t, float(np.clip(base + amp * np.sin(2 * np.pi * (t / 1.5 + j / 5)),
                                     lo, hi)))
                for t in np.linspace(0.0, duration, 7)]
        channels[name] = Channel(keys)
    return face, Clip(channels, fps=fps, range=(0.0, duration), name="bench"), label


def cpu_seconds() -> tuple[float, float]:
    """CPU seconds so far of this process (all threads) and of its waited-for children."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, kids.ru_utime + kids.ru_stime


def steal_ticks() -> tuple[int, int]:
    """(steal, total) jiffies from /proc/stat (0, 0 where there is none)."""
    try:
        with open("/proc/stat") as fh:
            fields = [int(x) for x in fh.readline().split()[1:]]
    except (OSError, ValueError):
        return 0, 0
    return (fields[7] if len(fields) > 7 else 0), sum(fields)


class Stats:
    def __init__(self) -> None:
        self.frames = 0
        self.wall = self.cpu = self.child = 0.0

    def timed(self, fn, frames: int) -> None:
        w0, (c0, k0) = time.perf_counter(), cpu_seconds()
        fn()
        w1, (c1, k1) = time.perf_counter(), cpu_seconds()
        self.frames += frames
        self.wall += w1 - w0
        self.cpu += c1 - c0
        self.child += k1 - k0

    @property
    def fps(self) -> float:
        return self.frames / self.wall

    @property
    def cpu_ms(self) -> float:
        """CPU ms per frame, this process and ffmpeg."""
        return 1e3 * (self.cpu + self.child) / self.frames


class FacerPath:
    """facer's clip -> mp4, as ``facer play`` runs it."""

    def __init__(self, face, clip, size, aa: str) -> None:
        from facer.cli.play import CHUNK_FRAMES
        from facer.player import Player
        from facer.render.scene import Scene

        self.player, self.size, self.fps = Player(face, clip), size, clip.fps
        self.chunk = CHUNK_FRAMES
        t0 = time.perf_counter()
        self.scene = Scene(face, size=size, aa=aa)
        self.scene.render(next(self.player.chunks(1))[1])  # compile shaders, upload texture
        self.setup = time.perf_counter() - t0
        self.stats = Stats()

    def run(self, out: Path) -> None:
        from facer.render.video import render_clip

        self.stats.timed(lambda: render_clip(self.scene, self.player.chunks(self.chunk), out,
                                             self.fps), len(self.player))


class PyvistaLoop:
    """The straightforward loop: per frame evaluate, update the mesh, write_frame()."""

    def __init__(self, face, clip, size) -> None:
        import pyvista as pv

        from facer.player import Player

        pv.OFF_SCREEN = True
        self.face, self.player, self.fps = face, Player(face, clip), clip.fps
        m = face.mesh
        t0 = time.perf_counter()
        faces = np.c_[np.full(len(m.triangles), 3), m.triangles].ravel()
        self.mesh = pv.PolyData(np.asarray(m.points, np.float32), faces)
        self.mesh.point_data["Normals"] = np.asarray(m.normals, np.float32)
        self.mesh.point_data.active_normals_name = "Normals"
        self.plotter = pv.Plotter(off_screen=True, window_size=size)
        self.plotter.add_mesh(self.mesh, color="tan", smooth_shading=True)
        self.setup = time.perf_counter() - t0
        self.stats = Stats()

    def _loop(self, out: Path) -> None:
        self.plotter.open_movie(str(out), framerate=self.fps)
        for t in self.player.times():
            frame = self.face.evaluate(self.player.pose_at(np.array([t])))
            self.mesh.points[:] = frame.points[0]
            self.mesh.point_data["Normals"][:] = frame.normals[0]
            self.mesh.Modified()
            self.plotter.write_frame()
        self.plotter.mwriter.close()

    def run(self, out: Path) -> None:
        self.stats.timed(lambda: self._loop(out), len(self.player))


def stages(path: FacerPath, tmp: Path) -> dict[str, float]:
    """facer's CPU ms per frame, stage by stage, on the clip's frames (each stage alone)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    from facer.render.video import VideoWriter

    scene, player = path.scene, path.player
    out: dict[str, float] = {}
    n = len(player)

    def per_frame(fn) -> float:
        c0 = sum(cpu_seconds())
        fn()
        return 1e3 * (sum(cpu_seconds()) - c0) / n

    out["rig: Character.evaluate, 1 frame a call"] = per_frame(
        lambda: [None for _ in player.chunks(1)])
    out["rig: Character.evaluate, 16 frames a call"] = per_frame(
        lambda: [None for _ in player.chunks(16)])
    frames = [f for _t, f in player.chunks(1)]
    out["scene.update (numpy -> VTK arrays)"] = per_frame(
        lambda: [scene.update(f) for f in frames])
    win = scene._win

    def draw():
        for f in frames:
            scene.update(f)
            win.Render()

    out["VTK + llvmpipe render (incl. update)"] = per_frame(draw)
    images = []
    out["scene.render: update, render, read back"] = per_frame(
        lambda: images.extend(scene.render(f) for f in frames))
    w, h = win.GetSize()
    out["read back + flip alone"] = per_frame(
        lambda: [(win.GetPixelData(0, 0, w - 1, h - 1, 0, scene._pixels, 0),
                  vtk_to_numpy(scene._pixels).reshape(h, w, 3)[::-1].copy()) for _ in frames])

    def encode():
        with VideoWriter(tmp / "encode.mp4", path.size, path.fps) as video:
            for image in images:
                video.write(image, copy=False)

    c0, k0 = cpu_seconds()
    encode()
    c1, k1 = cpu_seconds()
    out["encode: pipe (this process)"] = 1e3 * (c1 - c0) / n
    out["encode: ffmpeg libx264 veryfast (child)"] = 1e3 * (k1 - k0) / n
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--frames", type=int, default=60, help="frames per round")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--aa", default="none", help="facer's anti-aliasing (video default: none)")
    args = ap.parse_args()
    from facer.render.offscreen import ensure_offscreen
    from facer.render.options import parse_size

    size = parse_size(args.size)
    info = ensure_offscreen()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    t = time.perf_counter()
    face, clip, label = face_and_clip(args.frames, args.fps)
    build = time.perf_counter() - t
    print(f"face: {label}, {face.mesh.n_vertices} vertices, {len(face.mesh.triangles)} "
          f"triangles (built in {build:.1f} s)")
    print(f"GL: {info.window} ({info.renderer}); {cores} cores; {size[0]}x{size[1]}; "
          f"{args.rounds} interleaved rounds of {args.frames} frames per path")
    facer_label = f"facer clip -> mp4 (aa={args.aa})"
    base_label = "pyvista open_movie + write_frame"
    paths = {facer_label: FacerPath(face, clip, size, args.aa),
             base_label: PyvistaLoop(face, clip, size)}
    steal0 = steal_ticks()
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for k, path in enumerate(paths.values()):
                path.run(Path(tmp) / f"p{k}_{r}.mp4")
        steal1 = steal_ticks()
        parts = stages(paths[facer_label], Path(tmp))
    facer, base = paths[facer_label].stats, paths[base_label].stats
    print()
    print(f"{'path':<36}{'fps':>7}{'cpu ms/frame':>14}{'cpu-bound fps':>15}{'setup s':>9}")
    for name, path in paths.items():
        st = path.stats
        print(f"{name:<36}{st.fps:7.1f}{st.cpu_ms:14.1f}{cores * 1e3 / st.cpu_ms:15.1f}"
              f"{path.setup:9.2f}")
    print()
    print(f"facer / straightforward: {facer.fps / base.fps:.1f}x the frames per second, "
          f"{base.cpu_ms / facer.cpu_ms:.1f}x less CPU per frame")
    print(f"facer: {facer.fps:.1f} fps measured, {'at least' if facer.fps >= args.fps else 'below'}"
          f" real time ({args.fps:g} fps) in this run; {cores * 1e3 / facer.cpu_ms:.1f} fps "
          f"when the {cores} cores are its alone ({facer.cpu_ms:.1f} CPU ms per frame)")
    ds, dt = steal1[0] - steal0[0], steal1[1] - steal0[1]
    if dt:
        print(f"machine: load average {os.getloadavg()[0]:.1f}, hypervisor steal "
              f"{100 * ds / dt:.0f} % of CPU time during the rounds")
    print()
    print("facer's CPU ms per frame by stage (each measured alone on the same frames):")
    for name, ms in parts.items():
        print(f"  {name:<44}{ms:7.2f}")
    print()
    print("fps: frames / wall time, encoding included. cpu ms/frame: this process (every "
          "thread) plus ffmpeg. cpu-bound fps: cores x 1000 / cpu ms, the rate with the "
          "cores to itself and the stages overlapping perfectly (an upper bound).")


if __name__ == "__main__":
    main()
