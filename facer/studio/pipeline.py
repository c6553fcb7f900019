"""The studio's image pipeline: DOF values -> rig -> facer's own Scene -> JPEG -> the page.

The rig evaluates one pose at a time incrementally (:mod:`facer.studio.incremental`: only
the vertices the changed morph shapes move).

The face is drawn by :class:`facer.render.scene.Scene` (the same shading, wrinkles, blush and
materials as ``facer render``), offscreen on the server, encoded as a JPEG and handed to the
page as a ``data:`` URL that an ``<img>`` shows. That path costs the rig (~4 ms), the render
(~28 ms at 640x480 on llvmpipe, 2 cores) and the encode (~1.5 ms); a remote VTK view with its
interactive/still image protocol took ~0.7 s per change as seen in the browser on the same
machine (see ``docs/studio.md``).

    pipe = FacePipeline(character, size=(640, 480), camera="front")
    url = pipe.image_url(values)       # values (1, K) in character.dofs order
    pipe.timings                       # {"rig": s, "render": s, "encode": s} of that call
    pipe.look                          # the render DOF values that picture was drawn with
"""

from __future__ import annotations

import base64
import io
import time
from collections.abc import Sequence

import numpy as np

__all__ = ["FacePipeline", "encode_jpeg"]

#: JPEG quality of the pictures sent to the page (85: ~20 KB at 640x480, no visible blocking).
JPEG_QUALITY = 85


def encode_jpeg(image: np.ndarray, quality: int = JPEG_QUALITY) -> bytes:
    """``(H, W, 3) uint8`` -> JPEG bytes (Pillow, 4:2:0, no optimisation pass: speed first)."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="JPEG", quality=int(quality))
    return buf.getvalue()


class FacePipeline:
    """A character's scene and the last picture it made; see the module docstring.

    Parameters
    ----------
    character : the face (its rig evaluates the values given).
    size : (width, height) of the pictures.
    camera : a camera preset name or (azimuth, elevation) degrees.
    aa : the scene's anti-aliasing (``"none"`` by default: a slider move should feel live;
        ``"fxaa"`` smooths edges for ~+50 % render time).
    """

    def __init__(self, character, size: Sequence[int] = (640, 480),
                 camera: str | Sequence[float] = "front", aa: str = "none") -> None:
        from facer.render.scene import Scene

        from facer.studio.incremental import IncrementalRig

        self.character = character
        self.rig = IncrementalRig(character)
        self.scene = Scene(character, camera=camera, size=size, aa=aa)
        self.timings: dict[str, float] = {}
        self.look: dict[str, float] = {}
        self.renders = 0

    @property
    def size(self) -> tuple[int, int]:
        return self.scene.size

    def set_camera(self, camera: str | Sequence[float]) -> None:
        """Aim the camera (a preset name or (azimuth, elevation) degrees)."""
        self.scene.set_camera(camera)

    def image(self, values: np.ndarray) -> np.ndarray:
        """``values (1, K)`` -> the rendered picture ``(H, W, 3) uint8``."""
        t0 = time.perf_counter()
        frame = self.rig.evaluate(values)
        t1 = time.perf_counter()
        image = self.scene.render(frame)
        t2 = time.perf_counter()
        self.timings = {"rig": t1 - t0, "render": t2 - t1}
        self.look = self.scene.look(frame)
        self.renders += 1
        return image

    def jpeg(self, values: np.ndarray) -> bytes:
        """``values (1, K)`` -> JPEG bytes of the picture."""
        image = self.image(values)
        t = time.perf_counter()
        data = encode_jpeg(image)
        self.timings["encode"] = time.perf_counter() - t
        return data

    def image_url(self, values: np.ndarray) -> str:
        """``values (1, K)`` -> ``"data:image/jpeg;base64,..."`` for an ``<img src>``."""
        return "data:image/jpeg;base64," + base64.b64encode(self.jpeg(values)).decode("ascii")

    def view(self) -> tuple[float, float, float]:
        """(azimuth, elevation, distance scale) the last picture was seen from: the scene's
        camera plus the frame's camera render DOFs (elevation held in -89..89, as the scene
        does)."""
        az, el = self.scene.camera
        look = self.look
        el = min(max(el + look.get("camera.elevation", 0.0), -89.0), 89.0)
        return az + look.get("camera.azimuth", 0.0), el, look.get("camera.distance", 1.0)

    def close(self) -> None:
        self.scene.close()
