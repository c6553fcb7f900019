"""The offscreen scene really renders: coverage, poses, blush, wrinkles, materials, cameras."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from facer.character import Character, Frame, Mesh
from facer.errors import RenderError, ShapeError, UnknownNameError
from facer.render.options import parse_camera, parse_size
from facer.render.scene import BACKGROUND, Scene

from render_helpers import SIZE, lab, window

pytestmark = pytest.mark.render


def foreground(image: np.ndarray) -> np.ndarray:
    """Pixels that are not the vertical background gradient: (H, W) bool."""
    H = image.shape[0]
    t = np.linspace(1.0, 0.0, H)[:, None, None]  # row 0 is the top (BACKGROUND[1])
    bottom, top = (np.asarray(c) * 255 for c in BACKGROUND)
    bg = (1 - t) * bottom + t * top
    return np.abs(image.astype(float) - bg).max(axis=2) > 24


def test_image_is_not_blank_and_the_face_fills_the_frame(scene, rig):
    image = scene.render(rig.evaluate({}))
    assert image.shape == (SIZE[1], SIZE[0], 3) and image.dtype == np.uint8
    mask = foreground(image)
    rows, cols = np.nonzero(mask)
    height = (rows.max() - rows.min() + 1) / SIZE[1]
    centre = ((cols.min() + cols.max()) / 2 / SIZE[0], (rows.min() + rows.max()) / 2 / SIZE[1])
    # framed from the bind-pose points with a margin of 8 %: the head spans ~1/1.08 of the
    # height (a sphere's silhouette, seen in perspective, a little less), centred
    assert 0.84 <= height <= 0.95, height
    assert abs(centre[0] - 0.5) < 0.04 and abs(centre[1] - 0.5) < 0.04, centre
    assert image[mask].std() > 10  # shaded, not a flat silhouette


@pytest.mark.parametrize("aa", ["none", "ssaa"])
def test_the_background_is_vtks_own_gradient_pixel_for_pixel(rig, aa):
    """The gradient drawn last (behind the head) is the one VTK draws first, dither and all."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonCore import vtkUnsignedCharArray
    from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow

    with Scene(rig, size=SIZE, aa=aa) as sc:
        face = sc.render(rig.evaluate({}))
        for part in sc._parts:
            part.actor.VisibilityOff()
        empty = sc.render(rig.evaluate({}))
    ren = vtkRenderer()
    ren.GradientBackgroundOn()
    ren.SetBackground(*BACKGROUND[0])
    ren.SetBackground2(*BACKGROUND[1])
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetMultiSamples(0)
    ss = 2 if aa == "ssaa" else 1
    win.SetSize(SIZE[0] * ss, SIZE[1] * ss)
    win.AddRenderer(ren)
    win.Render()
    pixels = vtkUnsignedCharArray()
    win.GetPixelData(0, 0, SIZE[0] * ss - 1, SIZE[1] * ss - 1, 0, pixels, 0)
    win.Finalize()
    vtk_gradient = vtk_to_numpy(pixels).reshape(SIZE[1] * ss, SIZE[0] * ss, 3)[::-1]
    if ss == 2:
        from PIL import Image

        vtk_gradient = np.asarray(Image.fromarray(np.ascontiguousarray(vtk_gradient)).reduce(2))
    np.testing.assert_array_equal(empty, vtk_gradient)
    # and the head is drawn in front of it
    assert foreground(face).mean() > 0.2 and not foreground(empty).any()


def test_pose_change_changes_the_image(scene, rig):
    a = scene.render(rig.evaluate({}))
    b = scene.render(rig.evaluate({"head.rx": 0.3, "head.ry": 0.5}))
    changed = np.abs(a.astype(int) - b).max(axis=2) > 16
    assert changed.mean() > 0.02  # the eyes moved with the head
    c = scene.render(rig.evaluate({}))
    np.testing.assert_array_equal(a, c)  # and back


def test_updates_in_place_match_a_fresh_scene(scene, rig):
    frames = rig.evaluate({"smile": np.array([0.0, 1.0]), "brow_up_L": np.array([1.0, 0.0])})
    scene.render(frames, 1)
    again = scene.render(frames, 0)
    with Scene(rig, camera="front", size=SIZE, aa="none") as fresh:
        first = fresh.render(frames, 0)
    np.testing.assert_array_equal(again, first)


def test_blush_reddens_the_cheeks(scene, rig):
    cheek = rig.mesh.points[np.argmin(((rig.mesh.points - (3.5, -1.0, 10.0)) ** 2).sum(1))]
    at = scene.project(cheek[None])[0]
    neutral = lab(window(scene.render(rig.evaluate({})), at, 4))
    flushed = lab(window(scene.render(rig.evaluate({"flush": 1.0})), at, 4))
    gain = flushed[..., 1].mean() - neutral[..., 1].mean()
    assert gain > 8.0, f"cheek a* rose by {gain:.1f}"
    # far from the cheeks (the top of the head) nothing changes
    top = scene.project(np.array([[0.0, 9.0, 4.0]]))[0]
    a0 = lab(window(scene.render(rig.evaluate({})), top, 3))[..., 1].mean()
    a1 = lab(window(scene.render(rig.evaluate({"flush": 1.0})), top, 3))[..., 1].mean()
    assert abs(a1 - a0) < 0.5


def test_wrinkles_darken_the_forehead_band_where_the_au_acts(scene, rig):
    # the brow raisers put wrinkle on the brow band (y 3..6 cm), where the crease map draws
    # glabellar and forehead lines; compare the same geometry with the channel zeroed
    frame = rig.evaluate({"brow_up_L": 1.0, "brow_up_R": 1.0})
    k = frame.channel_names.index("wrinkle")
    channels = frame.channels.copy()
    channels[..., k] = 0
    plain = lab(scene.render(Frame(frame.points, frame.normals, channels,
                                   frame.channel_names)))[..., 0]
    creased = lab(scene.render(frame))[..., 0]
    darker = plain - creased
    lo = scene.project(np.array([[-6.0, 7.0, 7.0]]))[0]  # the upper face: forehead, brows,
    hi = scene.project(np.array([[6.0, 1.0, 9.5]]))[0]   # glabella, crow's feet
    band = np.zeros(darker.shape, bool)
    band[int(lo[1]):int(hi[1]) + 1, int(lo[0]):int(hi[0]) + 1] = True
    assert darker[band].mean() > 0.2
    assert np.percentile(darker[band], 99) > 3.0  # crease lines, ...
    assert darker[band].max() > 8.0
    assert np.median(darker[band]) < 0.5  # ... not a uniform tint
    assert np.abs(darker[~band]).max() < 2.0  # nothing on the lower face
    # and when the AU relaxes the creases go: the neutral pose has no crease darkening
    neutral = rig.evaluate({})
    assert neutral.channel("wrinkle").max() == 0


def test_shading_uses_the_rigs_normals(scene, rig):
    frame = rig.evaluate({})
    lit = scene.render(frame)
    flipped = scene.render(Frame(frame.points, -frame.normals, frame.channels,
                                 frame.channel_names))
    # VTK does not recompute normals: reversed normals light the surface from behind
    assert np.abs(lit.astype(int) - flipped).mean() > 5.0


def test_parts_have_their_own_materials(scene, rig):
    assert {"skin", "sclera"} <= set(scene.parts)
    assert scene.parts["sclera"].color != scene.parts["skin"].color
    image = scene.render(rig.evaluate({}))
    eye = scene.project(np.array([[3.2, 2.0, 10.2]]))[0]
    sclera = lab(window(image, eye, 1))
    cheek = lab(window(image, scene.project(np.array([[3.5, -3.0, 9.3]]))[0], 1))
    assert sclera[..., 0].mean() > cheek[..., 0].mean() + 10  # whiter than skin
    assert abs(sclera[..., 1].mean()) < cheek[..., 1].mean()  # and less red


def test_camera_presets_look_from_the_named_side(rig):
    nose = np.array([[0.0, 0.0, 10.0]])
    with Scene(rig, camera="profile", size=SIZE, aa="none") as side:
        col, _row = side.project(nose)[0]
        image = side.render(rig.evaluate({}))
    # profile from the subject's left (+x): the face points to the left of the image
    assert col < SIZE[0] * 0.4
    assert foreground(image).mean() > 0.2
    with Scene(rig, camera="three-quarter", size=SIZE, aa="none") as tq:
        col_tq = tq.project(nose)[0][0]
    assert col < col_tq < SIZE[0] / 2


def test_anti_aliasing_modes_render_the_same_picture(rig):
    frame = rig.evaluate({})
    images = {}
    for aa in ("none", "fxaa", "ssaa"):
        with Scene(rig, size=SIZE, aa=aa) as sc:
            images[aa] = sc.render(frame).astype(float)
    for aa in ("fxaa", "ssaa"):
        assert np.abs(images[aa] - images["none"]).mean() < 3.0
    # SSAA smooths the silhouette: more in-between values along the edge
    edge = foreground(images["none"].astype(np.uint8))
    edge = edge ^ np.roll(edge, 1, axis=1)
    assert np.abs(images["ssaa"] - images["none"])[edge].mean() > 5.0


def test_face_without_uv_darkens_wrinkles_per_vertex(rig):
    mesh = dataclasses.replace(rig.mesh, uv=None)
    plain = Character("no-uv", mesh, rig.morphs, rig.skeleton, rig.skin, rig.rig, rig.au_map,
                      rig.landmarks)
    with Scene(plain, size=SIZE, aa="none") as sc:
        brow = sc.project(np.array([[0.0, 4.0, 9.2]]))[0]
        a = lab(window(sc.render(plain.evaluate({})), brow, 6))[..., 0].mean()
        b = lab(window(sc.render(plain.evaluate({"brow_up_L": 1.0, "brow_up_R": 1.0})),
                       brow, 6))[..., 0].mean()
    assert b < a - 1.0


def test_bad_input_is_refused(scene, rig):
    frame = rig.evaluate({})
    with pytest.raises(ShapeError):
        scene.render(Frame(frame.points[:, :10], frame.normals[:, :10], frame.channels[:, :10],
                           frame.channel_names))
    with pytest.raises(UnknownNameError):
        parse_camera("behind")
    assert parse_camera("20,10") == (20.0, 10.0)
    assert parse_size("320x240") == (320, 240)
    with pytest.raises(UnknownNameError):
        Scene(rig, aa="msaa16")


def test_a_shader_failure_raises_instead_of_rendering_nothing(rig):
    with Scene(rig, size=(32, 32), aa="none") as sc:
        skin = next(p for p in sc._parts if p.name == "skin")
        skin.actor.GetShaderProperty().AddFragmentShaderReplacement(
            "//VTK::Light::Impl", True, "this is not GLSL", False)
        with pytest.raises(RenderError, match="VTK failed to render"):
            sc.render(rig.evaluate({}))


def test_mesh_without_parts_or_channels_renders_as_skin():
    from facer.testrig import uv_sphere

    p, n, t, uv = uv_sphere(5.0, 10, 16)
    mesh = Mesh(p, n, t, uv)
    with Scene(mesh, size=(48, 32), aa="none") as sc:
        assert set(sc.parts) == {"skin"}
        frame = Frame(p[None].astype(np.float32), n[None].astype(np.float32),
                      np.zeros((1, len(p), 0), np.float32), ())
        image = sc.render(frame)
    assert foreground(image).mean() > 0.2


def test_render_mesh_draws_bare_geometry_with_vertex_colours():
    from facer.render.scene import render_mesh
    from facer.testrig import uv_sphere

    p, _n, t, _uv = uv_sphere(5.0, 16, 24)
    colors = np.where(p[:, :1] > 0, [[0.1, 0.2, 0.9]], [[0.9, 0.2, 0.1]])  # +x blue, -x red
    image = render_mesh(p, t, colors=colors, size=(64, 48), aa="none")
    assert image.shape == (48, 64, 3)
    # the subject's left (+x) is on the image's right from the front
    right = image[20:28, 36:44].reshape(-1, 3).mean(0)
    left = image[20:28, 20:28].reshape(-1, 3).mean(0)
    assert right[2] > right[0] + 40 and left[0] > left[2] + 40


def test_vertex_colours_still_blush(rig):
    colors = np.full((rig.mesh.n_vertices, 3), 0.6)
    with Scene(rig, size=SIZE, aa="none", vertex_colors=colors) as sc:
        cheek = sc.project(np.array([[3.5, -1.0, 9.6]]))[0]
        a = lab(window(sc.render(rig.evaluate({})), cheek, 3))[..., 1].mean()
        b = lab(window(sc.render(rig.evaluate({"flush": 1.0})), cheek, 3))[..., 1].mean()
    assert abs(a) < 3 and b > a + 8  # grey skin, reddened by the blush channel
    with pytest.raises(ShapeError):
        Scene(rig, vertex_colors=np.zeros((3, 3)))


def test_channels_are_read_by_name(scene, rig):
    frame = rig.evaluate({"flush": 1.0, "brow_up_L": 1.0})
    swapped = Frame(frame.points, frame.normals, frame.channels[..., ::-1].copy(),
                    frame.channel_names[::-1])
    np.testing.assert_array_equal(scene.render(frame), scene.render(swapped))
    with pytest.raises(UnknownNameError, match="wrinkle"):
        scene.render(Frame(frame.points, frame.normals, frame.channels[..., 1:],
                           frame.channel_names[1:]))


def test_ctrl_c_during_a_render_is_raised_after_it_not_inside_vtk(tmp_path):
    """A SIGINT that lands while VTK runs one of the scene's Python observers must not let VTK
    end the process ("Caught a Ctrl-C within python"): it is raised once the render is over."""
    import subprocess
    import sys

    script = tmp_path / "ctrl_c.py"
    script.write_text(
        "import os, signal\n"
        "from facer.render.scene import Scene\n"
        "from facer.testrig import test_rig\n"
        "rig = test_rig(12)\n"
        "scene = Scene(rig, size=(48, 32), aa='none')\n"
        "sent = []\n"
        "def interrupt(obj, event):\n"
        "    if not sent:\n"
        "        sent.append(1)\n"
        "        os.kill(os.getpid(), signal.SIGINT)\n"
        "scene._parts[0].actor.GetMapper().AddObserver('UpdateShaderEvent', interrupt)\n"
        "try:\n"
        "    scene.render(rig.evaluate({}))\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted after the render', flush=True)\n"
        "image = scene.render(rig.evaluate({}))\n"  # and the scene still works
        "print('then rendered', image.shape, flush=True)\n")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split("\n")[:2] == ["interrupted after the render",
                                           "then rendered (32, 48, 3)"]


def test_translucent_parts_still_blend_over_the_background():
    """Opaque parts are drawn without GL blending; a part with opacity < 1 still blends."""
    from facer.testrig import uv_sphere

    p, n, t, uv = uv_sphere(5.0, 16, 24)
    frame = Frame(p[None].astype(np.float32), n[None].astype(np.float32),
                  np.zeros((1, len(p), 0), np.float32), ())
    centre = {}
    for opacity in (1.0, 0.4):
        mesh = Mesh(p, n, t, uv, materials={"skin": {"opacity": opacity}})
        with Scene(mesh, size=(64, 48), aa="none") as sc:
            centre[opacity] = sc.render(frame)[24, 32].astype(float)
            for part in sc._parts:
                part.actor.VisibilityOff()
            background = sc.render(frame)[24, 32].astype(float)
    # the translucent sphere lies between the background and the opaque sphere
    share = (centre[0.4] - background) / (centre[1.0] - background)
    assert np.all((share > 0.2) & (share < 0.9)), share


@pytest.mark.parametrize("toward", [1.0, -2.0])
def test_a_face_moved_along_the_view_is_neither_clipped_nor_hidden(rig, toward):
    """The view is framed on the rest pose; a pose that brings the face a head's length toward
    the camera keeps its nose (the near plane follows), one that takes it two lengths away
    stays in front of the backdrop, and the rest pose renders as framed."""
    rest = rig.evaluate({})
    span = float(np.ptp(rest.points[0], axis=0).max())
    moved = dataclasses.replace(rest, points=rest.points + np.float32([0, 0, toward * span]))
    with Scene(rig, camera="front", size=SIZE, aa="none") as sc:
        before = sc.render(rest)
        image = sc.render(moved)
        again = sc.render(rest)
        nose = moved.points[0][np.argmax(moved.points[0][:, 2])]
        col, row = np.round(sc.project(nose[None])[0]).astype(int)
    np.testing.assert_array_equal(again, before)
    fg = foreground(image)
    assert fg[row, col], "the point nearest the camera is not drawn"
    ratio = fg.sum() / foreground(before).sum()
    # nearer, the face is larger (about (2.5 / 1.5)^2 for a head framed at 2.5 lengths);
    # further, smaller, but drawn
    assert (ratio > 1.8) if toward > 0 else (0.05 < ratio < 0.6), ratio
