"""Part-id masks: which mesh part each pixel of a :class:`~facer.render.scene.Scene` shows.

    masks = PartMasks(scene)                  # shares the scene's camera
    ids, depth = masks.render(frame)          # (H, W) uint8 part ids, (H, W) float32 depth
    png = mask_png(ids)                       # a paletted PNG: pixel value = part id

The mask is drawn by its own offscreen renderer of the scene's size (no anti-aliasing, no
lighting, no blending) under the scene's own ``vtkCamera``: every opaque triangle carries its
part's id as its red channel (uint8 colours pass through unchanged), so the pixels are the ids;
a pixel with green or blue would be a blended one, and is an error. Like the scene, closed
parts are drawn with back faces culled away from their open edges. The PNG written
(:func:`mask_png`) gives each id its colour of :data:`PALETTE`. Parts drawn with
opacity below 0.5, and clear parts that only carry a highlight (the built-in face's corneas,
material ``glint_only``), are left out: what shows through them is what the mask names.

Part ids. The documented parts have fixed ids (:data:`PART_IDS`): 0 background, 1 skin,
2 brows, 3 sclera, 4 iris, 5 pupil, 6 lips, 7 teeth, 8 tongue, 9 mouth interior (part
``mouth``), 10 hair, 11 ears, 12 neck, 13 eyelashes, 14 gums, 15 socket (the eye's socket,
seen at the fissure's corners past the eyeball). Any other part name gets an id
in 64..255 from a CRC-32 of its name (:func:`part_id`; collisions within one face move on to
the next free id in name order), so the same name maps to the same id on every face and run.
Triangles in no part are skin. ``depth`` is the window depth 0..1 (1: background), used to
tell whether a point is hidden (:meth:`PartMasks.visible`).

Ids in the picture's own pass. A scene made with ``Scene(..., ids=True)`` draws the ids in
the alpha channel of the picture it renders (``Scene.part_ids()`` after ``render``): each
opaque part's fragments carry its id as their alpha (they are drawn without blending), the
cornea's glints and the backdrop do not write alpha (what is beneath keeps its id; the
background is 0). What that costs is the ids' reduction (~1 ms at 256x256 under SSAA), where a
second pass draws every triangle again (11-13 ms). Under SSAA each pixel takes the id most of
its four samples show (:func:`reduce_ids`). It needs a scene without FXAA (a post pass over
the picture) and without translucent parts (VTK composites them over the picture in a pass of
its own): :func:`ids_problem` says why a scene cannot, and :class:`PartMasks` serves there.
"""

from __future__ import annotations

import io
import zlib
from collections.abc import Mapping, Sequence

import numpy as np

from facer.errors import RenderError, ShapeError

__all__ = ["PART_IDS", "PALETTE", "part_id", "part_ids", "PartMasks", "visible", "mask_png",
           "read_mask_png", "ids_problem", "reduce_ids", "OPAQUE_BELOW"]

#: Parts drawn with opacity below this are left out of masks: what shows through them is
#: what the mask names.
OPAQUE_BELOW = 0.5

#: Fixed ids of the documented part names ("mouth" is the mouth interior).
PART_IDS: dict[str, int] = {
    "background": 0, "skin": 1, "brows": 2, "sclera": 3, "iris": 4, "pupil": 5, "lips": 6,
    "teeth": 7, "tongue": 8, "mouth": 9, "hair": 10, "ears": 11, "neck": 12, "eyelashes": 13,
    "gums": 14, "socket": 15,
}
_FIXED_COLOURS = {
    0: (0, 0, 0), 1: (224, 172, 140), 2: (90, 56, 30), 3: (240, 240, 240), 4: (40, 120, 200),
    5: (10, 10, 60), 6: (200, 40, 60), 7: (255, 255, 160), 8: (240, 110, 170),
    9: (100, 0, 40), 10: (140, 90, 20), 11: (250, 140, 60), 12: (170, 120, 220),
    13: (40, 200, 120), 14: (255, 60, 200), 15: (120, 60, 50),
}
UNKNOWN_IDS = (64, 256)  # ids of parts with other names: [64, 256)


def _palette() -> np.ndarray:
    """(256, 3) uint8: the fixed colours, then distinct colours for the other ids."""
    pal = np.zeros((256, 3), np.uint8)
    for i in range(256):
        if i in _FIXED_COLOURS:
            pal[i] = _FIXED_COLOURS[i]
        else:  # a bit-reversed spread over the RGB cube: neighbours in id look unlike
            r = int(f"{i:08b}"[::-1], 2)
            pal[i] = ((r * 37) % 256, (i * 91 + 40) % 256, (r * 173 + i * 29) % 256)
    if len({tuple(c) for c in pal}) != 256:  # the decoder needs distinct colours
        raise RuntimeError("mask palette: colours are not distinct")
    return pal


#: Part id -> sRGB colour (the PNG palette of the masks), (256, 3) uint8.
PALETTE: np.ndarray = _palette()


def part_id(name: str) -> int:
    """The id of a part name: fixed for the documented names, else 64 + CRC-32 mod 192."""
    if name in PART_IDS:
        return PART_IDS[name]
    lo, hi = UNKNOWN_IDS
    return lo + zlib.crc32(name.encode("utf-8")) % (hi - lo)


def part_ids(names: Sequence[str]) -> dict[str, int]:
    """Ids for a face's part names, distinct: fixed ones first, the others by :func:`part_id`
    in name order, moving past ids already taken."""
    out = {n: PART_IDS[n] for n in names if n in PART_IDS}
    taken = set(out.values()) | {0}
    lo, hi = UNKNOWN_IDS
    for n in sorted(set(names) - set(out)):
        k = part_id(n)
        for _ in range(hi - lo):
            if k not in taken:
                break
            k = lo + (k - lo + 1) % (hi - lo)
        else:
            raise ShapeError(f"mask: more than {hi - lo} part names without a fixed id")
        out[n] = k
        taken.add(k)
    return out


def ids_problem(character, aa: str) -> str | None:
    """Why a scene of ``character`` (a Character or a Mesh) with anti-aliasing ``aa`` cannot
    draw part ids in its picture's pass, or None when it can (see the module docstring)."""
    from facer.render import shading
    from facer.render.look import material_morph

    if aa == "fxaa":
        return "FXAA is a post pass over the picture (its alpha is not the ids)"
    mesh = getattr(character, "mesh", character)
    materials = getattr(mesh, "materials", None) or {}
    _, targets = material_morph(character, mesh)
    blended = []
    for name in dict.fromkeys([*(getattr(mesh, "parts", None) or {}), "skin"]):
        mat = shading.material_for(name, materials.get(name))
        if mat.glint_only:
            continue
        opacities = [mat.opacity] + ([targets[name].opacity] if name in targets else [])
        if min(opacities) < 1.0:
            blended.append(name)
    if blended:
        return (f"translucent parts ({', '.join(blended)}): VTK draws them in a pass of its "
                "own (order-independent transparency) and composites that over the picture")
    return None


def reduce_ids(ids: np.ndarray, s: int) -> np.ndarray:
    """``(H, W) uint8`` ids of a picture supersampled ``s`` x ``s`` (``ids (H s, W s)``, row 0
    at the top): per pixel, the id most of its samples show (2 x 2: one that two or more
    show, the first sample's first; four different ids: the first sample's)."""
    if s == 1:
        return np.ascontiguousarray(ids)
    h, w = ids.shape
    if s != 2 or h % 2 or w % 2:
        raise ShapeError(f"part ids: expected 2x2 supersampling of an even-sized picture, got "
                         f"s={s} and {ids.shape}")
    a, b = ids[0::2, 0::2], ids[0::2, 1::2]
    c, d = ids[1::2, 0::2], ids[1::2, 1::2]
    out = a.copy()
    mixed = np.flatnonzero(((a != b) | (a != c) | (a != d)).ravel())  # pixels on part edges
    if len(mixed):
        a, b, c, d = (x.ravel()[mixed] for x in (a, b, c, d))
        pick = np.where(c == d, c, a)
        pick = np.where((b == c) | (b == d), b, pick)
        out.ravel()[mixed] = np.where((a == b) | (a == c) | (a == d), a, pick)
    return out


class PartMasks:
    """An id renderer sharing a scene's camera and size; see the module docstring.

    ``opaque_below`` : parts whose material opacity is below it are left out.
    """

    def __init__(self, scene, opaque_below: float = OPAQUE_BELOW) -> None:
        import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (OpenGL factories)
        from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
        from vtkmodules.vtkCommonCore import vtkFloatArray, vtkPoints, vtkUnsignedCharArray
        from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
        from vtkmodules.vtkRenderingCore import (vtkActor, vtkPolyDataMapper, vtkRenderer,
                                                 vtkRenderWindow)

        from facer.render import shading
        from facer.render.topology import (OPEN_EDGE_RINGS, against_normals, cullable,
                                           near_open_edges)
        from facer.render.vtkutil import id_array_type

        mesh = scene.mesh
        self.size = scene.size
        self.n_points = scene.n_points
        m = len(mesh.triangles)
        given = dict(getattr(mesh, "parts", None) or {})
        materials = getattr(mesh, "materials", None) or {}
        self.ids = part_ids(list(given) + ["skin"])
        tri_id = np.full(m, self.ids["skin"], np.uint8)  # triangles in no part: skin
        keep = np.ones(m, bool)
        for name, index in given.items():
            index = np.asarray(index, np.int64).ravel()
            tri_id[index] = self.ids[name]
            material = shading.material_for(name, materials.get(name))
            if material.opacity < opaque_below or material.glint_only:
                keep[index] = False
        all_tris = np.array(mesh.triangles, dtype=np.int64)  # a copy: rewound below
        points = np.asarray(mesh.points, np.float32)
        normals = np.asarray(mesh.normals, np.float32)
        # like the scene: closed, consistently wound parts are drawn with back faces culled
        # away from their open edges (half the rasteriser's work on a head seen from outside)
        groups: dict[bool, list[np.ndarray]] = {True: [], False: []}
        for pid in np.unique(tri_id[keep]):
            index = np.flatnonzero(keep & (tri_id == pid))
            tris = all_tris[index]
            flip = against_normals(tris, points, normals)
            tris = tris.copy()
            tris[flip] = tris[flip][:, [0, 2, 1]]
            if cullable(tris, points, normals):
                near = near_open_edges(tris, OPEN_EDGE_RINGS)
                groups[True].append(index[~near])
                groups[False].append(index[near])
                all_tris[index] = tris
            else:
                groups[False].append(index)
                all_tris[index] = tris

        poly_points = numpy_to_vtk(points, deep=True)
        self._points = vtk_to_numpy(poly_points).reshape(-1, 3)
        self._pts_arr = poly_points
        vpts = vtkPoints()
        vpts.SetData(poly_points)
        actors = []
        for cull, parts in groups.items():
            index = np.concatenate(parts) if parts else np.zeros(0, np.int64)
            if not len(index):
                continue
            poly = vtkPolyData()
            poly.SetPoints(vpts)
            cells = vtkCellArray()
            cells.SetData(3, numpy_to_vtk(all_tris[index].ravel(), deep=True,
                                          array_type=id_array_type()))
            poly.SetPolys(cells)
            # the id itself is the red channel (uint8 through the pipeline unchanged)
            rgb = np.zeros((len(index), 3), np.uint8)
            rgb[:, 0] = tri_id[index]
            col = numpy_to_vtk(rgb, deep=True)
            col.SetName("part")
            poly.GetCellData().SetScalars(col)
            mapper = vtkPolyDataMapper()
            mapper.SetInputData(poly)
            mapper.ScalarVisibilityOn()
            mapper.SetColorModeToDirectScalars()
            mapper.SetScalarModeToUseCellData()
            # points near the origin need no per-frame shift and scale of the VBO (the scene's
            # rule): VTK would recompute their range on every upload
            extent = float(np.ptp(points, axis=0).max()) if len(points) else 0.0
            if not len(points) or float(np.abs(points).max()) <= 16.0 * extent:
                mapper.SetVBOShiftScaleMethod(vtkPolyDataMapper.DISABLE_SHIFT_SCALE)
            actor = vtkActor()
            actor.SetMapper(mapper)
            actor.GetProperty().LightingOff()
            if cull:
                actor.GetProperty().BackfaceCullingOn()
            actors.append(actor)
        self._ren = ren = vtkRenderer()
        ren.SetBackground(0.0, 0.0, 0.0)  # id 0
        ren.AutomaticLightCreationOff()
        ren.GetCullers().RemoveAllItems()
        ren.SetActiveCamera(scene.vtk_camera)
        for actor in actors:
            ren.AddActor(actor)
        self._camera = scene.vtk_camera
        self._win = win = vtkRenderWindow()
        win.SetOffScreenRendering(1)
        win.SetMultiSamples(0)
        win.SetAlphaBitPlanes(0)
        win.SetSize(*self.size)
        win.AddRenderer(ren)
        self._pixels = vtkUnsignedCharArray()
        self._depth = vtkFloatArray()

    def render(self, frame=None, i: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Frame ``i``'s part ids ``(H, W) uint8`` and window depth ``(H, W) float32``
        (row 0 at the top, like the scene's images)."""
        from vtkmodules.util.numpy_support import vtk_to_numpy

        if self._win is None:
            raise RenderError("these masks were closed")
        if frame is not None:
            P = np.asarray(frame.points[i])
            if P.shape != (self.n_points, 3):
                raise ShapeError(f"frame points: expected shape ({self.n_points}, 3), got "
                                 f"{P.shape}")
            self._points[:] = P
            self._pts_arr.Modified()
        self._win.Render()
        W, H = self.size
        if not self._win.GetPixelData(0, 0, W - 1, H - 1, 0, self._pixels, 0):
            raise RenderError("reading the mask back from the render window failed")
        rgb = vtk_to_numpy(self._pixels).reshape(H, W, 3)[::-1]
        self._win.GetZbufferData(0, 0, W - 1, H - 1, self._depth)
        depth = vtk_to_numpy(self._depth).reshape(H, W)[::-1].astype(np.float32)
        if rgb[..., 1:].any():
            raise RenderError(f"mask: {int(rgb[..., 1:].any(axis=2).sum())} pixels are not "
                              "part ids (the renderer blended or dithered them)")
        ids = rgb[..., 0].copy()
        return ids, depth

    def visible(self, points: np.ndarray, depth: np.ndarray, tol: float = 0.25) -> np.ndarray:
        """:func:`visible` under this renderer's camera and size."""
        return visible(self._camera, self.size, points, depth, tol)

    def close(self) -> None:
        if self._win is not None:
            self._win.Finalize()
            self._win = None

    def __enter__(self) -> PartMasks:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def visible(camera, size, points: np.ndarray, depth: np.ndarray,
            tol: float = 0.25) -> np.ndarray:
    """``(N,) bool``: world ``points (N, 3)`` inside the image of ``size`` (W, H) seen by the
    ``vtkCamera`` ``camera`` and not hidden by a surface nearer than ``tol`` (scene units,
    along the view) in the 3x3 depth samples around them. ``depth`` is window depth with row
    0 at the top, at the image's size or a multiple of it (a supersampled scene's)."""
    W, H = size
    s = depth.shape[0] / H
    m = camera.GetCompositeProjectionTransformMatrix(W / H, -1.0, 1.0)
    M = np.array([[m.GetElement(r, c) for c in range(4)] for r in range(4)])
    P = np.asarray(points, np.float64).reshape(-1, 3)
    clip = np.c_[P, np.ones(len(P))] @ M.T
    ndc = clip[:, :3] / clip[:, 3:4]
    near, far = camera.GetClippingRange()

    def eye_distance(z_window):
        z_ndc = 2.0 * np.asarray(z_window, np.float64) - 1.0
        return 2.0 * near * far / (far + near - z_ndc * (far - near))

    own = eye_distance((ndc[:, 2] + 1.0) / 2.0)
    h, w = depth.shape
    col = (ndc[:, 0] + 1.0) / 2.0 * W      # in pixels of the image, 0 at its left edge
    row = (1.0 - ndc[:, 1]) / 2.0 * H
    inside = (col >= 0) & (col < W) & (row >= 0) & (row < H) & (np.abs(ndc[:, 2]) <= 1.0)
    out = np.zeros(len(P), bool)
    k = np.flatnonzero(inside)
    if not len(k):
        return out
    c0 = np.floor(col[k] * s).astype(np.int64)
    r0 = np.floor(row[k] * s).astype(np.int64)
    reach = max(1, int(round(s)))
    # the samples around each point (clipped to the image: a repeated edge sample is one of
    # the window's own), all points at once: (K, 2 reach + 1, 2 reach + 1)
    step = np.arange(-reach, reach + 1)
    rr = np.clip(r0[:, None, None] + step[None, :, None], 0, h - 1)
    cc = np.clip(c0[:, None, None] + step[None, None, :], 0, w - 1)
    near = eye_distance(depth[rr, cc]) >= own[k, None, None] - tol
    out[k] = near.reshape(len(k), -1).any(axis=1)
    return out


def mask_png(ids: np.ndarray) -> bytes:
    """A paletted PNG of ``ids (H, W) uint8``: pixel values are part ids, the palette is
    :data:`PALETTE`."""
    from PIL import Image

    ids = np.asarray(ids)
    if ids.ndim != 2 or ids.dtype != np.uint8:
        raise ShapeError(f"mask: expected an (H, W) uint8 array of part ids, got {ids.dtype} "
                         f"{ids.shape}")
    im = Image.fromarray(np.ascontiguousarray(ids), mode="P")
    im.putpalette(PALETTE.ravel().tolist())
    buf = io.BytesIO()
    im.save(buf, format="PNG", compress_level=6)
    return buf.getvalue()


def read_mask_png(data: bytes | str) -> np.ndarray:
    """The part ids ``(H, W) uint8`` of a mask PNG (bytes or a path)."""
    from PIL import Image

    src = io.BytesIO(data) if isinstance(data, (bytes, bytearray)) else data
    with Image.open(src) as im:
        if im.mode != "P":
            raise ShapeError(f"mask: expected a paletted PNG, got mode {im.mode}")
        return np.asarray(im).copy()


def id_names(ids: Mapping[str, int]) -> dict[int, str]:
    """Inverse of a part -> id map (with 0 -> background)."""
    return {0: "background", **{v: k for k, v in ids.items()}}
