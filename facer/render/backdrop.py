"""The background gradient of a :class:`~facer.render.scene.Scene`, drawn after the head."""

from __future__ import annotations

import numpy as np

from facer.errors import RenderError
from facer.render.vtkutil import blend_setter, ctrl_c_after_render, id_array_type

__all__ = ["install_backdrop"]


def install_backdrop(scene) -> None:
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

    win, ren = scene._win, scene._ren
    for p in scene._parts:
        p.actor.VisibilityOff()
    try:
        with ctrl_c_after_render():
            win.Render()
        scene._raise_vtk_errors()
        w, h = win.GetSize()
        gradient = vtkUnsignedCharArray()
        if not win.GetPixelData(0, 0, w - 1, h - 1, 0, gradient, 0):
            raise RenderError("reading the background back from the render window failed")
    finally:
        for p in scene._parts:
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
    cells.SetData(3, numpy_to_vtk(conn, deep=True, array_type=id_array_type()))
    poly.SetPolys(cells)
    mapper = vtkPolyDataMapper()
    mapper.SetInputData(poly)
    mapper.ScalarVisibilityOff()
    mapper.AddObserver("ErrorEvent", scene._on_vtk_error)
    # where ids are drawn, the clear alpha stays: id 0 (VTK discards fragments of alpha 0)
    mapper.AddObserver("UpdateShaderEvent", blend_setter(
        scene, False, None if scene._id_of is None else False))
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
    scene._backdrop = (vtk_to_numpy(pts).reshape(4, 3), poly)
