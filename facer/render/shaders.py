"""The GLSL passes of a scene's parts (VTK shader replacements): three-point lighting, the
crease (wrinkle) map, hair strands.

Lighting is three-point, attached to the camera (the same look from every preset): a warm key
light above right, a cool fill light from the left at a third of the key's strength, and a rim
light from behind above that separates the head from the background gradient. It is one GLSL
pass with one specular lobe (VTK's own loop would pay a ``pow`` per light per fragment). The
lights' strengths and colours are render DOFs (:mod:`facer.renderdofs`), set per frame as
uniforms (:func:`light_values`, :func:`set_light_uniforms`).

The crease map is sampled trilinearly without VTK's default 4x anisotropic filtering (on a
software rasteriser that filtering costs about as much as the rest of the frame).
"""

from __future__ import annotations

import numpy as np

from facer import renderdofs

__all__ = ["LIGHTS", "STRAND_COUNT", "STRAND_LENGTH", "install_lighting", "install_strands",
           "install_wrinkle_shader", "light_values", "pass_vertex_attribute",
           "set_light_uniforms"]

# (direction toward the light in view coordinates: +x right, +y up, +z toward the camera;
#  colour and intensity at the render DOFs' defaults, facer.renderdofs)
LIGHTS = tuple((direction, renderdofs.LIGHT_COLOURS[name], renderdofs.LIGHT_INTENSITIES[name])
               for name, direction in (("key", (1.0, 0.9, 1.2)), ("fill", (-1.4, -0.1, 0.9)),
                                       ("rim", (0.4, 1.2, -1.6))))
STRAND_COUNT = 260    # hair streaks round the head
STRAND_LENGTH = 9.0   # noise cells per radian from the crown down (long streaks)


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


def light_values(values: np.ndarray) -> tuple:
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


def set_light_uniforms(uniforms, lights: tuple) -> None:
    for name, (direction, colour) in zip(renderdofs.LIGHT_NAMES, lights):
        uniforms.SetUniform3f(f"{name}Dir", list(direction))
        uniforms.SetUniform3f(f"{name}Color", list(colour))


def install_lighting(actor, wrap: float = 0.0, glint_only: bool = False,
                      lights: tuple | None = None, part_id: int | None = None):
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

    ``part_id`` (0..255, an opaque part of a scene that draws part ids): the fragment's alpha
    is the id (``partId / 255``) instead of its opacity (:mod:`facer.render.masks`).
    """
    sp = actor.GetShaderProperty()
    code = _LIGHTING
    if glint_only:
        code = code.replace(_OUTPUT, _GLINT)
    elif part_id is not None:
        code = code.replace(_OUTPUT, _OUTPUT.replace(", alpha);", ", partId);"))
    sp.AddFragmentShaderReplacement("//VTK::Light::Impl", True, code, False)
    uniforms = sp.GetFragmentCustomUniforms()
    uniforms.SetUniformf("lightWrap", float(wrap))
    if part_id is not None and not glint_only:
        if not 0 <= part_id <= 255:
            raise ValueError(f"part_id: expected 0..255, got {part_id}")
        uniforms.SetUniformf("partId", part_id / 255.0)
    set_light_uniforms(uniforms, light_values(renderdofs.DEFAULTS) if lights is None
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


def pass_vertex_attribute(mapper, actor, array: str, glsl_type: str):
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


def install_strands(actor, mapper, mat) -> None:
    """Hair strands on a part (material ``strands`` > 0): the colour and sheen vary along
    thin streaks running down from the part's top, from its bind-pose positions (a static
    vertex attribute), so they stay on the hair as it moves."""
    sp = pass_vertex_attribute(mapper, actor, "hairPos", "vec3")
    sp.AddFragmentShaderReplacement("//VTK::TCoord::Dec", True,
                                    "//VTK::TCoord::Dec\n" + _STRAND_FUNCTIONS, False)
    sp.AddFragmentShaderReplacement("//VTK::Normal::Impl", True,
                                    "//VTK::Normal::Impl\n" + _STRAND_IMPL, False)
    uniforms = sp.GetFragmentCustomUniforms()
    uniforms.SetUniformf("strandCount", float(STRAND_COUNT))
    uniforms.SetUniformf("strandLength", float(STRAND_LENGTH))
    uniforms.SetUniformf("strandDepth", float(mat.strands))


def install_wrinkle_shader(actor, mapper, mat, crease_map: np.ndarray) -> None:
    """The crease map ``(S1, S0)`` 0..1 of a skin part as a texture, darkening and bumping
    the surface by the per-vertex wrinkle channel (the point-data array ``wrinkle``) times the
    map, by the material's ``wrinkle_depth`` and ``wrinkle_bump``."""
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
    sp = pass_vertex_attribute(mapper, actor, "wrinkle", "float")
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
