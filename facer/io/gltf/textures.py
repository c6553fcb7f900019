"""Base-colour textures of glTF materials, sampled at the vertices (read with imageio).

The renderer draws per-vertex colours, so a texture becomes the colour of the texel under each
vertex's ``TEXCOORD_0`` (nearest texel, repeat wrapping): an approximation of the texture map
that keeps its colours where the mesh is dense. Images larger than :data:`MAX_TEXTURE_VALUES`
(checked from the header) or that imageio cannot decode (KTX2, say) are skipped with a warning.
"""

from __future__ import annotations

import warnings

import numpy as np

from facer.errors import FormatError
from facer.io.gltf.container import GltfFile, GltfWarning

__all__ = ["texture_colors", "MAX_TEXTURE_VALUES"]

#: Largest base-colour texture decoded (values: height x width x channels; 8192^2 RGBA).
MAX_TEXTURE_VALUES = 8192 * 8192 * 4


def texture_colors(f: GltfFile, tex_index: int, uv: np.ndarray, where: str,
                   stacklevel: int = 3) -> np.ndarray | None:
    """(n, 3) sRGB 0..1 of base-colour texture ``tex_index`` at ``uv`` (n, 2) (facer's v-up),
    nearest texel, repeat wrapping; None (with a warning, ``stacklevel`` as
    :func:`warnings.warn` counts it from here) when the image cannot be read."""
    import imageio.v3 as iio

    raw = f.raw
    textures = raw.get("textures") or []
    images = raw.get("images") or []
    if not 0 <= tex_index < len(textures):
        raise f.error(f"{where}.baseColorTexture.index: {tex_index} out of range "
                      f"({len(textures)} textures)")
    source = textures[tex_index].get("source")
    if source is None or not 0 <= source < len(images):
        warnings.warn(f"{f.path}: textures[{tex_index}] has no image facer reads; the part "
                      "keeps its colour", GltfWarning, stacklevel=stacklevel)
        return None
    image = images[source]
    try:
        if "bufferView" in image:
            data = f.view_bytes(image["bufferView"], f"images[{source}]")
        else:
            data = f.uri_bytes(image.get("uri", ""), f"images[{source}]")
        shape = iio.improps(data).shape        # the header: refuse a decompression bomb
        if int(np.prod(shape, dtype=np.float64)) > MAX_TEXTURE_VALUES:
            warnings.warn(f"{f.path}: images[{source}] is {'x'.join(map(str, shape))}: more "
                          f"than {MAX_TEXTURE_VALUES} values, not decoded; the part keeps its "
                          "colour", GltfWarning, stacklevel=stacklevel)
            return None
        pixels = np.asarray(iio.imread(data))
    except FormatError:
        raise
    except Exception as err:  # imageio raises assorted types on bad images
        warnings.warn(f"{f.path}: images[{source}] could not be decoded ({err}); the part "
                      "keeps its colour", GltfWarning, stacklevel=stacklevel)
        return None
    if pixels.ndim == 2:
        pixels = np.repeat(pixels[:, :, None], 3, axis=2)
    rgb = pixels[..., :3].astype(np.float64)
    rgb /= 65535.0 if pixels.dtype == np.uint16 else 255.0
    h, w = rgb.shape[:2]
    col = np.floor((uv[:, 0] % 1.0) * w).astype(np.int64).clip(0, w - 1)
    row = np.floor(((1.0 - uv[:, 1]) % 1.0) * h).astype(np.int64).clip(0, h - 1)
    return rgb[row, col]
