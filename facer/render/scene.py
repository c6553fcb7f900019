"""An offscreen VTK scene made once per character and updated in place per frame.

    scene = Scene(character, camera="three-quarter", size=(640, 480))
    image = scene.render(frame)            # (H, W, 3) uint8, frame[0]
    for image in scene.render_frames(frames): ...

The scene drives VTK (the library under pyvista) directly: one render window, renderer and
actor per part, made once; pyvista's Plotter would add MSAA by default, re-render on every
screenshot and read pixels through an image filter.

Per frame the scene copies the frame's points and the rig's blended normals into the VTK arrays
of each part (one ``np.take`` each from one contiguous float32 frame; VTK never recomputes
normals), recolours skin vertices through the blush look-up table, uploads the wrinkle channel
as a vertex attribute, marks just those arrays modified, renders, and reads the pixels
straight from the render window (no ``vtkWindowToImageFilter``, no re-render). Per frame
all of that costs ~1.4 ms of the main thread (numpy and the uploads); the rest is drawing.

Each mesh part (skin, sclera, iris, pupil, teeth, mouth ...) is its own actor with its own
:class:`~facer.render.shading.Material`; triangles in no part are drawn as skin.

Camera presets (azimuth, elevation in degrees; +azimuth moves the camera toward the subject's
left, +x): ``front`` (0, 0), ``three-quarter`` (35, 6), ``profile`` (90, 0); or ``"AZ,EL"``.
The view is framed once from the bind-pose points (the nearest camera distance at which all
of them fit with an 8 % margin; with face landmarks, the head down to just below the chin),
so it stays still through a clip.

Lighting is three-point, attached to the camera (the same look from every preset): a warm key
light above right, a cool fill light from the left at a third of the key's strength, and a rim
light from behind above that separates the head from the background gradient. It is one GLSL
pass with one specular lobe (VTK's own loop would pay a ``pow`` per light per fragment).

What a frame costs on a software rasteriser (Mesa llvmpipe, 2 cores) is fragments, so the
scene spends them carefully (CPU ms per 640x480 frame of the built-in face, measured in one
run, A/B interleaved): parts whose winding agrees with their normals are drawn with back
faces culled, except within a few rings of their open edges (eye and mouth slits, where the
inside shows) — 108 -> 92; the crease map is sampled trilinearly without VTK's default 4x
anisotropic filtering — 110 -> 65; skin the wrinkle channel never reaches gets a shader
without the crease lookup; opaque parts are drawn without GL blending, VTK's frustum culler
(which recomputed every part's bounds from its cells per frame) and per-frame VBO shift and
scale are off — 62 -> 56; the background gradient is drawn last, behind the head (see
:meth:`Scene._install_backdrop`) — 52 -> 49. Measured and left as they are: per-vertex
lighting of the skin would save ~4 ms but moves highlights by up to 28 levels; culling the
skin's back faces near the slits saves ~3 ms but loses the insides seen through them; the
skin colours' look-up and upload cost ~0.5 ms.

Anti-aliasing (``aa``), same measure (quieter machine): none ~41 ms, FXAA (a post pass) +24 ms
(+58 %), SSAA (2x2 supersampling, box-filtered down with PIL) +135 %; pyvista's default MSAA
costs 3-4x.
``"none"`` is the default for video (real time is the goal there, and H.264's chroma
subsampling softens edges anyway), ``"ssaa"`` for stills, ``"fxaa"`` in between.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Sequence

import numpy as np

from facer import renderdofs
from facer.errors import FacerError, RenderError, ShapeError, UnknownNameError
from facer.render import shading
from facer.render.offscreen import ensure_offscreen

__all__ = ["Scene", "CAMERAS", "AA_MODES", "parse_camera", "parse_size", "render_mesh"]

#: Camera presets: name -> (azimuth, elevation) in degrees.
CAMERAS: dict[str, tuple[float, float]] = {
    "front": (0.0, 0.0),
    "three-quarter": (35.0, 6.0),
    "profile": (90.0, 0.0),
}
AA_MODES = ("none", "fxaa", "ssaa")
VIEW_ANGLE = 24.0  # degrees, vertical: a short telephoto, flattering for faces
MARGIN = 1.08  # framing: the bounds fill 1 / MARGIN of the view
OPEN_EDGE_RINGS = 6  # triangles this close to a slit keep their back faces

# (direction toward the light in view coordinates: +x right, +y up, +z toward the camera;
#  colour and intensity at the render DOFs' defaults, facer.renderdofs)
LIGHTS = tuple((direction, renderdofs.LIGHT_COLOURS[name], renderdofs.LIGHT_INTENSITIES[name])
               for name, direction in (("key", (1.0, 0.9, 1.2)), ("fill", (-1.4, -0.1, 0.9)),
                                       ("rim", (0.4, 1.2, -1.6))))
BACKGROUND = ((0.10, 0.11, 0.13), (0.30, 0.32, 0.36))  # bottom, top
DRAW_FIRST = ("hair", "brows")  # parts over other parts: drawn before them
STRAND_COUNT = 260    # hair streaks round the head
STRAND_LENGTH = 9.0   # noise cells per radian from the crown down (long streaks)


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


class _Part:
    """One mesh part as a VTK actor, with numpy views on its VTK arrays."""

    __slots__ = ("name", "material", "vid", "poly", "actor", "points", "normals", "colors",
                 "wrinkle", "lut", "crease", "blush_col", "wrinkle_col", "vtk_arrays",
                 "target", "lut_target", "uniforms")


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
    """

    def __init__(self, character, camera: str | Sequence[float] = "front",
                 size: Sequence[int] = (640, 480), aa: str = "none",
                 channel_names: Sequence[str] | None = None,
                 background: tuple[tuple[float, float, float], ...] | None = BACKGROUND,
                 wrinkle_map_size: int = 1024,
                 vertex_colors: np.ndarray | None = None) -> None:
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
            vertex_colors = _material_vertex_colors(mesh)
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
        self._on_vtk_error = _error_collector(self._errors)
        self._backdrop = None
        # the identity morph's colours: (DOF name, {part: the second identity's Material})
        self._morph_dof, self._morph_targets = _material_morph(self.character, mesh)
        extra = () if self._morph_dof is None else (self._morph_dof,)
        self._look_extra = extra
        self._look_cols: dict[tuple[str, ...], tuple] = {}
        self._lights = _light_values(renderdofs.DEFAULTS)
        self._colour_look = (0.0, 0.0, renderdofs.TINT_COLOUR)  # morph, tint, tint colour
        self._build_vtk(mesh, points, triangles, background)
        self._framed = self._framing_points()
        if self._ren.GetGradientBackground():
            self._install_backdrop()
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
        parts = self._split_parts(mesh, len(triangles))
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
        self._parts: list[_Part] = []
        wrinkle_support = _channel_support(getattr(self.character, "morphs", None), "wrinkle",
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
            if _cullable(tris, points, normals):
                near = _near_open_edges(tris, OPEN_EDGE_RINGS)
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
                    part = self._make_part(name, mat, sub, points, normals, uv, sub_crease,
                                           cull, channel_index)
                    ren.AddActor(part.actor)
                    self._parts.append(part)

        self._win = win = vtkRenderWindow()
        win.SetOffScreenRendering(1)
        win.SetMultiSamples(0)
        win.SetAlphaBitPlanes(0)
        W, H = self.size
        win.SetSize(W * self._ss, H * self._ss)
        win.AddRenderer(ren)
        win.AddObserver("ErrorEvent", self._on_vtk_error)
        ren.AddObserver("ErrorEvent", self._on_vtk_error)
        self._pixels = vtkUnsignedCharArray()

    @staticmethod
    def _split_parts(mesh, m: int) -> dict[str, np.ndarray]:
        given = getattr(mesh, "parts", None) or {}
        parts: dict[str, np.ndarray] = {}
        covered = np.zeros(m, dtype=bool)
        for name, index in given.items():
            index = np.asarray(index, dtype=np.int64).ravel()
            if len(index) and (index.min() < 0 or index.max() >= m):
                raise ShapeError(f"mesh part {name!r}: triangle indices must be in 0..{m - 1}, "
                                 f"got {index.min()}..{index.max()}")
            if len(index):
                parts[name] = index
                covered[index] = True
        rest = np.flatnonzero(~covered)
        if len(rest):
            skin = parts.get("skin")
            parts["skin"] = rest if skin is None else np.concatenate([skin, rest])
        return parts

    def _make_part(self, name, mat, tris, points, normals, uv, crease, cull,
                   channel_index) -> _Part:
        from vtkmodules.util.numpy_support import numpy_to_vtk
        from vtkmodules.vtkCommonCore import vtkPoints
        from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
        from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper

        p = _Part()
        p.name = name
        p.material = mat
        p.vid, local = np.unique(tris.ravel(), return_inverse=True)
        local = local.reshape(-1, 3).astype(np.int64)
        p.vtk_arrays = []  # the arrays a frame changes (marked modified per update)

        def vtk_array(init: np.ndarray, name: str, dynamic: bool = True):
            arr = numpy_to_vtk(np.ascontiguousarray(init), deep=True)
            arr.SetName(name)
            if dynamic:
                p.vtk_arrays.append(arr)
            from vtkmodules.util.numpy_support import vtk_to_numpy
            view = vtk_to_numpy(arr)
            return arr, view.reshape(init.shape)

        poly = vtkPolyData()
        pts_arr, p.points = vtk_array(points[p.vid], "Points")
        vpts = vtkPoints()
        vpts.SetData(pts_arr)
        poly.SetPoints(vpts)
        # wind every triangle like its vertex normals (so back faces can be culled)
        flip = _against_normals(tris, points, normals)
        local[flip] = local[flip][:, [0, 2, 1]]
        cells = vtkCellArray()
        conn = numpy_to_vtk(local.ravel(), deep=True, array_type=_id_array_type())
        cells.SetData(3, conn)
        poly.SetPolys(cells)
        nrm_arr, p.normals = vtk_array(normals[p.vid], "Normals")
        poly.GetPointData().SetNormals(nrm_arr)

        mapper = vtkPolyDataMapper()
        mapper.SetInputData(poly)
        mapper.AddObserver("ErrorEvent", self._on_vtk_error)
        mapper.ScalarVisibilityOff()
        if not self._shift_scale:
            mapper.SetVBOShiftScaleMethod(vtkPolyDataMapper.DISABLE_SHIFT_SCALE)
        # opaque parts are drawn without blending (a software rasteriser would read back and
        # blend every fragment it writes); set per draw, since VTK keeps blending on
        p.target = self._morph_targets.get(name)
        translucent = mat.opacity < 1.0 or (p.target is not None and p.target.opacity < 1.0)
        mapper.AddObserver("UpdateShaderEvent", _blend_setter(self, translucent))
        actor = vtkActor()
        actor.SetMapper(mapper)
        prop = actor.GetProperty()
        prop.SetInterpolationToPhong()
        prop.SetColor(*mat.color)
        prop.SetAmbient(mat.ambient)
        prop.SetDiffuse(mat.diffuse)
        prop.SetSpecular(mat.specular)
        prop.SetSpecularPower(mat.specular_power)
        prop.SetOpacity(mat.opacity)
        if cull:
            prop.BackfaceCullingOn()
        p.uniforms = _install_lighting(actor, mat.wrap, mat.glint_only, self._lights)
        if mat.strands > 0.0 and len(p.vid):
            rel = points[p.vid] - points[p.vid].mean(axis=0)
            h_arr, _ = vtk_array(rel.astype(np.float32), "hairPos", dynamic=False)
            poly.GetPointData().AddArray(h_arr)
            _install_strands(actor, mapper, mat)
        p.colors = p.wrinkle = p.lut = p.crease = p.lut_target = None
        p.blush_col = channel_index.get("blush") if mat.skin else None
        p.wrinkle_col = channel_index.get("wrinkle") if mat.skin and crease is not None \
            else None

        if mat.skin and (p.blush_col is not None or p.wrinkle_col is not None):
            part_uv = None if uv is None else uv[p.vid]
            per_vertex_wrinkle = p.wrinkle_col is not None and part_uv is None
            if per_vertex_wrinkle:
                p.crease = crease[p.vid]  # (n_p,) crease value at each vertex
            if self._vertex_colors is not None:
                p.lut = shading.VertexBlush(self._vertex_colors[p.vid], mat.blush_color,
                                            mat.blush_strength, dark_max=mat.wrinkle_depth)
            else:
                p.lut = shading.build_skin_lut(mat.color, mat.blush_color, mat.blush_strength,
                                               dark_levels=16 if per_vertex_wrinkle else 1,
                                               dark_max=mat.wrinkle_depth)
                if p.target is not None:
                    tm = p.target
                    p.lut_target = shading.build_skin_lut(
                        tm.color, tm.blush_color, tm.blush_strength,
                        dark_levels=16 if per_vertex_wrinkle else 1, dark_max=mat.wrinkle_depth)
            col_arr, p.colors = vtk_array(p.lut.colors(np.zeros(len(p.vid), np.float32)),
                                          "Colors")
            poly.GetPointData().SetScalars(col_arr)
            mapper.ScalarVisibilityOn()
            mapper.SetColorModeToDirectScalars()
            mapper.SetScalarModeToUsePointData()
            if p.wrinkle_col is not None and part_uv is not None:
                tc_arr, _ = vtk_array(part_uv, "UV", dynamic=False)
                poly.GetPointData().SetTCoords(tc_arr)
                w_arr, p.wrinkle = vtk_array(np.zeros(len(p.vid), np.float32), "wrinkle")
                poly.GetPointData().AddArray(w_arr)
                self._install_wrinkle_shader(actor, mapper, mat, crease)
        elif self._vertex_colors is not None:  # fixed per-vertex colours
            rgb = np.round(self._vertex_colors[p.vid] * 255.0).astype(np.uint8)
            col_arr, _ = vtk_array(rgb, "Colors", dynamic=False)
            poly.GetPointData().SetScalars(col_arr)
            mapper.ScalarVisibilityOn()
            mapper.SetColorModeToDirectScalars()
            mapper.SetScalarModeToUsePointData()
        p.poly, p.actor = poly, actor
        return p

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

    def _install_wrinkle_shader(self, actor, mapper, mat, crease_map: np.ndarray) -> None:
        from vtkmodules.util.numpy_support import numpy_to_vtk
        from vtkmodules.vtkCommonDataModel import vtkImageData
        from vtkmodules.vtkRenderingCore import vtkTexture

        S1, S0 = crease_map.shape
        img = vtkImageData()
        img.SetDimensions(S0, S1, 1)
        data = np.clip(np.round(crease_map * 255.0), 0, 255).astype(np.uint8).ravel()
        arr = numpy_to_vtk(data, deep=True)
        arr.SetName("crease")
        img.GetPointData().SetScalars(arr)
        tex = vtkTexture()
        tex.SetInputData(img)
        tex.InterpolateOn()
        tex.MipmapOn()
        tex.RepeatOff()
        tex.EdgeClampOn()
        # VTK's default 4x anisotropic filtering costs a software rasteriser about as much
        # as the rest of the frame; trilinear mipmapping is enough for creases on a face
        tex.SetMaximumAnisotropicFiltering(1.0)
        actor.GetProperty().SetTexture("creaseMap", tex)
        sp = _pass_vertex_attribute(mapper, actor, "wrinkle", "float")
        sp.AddFragmentShaderReplacement(
            "//VTK::TCoord::Dec", True,
            "//VTK::TCoord::Dec\nin float wrinkleVSOut;", False)  # uniforms: declared by VTK
        # crease strength h and its screen-space derivatives (dFdx needs uniform control flow)
        sp.AddFragmentShaderReplacement(
            "//VTK::UniformFlow::Impl", True,
            "//VTK::UniformFlow::Impl\n"
            "float creaseH = texture(creaseMap, tcoordVCVSOutput).r"
            " * min(wrinkleVSOut, 1.0);\n"
            "vec3 creaseDpdx = dFdx(vertexVC.xyz);\n"
            "vec3 creaseDpdy = dFdy(vertexVC.xyz);\n"
            "float creaseDhdx = dFdx(creaseH) * wrinkleBump;\n"
            "float creaseDhdy = dFdy(creaseH) * wrinkleBump;\n", False)
        # VTK's own texture blend (after lighting) is replaced by the darkening below
        sp.AddFragmentShaderReplacement("//VTK::TCoord::Impl", True, "", False)
        sp.AddFragmentShaderReplacement(
            "//VTK::Normal::Impl", True,
            "//VTK::Normal::Impl\n"
            "{\n"
            "  vec3 r1 = cross(creaseDpdy, normalVCVSOutput);\n"
            "  vec3 r2 = cross(normalVCVSOutput, creaseDpdx);\n"
            "  float det = dot(creaseDpdx, r1);\n"
            "  vec3 grad = sign(det) * (creaseDhdx * r1 + creaseDhdy * r2);\n"
            "  // a groove: height -wrinkleBump*h, so the normal tilts up the gradient of h\n"
            "  normalVCVSOutput = normalize(abs(det) * normalVCVSOutput + grad);\n"
            "  float keep = 1.0 - wrinkleDepth * creaseH;\n"
            "  diffuseColor *= keep;\n"
            "  ambientColor *= keep;\n"
            "  specularColor *= 1.0 - 0.8 * creaseH;\n"
            "}\n", False)
        uniforms = sp.GetFragmentCustomUniforms()
        uniforms.SetUniformf("wrinkleDepth", float(mat.wrinkle_depth))
        uniforms.SetUniformf("wrinkleBump", float(mat.wrinkle_bump))

    def _install_backdrop(self) -> None:
        """Draw the background gradient last instead of first.

        VTK paints its (dithered) gradient over the whole window before the geometry, so a
        software rasteriser shades every pixel the head covers twice. Here VTK's gradient is
        rendered once, kept as a texture, and drawn after the opaque parts on a quad behind
        the head, fetched texel for pixel (``texelFetch`` at ``gl_FragCoord``): the depth test
        skips the pixels the head covers, and the background is VTK's own, pixel for pixel.
        """
        from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
        from vtkmodules.vtkCommonCore import vtkPoints, vtkUnsignedCharArray
        from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkImageData, vtkPolyData
        from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper, vtkTexture

        win, ren = self._win, self._ren
        for p in self._parts:
            p.actor.VisibilityOff()
        try:
            with _ctrl_c_after_render():
                win.Render()
            self._raise_vtk_errors()
            w, h = win.GetSize()
            gradient = vtkUnsignedCharArray()
            if not win.GetPixelData(0, 0, w - 1, h - 1, 0, gradient, 0):
                raise RenderError("reading the background back from the render window failed")
        finally:
            for p in self._parts:
                p.actor.VisibilityOn()
        ren.GradientBackgroundOff()
        ren.SetBackground(0.0, 0.0, 0.0)  # every pixel is covered by the quad or the head

        image = vtkImageData()
        image.SetDimensions(w, h, 1)
        image.GetPointData().SetScalars(gradient)
        texture = vtkTexture()
        texture.SetInputData(image)
        texture.InterpolateOff()
        texture.MipmapOff()
        texture.RepeatOff()
        texture.EdgeClampOn()

        poly = vtkPolyData()
        pts = numpy_to_vtk(np.zeros((4, 3), np.float32), deep=True)
        vpts = vtkPoints()
        vpts.SetData(pts)
        poly.SetPoints(vpts)
        cells = vtkCellArray()
        conn = np.array([0, 1, 2, 0, 2, 3], dtype=np.int64)
        cells.SetData(3, numpy_to_vtk(conn, deep=True, array_type=_id_array_type()))
        poly.SetPolys(cells)
        mapper = vtkPolyDataMapper()
        mapper.SetInputData(poly)
        mapper.ScalarVisibilityOff()
        mapper.AddObserver("ErrorEvent", self._on_vtk_error)
        mapper.AddObserver("UpdateShaderEvent", _blend_setter(self, False))
        actor = vtkActor()
        actor.SetMapper(mapper)
        actor.GetProperty().LightingOff()
        actor.GetProperty().SetTexture("backdrop", texture)
        sp = actor.GetShaderProperty()
        sp.AddFragmentShaderReplacement(
            "//VTK::Light::Impl", True,
            "fragOutput0 = vec4(texelFetch(backdrop, ivec2(gl_FragCoord.xy), 0).rgb, 1.0);",
            False)
        ren.AddActor(actor)  # after the parts: drawn last
        self._backdrop = (vtk_to_numpy(pts).reshape(4, 3), poly)

    # ---------------------------------------------------------------------------------------
    # camera

    def _framing_points(self) -> np.ndarray:
        """The points the camera frames: the face at its default DOF values (a shape moved by
        its default weight, a skinned body in its rest pose), the head down to just below the
        chin when landmarks place the face (a neck is not the subject), else every point."""
        from facer.render import creases

        points = self._bind_points
        if self.character is not None and hasattr(self.character, "evaluate"):
            points = np.asarray(self.character.evaluate().points[0], dtype=np.float32)
        landmarks = getattr(self.character, "landmarks", None) or {}
        frame = creases.face_frame(landmarks, points) if landmarks else None
        if frame is None or "chin" not in landmarks:
            return points
        b = frame.to_face(points)[:, 1]
        keep = b >= frame.anchors["chin"][1] - 0.3
        return points[keep] if keep.sum() >= 4 else points

    def set_camera(self, camera: str | Sequence[float]) -> None:
        """Aim the camera: a preset name or (azimuth, elevation) degrees; framed from bounds."""
        az, el = parse_camera(camera)
        self.camera = (az, el)
        self._aim(az, el, 1.0)

    def _aim(self, az: float, el: float, scale: float) -> None:
        """Point the camera from (azimuth, elevation) degrees at ``scale`` times the framed
        distance (the camera render DOFs; :meth:`set_camera` is ``scale`` 1)."""
        self._aimed = (az, el, scale)
        a, e = math.radians(az), math.radians(el)
        d = np.array([math.sin(a) * math.cos(e), math.sin(e), math.cos(a) * math.cos(e)])
        up0 = np.array([0.0, 1.0, 0.0])
        right = np.cross(up0, d)
        right /= np.linalg.norm(right)
        up = np.cross(d, right)
        pts = self._framed
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = (lo + hi) / 2.0
        # the nearest distance at which every bind-pose point is inside the view (with margin):
        # a point at (r, u) across the view and d toward the camera needs
        # dist - d >= MARGIN * max(|u| / tan(fov/2), |r| / (tan(fov/2) * aspect))
        rel = pts - centre
        W, H = self.size
        t = math.tan(math.radians(VIEW_ANGLE) / 2.0)
        need = MARGIN * np.maximum(np.abs(rel @ up) / t, np.abs(rel @ right) / (t * W / H))
        dist = float((rel @ d + need).max())
        if scale != 1.0:
            dist *= scale
        depth = float(np.abs(rel @ d).max())
        cam = self._camera
        cam.SetViewAngle(VIEW_ANGLE)
        cam.SetFocalPoint(*centre)
        cam.SetPosition(*(centre + dist * d))
        cam.SetViewUp(*up)
        span = float(np.linalg.norm(hi - lo))
        cam.SetClippingRange(max(dist - depth - 0.05 * span, 1e-3 * dist), dist + depth + span)
        if self._backdrop is not None:
            # behind every point, inside the far plane, a little larger than the view
            D = dist + depth + 0.5 * span
            hh = 1.05 * t * D
            hw = hh * W / H
            c = centre + (dist - D) * d
            corners = [c + sx * hw * right + sy * hh * up
                       for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            points, poly = self._backdrop
            points[:] = np.asarray(corners, dtype=np.float32)
            poly.GetPoints().Modified()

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
        morph, tint, tint_colour = self._apply_look(frame, i)
        P = frame.points[i]
        N = frame.normals[i]
        if P.shape != (self.n_points, 3):
            raise ShapeError(f"frame points: expected shape ({self.n_points}, 3), got {P.shape}")
        # the parts gather rows of one contiguous float32 frame (a batch evaluated at once may
        # be laid out time-innermost, and np.take would copy a strided source once per part)
        P, N = self._contiguous(P, 0), self._contiguous(N, 1)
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
                p.lut.colors(blush, dark, out=p.colors)
                if morph or tint:
                    self._recolour(p, blush, dark, morph, tint, tint_colour)
            if p.wrinkle is not None:
                np.take(column(p.wrinkle_col), p.vid, out=p.wrinkle)
            for arr in p.vtk_arrays:  # the mapper re-uploads these; topology is unchanged
                arr.Modified()

    def look(self, frame, i: int = 0) -> dict[str, float]:
        """The render DOF values frame ``i`` is drawn with (defaults where it has none)."""
        values = self._look_values(frame, i)
        return dict(zip(renderdofs.RENDER_DOF_NAMES + self._look_extra, values.tolist()))

    def _look_values(self, frame, i: int) -> np.ndarray:
        """(R + E,) the render DOFs of frame ``i`` (then the identity morph's DOF)."""
        names = tuple(getattr(frame, "dof_names", ()) or ())
        values = getattr(frame, "dof_values", None)
        hit = self._look_cols.get(names)
        if hit is None:
            wanted = renderdofs.RENDER_DOF_NAMES + self._look_extra
            index = {n: k for k, n in enumerate(names)}
            pairs = [(j, index[n]) for j, n in enumerate(wanted) if n in index]
            dst = np.array([j for j, _ in pairs], dtype=np.intp)
            src = np.array([k for _, k in pairs], dtype=np.intp)
            base = np.concatenate([renderdofs.DEFAULTS, np.zeros(len(self._look_extra))])
            hit = self._look_cols[names] = (dst, src, base)
        dst, src, base = hit
        out = base.copy()
        if values is not None and len(src):
            out[dst] = np.asarray(values[i], dtype=np.float64)[src]
        return out

    def _apply_look(self, frame, i: int):
        """Set lights and camera from frame ``i``'s render DOFs where they changed; returns
        (identity morph 0..1, skin tint 0..1, tint colour) for the colours of this frame."""
        v = self._look_values(frame, i)
        R = len(renderdofs.RENDER_DOF_NAMES)
        lights = _light_values(v[:R])
        if lights != self._lights:
            self._lights = lights
            for p in self._parts:
                _set_light_uniforms(p.uniforms, lights)
        k = renderdofs.RENDER_DOF_NAMES.index
        az0, el0 = self.camera
        az = az0 + float(v[k("camera.azimuth")])
        el = min(max(el0 + float(v[k("camera.elevation")]), -89.0), 89.0)
        aim = (az, el, float(v[k("camera.distance")]))
        if aim != self._aimed:
            self._aim(*aim)
        morph = float(np.clip(v[R], 0.0, 1.0)) if self._look_extra else 0.0
        tint = float(v[k("skin.tint")])
        tint_colour = tuple(float(v[k(f"skin.tint_{c}")]) for c in "rgb")
        look = (morph, tint, tint_colour)
        if look != self._colour_look:
            self._colour_look = look
            for p in self._parts:  # (VTK takes the ambient colour from the material)
                self._recolour_plain(p, morph, tint, tint_colour)
        return look

    def _recolour(self, p: _Part, blush, dark, morph: float, tint: float, tint_colour) -> None:
        """Per-vertex colours of a skin part blended toward the identity morph's second
        identity (its own blush table) and toward the tint colour, in sRGB."""
        c = p.colors.astype(np.float32)
        if morph and p.lut_target is not None:
            c += morph * (p.lut_target.colors(blush, dark).astype(np.float32) - c)
        if tint:
            c += tint * (np.asarray(tint_colour, np.float32) * 255.0 - c)
        np.copyto(p.colors, np.clip(np.rint(c), 0, 255), casting="unsafe")

    def _recolour_plain(self, p: _Part, morph: float, tint: float, tint_colour) -> None:
        mat = p.material
        colour = np.asarray(mat.color, dtype=np.float64)
        opacity = mat.opacity
        if p.target is not None:
            colour = colour + morph * (np.asarray(p.target.color) - colour)
            opacity = opacity + morph * (p.target.opacity - opacity)
        if mat.skin and tint:
            colour = colour + tint * (np.asarray(tint_colour) - colour)
        prop = p.actor.GetProperty()
        if morph or (mat.skin and tint):
            prop.SetColor(*colour.tolist())
            prop.SetOpacity(float(opacity))
        else:  # exactly as built
            prop.SetColor(*mat.color)
            prop.SetOpacity(mat.opacity)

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
        with _ctrl_c_after_render():
            win.Render()
        self._raise_vtk_errors()
        W, H = self.size
        w, h = W * self._ss, H * self._ss
        if not win.GetPixelData(0, 0, w - 1, h - 1, 0, self._pixels, 0):
            raise RenderError("reading pixels back from the render window failed")
        from vtkmodules.util.numpy_support import vtk_to_numpy

        raw = vtk_to_numpy(self._pixels).reshape(h, w, 3)
        if self._ss == 1:
            return raw[::-1].copy()
        from PIL import Image

        im = Image.frombuffer("RGB", (w, h), raw, "raw", "RGB", 0, -1).reduce(self._ss)
        return np.asarray(im).copy()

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


_LIGHTING = """
  {
  // three-point lighting, lights fixed to the camera (view space: camera at the origin
  // looking down -z): key with a Phong highlight, fill and rim diffuse only; key and fill
  // wrap round the terminator by lightWrap (light scattered under the skin)
  vec3 V = normalize(-vertexVC.xyz);
  vec3 N = normalVCVSOutput;
  float nl = dot(N, keyDir);
  float kd = max(nl + lightWrap, 0.0) / (1.0 + lightWrap);
  vec3 diffuse = kd * keyColor
               + max(dot(N, fillDir) + lightWrap, 0.0) / (1.0 + lightWrap) * fillColor
               + max(dot(N, rimDir), 0.0) * rimColor;
  vec3 specular = nl > 0.0
      ? pow(max(dot(reflect(-keyDir, N), V), 0.0), specularPower) * keyColor : vec3(0.0);
  vec3 highlight = specular * specularColor;
  // a clear surface (the cornea) is as opaque as its highlight is bright
  float alpha = clamp(opacity + max(highlight.r, max(highlight.g, highlight.b)), 0.0, 1.0);
  fragOutput0 = vec4(ambientColor + diffuse * diffuseColor + highlight, alpha);
  }
"""


_OUTPUT = "  fragOutput0 = vec4(ambientColor + diffuse * diffuseColor + highlight, alpha);"
_GLINT = """  float glint = max(highlight.r, max(highlight.g, highlight.b));
  if (glint < 0.28) discard;
  fragOutput0 = vec4(min(highlight * 1.15, vec3(1.0)), 1.0);"""


def _light_values(values: np.ndarray) -> tuple:
    """((direction, colour x intensity) per light) for the first values of the render DOFs
    ``values`` (:data:`facer.renderdofs.RENDER_DOF_NAMES` order), as the shader gets them."""
    k = renderdofs.RENDER_DOF_NAMES.index
    out = []
    for name, (pos, _colour, intensity) in zip(renderdofs.LIGHT_NAMES, LIGHTS):
        d = np.asarray(pos, dtype=float)
        colour = np.array([values[k(f"light.{name}_{c}")] for c in "rgb"], dtype=float)
        out.append((tuple((d / np.linalg.norm(d)).tolist()),
                    tuple((colour * intensity * float(values[k(f"light.{name}")])).tolist())))
    return tuple(out)


def _set_light_uniforms(uniforms, lights: tuple) -> None:
    for name, (direction, colour) in zip(renderdofs.LIGHT_NAMES, lights):
        uniforms.SetUniform3f(f"{name}Dir", list(direction))
        uniforms.SetUniform3f(f"{name}Color", list(colour))


def _material_morph(character, mesh) -> tuple[str | None, dict]:
    """(the identity morph's DOF, {part: the second identity's Material}) of a character
    made by :func:`facer.identity.morph.identity_morph`, else (None, {})."""
    morph = getattr(character, "material_morph", None)
    if not morph:
        return None, {}
    name, materials = morph
    if name not in getattr(character, "dofs", ()):
        return None, {}
    own = getattr(mesh, "materials", None) or {}
    targets = {}
    for part in (getattr(mesh, "parts", None) or {"skin": None}):
        given = materials.get(part, own.get(part))
        if given is not None and "vertex_colors" in given:
            continue  # per-vertex colours stay the first identity's
        targets[part] = shading.material_for(part, given)
    return name, targets


def _install_lighting(actor, wrap: float = 0.0, glint_only: bool = False,
                      lights: tuple | None = None):
    """Replace VTK's per-light loop by the three-point lighting of :data:`LIGHTS`.

    VTK would evaluate diffuse and a specular ``pow`` for every light per fragment; one
    specular lobe (the key's) costs a third of that on a software rasteriser and looks the
    same, since fill and rim highlights are hardly visible on skin. ``wrap`` (the material's)
    lets key and fill reach past the terminator, ``max(n.l + wrap, 0) / (1 + wrap)``: light
    scattered under the skin keeps its hollows (the lid folds, the tear trough) from going
    dark. A ``glint_only`` part (the cornea) is drawn only where its highlight is bright, as
    opaque highlight: a clear surface without a translucent pass (which would cost a
    software rasteriser about a fifth of the frame), its other fragments discarded (only its
    shader has a discard, so the other parts keep their early depth test).
    """
    sp = actor.GetShaderProperty()
    code = _LIGHTING
    if glint_only:
        code = code.replace(_OUTPUT, _GLINT)
    sp.AddFragmentShaderReplacement("//VTK::Light::Impl", True, code, False)
    uniforms = sp.GetFragmentCustomUniforms()
    uniforms.SetUniformf("lightWrap", float(wrap))
    _set_light_uniforms(uniforms, _light_values(renderdofs.DEFAULTS) if lights is None
                        else lights)
    return uniforms


_STRAND_FUNCTIONS = """
in vec3 hairPosVSOut;
float strandHash(vec2 c) { return fract(sin(dot(c, vec2(127.1, 311.7))) * 43758.5453); }
float strandNoise(vec2 s) {
  vec2 i = floor(s);
  vec2 f = fract(s);
  f = f * f * (3.0 - 2.0 * f);
  return mix(mix(strandHash(i), strandHash(i + vec2(1.0, 0.0)), f.x),
             mix(strandHash(i + vec2(0.0, 1.0)), strandHash(i + vec2(1.0, 1.0)), f.x), f.y);
}
"""

_STRAND_IMPL = """
{
  // strands run from the crown down (polar angle), side by side round the head (azimuth):
  // value noise stretched along them, faded where a strand is smaller than a pixel
  vec3 hq = hairPosVSOut;
  vec2 hs = vec2(atan(hq.x, hq.z) * strandCount / 6.2831853,
                 acos(clamp(hq.y / max(length(hq), 1e-6), -1.0, 1.0)) * strandLength);
  float hn = 0.65 * strandNoise(hs) + 0.35 * strandNoise(hs * vec2(2.3, 1.9) + 17.0);
  float hfade = clamp(1.6 - 1.2 * fwidth(hs.x), 0.0, 1.0);
  float hk = 1.0 + strandDepth * hfade * (hn - 0.5) * 2.0;
  diffuseColor *= hk;
  ambientColor *= hk;
  specularColor *= mix(1.0, 1.8 * hn, hfade);
}
"""


def _pass_vertex_attribute(mapper, actor, array: str, glsl_type: str):
    """Hand the point-data array ``array`` to the fragment shader as ``<array>VSOut`` (a vertex
    attribute ``<array>Attr`` passed through the vertex shader); returns the actor's shader
    property for the fragment-side replacements."""
    from vtkmodules.vtkCommonDataModel import vtkDataObject

    mapper.MapDataArrayToVertexAttribute(f"{array}Attr", array,
                                         vtkDataObject.FIELD_ASSOCIATION_POINTS, -1)
    sp = actor.GetShaderProperty()
    sp.AddVertexShaderReplacement(
        "//VTK::TCoord::Dec", True,
        f"//VTK::TCoord::Dec\nin {glsl_type} {array}Attr;\nout {glsl_type} {array}VSOut;", False)
    sp.AddVertexShaderReplacement(
        "//VTK::TCoord::Impl", True, f"//VTK::TCoord::Impl\n{array}VSOut = {array}Attr;", False)
    return sp


def _install_strands(actor, mapper, mat) -> None:
    """Hair strands on a part (material ``strands`` > 0): the colour and sheen vary along
    thin streaks running down from the part's top, from its bind-pose positions (a static
    vertex attribute), so they stay on the hair as it moves."""
    sp = _pass_vertex_attribute(mapper, actor, "hairPos", "vec3")
    sp.AddFragmentShaderReplacement("//VTK::TCoord::Dec", True,
                                    "//VTK::TCoord::Dec\n" + _STRAND_FUNCTIONS, False)
    sp.AddFragmentShaderReplacement("//VTK::Normal::Impl", True,
                                    "//VTK::Normal::Impl\n" + _STRAND_IMPL, False)
    uniforms = sp.GetFragmentCustomUniforms()
    uniforms.SetUniformf("strandCount", float(STRAND_COUNT))
    uniforms.SetUniformf("strandLength", float(STRAND_LENGTH))
    uniforms.SetUniformf("strandDepth", float(mat.strands))


def _against_normals(tris: np.ndarray, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(m,) bool: triangles whose winding (right-hand rule) points against their vertex
    normals. Rendering rewinds them, so front faces are the faces the normals point out of."""
    a, b, c = (points[tris[:, k]] for k in range(3))
    geometric = np.cross(b - a, c - a)
    smooth = normals[tris[:, 0]] + normals[tris[:, 1]] + normals[tris[:, 2]]
    return np.einsum("ij,ij->i", geometric, smooth) < 0


def _channel_support(morphs, name: str, n: int) -> np.ndarray | None:
    """(n,) bool: vertices whose channel ``name`` can be nonzero (in the base or in any
    target, in-between or corrective), or None when that cannot be told."""
    if morphs is None or name not in getattr(morphs, "channel_names", ()):
        return None
    try:
        k = morphs.channel_names.index(name)
        reach = np.asarray(morphs.base_channels)[:, k] != 0
        shapes = list(morphs.targets)
        shapes += [ib.shape for ib in getattr(morphs, "inbetweens", ())]
        shapes += [c.shape for c in getattr(morphs, "combinations", ())]
        for shape in shapes:
            values = shape.channels.get(name)
            if values is not None:
                values = np.asarray(values)
                reach[np.asarray(shape.indices)[values != 0]] = True
    except (AttributeError, IndexError, TypeError, ValueError):
        return None
    return reach


def _near_open_edges(tris: np.ndarray, rings: int) -> np.ndarray:
    """(m,) bool: triangles within ``rings`` vertex rings of an open edge (an edge with one
    triangle: slits, rims, seams)."""
    from scipy import sparse

    edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(edges, axis=0, return_counts=True)
    ids, local = np.unique(tris, return_inverse=True)
    local = local.reshape(-1, 3)
    near = np.zeros(len(ids), bool)
    near[np.searchsorted(ids, uniq[count == 1].ravel())] = True
    if not near.any():
        return np.zeros(len(tris), bool)
    rows = np.repeat(np.arange(len(tris)), 3)
    incidence = sparse.csr_matrix((np.ones(rows.size), (rows, local.ravel())),
                                  shape=(len(tris), len(ids)))
    for _ in range(rings):
        touched = incidence @ near.astype(float) > 0            # triangles on a marked vertex
        near = near | (incidence.T @ touched.astype(float) > 0)  # their vertices
    return incidence @ near.astype(float) > 0


def _cullable(tris: np.ndarray, points: np.ndarray, normals: np.ndarray) -> bool:
    """Whether a part's back faces may be culled: its triangles agree on a side (winding and
    normals consistent for >= 99.5 % of them, either way round), so it is a closed or
    outward-facing surface, not a double-sided card. Culling halves the rasteriser's work on
    a head seen from outside."""
    if not len(tris):
        return False
    against = float(_against_normals(tris, points, normals).mean())
    return min(against, 1.0 - against) <= 0.005


def _material_vertex_colors(mesh) -> np.ndarray | None:
    """(n, 3) sRGB per vertex when a part's material carries ``vertex_colors`` (its
    vertices' colours in ``Mesh.part_vertices`` order, e.g. a glTF base-colour texture
    sampled), the other parts in their material colours; None when no part does."""
    given = {p: m["vertex_colors"] for p, m in mesh.materials.items() if "vertex_colors" in m}
    if not given:
        return None
    out = np.empty((mesh.n_vertices, 3))
    for part in mesh.parts:
        keys = {k: v for k, v in mesh.materials.get(part, {}).items() if k != "vertex_colors"}
        out[mesh.part_vertices(part)] = shading.material_for(part, keys).color
    for part, colors in given.items():
        colors = np.asarray(colors, dtype=np.float64)
        vid = mesh.part_vertices(part)
        if colors.shape != (len(vid), 3):
            raise ShapeError(f"material {part!r} vertex_colors: expected shape ({len(vid)}, 3), "
                             f"got {colors.shape}")
        out[vid] = np.clip(colors, 0.0, 1.0)
    return out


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


class _ctrl_c_after_render:
    """Hold Ctrl-C (SIGINT) and SIGTERM while VTK renders and deliver them once the render is
    over.

    VTK calls the scene's Python observers from inside ``Render()``; a KeyboardInterrupt raised
    in one of them makes VTK end the process on the spot ("Caught a Ctrl-C within python,
    exiting program"), so no ``with`` block gets to remove a temporary video or stop ffmpeg.
    While the render runs, a signal is only noted; afterwards the previous handler gets it
    (Python's default raises KeyboardInterrupt here, outside VTK; the command line raises its
    own exception for SIGTERM). Only signals with a Python handler are held. Only the main
    thread can hold signals; elsewhere this does nothing (Python delivers signals to the main
    thread).
    """

    __slots__ = ("previous", "pending")

    def __enter__(self):
        import signal
        import threading

        self.previous, self.pending = {}, []
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                handler = signal.getsignal(sig)
                if callable(handler):  # SIG_IGN / SIG_DFL / None: nothing Python would raise
                    self.previous[sig] = handler
                    signal.signal(sig, self._note)
        return self

    def _note(self, signum, frame) -> None:
        self.pending.append((signum, frame))

    def __exit__(self, *exc) -> None:
        if not self.previous:
            return
        import signal

        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        for signum, frame in self.pending[:1]:
            self.previous[signum](signum, frame)


def _blend_setter(scene: Scene, blend: bool):
    """A mapper UpdateShaderEvent observer that turns GL blending on or off for its draw.

    Holds the scene weakly (the observer lives in VTK, out of Python's cycle collector).
    """
    import weakref

    ref = weakref.ref(scene)
    GL_BLEND = 0x0BE2

    def on_update_shader(obj, event):
        sc = ref()
        win = None if sc is None else sc._win
        if win is not None:
            state = win.GetState()
            if blend:
                state.vtkglEnable(GL_BLEND)
            else:
                state.vtkglDisable(GL_BLEND)

    return on_update_shader


def _error_collector(errors: list[str]):
    """A VTK ErrorEvent observer that keeps the message (VTK would only print it)."""
    from vtkmodules.util.misc import calldata_type
    from vtkmodules.util.vtkConstants import VTK_STRING

    @calldata_type(VTK_STRING)
    def on_error(obj, event, message):
        errors.append(f"{obj.GetClassName()}: {message}")

    return on_error


def _id_array_type() -> int:
    from vtkmodules.util.numpy_support import get_vtk_array_type

    return get_vtk_array_type(np.int64)
