"""An offscreen VTK scene made once per character and updated in place per frame.

    scene = Scene(character, camera="three-quarter", size=(640, 480))
    image = scene.render(frame)            # (H, W, 3) uint8, frame[0]
    for image in scene.render_frames(frames): ...

The scene drives VTK (the library under pyvista) directly: one render window, renderer and
actor per part, made once; pyvista's Plotter would add MSAA by default, re-render on every
screenshot and read pixels through an image filter.

Per frame the scene copies the frame's points and the rig's blended normals into the VTK arrays
of each part (one ``np.take`` each from one contiguous float32 frame; VTK never recomputes
normals), recolours skin vertices through the blush look-up table and sets lights, camera and
colours from the frame's render DOFs (:mod:`facer.render.look`), uploads the wrinkle channel
as a vertex attribute, marks just those arrays modified, renders, and reads the pixels
straight from the render window (no ``vtkWindowToImageFilter``, no re-render). Per frame
all of that costs ~1.4 ms of the main thread (numpy and the uploads); the rest is drawing.

Each mesh part (skin, sclera, iris, pupil, teeth, mouth ...) is its own actor with its own
:class:`~facer.render.shading.Material` and GLSL passes (:mod:`facer.render.shaders`: the
three-point lighting, the crease map, hair strands); triangles in no part are drawn as skin.

The camera is a preset or (azimuth, elevation) (:func:`facer.render.options.parse_camera`),
framed once from the bind-pose points (:mod:`facer.render.framing`), so it stays still
through a clip.

What a frame costs on a software rasteriser (Mesa llvmpipe, 2 cores) is fragments, so the
scene spends them carefully (CPU ms per 640x480 frame of the built-in face, measured in one
run, A/B interleaved): parts whose winding agrees with their normals are drawn with back
faces culled, except within a few rings of their open edges (eye and mouth slits, where the
inside shows; :mod:`facer.render.topology`) — 108 -> 92; the crease map is sampled
trilinearly without VTK's default 4x anisotropic filtering — 110 -> 65; skin the wrinkle
channel never reaches gets a shader without the crease lookup; opaque parts are drawn without
GL blending, VTK's frustum culler (which recomputed every part's bounds from its cells per
frame) and per-frame VBO shift and scale are off — 62 -> 56; the background gradient is drawn
last, behind the head (:func:`facer.render.backdrop.install_backdrop`) — 52 -> 49. Measured and
left as they are: per-vertex lighting of the skin would save ~4 ms but moves highlights by up
to 28 levels; culling the skin's back faces near the slits saves ~3 ms but loses the insides
seen through them; the skin colours' look-up and upload cost ~0.5 ms.

Anti-aliasing (``aa``), same measure (quieter machine): none ~41 ms, FXAA (a post pass) +24 ms
(+58 %), SSAA (2x2 supersampling, box-filtered down with PIL) +135 %; pyvista's default MSAA
costs 3-4x.
``"none"`` is the default for video (real time is the goal there, and H.264's chroma
subsampling softens edges anyway), ``"ssaa"`` for stills, ``"fxaa"`` in between.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from facer.errors import RenderError, ShapeError, UnknownNameError
from facer.render import shading
from facer.render.framing import VIEW_ANGLE, framing_points, view_from
from facer.render.backdrop import install_backdrop
from facer.render.look import Look, colour_vertices, material_vertex_colors
from facer.render.masks import ids_problem, part_ids, reduce_ids
from facer.render.offscreen import ensure_offscreen
from facer.render.options import AA_MODES, parse_camera, parse_size
from facer.render.parts import Part, make_part
from facer.render.topology import (OPEN_EDGE_RINGS, channel_support, cullable, near_open_edges,
                                   split_parts)
from facer.render.vtkutil import ctrl_c_after_render, error_collector

__all__ = ["Scene", "BACKGROUND", "DRAW_FIRST", "render_mesh"]

BACKGROUND = ((0.10, 0.11, 0.13), (0.30, 0.32, 0.36))  # bottom, top
DRAW_FIRST = ("hair", "brows")  # parts over other parts: drawn before them


class Scene:
    """A character's offscreen scene; see the module docstring.

    Parameters
    ----------
    character : a Character (its ``.mesh`` and morph channel names are used) or a Mesh.
    camera : a preset name (``front``, ``three-quarter``, ``profile``) or (azimuth, elevation).
    size : (width, height) of the images returned.
    aa : ``"none"``, ``"fxaa"`` or ``"ssaa"`` (see the module docstring).
    channel_names : the per-vertex channels frames carry; taken from the character's morph set
        when not given. ``"blush"`` and ``"wrinkle"`` are used.
    wrinkle_map_size : texels per side of the procedural crease map.
    vertex_colors : optional ``(n, 3)`` sRGB per vertex (0..1 floats or uint8), used in place
        of the materials' colours (blush still blends them toward red in CIELAB).
    ids : also draw each pixel's part id (:mod:`facer.render.masks`) in the picture's own
        pass, read with :meth:`part_ids` after :meth:`render`; a RenderError says why when
        the scene cannot (:func:`facer.render.masks.ids_problem`).
    """

    def __init__(self, character, camera: str | Sequence[float] = "front",
                 size: Sequence[int] = (640, 480), aa: str = "none",
                 channel_names: Sequence[str] | None = None,
                 background: tuple[tuple[float, float, float], ...] | None = BACKGROUND,
                 wrinkle_map_size: int = 1024,
                 vertex_colors: np.ndarray | None = None, ids: bool = False) -> None:
        if aa not in AA_MODES:
            raise UnknownNameError("anti-aliasing mode", [aa], AA_MODES)
        ensure_offscreen()
        mesh = getattr(character, "mesh", character)
        self.mesh = mesh
        self.character = character if mesh is not character else None
        self.size = parse_size(size)
        self.aa = aa
        self._ss = 2 if aa == "ssaa" else 1
        if channel_names is None:
            morphs = getattr(character, "morphs", None)
            channel_names = tuple(getattr(morphs, "channel_names", ()) or ())
        self.channel_names = tuple(channel_names)

        points = np.asarray(mesh.points, dtype=np.float32)
        triangles = np.asarray(mesh.triangles, dtype=np.int64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ShapeError(f"mesh points: expected shape (n, 3), got {points.shape}")
        if triangles.ndim != 2 or triangles.shape[1] != 3:
            raise ShapeError(f"mesh triangles: expected shape (m, 3), got {triangles.shape}")
        self.n_points = len(points)
        self._bind_points = points
        self._vertex_colors = None
        if vertex_colors is None:
            vertex_colors = material_vertex_colors(mesh)
        if vertex_colors is not None:
            vc = np.asarray(vertex_colors)
            if vc.shape != (len(points), 3):
                raise ShapeError(f"vertex_colors: expected shape ({len(points)}, 3), got "
                                 f"{vc.shape}")
            vc = vc / 255.0 if vc.dtype == np.uint8 else vc.astype(np.float64)
            if not np.all(np.isfinite(vc)) or vc.min() < 0 or vc.max() > 1:
                raise ShapeError("vertex_colors: expected sRGB values in 0..1 (or uint8)")
            self._vertex_colors = vc
        self._wrinkle_map_size = int(wrinkle_map_size)
        self._errors: list[str] = []
        self._columns_cache: dict[tuple[str, ...], dict[int, int]] = {}
        self._buffers: dict[int, np.ndarray] = {}
        self._on_vtk_error = error_collector(self._errors)
        self._backdrop = None
        self._id_of: dict[str, int] | None = None  # part name -> id, when drawing ids
        self._ids_drawn: np.ndarray | None = None  # (h, w) alpha of the last render (ids)
        if ids:
            problem = ids_problem(character, aa)
            if problem is not None:
                raise RenderError(f"this scene cannot draw part ids in its picture: {problem} "
                                  "(facer.render.masks.PartMasks draws them in a pass of their "
                                  "own)")
            self._id_of = part_ids(list(getattr(mesh, "parts", None) or {}) + ["skin"])
        # the render DOFs and the identity morph's colours (its second identity's materials)
        self._look = Look(self.character, mesh)
        self._build_vtk(mesh, points, triangles, background)
        self._framed = framing_points(self.character, self._bind_points)
        if self._ren.GetGradientBackground():
            install_backdrop(self)
        self.set_camera(camera)

    # ---------------------------------------------------------------------------------------
    # construction

    def _build_vtk(self, mesh, points, triangles, background) -> None:
        import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (OpenGL factories)
        from vtkmodules.vtkCommonCore import vtkUnsignedCharArray
        from vtkmodules.vtkRenderingCore import vtkCamera, vtkLight, vtkRenderer, vtkRenderWindow

        self._ren = ren = vtkRenderer()
        if background is None:
            ren.SetBackground(0, 0, 0)
        elif len(background) == 2:
            ren.GradientBackgroundOn()
            ren.SetBackground(*background[0])
            ren.SetBackground2(*background[1])
        else:
            ren.SetBackground(*background[0])
        ren.SetUseFXAA(self.aa == "fxaa")
        ren.SetAmbient(1.0, 1.0, 1.0)
        ren.AutomaticLightCreationOff()
        # one VTK light keeps VTK's lit shader path; the three-point lighting itself is the
        # fragment code of _install_lighting (one pass, one specular lobe)
        light = vtkLight()
        light.SetLightTypeToHeadlight()
        ren.AddLight(light)
        self._camera = vtkCamera()
        ren.SetActiveCamera(self._camera)
        # every part is always in view: VTK's frustum culler would only recompute each
        # part's bounds per frame (a walk over its cells once the points move)
        ren.GetCullers().RemoveAllItems()

        channel_index = {name: k for k, name in enumerate(self.channel_names)}
        parts = split_parts(mesh, len(triangles))
        materials = getattr(mesh, "materials", None) or {}
        uv = getattr(mesh, "uv", None)
        uv = None if uv is None else np.asarray(uv, dtype=np.float32)
        if uv is not None and uv.shape != (len(points), 2):
            raise ShapeError(f"mesh uv: expected shape ({len(points)}, 2), got {uv.shape}")
        normals = np.asarray(mesh.normals, dtype=np.float32)
        if normals.shape != points.shape:
            raise ShapeError(f"mesh normals: expected shape {points.shape}, got {normals.shape}")
        # points near the origin (against their extent) keep full precision in float32 VBOs:
        # VTK's automatic shift and scale would only recompute their range per frame
        extent = float(np.ptp(points, axis=0).max()) if len(points) else 0.0
        self._shift_scale = bool(len(points)) and float(np.abs(points).max()) > 16.0 * extent
        self._parts: list[Part] = []
        wrinkle_support = channel_support(getattr(self.character, "morphs", None), "wrinkle",
                                           len(points))
        # parts that lie over others are drawn first, so the depth test drops the fragments
        # they hide before those are shaded (the scalp under the hair)
        order = sorted(parts, key=lambda name: name not in DRAW_FIRST)
        for name in order:
            tris = triangles[parts[name]]
            mat = shading.material_for(name, materials.get(name))
            crease = None
            if mat.skin and "wrinkle" in channel_index:
                crease = self._creases(name, mat, tris, uv)
            # a closed, consistently wound surface is drawn with back faces culled, except
            # near its open edges (eye and mouth slits), where its inside can be seen
            groups = [(tris, False)]
            if cullable(tris, points, normals):
                near = near_open_edges(tris, OPEN_EDGE_RINGS)
                groups = [(tris[~near], True), (tris[near], False)]
            # triangles the wrinkle channel never reaches need no crease map: a software
            # rasteriser pays for every texture lookup, so they get the plain skin shader
            if crease is not None and uv is not None and wrinkle_support is not None:
                split = []
                for sub, cull in groups:
                    reach = wrinkle_support[sub].any(axis=1)
                    split += [(sub[reach], cull, crease), (sub[~reach], cull, None)]
            else:
                split = [(sub, cull, crease) for sub, cull in groups]
            for sub, cull, sub_crease in split:
                if len(sub):
                    part = make_part(self, name, mat, sub, points, normals, uv, sub_crease,
                                     cull, channel_index)
                    ren.AddActor(part.actor)
                    self._parts.append(part)

        self._win = win = vtkRenderWindow()
        win.SetOffScreenRendering(1)
        win.SetMultiSamples(0)
        win.SetAlphaBitPlanes(0 if self._id_of is None else 1)
        W, H = self.size
        win.SetSize(W * self._ss, H * self._ss)
        win.AddRenderer(ren)
        win.AddObserver("ErrorEvent", self._on_vtk_error)
        ren.AddObserver("ErrorEvent", self._on_vtk_error)
        self._pixels = vtkUnsignedCharArray()

    def _creases(self, name, mat, tris, uv) -> np.ndarray:
        """The crease map of a skin part: an (S, S) texture when the mesh has uv, else a
        value per mesh vertex (n,). ``tris (m_p, 3)`` in mesh vertex numbering."""
        from facer.render import creases

        n = self.n_points
        if mat.wrinkle_map is not None:
            cmap = shading.load_wrinkle_map(mat.wrinkle_map, f"material {name!r}")
            # without uv the map cannot be looked up: the channel alone darkens
            return cmap if uv is not None else np.ones(n, np.float32)
        landmarks = getattr(self.character, "landmarks", None) or {}
        if uv is None:
            frame = creases.face_frame(landmarks, self._bind_points)
            if frame is None:
                return np.ones(n, np.float32)
            out = np.zeros(n, np.float32)
            vid = np.unique(tris)
            out[vid] = creases.crease_field(frame)(self._bind_points[vid])
            return out
        cmap = creases.crease_map(landmarks, self._bind_points, uv, tris,
                                  size=self._wrinkle_map_size)
        return np.ones((2, 2), np.float32) if cmap is None else cmap

    # ---------------------------------------------------------------------------------------
    # camera

    def set_camera(self, camera: str | Sequence[float]) -> None:
        """Aim the camera: a preset name or (azimuth, elevation) degrees; framed from bounds."""
        az, el = parse_camera(camera)
        self.camera = (az, el)
        self._aim(az, el, 1.0)

    def _aim(self, az: float, el: float, scale: float) -> None:
        """Point the camera from (azimuth, elevation) degrees at ``scale`` times the framed
        distance (the camera render DOFs; :meth:`set_camera` is ``scale`` 1)."""
        self._aimed = (az, el, scale)
        view = view_from(self._framed, self.size, az, el, scale)
        self._view = view
        axis = view.position - view.focal
        self._view_axis = (axis / np.linalg.norm(axis)).astype(np.float32)
        self._clipping = view.clipping
        cam = self._camera
        cam.SetViewAngle(VIEW_ANGLE)
        cam.SetFocalPoint(*view.focal)
        cam.SetPosition(*view.position)
        cam.SetViewUp(*view.up)
        cam.SetClippingRange(*view.clipping)
        if self._backdrop is not None:
            points, poly = self._backdrop
            points[:] = view.backdrop
            poly.GetPoints().Modified()
        # the backdrop's distance along the view, as framed and as last placed
        self._behind = self._backdrop_at = float((view.position - view.backdrop[0])
                                                 @ self._view_axis)

    @property
    def aimed(self) -> tuple[float, float, float]:
        """``(azimuth, elevation, distance scale)`` the camera is aimed from now: the angles of
        :meth:`set_camera` plus the camera render DOFs of the last frame drawn."""
        return self._aimed

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel positions of world ``points (N, 3)`` in the returned images: ``(N, 2)``
        as (column, row), row 0 at the top."""
        W, H = self.size
        m = self._camera.GetCompositeProjectionTransformMatrix(W / H, -1.0, 1.0)
        M = np.array([[m.GetElement(r, c) for c in range(4)] for r in range(4)])
        P = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        clip = np.c_[P, np.ones(len(P))] @ M.T
        ndc = clip[:, :2] / clip[:, 3:4]
        col = (ndc[:, 0] + 1.0) / 2.0 * W - 0.5
        row = (1.0 - ndc[:, 1]) / 2.0 * H - 0.5
        return np.stack([col, row], axis=1)

    # ---------------------------------------------------------------------------------------
    # per frame

    def update(self, frame, i: int = 0) -> None:
        """Copy frame ``i`` (points, normals, channels) into the scene's VTK arrays, and set
        the lights, camera and colours from its render DOFs (:mod:`facer.renderdofs`; a frame
        without them renders at their defaults)."""
        aim, colours = self._look.apply(frame, i, self._parts, self.camera)
        if aim != self._aimed:
            self._aim(*aim)
        P = frame.points[i]
        N = frame.normals[i]
        if P.shape != (self.n_points, 3):
            raise ShapeError(f"frame points: expected shape ({self.n_points}, 3), got {P.shape}")
        # the parts gather rows of one contiguous float32 frame (a batch evaluated at once may
        # be laid out time-innermost, and np.take would copy a strided source once per part)
        P, N = self._contiguous(P, 0), self._contiguous(N, 1)
        self._clip_to(P)
        names = tuple(getattr(frame, "channel_names", ()) or ())
        # the scene's channel columns, looked up by name in this frame's order
        col = self._frame_columns(names) if names != self.channel_names else None
        columns: dict[int, np.ndarray] = {}  # scene channel index -> (n,) float32, this frame

        def column(k: int) -> np.ndarray:
            got = columns.get(k)
            if got is None:
                c = frame.channels[i][:, k if col is None else col[k]]
                got = columns[k] = self._contiguous(c, 2 + k)
            return got

        for p in self._parts:
            np.take(P, p.vid, axis=0, out=p.points)
            np.take(N, p.vid, axis=0, out=p.normals)
            if p.colors is not None:
                blush = (np.take(column(p.blush_col), p.vid) if p.blush_col is not None
                         else np.zeros(len(p.vid), np.float32))
                dark = None
                if p.crease is not None:
                    dark = np.take(column(p.wrinkle_col), p.vid) * p.crease
                colour_vertices(p, blush, dark, colours)
            if p.wrinkle is not None:
                np.take(column(p.wrinkle_col), p.vid, out=p.wrinkle)
            for arr in p.vtk_arrays:  # the mapper re-uploads these; topology is unchanged
                arr.Modified()

    def _clip_to(self, P: np.ndarray) -> None:
        """Keep the frame's points ``P (n, 3)`` between the clipping planes and in front of the
        backdrop: the range framed from the rest pose, widened while a pose leaves it (a head
        moved toward the camera would otherwise lose its nose to the near plane, one moved
        away would pass behind the backdrop)."""
        view, axis = self._view, self._view_axis
        eye = float(view.position @ axis)
        depth = eye - P @ axis                                   # (n,) distance along the view
        near, far = view.clipping
        margin = 0.02 * (far - near)
        lo, hi = float(depth.min()) - margin, float(depth.max()) + margin
        behind = self._behind
        back = max(behind, hi)
        want = (near if lo >= near else max(lo, 1e-3 * near),
                far if back + margin <= far else back + margin)
        if want != self._clipping:
            self._clipping = want
            self._camera.SetClippingRange(*want)
        if self._backdrop is not None and back != self._backdrop_at:
            points, poly = self._backdrop
            points[:] = view.position + (view.backdrop - view.position) * (back / behind)
            poly.GetPoints().Modified()
            self._backdrop_at = back

    def look(self, frame, i: int = 0) -> dict[str, float]:
        """The render DOF values frame ``i`` is drawn with (defaults where it has none)."""
        return self._look.as_dict(frame, i)

    def _contiguous(self, a: np.ndarray, slot: int) -> np.ndarray:
        """``a`` itself when C-contiguous float32, else its copy in a buffer kept per slot."""
        a = np.asarray(a)
        if a.dtype == np.float32 and a.flags.c_contiguous:
            return a
        buf = self._buffers.get(slot)
        if buf is None or buf.shape != a.shape:
            buf = self._buffers[slot] = np.empty(a.shape, np.float32)
        np.copyto(buf, a, casting="same_kind")
        return buf

    def _frame_columns(self, names: tuple[str, ...]) -> dict[int, int]:
        """Scene channel index -> column in a frame whose channels are ``names``."""
        hit = self._columns_cache.get(names)
        if hit is not None:
            return hit
        used = {k for q in self._parts for k in (q.blush_col, q.wrinkle_col) if k is not None}
        missing = [self.channel_names[k] for k in sorted(used) if self.channel_names[k]
                   not in names]
        if missing:
            raise UnknownNameError("frame channel", missing, names,
                                   "the scene shades these channels; the frame")
        cols = {k: names.index(self.channel_names[k]) for k in used}
        self._columns_cache[names] = cols
        return cols

    def render(self, frame=None, i: int = 0) -> np.ndarray:
        """Update with frame ``i`` (if given), render, read back: ``(H, W, 3) uint8``, a new
        array each call (the caller may keep it)."""
        if frame is not None:
            self.update(frame, i)
        win = self._win
        if win is None:
            raise RenderError("this scene was closed")
        with ctrl_c_after_render():
            win.Render()
        self._raise_vtk_errors()
        W, H = self.size
        w, h = W * self._ss, H * self._ss
        if self._id_of is None:
            read, channels, rawmode = win.GetPixelData, 3, "RGB"
        else:  # the ids are the alpha: one read of both
            read, channels, rawmode = win.GetRGBACharPixelData, 4, "RGBX"
        if not read(0, 0, w - 1, h - 1, 0, self._pixels, 0):
            raise RenderError("reading pixels back from the render window failed")
        from vtkmodules.util.numpy_support import vtk_to_numpy

        raw = vtk_to_numpy(self._pixels).reshape(h, w, channels)
        self._ids_drawn = None if self._id_of is None else raw[..., 3]
        if self._ss == 1:
            return raw[::-1, :, :3].copy()
        from PIL import Image

        make = Image.frombuffer if rawmode == "RGB" else Image.frombytes  # (no copy of RGB)
        im = make("RGB", (w, h), raw, "raw", rawmode, 0, -1).reduce(self._ss)
        return np.asarray(im).copy()

    def part_ids(self) -> np.ndarray:
        """``(H, W) uint8`` part ids of the last :meth:`render` (row 0 at the top; ids of
        :func:`facer.render.masks.part_ids`, 0 the background), of a scene made with
        ``ids=True``."""
        if self._id_of is None:
            raise RenderError("this scene does not draw part ids (make it with ids=True)")
        drawn = self._ids_drawn
        if drawn is None:
            raise RenderError("no part ids yet: render a frame first")
        return reduce_ids(drawn[::-1], self._ss)

    @property
    def ids(self) -> dict[str, int] | None:
        """Part name -> the id it is drawn with, when the scene draws ids, else None."""
        return None if self._id_of is None else dict(self._id_of)

    def _raise_vtk_errors(self) -> None:
        if self._errors:
            said = "; ".join(dict.fromkeys(m.strip().splitlines()[-1] for m in self._errors))
            self._errors.clear()
            raise RenderError(f"VTK failed to render: {said}")

    def render_frames(self, frames) -> Iterator[np.ndarray]:
        """Render every frame of a batch in turn: yields ``(H, W, 3) uint8`` images."""
        for i in range(len(frames)):
            yield self.render(frames, i)

    def close(self) -> None:
        """Release the render window (the scene cannot render afterwards)."""
        win = getattr(self, "_win", None)
        if win is not None:
            win.Finalize()
            self._win = None

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def depth(self) -> np.ndarray:
        """Window depth (0..1) of the last render, ``(H * s, W * s) float32`` with ``s`` = 2
        under SSAA, else 1; row 0 at the top (what hides what, for labels)."""
        from vtkmodules.util.numpy_support import vtk_to_numpy
        from vtkmodules.vtkCommonCore import vtkFloatArray

        if self._win is None:
            raise RenderError("this scene was closed")
        W, H = self.size
        w, h = W * self._ss, H * self._ss
        buf = vtkFloatArray()
        self._win.GetZbufferData(0, 0, w - 1, h - 1, buf)
        return vtk_to_numpy(buf).reshape(h, w)[::-1].copy()

    @property
    def vtk_camera(self):
        """The scene's ``vtkCamera`` (aim it with :meth:`set_camera`); another renderer that
        shares it sees exactly this scene's view (e.g. :mod:`facer.render.masks`)."""
        return self._camera

    @property
    def parts(self) -> dict[str, shading.Material]:
        """Part name -> the material it is drawn with."""
        return {p.name: p.material for p in self._parts}


def render_mesh(points: np.ndarray, triangles: np.ndarray, normals: np.ndarray | None = None,
                colors: np.ndarray | None = None, camera: str | Sequence[float] = "front",
                size: Sequence[int] = (640, 480), aa: str = "ssaa") -> np.ndarray:
    """One picture of bare geometry: ``(H, W, 3) uint8``.

    ``points (n, 3)``, ``triangles (m, 3)``, ``normals (n, 3)`` (default: area-weighted
    vertex normals), ``colors (n, 3)`` sRGB per vertex (0..1 or uint8; default: skin).
    """
    from facer.character import Frame, Mesh

    P = np.asarray(points, dtype=np.float64)
    tris = np.asarray(triangles, dtype=np.int64)
    if normals is None:
        face_n = np.cross(P[tris[:, 1]] - P[tris[:, 0]], P[tris[:, 2]] - P[tris[:, 0]])
        normals = np.zeros_like(P)
        for k in range(3):
            np.add.at(normals, tris[:, k], face_n)
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    mesh = Mesh(P, normals, tris)
    frame = Frame(P[None].astype(np.float32), np.asarray(normals, np.float32)[None],
                  np.zeros((1, len(P), 0), np.float32), ())
    with Scene(mesh, camera=camera, size=size, aa=aa, channel_names=(),
               vertex_colors=colors) as scene:
        return scene.render(frame)
