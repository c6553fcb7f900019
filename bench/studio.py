"""The studio's latency: a slider move to the new picture, server-side and as the browser sees it.

Measured in one run, on the built-in face at 640x480 (by default):

* rig: one AU12 edit through ``character.evaluate`` and through the studio's incremental
  evaluation (:mod:`facer.studio.incremental`), in blocks of edits, alternating rounds;
* server, studio: what the studio does per edit -- the model takes the new AU12 value, the
  rig evaluates the pose (incrementally), facer's Scene renders it, Pillow encodes a JPEG and
  base64 makes the ``data:`` URL the page's ``<img>`` gets
  (:class:`facer.studio.pipeline.FacePipeline`);
* server, straightforward: the same edit through a plain pyvista ``Plotter`` (its defaults:
  MSAA, ``screenshot()`` through ``vtkWindowToImageFilter``), the mesh's points and normals
  replaced, then the same JPEG + base64. It draws one plain material, without blush or
  creases: less work than the studio's picture;
* browser: ``facer studio`` started as a subprocess, the page opened in headless Chromium
  (Playwright, the Debian ``chromium``); per sample the AU12 slider's value is set from the
  page's own script and the time until the face's ``<img>`` shows a new picture (its ``src``
  changed and the image decoded) is taken with ``performance.now()``. This includes the
  websocket both ways, the server's work and the browser's decode.

The server paths (studio and plotter) alternate edit by edit (A/B interleaved), so the
machine's load hits both alike. Printed: median and 90th percentile of each, and the ratio of the medians.

    .venv/bin/python bench/studio.py [--size 640x480] [--samples 40] [--browser-samples 30]
"""

from __future__ import annotations

import argparse
import base64
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _q(a) -> str:
    a = np.asarray(a) * 1e3
    return f"median {np.median(a):6.1f} ms   p90 {np.percentile(a, 90):6.1f} ms"


class PlotterPath:
    """A slider edit through a straightforward pyvista plotter re-render."""

    def __init__(self, face, size) -> None:
        import pyvista as pv

        from facer.studio.pipeline import encode_jpeg

        self.face, self.encode = face, encode_jpeg
        m = face.mesh
        faces = np.c_[np.full(len(m.triangles), 3), m.triangles].ravel()
        self.mesh = pv.PolyData(np.asarray(m.points, np.float32), faces)
        self.mesh.point_data["Normals"] = np.asarray(m.normals, np.float32)
        self.mesh.point_data.active_normals_name = "Normals"
        self.plotter = pv.Plotter(off_screen=True, window_size=size)
        self.plotter.add_mesh(self.mesh, color="tan", smooth_shading=True)
        self.plotter.camera_position = "xy"

    def edit(self, values) -> str:
        frame = self.face.evaluate(values)
        self.mesh.points[:] = frame.points[0]
        self.mesh.point_data["Normals"][:] = frame.normals[0]
        self.mesh.Modified()
        self.plotter.render()
        image = self.plotter.screenshot(return_img=True)
        return "data:image/jpeg;base64," + base64.b64encode(self.encode(image)).decode()


def server_side(size, samples: int) -> tuple[list[float], list[float], dict, dict]:
    from facer.io.faces import load_face
    from facer.io.presets import check_folder
    from facer.studio.model import StudioModel
    from facer.studio.pipeline import FacePipeline

    face = load_face(None)
    presets, _ = check_folder(None)
    model = StudioModel(face, None, presets)
    pipe = FacePipeline(face, size=size)
    plain = PlotterPath(face, size)
    from facer.studio.incremental import IncrementalRig

    inc = IncrementalRig(face)
    rig = {"full": [], "incremental": []}
    poses = []
    for i in range(samples):
        model.set_value("AU12", 0.2 + 0.6 * ((i * 7) % samples) / samples)
        poses.append(model.dof_values())
    inc.evaluate(poses[-1])
    # one pose at a time, a full evaluation vs the incremental one: blocks of edits in
    # alternating rounds (interleaving edit by edit would let each evict the other's arrays)
    for _ in range(3):
        for name, evaluate in (("full", face.evaluate), ("incremental", inc.evaluate)):
            for values in poses:
                t0 = time.perf_counter()
                evaluate(values)
                rig[name].append(time.perf_counter() - t0)
    for v in (0.3, 0.6):  # first renders compile shaders: not timed
        model.set_value("AU12", v)
        pipe.image_url(model.dof_values())
        plain.edit(model.dof_values())
    studio, straight, stages = [], [], {"rig": [], "render": [], "encode": []}
    for i in range(samples):
        value = 0.2 + 0.6 * ((i * 7) % samples) / samples
        t0 = time.perf_counter()
        model.set_value("AU12", value)
        pipe.image_url(model.dof_values())
        studio.append(time.perf_counter() - t0)
        for k in stages:
            stages[k].append(pipe.timings[k])
        t0 = time.perf_counter()
        model.set_value("AU12", value + 0.05)
        plain.edit(model.dof_values())
        straight.append(time.perf_counter() - t0)
    pipe.close()
    plain.plotter.close()
    return studio, straight, stages, rig


# runs in the page: set the AU12 slider, resolve with the ms until the face shows a new picture
_MEASURE = """async (value) => {
  const img = document.querySelector('img[alt=face]');
  const slider = document.querySelector('input[aria-label=AU12]');
  const before = img.src;
  const t0 = performance.now();
  slider.value = String(value);
  slider.dispatchEvent(new Event('input', {bubbles: true}));
  while (img.src === before) { await new Promise(r => requestAnimationFrame(r)); }
  await img.decode();
  return performance.now() - t0;
}"""


def browser_side(samples: int, size) -> list[float] | str:
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        return "playwright is not installed (pip install playwright)"
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        return "no chromium browser (apt-get install chromium)"
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "facer", "studio", "--no-browser", "--port",
                             str(port), "--size", f"{size[0]}x{size[1]}"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        url = None
        for line in proc.stdout:
            if "serving http" in line:
                url = line.split("serving ", 1)[1].split()[0]
                break
        if url is None:
            return "facer studio did not start"
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1400, "height": 950})
            page.goto(url)
            page.wait_for_function("() => (document.querySelector('img[alt=face]') || "
                                   "{src: ''}).src.startsWith('data:')", timeout=120_000)
            out = []
            for i in range(samples + 2):
                ms = page.evaluate(_MEASURE, round(0.2 + 0.6 * ((i * 7) % samples) / samples
                                                   + (0.01 if i % 2 else 0.0), 2))
                if i >= 2:  # the first edits warm up the page
                    out.append(ms / 1e3)
                time.sleep(0.05)
            browser.close()
        return out
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()


def main() -> None:
    from facer.render.options import parse_size

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--samples", type=int, default=40)
    ap.add_argument("--browser-samples", type=int, default=30)
    args = ap.parse_args()
    size = parse_size(args.size)
    print(f"studio latency, built-in face, {size[0]}x{size[1]}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f} at the start (times scale with it)")
    studio, straight, stages, rig = server_side(size, args.samples)
    print(f"  rig, one AU12 edit: character.evaluate         {_q(rig['full'])}")
    print(f"  rig, one AU12 edit: incremental                {_q(rig['incremental'])}")
    print(f"  ratio full / incremental (medians)             "
          f"{np.median(rig['full']) / np.median(rig['incremental']):6.2f}x")
    print(f"  server, studio (model, rig, Scene, JPEG, base64)   {_q(studio)}")
    for k, v in stages.items():
        print(f"      {k:<8} {_q(v)}")
    print(f"  server, pyvista Plotter re-render + same encode   {_q(straight)}")
    print(f"  ratio straightforward / studio (medians)           "
          f"{np.median(straight) / np.median(studio):6.2f}x")
    seen = browser_side(args.browser_samples, size)
    if isinstance(seen, str):
        print(f"  browser: not measured: {seen}")
    else:
        print(f"  browser, slider input -> new picture decoded       {_q(seen)}")
        print(f"  browser / server (medians)                         "
              f"{np.median(seen) / np.median(studio):6.2f}x")


if __name__ == "__main__":
    main()
