"""OBJ meshes and blendshape sets."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from facer.errors import FormatError
from facer.io.obj import ObjWarning, parse_obj, vertex_normals
from facer.io.objload import load_obj_set
from facer.io.objset import canonical_part, find_neutral, read_obj_set, shape_names

# A quad (two triangles after the fan) and a triangle on a separate material.
GRID = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]], float)


def obj_text(points, faces="f 1/1/1 2/2/1 3/3/1 4/4/1\nusemtl Eye_L\nf 2/2/1 5/1/1 6/3/1 3/3/1\n",
             eol="\n", header="mtllib face.mtl\nusemtl headMat\n"):
    lines = [header.rstrip("\n")] if header else []
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in points]
    lines += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1", "vn 0 0 1"]
    return eol.join(lines + faces.rstrip("\n").split("\n")) + eol


def test_parse_quads_fan_parts_uv_normals():
    mesh = parse_obj(obj_text(GRID), "g.obj")
    np.testing.assert_array_equal(mesh.points, GRID)
    np.testing.assert_array_equal(mesh.triangles, [[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]])
    assert mesh.face_count == 2
    np.testing.assert_array_equal(mesh.parts["headMat"], [0, 1])
    np.testing.assert_array_equal(mesh.parts["Eye_L"], [2, 3])
    np.testing.assert_array_equal(mesh.uv[:4], [[0, 0], [1, 0], [1, 1], [0, 1]])
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1.0], (6, 1)))
    assert mesh.normals_from == "file"


def test_negative_indices_and_forms():
    text = ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\n"
            "v 0 1 0\nvt 0 0\nvt 1 1\nf 1/1 3/2 -1/-1\n"
            "vn 0 0 1\nf 1//1 2//-1 3//1\n")
    mesh = parse_obj(text)
    np.testing.assert_array_equal(mesh.triangles, [[0, 1, 2], [0, 2, 3], [0, 1, 2]])


@pytest.mark.parametrize("eol", ["\r\n", "\r", "\r\r\n"])
def test_line_endings(eol):
    mesh = parse_obj(obj_text(GRID, eol=eol), "g.obj")
    assert mesh.points.shape == (6, 3) and len(mesh.triangles) == 4


def test_normals_from_faces_without_vn():
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 4 2\n"
    mesh = parse_obj(text)
    assert mesh.normals_from == "faces"
    np.testing.assert_allclose(mesh.normals[2], [0, 0, 1])
    np.testing.assert_allclose(mesh.normals[3], [0, 1, 0])
    np.testing.assert_allclose(mesh.normals[0], np.array([0, 1, 1]) / np.sqrt(2))
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1)


def test_vertex_normals_match_per_triangle_loop():
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(30, 3))
    tris = rng.integers(0, 30, size=(50, 3))
    got = vertex_normals(pts, tris)
    ref = np.zeros((30, 3))
    for a, b, c in tris:
        fn = np.cross(pts[b] - pts[a], pts[c] - pts[a])
        for v in (a, b, c):
            ref[v] += fn
    used = np.linalg.norm(ref, axis=1) > 1e-12
    np.testing.assert_allclose(got[used], ref[used] / np.linalg.norm(ref[used], axis=1)[:, None],
                               atol=1e-12)


def test_uv_seam_keeps_order_and_warns():
    text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0.5 0.5\nf 1/1 2/2 3/3\nf 1/4 3/3 2/2\n"
    with pytest.warns(ObjWarning, match="1 extra texture coordinate"):
        mesh = parse_obj(text)
    assert mesh.points.shape == (3, 3)
    np.testing.assert_array_equal(mesh.uv[0], [0, 0])


def test_unknown_keyword_warns_with_line():
    with pytest.warns(ObjWarning, match=r"x\.obj:2: unknown OBJ keyword 'foo'"):
        parse_obj("v 0 0 0\nfoo 1\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "x.obj")


@pytest.mark.parametrize("text, fragment", [
    ("v 0 0 0\nv 1 0 0\nf 1 2 3\n", "x.obj:3:7: vertex index out of range in corner '3'"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "x.obj:4:7: vertex index out of range"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 1 9\n", "x.obj:4:9: vertex index out of range"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "expected 1..3 or -3..-1"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "x.obj:4: expected at least 3 corners"),
    ("v 0 0\n", "x.obj:1: expected 3 to 7 numbers after 'v', got 2"),
    ("v 0 zero 0\n", "x.obj:1:5: expected a finite number after 'v', got 'zero'"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2 3\n", "same form"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2 2/2 3/2\n", "texture index out of range"),
    ("# nothing\n", "expected 'v' lines, got none"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3.5\n", "whole-number indices"),
])
def test_obj_errors(text, fragment):
    with pytest.raises(FormatError) as err:
        parse_obj(text, "x.obj")
    assert fragment in str(err.value), str(err.value)


# -- blendshape sets ------------------------------------------------------------------------
def write_set(folder, shapes, neutral_name="neutral", prefix=""):
    folder.mkdir(exist_ok=True)
    (folder / f"{prefix}{neutral_name}.obj").write_text(obj_text(GRID))
    for name, pts in shapes.items():
        (folder / f"{prefix}{name}.obj").write_text(obj_text(pts))
    return folder


def moved(index, delta):
    pts = GRID.copy()
    pts[index] += delta
    return pts


def test_obj_set_sparse_deltas(tmp_path):
    folder = write_set(tmp_path / "face", {
        "jawOpen": moved(0, (0, -0.5, 0)),
        "mouthSmile_L": moved(4, (0, 0, 0.25)),
        "tiny": moved(1, (1e-9, 0, 0)),
    })
    objs = read_obj_set(folder)
    assert objs.names == ("jawOpen", "mouthSmile_L", "tiny")
    targets = {t.name: t for t in objs.targets(tol=1e-6)}
    np.testing.assert_array_equal(targets["jawOpen"].indices, [0])
    np.testing.assert_allclose(targets["jawOpen"].positions, [[0, -0.5, 0]])
    assert len(targets["tiny"]) == 0
    smile = targets["mouthSmile_L"]
    # vertex 4 moved out of the plane: its normal and its neighbours' change; position only at 4
    assert 4 in smile.indices
    np.testing.assert_allclose(smile.positions[list(smile.indices).index(4)], [0, 0, 0.25])


def test_obj_set_prefix_and_neutral_rule(tmp_path):
    folder = write_set(tmp_path / "kit", {"eyeBlink_L": moved(2, (0, 0.1, 0))},
                       neutral_name="Neutral", prefix="head_")
    path, prefix = find_neutral(sorted(folder.iterdir()))
    assert path.name == "head_Neutral.obj" and prefix == "head_"
    assert read_obj_set(folder).names == ("eyeBlink_L",)


def test_obj_set_neutral_errors(tmp_path):
    folder = write_set(tmp_path / "none", {"a": GRID}, neutral_name="b")
    (folder / "b.obj").rename(folder / "c.obj")
    with pytest.raises(FormatError, match="expected a neutral OBJ .* got none among a.obj, c.obj"):
        read_obj_set(folder)
    (folder / "base.obj").write_text(obj_text(GRID))
    (folder / "head_base.obj").write_text(obj_text(GRID))
    with pytest.raises(FormatError, match="got several: base.obj, head_base.obj"):
        read_obj_set(folder)
    objs = read_obj_set(folder, neutral="head_base.obj")
    assert set(objs.names) == {"a", "c", "base"}
    # 'neutral' outranks 'base'
    (folder / "neutral.obj").write_text(obj_text(GRID))
    assert find_neutral(sorted(folder.glob("*.obj")))[0].name == "neutral.obj"


def test_obj_set_mismatched_vertex_count_names_shape_and_counts(tmp_path):
    folder = write_set(tmp_path / "bad", {"jawOpen": GRID[:5]})
    with pytest.raises(FormatError) as err:
        read_obj_set(folder)
    msg = str(err.value)
    assert "jawOpen.obj" in msg and "shape 'jawOpen'" in msg
    assert "expected 6 vertices" in msg and "got 5" in msg


def test_obj_set_mismatched_faces(tmp_path):
    folder = write_set(tmp_path / "bad", {})
    (folder / "jawOpen.obj").write_text(obj_text(GRID, faces="f 1 2 3\nf 1 3 4\nf 2 5 6\n"))
    with pytest.raises(FormatError, match=r"shape 'jawOpen': mismatched topology: expected the "
                                          r"neutral's 2 faces \(4 triangles\), got 3 faces"):
        read_obj_set(folder)


def test_obj_set_same_faces_written_differently_is_accepted(tmp_path):
    folder = write_set(tmp_path / "ok", {})
    # the same polygons as the neutral but without vt/vn and with negative indices
    (folder / "jawOpen.obj").write_text(
        obj_text(moved(0, (0, -1, 0)), faces="f -6 -5 -4 -3\nf -5 -2 -1 -4\n", header=""))
    assert read_obj_set(folder).names == ("jawOpen",)


def test_shape_names_normalise_arkit_and_refuse_collisions():
    assert shape_names(["mouthSmile_L", "browInnerUp_R", "myShape", "jawOpen"]) == {
        "mouthSmile_L": "mouthSmileLeft", "browInnerUp_R": "browInnerUpRight",
        "myShape": "myShape", "jawOpen": "jawOpen"}
    with pytest.raises(FormatError, match="'mouthSmile_L' and 'mouthSmileLeft' both name"):
        shape_names(["mouthSmile_L", "mouthSmileLeft"])


def test_canonical_parts():
    names = ("Eye_L_Mat", "teethLower", "Tongue", "Material.001", "iris_R", "head",
             "EyebrowMat", "eyelashes", "upperLip", "mouthInterior", "gums", "Cornea_R")
    assert [canonical_part(m) for m in names] == [
        "sclera", "teeth", "tongue", "skin", "iris", "skin", "brows", "eyelashes", "lips",
        "mouth", "gums", "cornea"]


def test_load_obj_set_character_plays_aus(tmp_path):
    folder = write_set(tmp_path / "arkitFace", {
        "jawOpen": moved(0, (0, -0.5, 0)),
        "mouthSmile_L": moved(4, (0.2, 0.3, 0)),
        "mouthSmile_R": moved(5, (-0.2, 0.3, 0)),
        "custom": moved(1, (0, 0, 1)),
    })
    face = load_obj_set(folder)
    assert face.name == "arkitFace"
    assert face.morphs.names == ("custom", "jawOpen", "mouthSmileLeft", "mouthSmileRight")
    assert set(face.mesh.parts) == {"skin", "sclera"}
    frame = face.evaluate(face.au_map.to_pose("12+26", face.dofs))
    expected = GRID + [[0, -0.5, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0.2, 0.3, 0],
                       [-0.2, 0.3, 0]]
    np.testing.assert_allclose(frame.points[0], expected, atol=1e-6)
    one_side = face.evaluate(face.au_map.to_pose("L12", face.dofs))
    np.testing.assert_allclose(one_side.points[0, 5], GRID[5], atol=1e-6)


def test_non_finite_coordinates_refused(tmp_path):
    with pytest.raises(FormatError, match=r"x\.obj:2:7: expected a finite number after 'v', got 'nan'"):
        parse_obj("v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n", "x.obj")
    folder = write_set(tmp_path / "f", {"jawOpen": GRID})
    (folder / "jawOpen.obj").write_text(obj_text(GRID).replace("v 1 1 0", "v 1 inf 0"))
    with pytest.raises(FormatError, match=r"jawOpen\.obj:\d+:5: expected a finite number"):
        read_obj_set(folder)


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_truncated_or_corrupted_obj_raises_format_error_only(data):
    text = obj_text(GRID)
    cut = data.draw(st.integers(0, len(text)))
    junk = data.draw(st.sampled_from(["", "/", "f 1", "v", "-0", "//", "f 0 0 0\n", "\r", "#"]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObjWarning)
        try:
            parse_obj(text[:cut] + junk + text[cut:], "x.obj")
        except FormatError as err:
            assert str(err).startswith("x.obj")
