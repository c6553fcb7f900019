"""Offscreen rendering: probe, scene, shading, video.

Nothing here imports VTK, pyvista or colour-science until it is used::

    from facer.render import Scene, write_png, write_video
    with Scene(face, camera="three-quarter", size=(640, 480)) as scene:
        write_png("face.png", scene.render(face.evaluate({"AU12": 0.8})))

- :func:`probe` finds an offscreen OpenGL window that works (checked in a subprocess, since VTK
  crashes instead of raising when a GL library is missing) and says what to install if none.
- :class:`Scene` is made once per character and updated in place per frame.
- :mod:`~facer.render.shading`: materials, blush in CIELAB through a look-up table, crease maps.
- :func:`write_video` streams frames to mp4 / webm / gif or a folder of PNGs, atomically;
  :func:`render_clip` plays chunks of frames through a scene into one, the rig, the renderer
  and the encoder running at once.
"""

from __future__ import annotations

import importlib

_LAZY = {
    "probe": "facer.render.offscreen",
    "ensure_offscreen": "facer.render.offscreen",
    "GLInfo": "facer.render.offscreen",
    "Scene": "facer.render.scene",
    "CAMERAS": "facer.render.options",
    "parse_camera": "facer.render.options",
    "parse_size": "facer.render.options",
    "render_mesh": "facer.render.scene",
    "Material": "facer.render.shading",
    "material_for": "facer.render.shading",
    "write_png": "facer.render.video",
    "write_video": "facer.render.video",
    "VideoWriter": "facer.render.video",
    "video_format": "facer.render.video",
    "render_clip": "facer.render.video",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'facer.render' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
