"""What a render is asked for, checked before any scene is built (no VTK): the camera (a
preset or azimuth, elevation), the picture size, the anti-aliasing mode, and whether the
memory a render needs is there.

Camera presets (azimuth, elevation in degrees; +azimuth moves the camera toward the subject's
left, +x): ``front`` (0, 0), ``three-quarter`` (35, 6), ``profile`` (90, 0); or ``"AZ,EL"``.
Anti-aliasing modes are described in :mod:`facer.render.scene`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

from facer.errors import FacerError, UnknownNameError

__all__ = ["AA_MODES", "CAMERAS", "available_memory", "check_render_memory", "parse_camera",
           "parse_size", "render_memory"]

#: Camera presets: name -> (azimuth, elevation) in degrees.
CAMERAS: dict[str, tuple[float, float]] = {
    "front": (0.0, 0.0),
    "three-quarter": (35.0, 6.0),
    "profile": (90.0, 0.0),
}
AA_MODES = ("none", "fxaa", "ssaa")


def parse_camera(spec: str | Sequence[float]) -> tuple[float, float]:
    """A camera preset name or ``"AZ,EL"`` degrees -> (azimuth, elevation)."""
    if not isinstance(spec, str):
        az, el = (float(x) for x in spec)
        return az, el
    key = spec.strip().lower().replace("_", "-")
    if key in ("three-quarters", "3/4", "threequarter"):
        key = "three-quarter"
    if key in CAMERAS:
        return CAMERAS[key]
    parts = key.split(",")
    if len(parts) == 2:
        try:
            az, el = float(parts[0]), float(parts[1])
        except ValueError:
            pass
        else:
            if not (-90.0 < el < 90.0 and math.isfinite(az)):
                raise FacerError(f"camera: expected elevation in (-90, 90), got {spec!r}")
            return az, el
    raise UnknownNameError("camera", [spec], list(CAMERAS) + ["AZ,EL (degrees)"])


def parse_size(spec: str | Sequence[int]) -> tuple[int, int]:
    """``"640x480"`` or (640, 480) -> (width, height), each 16..8192."""
    if isinstance(spec, str):
        parts = spec.lower().replace("*", "x").split("x")
        try:
            w, h = (int(p) for p in parts)
        except ValueError:
            raise FacerError(f"size: expected WIDTHxHEIGHT like 640x480, got {spec!r}") from None
    else:
        w, h = (int(x) for x in spec)
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise FacerError(f"size: expected width and height in 16..8192, got {w}x{h}")
    return w, h


#: Peak memory of one render, measured on the built-in face: a base plus bytes per output
#: pixel (2x2 supersampling renders four times the pixels).
RENDER_BASE_BYTES = 300 * 2**20
RENDER_PIXEL_BYTES = {"none": 50, "fxaa": 50, "ssaa": 200}


def render_memory(size: tuple[int, int], aa: str = "none") -> int:
    """Estimated peak bytes of rendering at ``size`` (W, H) with anti-aliasing ``aa``."""
    return RENDER_BASE_BYTES + size[0] * size[1] * RENDER_PIXEL_BYTES.get(aa, 200)


def available_memory() -> int | None:
    """Bytes the system can give without swapping (MemAvailable), or None if unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_render_memory(size: tuple[int, int], aa: str = "none") -> int:
    """Refuse a render whose estimated peak (:func:`render_memory`) exceeds the memory
    available now; returns the estimate."""
    need = render_memory(size, aa)
    have = available_memory()
    if have is not None and need > have:
        hint = " (or --aa fxaa: a quarter of the pixels)" if aa == "ssaa" else ""
        raise FacerError(f"size {size[0]}x{size[1]} with --aa {aa}: rendering needs about "
                         f"{need / 2**30:.1f} GiB, this machine has {have / 2**30:.1f} GiB "
                         f"available; choose a smaller --size{hint}")
    return need
