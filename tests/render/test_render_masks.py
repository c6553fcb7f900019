"""Part ids drawn in the picture's own pass against a mask pass of their own (a second
renderer that draws every triangle again with its id as a flat colour)."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from facer.errors import RenderError

pytestmark = pytest.mark.render

SIZE = (96, 96)


@pytest.fixture(scope="module")
def face():
    from facer import builtin_face

    return builtin_face()


@pytest.fixture(scope="module")
def frame(face):
    # lips apart and the jaw down: teeth, tongue and the mouth's inside show; eyes open
    values = face.au_map.to_values({"AU12": 0.8, "AU25": 1.0, "AU26": 0.7, "AU6": 0.4},
                                   face.dofs)
    return face.evaluate(values)


def with_materials(face, **materials):
    """The face (a shallow copy) with some parts' materials replaced."""
    out = copy.copy(face)
    out.mesh = dataclasses.replace(face.mesh,
                                   materials={**dict(face.mesh.materials), **materials})
    return out


def both(face, frame, camera, aa):
    """(picture without ids, picture with ids, ids of the picture pass, ids of the mask pass)."""
    from facer.render.masks import PartMasks
    from facer.render.scene import Scene

    with Scene(face, camera=camera, size=SIZE, aa=aa, wrinkle_map_size=64) as plain, \
            Scene(face, camera=camera, size=SIZE, aa=aa, wrinkle_map_size=64, ids=True) as sc:
        picture = plain.render(frame)
        with_ids = sc.render(frame)
        with PartMasks(plain) as masks:
            separate, _ = masks.render(frame)
        return picture, with_ids, sc.part_ids(), separate


@pytest.mark.parametrize("camera", ["front", "three-quarter", "profile"])
def test_ids_of_the_picture_pass_are_those_of_a_pass_of_their_own(face, frame, camera):
    """Without supersampling every pixel's id is the one the separate pass draws (the cornea's
    glints keep the iris and pupil beneath them, the backdrop is 0), and drawing the ids
    leaves the picture byte for byte as it was."""
    from facer.render.masks import PART_IDS

    picture, with_ids, ids, separate = both(face, frame, camera, "none")
    assert np.array_equal(picture, with_ids)
    assert np.array_equal(ids, separate)
    present = set(np.unique(ids).tolist())
    assert {PART_IDS[p] for p in ("background", "skin", "lips", "hair", "sclera")} <= present
    if camera == "front":
        assert {PART_IDS[p] for p in ("iris", "pupil", "teeth", "brows")} <= present


def test_the_cornea_glints_are_drawn_but_not_named(face, frame):
    """The glint pixels (brighter with the cornea than without it) keep the id beneath."""
    from facer.render.masks import PART_IDS
    from facer.render.scene import Scene

    with Scene(face, size=(256, 256), aa="none", wrinkle_map_size=64, ids=True) as sc:
        shown = sc.render(frame).astype(int)  # (a glint is a few pixels at this size)
        ids = sc.part_ids()
        for part in sc._parts:
            if part.name == "cornea":
                part.actor.VisibilityOff()
        bare = sc.render(frame).astype(int)
        assert np.array_equal(sc.part_ids(), ids)
    glint = (shown - bare).sum(axis=2) > 30
    assert glint.sum() >= 2
    assert set(np.unique(ids[glint]).tolist()) <= {PART_IDS[p] for p in ("iris", "pupil",
                                                                          "sclera")}


def test_supersampled_ids_differ_from_one_sample_per_pixel_only_along_part_edges(face, frame):
    """Under SSAA a pixel takes the id most of its four samples show: against the separate
    pass (one sample at the pixel's centre) pixels differ only where parts meet (8 % of the
    pixels there at this size)."""
    picture, with_ids, ids, separate = both(face, frame, "three-quarter", "ssaa")
    assert np.array_equal(picture, with_ids)
    differ = ids != separate
    edge = np.zeros_like(differ)
    padded = np.pad(separate, 1, mode="edge")
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            edge |= padded[dy:dy + SIZE[1], dx:dx + SIZE[0]] != separate
    assert not (differ & ~edge).any()
    assert differ.sum() < 0.25 * edge.sum() and differ.mean() < 0.02


def test_reduce_ids_takes_the_majority_of_four_samples():
    from facer.render.masks import reduce_ids

    blocks = {  # (top-left, top-right, bottom-left, bottom-right) -> id
        (1, 1, 1, 1): 1, (1, 1, 2, 3): 1, (2, 1, 1, 3): 1, (2, 3, 1, 1): 1,
        (2, 1, 3, 1): 1, (1, 2, 2, 1): 1, (2, 2, 1, 1): 2, (4, 3, 2, 1): 4, (0, 5, 5, 5): 5,
    }
    full = np.zeros((2, 2 * len(blocks)), np.uint8)
    for k, (a, b, c, d) in enumerate(blocks):
        full[:, 2 * k:2 * k + 2] = [[a, b], [c, d]]
    assert reduce_ids(full, 2).tolist() == [list(blocks.values())]
    assert np.array_equal(reduce_ids(full, 1), full)


def test_scenes_that_cannot_draw_ids_say_why(face):
    from facer.render.masks import ids_problem
    from facer.render.scene import Scene

    assert ids_problem(face, "ssaa") is None
    assert "FXAA" in ids_problem(face, "fxaa")
    veiled = with_materials(face, brows={"opacity": 0.6}, hair={"opacity": 0.3})
    assert "brows, hair" in ids_problem(veiled, "none")
    with pytest.raises(RenderError, match="brows"):
        Scene(veiled, size=SIZE, ids=True)
    with Scene(face, size=SIZE) as sc, pytest.raises(RenderError, match="ids=True"):
        sc.part_ids()
    with Scene(face, size=SIZE, ids=True) as sc, pytest.raises(RenderError, match="render"):
        sc.part_ids()


@pytest.mark.parametrize("s", [1, 2])
def test_visibility_is_the_nearest_surface_in_the_samples_around_each_point(face, s):
    """:func:`visible` against a loop over the points, each with its own window of samples
    (points at the image's edges and outside it among them)."""
    from facer.render.masks import visible
    from facer.render.scene import Scene

    with Scene(face, camera="30,10", size=(64, 48), aa="ssaa" if s == 2 else "none") as sc:
        sc.render(face.evaluate(None))
        depth = sc.depth()
        camera = sc.vtk_camera
        rng = np.random.default_rng(s)
        points = np.vstack([face.mesh.points[rng.choice(face.mesh.n_vertices, 300)],
                            rng.uniform(-30, 30, (60, 3))])
        got = visible(camera, (64, 48), points, depth)
        m = camera.GetCompositeProjectionTransformMatrix(64 / 48, -1.0, 1.0)
        M = np.array([[m.GetElement(r, c) for c in range(4)] for r in range(4)])
        near, far = camera.GetClippingRange()
    h, w = depth.shape

    def distance(zw):
        return 2.0 * near * far / (far + near - (2.0 * zw - 1.0) * (far - near))

    for p, g in zip(points, got):
        q = M @ np.r_[p, 1.0]
        x, y, z = q[:3] / q[3]
        col, row = (x + 1) / 2 * 64, (1 - y) / 2 * 48
        if not (0 <= col < 64 and 0 <= row < 48 and abs(z) <= 1):
            assert not g
            continue
        r0, c0 = int(np.floor(row * s)), int(np.floor(col * s))
        window = depth[max(r0 - s, 0):r0 + s + 1, max(c0 - s, 0):c0 + s + 1]
        assert g == bool((distance(window) >= distance((z + 1) / 2) - 0.25).any())
    assert 0 < got.sum() < len(points)


def test_a_re_aimed_scene_keeps_no_ids_of_its_last_frame(face, frame):
    """The alpha is cleared with the picture each frame (the last draw leaves alpha writes
    off): ids after turning the camera are those of a scene made at that view."""
    from facer.render.scene import Scene

    with Scene(face, camera="front", size=SIZE, aa="ssaa", wrinkle_map_size=64, ids=True) as sc:
        sc.render(frame)
        sc.set_camera("profile")
        sc.render(frame)
        turned = sc.part_ids()
    with Scene(face, camera="profile", size=SIZE, aa="ssaa", wrinkle_map_size=64,
               ids=True) as sc:
        sc.render(frame)
        assert np.array_equal(turned, sc.part_ids())
