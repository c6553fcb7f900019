"""Materials and skin shading: part materials, blush in CIELAB, wrinkle maps in UV space.

Blush. A vertex's blush value ``b`` (the Frame's ``"blush"`` channel, 0..1) moves its skin
colour toward a vascular red along a straight line in CIELAB, not in RGB::

    Lab(b) = (1 - s·b) · Lab_skin + s·b · Lab_red            s = blush_strength (default 0.6)
    rgb(b) = sRGB(Lab(b))                                      display-referred sRGB, 0..255

colour-science converts the ``L`` levels once into a look-up table ``(L, D, 3) uint8``; a frame
then costs one gather ``lut[round(b·(L-1)), j]`` per vertex (numpy, no colour-science).

Wrinkles. A vertex's wrinkle value ``w`` (the ``"wrinkle"`` channel, 0..1) says where and how much
the skin creases; a crease map ``c(u, v)`` (0..1, a texture in UV space) says where the crease
lines are. Per fragment (GLSL, :mod:`facer.render.shaders`)::

    h      = w · c(uv)                                         crease strength
    colour = colour · (1 - wrinkle_depth · h)                  darkening (diffuse and ambient)
    n'     = normalize(|det| n - sign(det) (∂h/∂x r1 + ∂h/∂y r2) · wrinkle_bump)

the last line is screen-space bump mapping of a groove of depth ``wrinkle_bump · h`` (Mikkelsen,
"Bump mapping unparametrized surfaces on the GPU", 2010; r1 = ∂p/∂y × n, r2 = n × ∂p/∂x,
det = ∂p/∂x · r1). A face without UVs gets the same darkening per vertex instead, applied to
CIELAB lightness through the second axis of the look-up table::

    L*(v) = L*(b) · (1 - wrinkle_depth · w · c(p_v))          c evaluated at the bind-pose vertex

The crease map, in order of preference: the skin material's ``"wrinkle_map"`` (a path to a
greyscale image or an (S, S) array in UV space, v up); else a procedural map baked from the
face's landmarks (:mod:`facer.render.creases`: forehead lines, glabella, crow's feet, nose
bridge, nasolabial folds, chin); else ``c = 1`` (the channel alone darkens).

Material keys read from ``Mesh.materials[part]`` (all optional; defaults by part name in
:data:`DEFAULT_MATERIALS`, unknown parts are grey plastic):

    color | colour    sRGB as (r, g, b) in 0..1, (r, g, b) in 0..255, or "#rrggbb"
    ambient, diffuse, specular            0..1 Phong coefficients
    specular_power    Phong exponent; or roughness (0..1) -> power = 2 / roughness**2 - 2
    opacity           0..1 (a clear part's highlight is drawn opaque: the cornea's glint)
    wrap              0..1 diffuse light wrapping past the terminator (skin: subsurface light)
    strands           0..1 depth of hair streaks in colour and sheen (hair: 0.35)
    glint_only        true: a clear part, drawn only where its highlight is bright (cornea)
    shading           "skin" (blush + wrinkles applied) or "plain"
    blush_color, blush_strength, wrinkle_depth, wrinkle_bump (cm), wrinkle_map
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from facer.errors import FormatError, ShapeError, shape_error
from facer.cachedir import cache_file, load_array, save_array

__all__ = [
    "Material",
    "DEFAULT_MATERIALS",
    "SKIN_PARTS",
    "material_for",
    "parse_color",
    "SkinLUT",
    "VertexBlush",
    "build_skin_lut",
    "lab_to_srgb8",
    "rasterize_uv",
    "bake_uv",
    "load_wrinkle_map",
]

#: Part names shaded as skin (blush and wrinkles apply) unless the material says otherwise.
SKIN_PARTS = frozenset({"skin", "face", "head", "lips", "ears", "neck", "body", "eyelids"})

# Skin: a light-medium tone, CIELAB about (67, 15, 21). Vascular red: oxygenated blood seen
# through the epidermis, CIELAB about (42, 53, 32).
SKIN_RGB = (0.80, 0.60, 0.50)
SKIN_WRAP = 0.35
BLUSH_RGB = (0.72, 0.20, 0.20)


@dataclasses.dataclass(frozen=True)
class Material:
    """How one mesh part is lit and coloured (Phong; colours in display sRGB 0..1)."""

    color: tuple[float, float, float] = (0.7, 0.7, 0.7)
    ambient: float = 0.12
    diffuse: float = 0.85
    specular: float = 0.2
    specular_power: float = 20.0
    opacity: float = 1.0
    wrap: float = 0.0
    strands: float = 0.0
    glint_only: bool = False
    skin: bool = False
    blush_color: tuple[float, float, float] = BLUSH_RGB
    blush_strength: float = 0.6
    wrinkle_depth: float = 0.4
    wrinkle_bump: float = 0.14
    wrinkle_map: object = None


#: Defaults per part name. Eyes have a glossy cornea (high specular); the mouth interior is dark.
DEFAULT_MATERIALS: dict[str, Material] = {
    "skin": Material(SKIN_RGB, specular=0.14, specular_power=18.0, wrap=SKIN_WRAP, skin=True),
    "lips": Material((0.74, 0.42, 0.40), specular=0.25, specular_power=30.0, wrap=SKIN_WRAP,
                     skin=True),
    "sclera": Material((0.93, 0.91, 0.88), ambient=0.2, specular=0.6, specular_power=80.0),
    "iris": Material((0.33, 0.22, 0.13), specular=0.7, specular_power=90.0),
    "pupil": Material((0.02, 0.02, 0.02), specular=0.8, specular_power=100.0),
    # clear: only the key light's glint on it shows, the eye's moist highlight
    "cornea": Material((1.0, 1.0, 1.0), ambient=0.0, diffuse=0.0, specular=1.0,
                       specular_power=160.0, glint_only=True),
    "teeth": Material((0.92, 0.89, 0.80), ambient=0.15, specular=0.35, specular_power=40.0),
    "gums": Material((0.78, 0.38, 0.38), specular=0.3, specular_power=30.0),
    "tongue": Material((0.72, 0.34, 0.34), specular=0.3, specular_power=30.0),
    "mouth": Material((0.30, 0.07, 0.07), ambient=0.05, specular=0.15, specular_power=20.0),
    # the eye's socket, seen at the fissure's corners past the eyeball: conjunctiva in shadow
    "socket": Material((0.24, 0.13, 0.12), ambient=0.05, specular=0.1, specular_power=20.0),
    "brows": Material((0.20, 0.14, 0.10), specular=0.06, specular_power=8.0, wrap=0.2),
    "eyelashes": Material((0.08, 0.06, 0.05), specular=0.05),
    # short brown hair: matte, a broad soft sheen, light wrapping through its tips
    "hair": Material((0.19, 0.13, 0.09), ambient=0.1, specular=0.12, specular_power=6.0,
                     wrap=0.3, strands=0.35),
}
for _name in SKIN_PARTS - DEFAULT_MATERIALS.keys():
    DEFAULT_MATERIALS[_name] = DEFAULT_MATERIALS["skin"]
_PLAIN = Material()


def parse_color(value: object, where: str) -> tuple[float, float, float]:
    """A colour given as (r, g, b) in 0..1, (r, g, b) in 0..255 or '#rrggbb' -> sRGB 0..1."""
    if isinstance(value, str):
        text = value.strip().lstrip("#")
        if len(text) == 6:
            try:
                return tuple(int(text[i:i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore
            except ValueError:
                pass
        raise FormatError(f"expected a colour '#rrggbb', got {value!r}", where)
    arr = np.asarray(value, dtype=float).ravel()
    if arr.shape not in ((3,), (4,)) or not np.all(np.isfinite(arr)) or arr.min() < 0:
        raise FormatError(f"expected a colour (r, g, b) in 0..1 or 0..255, got {value!r}", where)
    arr = arr[:3]
    if arr.max() > 1.0:
        if arr.max() > 255.0:
            raise FormatError(f"expected colour components up to 255, got {value!r}", where)
        arr = arr / 255.0
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _unit(value: object, key: str, where: str, hi: float = 1.0) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise FormatError(f"{key}: expected a number, got {value!r}", where) from None
    if not (0.0 <= x <= hi):
        raise FormatError(f"{key}: expected a number in 0..{hi:g}, got {value!r}", where)
    return x


def material_for(part: str, given: Mapping[str, object] | None = None) -> Material:
    """The material of mesh part ``part``: defaults by name, overridden by ``given`` keys."""
    base = DEFAULT_MATERIALS.get(part, DEFAULT_MATERIALS["skin"] if part in SKIN_PARTS else _PLAIN)
    if not given:
        return base
    where = f"material {part!r}"
    kw: dict[str, object] = {}
    for key in ("color", "colour"):
        if key in given:
            kw["color"] = parse_color(given[key], where)
    for key in ("ambient", "diffuse", "specular", "opacity", "wrap", "strands",
                "blush_strength", "wrinkle_depth"):
        if key in given:
            kw[key] = _unit(given[key], key, where)
    if "wrinkle_bump" in given:
        kw["wrinkle_bump"] = _unit(given["wrinkle_bump"], "wrinkle_bump", where, hi=1.0)
    if "roughness" in given:
        r = max(_unit(given["roughness"], "roughness", where), 0.02)
        kw["specular_power"] = float(min(2.0 / r**2 - 2.0, 200.0))
    if "specular_power" in given:
        kw["specular_power"] = _unit(given["specular_power"], "specular_power", where, hi=1000.0)
    if "blush_color" in given:
        kw["blush_color"] = parse_color(given["blush_color"], where)
    if "shading" in given:
        shading = given["shading"]
        if shading not in ("skin", "plain"):
            raise FormatError(f"shading: expected 'skin' or 'plain', got {shading!r}", where)
        kw["skin"] = shading == "skin"
    if "glint_only" in given:
        if not isinstance(given["glint_only"], bool):
            raise FormatError(f"glint_only: expected true or false, got {given['glint_only']!r}",
                              where)
        kw["glint_only"] = given["glint_only"]
    if "wrinkle_map" in given:
        kw["wrinkle_map"] = given["wrinkle_map"]
    return dataclasses.replace(base, **kw)


# --------------------------------------------------------------------------------------------
# Skin colour look-up table (colour-science once, numpy per frame)


@dataclasses.dataclass(frozen=True)
class SkinLUT:
    """sRGB colours for blush levels x darkening levels: ``table (L, D, 3) uint8``.

    ``table[i, j]`` is the skin at blush ``i / (L-1)`` with CIELAB lightness scaled by
    ``1 - dark_max · j / (D-1)``.
    """

    table: np.ndarray
    dark_max: float

    @property
    def levels(self) -> int:
        return self.table.shape[0]

    def colors(self, blush: np.ndarray, dark: np.ndarray | None = None,
               out: np.ndarray | None = None) -> np.ndarray:
        """Per-vertex colours. ``blush (n,)`` 0..1, ``dark (n,)`` 0..1 (fraction of dark_max).

        Returns ``(n, 3) uint8`` (written into ``out`` when given).
        """
        L, D = self.table.shape[:2]
        i = np.multiply(blush, L - 1, dtype=np.float32)
        np.clip(i, 0, L - 1, out=i)
        idx = (i + 0.5).astype(np.intp)
        if dark is not None and D > 1:
            j = np.multiply(dark, D - 1, dtype=np.float32)
            np.clip(j, 0, D - 1, out=j)
            idx *= D
            idx += (j + 0.5).astype(np.intp)
        else:
            idx *= D
        flat = self.table.reshape(L * D, 3)
        return np.take(flat, idx, axis=0, out=out)


@functools.lru_cache(maxsize=64)
def build_skin_lut(base: tuple[float, float, float], red: tuple[float, float, float],
                   strength: float, levels: int = 256, dark_levels: int = 1,
                   dark_max: float = 0.0) -> SkinLUT:
    """Blend ``base`` toward ``red`` (sRGB 0..1) in CIELAB; darken in L*.

    Built with colour-science once per set of arguments: cached in this process and on disk
    (``$FACER_CACHE_DIR`` or ``~/.cache/facer``), since importing colour-science costs 1-3 s.
    """
    key = (tuple(round(float(x), 6) for x in base), tuple(round(float(x), 6) for x in red),
           round(float(strength), 6), int(levels), int(dark_levels), round(float(dark_max), 6))
    path = cache_file("skin-lut", hashlib.sha1(repr((_LUT_FORMAT, key)).encode()), 16)
    table = load_array(path, (levels, dark_levels, 3), np.uint8)
    if table is not None:
        return SkinLUT(table, float(dark_max))
    import colour  # lazily: importing colour-science takes 1-3 s

    lab0 = colour.XYZ_to_Lab(colour.sRGB_to_XYZ(np.asarray(base, float)))
    lab1 = colour.XYZ_to_Lab(colour.sRGB_to_XYZ(np.asarray(red, float)))
    t = strength * np.linspace(0.0, 1.0, levels)[:, None, None]             # (L, 1, 1)
    lab = (1.0 - t) * lab0 + t * lab1                                      # (L, 1, 3)
    lab = np.repeat(lab, dark_levels, axis=1)                              # (L, D, 3)
    if dark_levels > 1:
        lab[..., 0] *= 1.0 - dark_max * np.linspace(0.0, 1.0, dark_levels)[None, :]
    rgb = colour.XYZ_to_sRGB(colour.Lab_to_XYZ(lab))
    table = np.clip(np.round(rgb * 255.0), 0, 255).astype(np.uint8)
    save_array(path, table)
    return SkinLUT(table, float(dark_max))


_LUT_FORMAT = 1


class VertexBlush:
    """Blush for per-vertex base colours: the CIELAB blend of :class:`SkinLUT`, per vertex.

    ``base (n, 3)`` sRGB 0..1 per vertex. colour-science converts the bases and the red to
    CIELAB once; each frame blends in CIELAB and converts back with the sRGB formulas in numpy
    (D65; ~2 ms for 50k vertices), since a table cannot be indexed by an arbitrary colour.
    """

    def __init__(self, base: np.ndarray, red: tuple[float, float, float], strength: float,
                 dark_max: float = 0.0) -> None:
        import colour  # lazily

        base = np.asarray(base, dtype=np.float64)
        self.lab0 = colour.XYZ_to_Lab(colour.sRGB_to_XYZ(base)).astype(np.float32)
        lab1 = colour.XYZ_to_Lab(colour.sRGB_to_XYZ(np.asarray(red, float)))
        self.step = (strength * (lab1 - self.lab0)).astype(np.float32)        # (n, 3)
        self.dark_max = float(dark_max)

    def colors(self, blush: np.ndarray, dark: np.ndarray | None = None,
               out: np.ndarray | None = None) -> np.ndarray:
        """``(n, 3) uint8`` for ``blush (n,)`` (and ``dark (n,)``), both clamped to 0..1."""
        b = np.clip(np.asarray(blush, np.float32), 0.0, 1.0)[:, None]
        lab = self.lab0 + b * self.step
        if dark is not None and self.dark_max:
            lab[:, 0] *= 1.0 - self.dark_max * np.clip(np.asarray(dark, np.float32), 0, 1)
        rgb = lab_to_srgb8(lab)
        if out is None:
            return rgb
        out[...] = rgb
        return out


def lab_to_srgb8(lab: np.ndarray) -> np.ndarray:
    """CIELAB (D65) ``(..., 3)`` -> sRGB ``uint8``: the CIE and IEC 61966-2-1 formulas."""
    L, a, b = lab[..., 0], lab[..., 1], lab[..., 2]
    fy = (L + 16.0) / 116.0
    f = np.stack([fy + a / 500.0, fy, fy - b / 200.0], axis=-1)
    e = 6.0 / 29.0
    xyz = np.where(f > e, f**3, 3 * e * e * (f - 4.0 / 29.0))
    xyz *= np.array([0.95047, 1.0, 1.08883], np.float32)
    M = np.array([[3.2404542, -1.5371385, -0.4985314],
                  [-0.9692660, 1.8760108, 0.0415560],
                  [0.0556434, -0.2040259, 1.0572252]], np.float32)
    rgb = np.clip(xyz @ M.T, 0.0, 1.0)
    srgb = np.where(rgb <= 0.0031308, 12.92 * rgb, 1.055 * np.power(rgb, 1 / 2.4) - 0.055)
    return np.clip(np.round(srgb * 255.0), 0, 255).astype(np.uint8)


# --------------------------------------------------------------------------------------------
# Maps in UV space


def rasterize_uv(uv: np.ndarray, triangles: np.ndarray, size: int,
                 points: np.ndarray | None = None,
                 budget: int = 1 << 22) -> tuple[np.ndarray, np.ndarray]:
    """Which triangle covers each texel centre of a ``size x size`` map, and where.

    ``uv (n, 2)`` in 0..1 (v up; texel ``[y, x]`` has centre ``((x+.5)/S, (y+.5)/S)``),
    ``triangles (m, 3)``. Returns ``tri (S, S) int`` (-1 where no triangle) and
    ``bary (S, S, 3) float32``. Overlapping triangles: the later one wins.

    With ``points (n, 3)``, triangles with an edge stretched in UV far beyond the mesh's typical
    stretch (``|uv edge| / |3-D edge|`` above 10x the median edge's) are skipped: they are
    wrap-around seams (a UV sphere without a duplicated seam column), not texture area.
    """
    S = int(size)
    uv = np.asarray(uv, dtype=np.float64)
    tris = np.asarray(triangles, dtype=np.intp)
    tri_of = np.full(S * S, -1, dtype=np.int64)
    bary = np.zeros((S * S, 3), dtype=np.float32)
    a, b, c = (uv[tris[:, k]] * S - 0.5 for k in range(3))                 # texel units
    lo = np.floor(np.minimum(np.minimum(a, b), c)).astype(np.int64) + 1
    hi = np.floor(np.maximum(np.maximum(a, b), c)).astype(np.int64)
    lo = np.clip(lo, 0, S - 1)
    hi = np.clip(hi, -1, S - 1)
    wx = np.maximum(hi[:, 0] - lo[:, 0] + 1, 0)
    wy = np.maximum(hi[:, 1] - lo[:, 1] + 1, 0)
    count = wx * wy
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    ok = (count > 0) & (np.abs(det) > 1e-12)
    if points is not None and len(tris):
        P = np.asarray(points, dtype=np.float64)
        stretch = np.zeros((len(tris), 3))
        for k in range(3):
            i, j = tris[:, k], tris[:, (k + 1) % 3]
            duv = np.linalg.norm(uv[i] - uv[j], axis=1)
            dp = np.linalg.norm(P[i] - P[j], axis=1)
            stretch[:, k] = np.where(dp > 0, duv / np.maximum(dp, 1e-30), np.where(duv > 0,
                                                                                  np.inf, 0.0))
        finite = stretch[np.isfinite(stretch) & (stretch > 0)]
        if len(finite):
            ok &= stretch.max(axis=1) <= 10.0 * np.median(finite)
    ends = np.cumsum(count * ok)
    start = 0
    while start < len(tris):
        # a batch of triangles whose candidate texels fit the budget
        base = ends[start - 1] if start else 0
        stop = int(np.searchsorted(ends, base + budget, side="right"))
        stop = max(stop, start + 1)
        sel = np.arange(start, min(stop, len(tris)))
        sel = sel[ok[sel]]
        start = stop
        if not len(sel):
            continue
        reps = count[sel]
        t = np.repeat(sel, reps)
        k = np.arange(len(t)) - np.repeat(np.cumsum(reps) - reps, reps)
        x = lo[t, 0] + k % wx[t]
        y = lo[t, 1] + k // wx[t]
        px = x - a[t, 0]
        py = y - a[t, 1]
        l1 = (px * (c[t, 1] - a[t, 1]) - py * (c[t, 0] - a[t, 0])) / det[t]
        l2 = (py * (b[t, 0] - a[t, 0]) - px * (b[t, 1] - a[t, 1])) / det[t]
        l0 = 1.0 - l1 - l2
        eps = -1e-6
        inside = (l0 >= eps) & (l1 >= eps) & (l2 >= eps)
        cell = (y * S + x)[inside]
        tri_of[cell] = t[inside]
        bary[cell] = np.stack([l0, l1, l2], axis=1)[inside]
    return tri_of.reshape(S, S), bary.reshape(S, S, 3)


def bake_uv(values: np.ndarray, uv: np.ndarray, triangles: np.ndarray, size: int,
            dilate: int = 4) -> np.ndarray:
    """Bake per-vertex ``values (n, ...)`` into a ``(S, S, ...)`` map in UV space.

    Each texel interpolates its triangle's vertex values barycentrically; texels no triangle
    covers take the nearest covered texel within ``dilate`` texels (so filtering and mipmaps do
    not bleed background into UV seams), else 0.
    """
    from scipy import ndimage

    values = np.asarray(values)
    tri, bary = rasterize_uv(uv, triangles, size)
    tris = np.asarray(triangles, dtype=np.intp)
    empty = tri < 0
    safe = np.where(empty, 0, tri)
    corner = values[tris[safe]]                                            # (S, S, 3, ...)
    w = bary.reshape(bary.shape + (1,) * (values.ndim - 1))
    out = (corner * w).sum(axis=2).astype(np.float32)
    if empty.all():
        return np.zeros_like(out)
    if dilate and empty.any():
        dist, (iy, ix) = ndimage.distance_transform_edt(empty, return_indices=True)
        near = empty & (dist <= dilate)
        out[near] = out[iy[near], ix[near]]
        out[empty & ~near] = 0
    else:
        out[empty] = 0
    return out


def load_wrinkle_map(value: object, where: str) -> np.ndarray:
    """A crease map given by a material: a greyscale image path or an (S, S) array, 0..1.

    Images are stored top row first; the map is returned with row 0 at v = 0 (VTK's order).
    """
    if isinstance(value, (str, Path)):
        import imageio.v3 as iio

        try:
            img = np.asarray(iio.imread(value))
        except (OSError, ValueError) as err:
            raise FormatError(f"wrinkle_map: cannot read image {str(value)!r}: {err}", where) \
                from None
        if img.ndim == 3:
            img = img[..., :3].mean(axis=2)
        scale = 65535.0 if img.dtype == np.uint16 else (255.0 if img.dtype == np.uint8 else 1.0)
        return np.ascontiguousarray(img[::-1] / scale, dtype=np.float32)
    arr = np.asarray(value, dtype=np.float32)
    if arr.ndim != 2 or arr.shape[0] < 2 or arr.shape[1] < 2:
        raise shape_error(f"{where}: wrinkle_map", "an (S, S) array in 0..1", arr.shape)
    if not np.all(np.isfinite(arr)) or arr.min() < 0 or arr.max() > 1:
        raise ShapeError(f"{where}: wrinkle_map: expected values in 0..1, got "
                         f"{float(np.nanmin(arr)):.3g}..{float(np.nanmax(arr)):.3g}")
    return arr
