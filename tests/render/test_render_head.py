"""The head's parts, rendered: hair, ears and corneas have their materials, the corneas glint,
the hollow between the upper lid and the brow is not a dark ring."""

from __future__ import annotations

import numpy as np
import pytest

from facer.errors import FormatError
from facer.render import shading
from facer.render.scene import Scene

from render_helpers import lab, window

pytestmark = pytest.mark.render


@pytest.fixture(scope="module")
def face():
    from facer.face import builtin_face

    return builtin_face()


@pytest.fixture(scope="module")
def image_and_scene(face):
    with Scene(face, size=(320, 320), aa="none") as sc:
        yield sc.render(face.evaluate({})), sc


def _px(scene, points):
    return np.round(scene.project(np.atleast_2d(points))).astype(int)


def test_hair_ears_and_corneas_have_their_materials(image_and_scene, face):
    image, scene = image_and_scene
    parts = scene.parts
    assert parts["hair"] == shading.DEFAULT_MATERIALS["hair"]
    assert parts["cornea"].glint_only and parts["cornea"].specular_power > 100
    assert parts["ears"].skin  # shaded as skin (and blushes with it)
    L = lab(image)[..., 0]
    # the hair over the forehead is dark against the skin below the hairline
    hair = face.mesh.points[face.mesh.part_vertices("hair")]
    fore = hair[(np.abs(hair[:, 0]) < 1.0) & (hair[:, 2] > 0.0)]
    top = fore[np.argmax(fore[:, 2])]
    c, r = _px(scene, top)[0]
    brow = _px(scene, face.mesh.points[face.landmarks["brow_mid_L"]])[0]
    assert L[r, c] < lab(window(image, (c, (r + brow[1]) // 2), 2))[..., 0].mean() - 20


def test_the_corneas_glint(image_and_scene, face):
    """Each eye carries a small bright highlight on its cornea (the key light, above right,
    lands near the top of the iris, just under the upper lid that covers the iris' top): a
    few pixels near white within the cornea's outline, most of it dark."""
    image, scene = image_and_scene
    L = lab(image)[..., 0]
    from facer.face.cornea import CURVATURE
    from facer.face.sculpt import EYE_RADIUS

    for side in "LR":
        apex = face.mesh.points[face.landmarks[f"eye_{side}"]]
        c = scene.project(apex[None])[0]
        # the cornea's rim (radius ~ R sin(iris angle) ~ 0.6 cm) in pixels at the apex's depth
        rim = scene.project((apex + [CURVATURE * EYE_RADIUS, 0.0, 0.0])[None])[0]
        r = abs(rim[0] - c[0])
        rows, cols = np.mgrid[0:L.shape[0], 0:L.shape[1]]
        iris = L[np.hypot(cols - c[0], rows - c[1]) <= r]
        bright = iris > 85.0
        assert bright.any(), (side, iris.max())
        assert bright.mean() < 0.25 and np.median(iris) < 55.0, side


def test_no_dark_ring_between_the_upper_lid_and_the_brow(image_and_scene, face):
    """The sulcus over the upper lid is in the brow's soft shade, not a dark hole: its
    darkest tenth keeps at least 40 % of the cheek's lightness."""
    image, scene = image_and_scene
    L = lab(image)[..., 0]
    p = face.mesh.points
    skin = face.mesh.part_vertices("skin")
    for side, x in (("L", 3.1), ("R", -3.1)):
        q = p[skin]
        band = skin[(np.abs(q[:, 0] - x) < 1.6) & (q[:, 1] > 1.55) & (q[:, 1] < 2.05)
                    & (q[:, 2] > 7.0)]
        px = _px(scene, p[band])
        dark = np.percentile(L[px[:, 1], px[:, 0]], 10)
        cheek = scene.project(p[face.landmarks[f"cheekbone_{side}"]][None])[0]
        assert dark > 0.4 * lab(window(image, cheek, 3))[..., 0].mean(), side


def test_wrap_is_a_material_key():
    assert shading.material_for("skin", {"wrap": 0.5}).wrap == 0.5
    assert shading.DEFAULT_MATERIALS["skin"].wrap > 0.0
    assert shading.DEFAULT_MATERIALS["sclera"].wrap == 0.0
    with pytest.raises(FormatError, match="wrap"):
        shading.material_for("skin", {"wrap": 2.0})
    with pytest.raises(FormatError, match="glint_only"):
        shading.material_for("cornea", {"glint_only": "yes"})


def test_the_hair_has_strands(image_and_scene, face):
    """The hair is streaked: across the crown, neighbouring pixels differ in lightness at
    least 1.3 times as much as on the same hair drawn without strands (320 px: the
    finest streaks fade out below a pixel)."""
    import dataclasses

    from facer.character import Character

    image, scene = image_and_scene
    hair = face.mesh.points[face.mesh.part_vertices("hair")]
    crown = hair[(hair[:, 2] > 2.0) & (np.abs(hair[:, 0]) < 2.5) & (hair[:, 1] > 9.5)]
    px = _px(scene, crown)

    def roughness(img):
        L = lab(img)[..., 0]
        return np.abs(L[px[:, 1], px[:, 0] + 1] - L[px[:, 1], px[:, 0]]).mean()

    mesh = dataclasses.replace(face.mesh, materials={"hair": {"strands": 0.0}})
    plain = Character(face.name, mesh, face.morphs, face.skeleton, face.skin, face.rig,
                      face.au_map, face.landmarks)
    with Scene(plain, size=(320, 320), aa="none") as sc:
        flat = sc.render(plain.evaluate({}))
    assert roughness(image) > 1.3 * roughness(flat)
