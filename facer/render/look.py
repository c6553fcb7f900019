"""The per-frame look of a scene: its render DOFs (lights, camera offsets, skin tint) and the
colours of its parts (blush and wrinkle darkening through each skin part's look-up table, the
identity morph's second identity, the tint).

    look = Look(character, mesh)
    values = look.values(frame, i)                  # (R + E,) render DOFs, then the morph DOF
    aim, colours = look.apply(frame, i, parts, (az, el))
    colour_vertices(part, blush, dark, colours)     # a skin part's per-vertex colours

A frame without render DOFs renders at their defaults (:mod:`facer.renderdofs`); the lights'
uniforms and the parts' plain colours are set only when the values change. Skin colours are
looked up per vertex in a table built once per part (CIELAB blends, colour-science; see
:mod:`facer.render.shading`): that look-up and its upload cost ~0.5 ms per frame.
"""

from __future__ import annotations

import numpy as np

from facer import renderdofs
from facer.errors import ShapeError
from facer.render import shading
from facer.render.shaders import light_values, set_light_uniforms

__all__ = ["Look", "colour_vertices", "material_morph", "material_vertex_colors",
           "recolour_plain", "skin_tables"]


class Look:
    """The render DOFs a scene reads from each frame and what it last set from them.

    ``names`` are :data:`facer.renderdofs.RENDER_DOF_NAMES` then the identity morph's DOF
    (when the character has one, :func:`material_morph`); ``morph_targets`` maps a part to the
    second identity's :class:`~facer.render.shading.Material`.
    """

    def __init__(self, character, mesh) -> None:
        self.morph_dof, self.morph_targets = material_morph(character, mesh)
        self.extra = () if self.morph_dof is None else (self.morph_dof,)
        self.names = renderdofs.RENDER_DOF_NAMES + self.extra
        self._cols: dict[tuple[str, ...], tuple] = {}
        self.lights = light_values(renderdofs.DEFAULTS)
        self.colours = (0.0, 0.0, renderdofs.TINT_COLOUR)  # morph, tint, tint colour

    def as_dict(self, frame, i: int = 0) -> dict[str, float]:
        """The render DOF values frame ``i`` is drawn with (defaults where it has none)."""
        return dict(zip(self.names, self.values(frame, i).tolist()))

    def values(self, frame, i: int) -> np.ndarray:
        """(R + E,) the render DOFs of frame ``i`` (then the identity morph's DOF)."""
        names = tuple(getattr(frame, "dof_names", ()) or ())
        values = getattr(frame, "dof_values", None)
        hit = self._cols.get(names)
        if hit is None:
            index = {n: k for k, n in enumerate(names)}
            pairs = [(j, index[n]) for j, n in enumerate(self.names) if n in index]
            dst = np.array([j for j, _ in pairs], dtype=np.intp)
            src = np.array([k for _, k in pairs], dtype=np.intp)
            base = np.concatenate([renderdofs.DEFAULTS, np.zeros(len(self.extra))])
            hit = self._cols[names] = (dst, src, base)
        dst, src, base = hit
        out = base.copy()
        if values is not None and len(src):
            out[dst] = np.asarray(values[i], dtype=np.float64)[src]
        return out

    def apply(self, frame, i: int, parts, camera: tuple[float, float]):
        """Set the lights' uniforms and the parts' plain colours from frame ``i``'s render DOFs
        where they changed. ``camera`` is the scene's (azimuth, elevation) degrees.

        Returns ``(aim, colours)``: ``aim`` = (azimuth, elevation, distance scale) the camera
        is to look from (elevation kept in -89..89), ``colours`` = (identity morph 0..1, skin
        tint 0..1, tint colour) for this frame's per-vertex colours (:func:`colour_vertices`).
        """
        v = self.values(frame, i)
        R = len(renderdofs.RENDER_DOF_NAMES)
        lights = light_values(v[:R])
        if lights != self.lights:
            self.lights = lights
            for p in parts:
                set_light_uniforms(p.uniforms, lights)
        k = renderdofs.RENDER_DOF_NAMES.index
        az0, el0 = camera
        az = az0 + float(v[k("camera.azimuth")])
        el = min(max(el0 + float(v[k("camera.elevation")]), -89.0), 89.0)
        aim = (az, el, float(v[k("camera.distance")]))
        morph = float(np.clip(v[R], 0.0, 1.0)) if self.extra else 0.0
        tint = float(v[k("skin.tint")])
        tint_colour = tuple(float(v[k(f"skin.tint_{c}")]) for c in "rgb")
        colours = (morph, tint, tint_colour)
        if colours != self.colours:
            if morph != self.colours[0]:
                for p in parts:
                    morph_strands(p, morph)
            self.colours = colours
            for p in parts:  # (VTK takes the ambient colour from the material)
                recolour_plain(p, morph, tint, tint_colour)
        return aim, colours

    def rest_delta(self, character, n: int) -> np.ndarray | None:
        """(n, 3) the identity morph's rest-shape deltas (the second identity's rest points
        less the first's), or None without an identity morph."""
        if self.morph_dof is None or character is None:
            return None
        target = next((t for t in character.morphs.targets if t.name == self.morph_dof), None)
        if target is None:
            return None
        out = np.zeros((n, 3))
        out[target.indices] = target.positions
        return out


def morph_strands(p, morph: float) -> None:
    """Lay a hair part's strands over its rest shape morphed ``morph`` (0..1) of the way to
    the second identity's (``p.strands``: the VTK array, its view, the first identity's rest
    shape about its centre and the change to the second's, each (n_p, 3))."""
    if getattr(p, "strands", None) is None:
        return
    arr, view, rel, delta = p.strands
    np.multiply(delta, np.float32(morph), out=view)
    view += rel
    arr.Modified()


def colour_vertices(p, blush: np.ndarray, dark: np.ndarray | None, colours: tuple) -> None:
    """Write a skin part's per-vertex colours (``p.colors (n_p, 3) uint8``, in place): blush
    ``(n_p,)`` and wrinkle darkening ``(n_p,) | None`` through its look-up table ``p.lut``,
    then blended toward the identity morph's second identity (its own table,
    ``p.lut_target``) and toward the tint colour, in sRGB; ``colours`` as
    :meth:`Look.apply` returns them."""
    morph, tint, tint_colour = colours
    p.lut.colors(blush, dark, out=p.colors)
    if not (morph or tint):
        return
    c = p.colors.astype(np.float32)
    if morph and p.lut_target is not None:
        c += morph * (p.lut_target.colors(blush, dark).astype(np.float32) - c)
    if tint:
        c += tint * (np.asarray(tint_colour, np.float32) * 255.0 - c)
    np.copyto(p.colors, np.clip(np.rint(c), 0, 255), casting="unsafe")


def recolour_plain(p, morph: float, tint: float, tint_colour) -> None:
    """A part's actor colour and opacity: its material blended toward the second identity's
    (``p.target``) by ``morph`` and, on skin, toward the tint colour by ``tint``."""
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


def skin_tables(mat, target, vertex_colors: np.ndarray | None, per_vertex_wrinkle: bool):
    """(table, second identity's table | None) of a skin part: what :func:`colour_vertices`
    looks blush and darkening up in. ``vertex_colors (n_p, 3)`` sRGB 0..1 of the part's
    vertices, or None for the material's colour; ``target`` the second identity's Material
    or None; ``per_vertex_wrinkle``: darkening levels in the table (no crease texture)."""
    if vertex_colors is not None:
        return shading.VertexBlush(vertex_colors, mat.blush_color, mat.blush_strength,
                                   dark_max=mat.wrinkle_depth), None
    levels = 16 if per_vertex_wrinkle else 1
    lut = shading.build_skin_lut(mat.color, mat.blush_color, mat.blush_strength,
                                 dark_levels=levels, dark_max=mat.wrinkle_depth)
    lut_target = None
    if target is not None:
        lut_target = shading.build_skin_lut(target.color, target.blush_color,
                                            target.blush_strength, dark_levels=levels,
                                            dark_max=mat.wrinkle_depth)
    return lut, lut_target


def material_morph(character, mesh) -> tuple[str | None, dict]:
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


def material_vertex_colors(mesh) -> np.ndarray | None:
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
