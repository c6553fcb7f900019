"""One mesh part of a :class:`~facer.render.scene.Scene` as a VTK actor: its triangles wound
like their normals, its arrays (points, normals, per-vertex colours, the wrinkle channel, the
strands' rest shape) with numpy views the scene writes each frame, its material and shaders
(three-point lighting, crease map, strands), its blending and part id."""

from __future__ import annotations

import numpy as np

from facer.render.look import skin_tables
from facer.render.shaders import install_lighting, install_strands, install_wrinkle_shader
from facer.render.topology import against_normals
from facer.render.vtkutil import blend_setter, id_array_type

__all__ = ["Part", "make_part"]


class Part:
    """One mesh part as a VTK actor, with numpy views on its VTK arrays."""

    __slots__ = ("name", "material", "vid", "poly", "actor", "points", "normals", "colors",
                 "wrinkle", "lut", "crease", "blush_col", "wrinkle_col", "vtk_arrays",
                 "target", "lut_target", "uniforms", "strands")


def make_part(scene, name, mat, tris, points, normals, uv, crease, cull,
              channel_index) -> Part:
    """One part of ``scene`` (a :class:`~facer.render.scene.Scene` being built): the
    triangles ``tris (m_p, 3)`` of part ``name`` (mesh vertex numbering) drawn with material
    ``mat``, its arrays over the mesh's rest ``points``, ``normals`` (n, 3) and ``uv`` (n, 2)
    or None; ``crease`` the part's crease map (or None), ``cull`` whether back faces are
    culled, ``channel_index`` {channel name: column}."""
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
    from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper

    p = Part()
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
    flip = against_normals(tris, points, normals)
    local[flip] = local[flip][:, [0, 2, 1]]
    cells = vtkCellArray()
    conn = numpy_to_vtk(local.ravel(), deep=True, array_type=id_array_type())
    cells.SetData(3, conn)
    poly.SetPolys(cells)
    nrm_arr, p.normals = vtk_array(normals[p.vid], "Normals")
    poly.GetPointData().SetNormals(nrm_arr)

    mapper = vtkPolyDataMapper()
    mapper.SetInputData(poly)
    mapper.AddObserver("ErrorEvent", scene._on_vtk_error)
    mapper.ScalarVisibilityOff()
    if not scene._shift_scale:
        mapper.SetVBOShiftScaleMethod(vtkPolyDataMapper.DISABLE_SHIFT_SCALE)
    # opaque parts are drawn without blending (a software rasteriser would read back and
    # blend every fragment it writes); set per draw, since VTK keeps blending on
    p.target = scene._look.morph_targets.get(name)
    translucent = mat.opacity < 1.0 or (p.target is not None and p.target.opacity < 1.0)
    # a scene drawing ids (it has no translucent part: masks.ids_problem) writes each part's
    # id as its alpha, except the cornea's glints
    names_pixels = scene._id_of is not None and not mat.glint_only
    mapper.AddObserver("UpdateShaderEvent", blend_setter(
        scene, translucent, None if scene._id_of is None else names_pixels))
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
    p.uniforms = install_lighting(actor, mat.wrap, mat.glint_only, scene._look.lights,
                                  scene._id_of[name] if names_pixels else None)
    p.strands = None
    if mat.strands > 0.0 and len(p.vid):
        # the strands' noise is laid out over the hair's rest shape (so an expression
        # does not make it swim); under an identity morph, the rest shape morphs too
        rel = points[p.vid] - points[p.vid].mean(axis=0)
        h_arr, h_view = vtk_array(rel.astype(np.float32), "hairPos", dynamic=False)
        poly.GetPointData().AddArray(h_arr)
        install_strands(actor, mapper, mat)
        delta = scene._look.rest_delta(scene.character, len(points))
        if delta is not None and np.any(delta[p.vid]):
            d = delta[p.vid] - delta[p.vid].mean(axis=0)
            p.strands = (h_arr, h_view, rel.astype(np.float32), d.astype(np.float32))
    p.colors = p.wrinkle = p.lut = p.crease = p.lut_target = None
    p.blush_col = channel_index.get("blush") if mat.skin else None
    p.wrinkle_col = channel_index.get("wrinkle") if mat.skin and crease is not None \
        else None

    if mat.skin and (p.blush_col is not None or p.wrinkle_col is not None):
        part_uv = None if uv is None else uv[p.vid]
        per_vertex_wrinkle = p.wrinkle_col is not None and part_uv is None
        if per_vertex_wrinkle:
            p.crease = crease[p.vid]  # (n_p,) crease value at each vertex
        vc = None if scene._vertex_colors is None else scene._vertex_colors[p.vid]
        p.lut, p.lut_target = skin_tables(mat, p.target, vc, per_vertex_wrinkle)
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
            install_wrinkle_shader(actor, mapper, mat, crease)
    elif scene._vertex_colors is not None:  # fixed per-vertex colours
        rgb = np.round(scene._vertex_colors[p.vid] * 255.0).astype(np.uint8)
        col_arr, _ = vtk_array(rgb, "Colors", dynamic=False)
        poly.GetPointData().SetScalars(col_arr)
        mapper.ScalarVisibilityOn()
        mapper.SetColorModeToDirectScalars()
        mapper.SetScalarModeToUsePointData()
    p.poly, p.actor = poly, actor
    return p
