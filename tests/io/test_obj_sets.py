"""OBJ sets as published: neutral names, identity shapes, materials and transparency, the
numpy vertex parser, the parsed-set cache."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from facer.errors import FormatError
from facer.io.faces import describe_face, load_face
from facer.io.obj import parse_obj, read_obj_points
from facer.io.objload import load_obj_set
from facer.io.objset import find_neutral, read_obj_set

# two quads and four triangles on six materials, as an eye rig ships them
PTS = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0],
                [0, 2, 0], [1, 2, 0]], float)
FACES = """usemtl Face
f 1 2 3 4
usemtl EyeOcclusion_Mat
f 2 5 6
usemtl lacrimal_fluid
f 2 6 3
usemtl Cornea
f 4 3 8
usemtl Iris
f 4 8 7
usemtl Eyelashes
f 3 6 8
"""
MTL = """# a few materials
newmtl Face
Kd 0.8 0.6 0.5
newmtl EyeOcclusion_Mat
d 0.3
newmtl Eyelashes
Tr 0.75
"""


def obj(points, faces=FACES, header="mtllib eyes.mtl\n"):
    return header + "".join(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in points) + faces


def ict_like(folder, n_identity=3):
    folder.mkdir()
    (folder / "eyes.mtl").write_text(MTL)
    (folder / "generic_neutral_mesh.obj").write_text(obj(PTS))
    for name, (v, d) in {"jawOpen": (0, (0, -0.5, 0)), "eyeBlink_L": (3, (0, -0.2, 0)),
                         "mouthSmile_R": (1, (0.1, 0.1, 0))}.items():
        p = PTS.copy()
        p[v] += d
        (folder / f"{name}.obj").write_text(obj(p))
    for i in range(n_identity):
        p = PTS * (1 + 0.01 * (i + 1))
        (folder / f"identity{i:03d}.obj").write_text(obj(p))
    return folder


def test_a_published_set_finds_its_neutral_and_keeps_identity_apart(tmp_path):
    face = load_obj_set(ict_like(tmp_path / "ict"))
    kinds = {d.name: d.kind for d in face.dofs}
    assert kinds["jawOpen"] == "morph" and kinds["mouthSmileRight"] == "morph"
    assert [n for n, k in kinds.items() if k == "identity"] == [
        "identity000", "identity001", "identity002"]
    assert face.dofs["identity001"].min == -3 and face.dofs["identity001"].max == 3
    # the AU map plays expressions only
    au_dofs = {d for key in face.au_map.keys for d in face.au_map.gains(key)}
    assert au_dofs and not any(d.startswith("identity") for d in au_dofs)
    info = describe_face(face)
    assert info["identity_shapes"] == ["identity000", "identity001", "identity002"]
    assert "identity000" not in info["targets"] and "jawOpen" in info["targets"]
    # an identity DOF moves the face, as published
    moved = face.evaluate({"identity002": 1.0}).points[0]
    np.testing.assert_allclose(moved, PTS * 1.03, atol=1e-6)


def test_info_lists_identity_shapes_on_their_own_line(tmp_path, capsys):
    from facer.cli import main

    folder = ict_like(tmp_path / "ict")
    assert main(["info", str(folder)]) == 0
    lines = capsys.readouterr().out.splitlines()
    identity = [ln for ln in lines if ln.startswith("identit")]
    targets = [ln for ln in lines if ln.startswith("targets")]
    assert identity == ["identities  3: identity000, identity001, identity002"]
    assert "identity" not in targets[0] and "jawOpen" in targets[0]


def test_identity_dofs_are_never_driven_by_an_au_map(tmp_path):
    from facer.facs import AUMap

    face = load_obj_set(ict_like(tmp_path / "ict"))
    with pytest.raises(FormatError, match="'identity000' is an identity DOF"):
        AUMap({"AU26": {"identity000": 1.0}}).validate(face.dofs)


def test_neutral_rule_covers_published_names(tmp_path):
    for stem, prefix in (("generic_neutral_mesh", ""), ("head_neutral", "head_"),
                         ("headNeutral", "head"), ("Neutral", ""), ("mesh-basis", "mesh-")):
        hit, got = find_neutral([tmp_path / "jawOpen.obj", tmp_path / f"{stem}.obj",
                                 tmp_path / "identity000.obj"])
        assert (hit.stem, got) == (stem, prefix)
    # words, not substrings: no neutral in 'database' or 'restless'
    with pytest.raises(FormatError, match="got none"):
        find_neutral([tmp_path / "database.obj", tmp_path / "restless.obj"])


def test_long_name_lists_are_cut(tmp_path):
    folder = tmp_path / "many"
    folder.mkdir()
    for i in range(157):
        (folder / f"shape{i:03d}.obj").write_text(obj(PTS))
    with pytest.raises(FormatError) as err:
        read_obj_set(folder)
    msg = str(err.value)
    assert "(157 in all)" in msg and "shape000.obj" in msg and "shape100.obj" not in msg
    assert len(msg) < 400
    face = load_face(folder, neutral="shape005.obj")
    assert "shape005" not in face.morphs.names and len(face.morphs.names) == 156


def test_parts_and_transparent_layers(tmp_path):
    face = load_obj_set(ict_like(tmp_path / "ict", n_identity=0))
    parts = face.mesh.parts
    assert set(parts) == {"skin", "eye_occlusion", "tear_film", "cornea", "iris", "eyelashes"}
    mats = face.mesh.materials
    assert mats["eye_occlusion"]["opacity"] == pytest.approx(0.3)      # the .mtl's d
    assert mats["eyelashes"]["opacity"] == pytest.approx(0.25)         # 1 - Tr
    assert mats["tear_film"]["opacity"] == pytest.approx(0.1)          # by name
    assert mats["cornea"]["opacity"] == pytest.approx(0.15)
    assert "skin" not in mats and "iris" not in mats                   # opaque


def test_the_renderer_draws_those_layers_see_through(tmp_path):
    from facer.render.shading import material_for

    face = load_obj_set(ict_like(tmp_path / "ict", n_identity=0))
    for part in ("eye_occlusion", "tear_film", "cornea", "eyelashes"):
        assert material_for(part, face.mesh.materials.get(part)).opacity < 1.0
    assert material_for("iris", face.mesh.materials.get("iris")).opacity == 1.0


def test_cached_set_is_read_back_and_refreshed_when_a_file_changes(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    monkeypatch.setenv("FACER_CACHE_DIR", str(cache))
    folder = ict_like(tmp_path / "ict")
    first = load_obj_set(folder)
    entries = list(cache.glob("objset-*.arrays"))
    assert len(entries) == 1
    again = load_obj_set(folder)
    assert again.morphs.names == first.morphs.names
    assert [d.kind for d in again.dofs] == [d.kind for d in first.dofs]
    np.testing.assert_array_equal(again.evaluate({"jawOpen": 1.0}).points,
                                  first.evaluate({"jawOpen": 1.0}).points)
    assert again.mesh.materials == first.mesh.materials
    # an edited shape (new size and time) is a new entry, read from the files
    p = PTS.copy()
    p[0] += (0, -1.0, 0)
    (folder / "jawOpen.obj").write_text(obj(p) + "# edited\n")
    st_ = os.stat(folder / "jawOpen.obj")
    os.utime(folder / "jawOpen.obj", ns=(st_.st_atime_ns, st_.st_mtime_ns + 10**9))
    edited = load_obj_set(folder)
    assert len(list(cache.glob("objset-*.arrays"))) == 2
    assert edited.evaluate({"jawOpen": 1.0}).points[0, 0, 1] == pytest.approx(-1.0)
    # a damaged entry (cut short, or not one at all) is rebuilt
    for damage in (lambda b: b[:-1000], lambda b: b"not a cache entry"):
        for e in cache.glob("objset-*.arrays"):
            e.write_bytes(damage(e.read_bytes()))
        rebuilt = load_obj_set(folder)
        assert rebuilt.morphs.names == edited.morphs.names
        np.testing.assert_array_equal(rebuilt.evaluate({"jawOpen": 1.0}).points,
                                      edited.evaluate({"jawOpen": 1.0}).points)
    monkeypatch.setenv("FACER_CACHE_DIR", "")
    assert load_obj_set(folder).morphs.names == edited.morphs.names


# -- the numpy vertex reader ---------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(*[st.floats(-1e300, 1e300)] * 3),
                min_size=1, max_size=30),
       st.sampled_from(["{:.6f}", "{!r}", "{:.3e}", "{:+.9g}", "{:g}", "{:.0f}", "{:E}"]))
def test_fast_points_equal_float(tmp_path_factory, rows, fmt):
    p = tmp_path_factory.mktemp("h") / "s.obj"
    text = "".join("v " + " ".join(fmt.format(x) for x in r) + "\n" for r in rows)
    p.write_text(text + "vt 0 0\nf 1 1 1\n")
    points = read_obj_points(p)[0]
    np.testing.assert_array_equal(points, [[float(fmt.format(x)) for x in r] for r in rows])


@pytest.mark.parametrize("body", [
    "v 1 2 3\nv -4.5 5e-3 +6\nv .5 7. -0\n",
    "v 1 2 3 1\nv 4 5 6 1\nv 7 8 9 1\n",            # w
    "v 1 2 3 0.5 0.5 0.5\nv 4 5 6 1 1 1\nv 7 8 9 0 0 0\n",   # colours
    "v\t1\t2\t3\r\nv 4 5 6\r\nvt 0 0\r\nv 7 8 9\r\n",  # tabs, CRLF, interleaved
    "# c\nv 1 2 3 # trailing comment\n  v 4 5 6\nv 7 8 \\\n9\n",  # comment, indent, continuation
    "v 1_0 2 3\nv 4 5 6\nv 7 8 9\n",                 # what float() reads, not loadtxt
    "v 1 2 3 4\nv 5 6 7\nv 8 9 1 1\n",               # uneven lines
    "v 1 2 3\nvn 0 0 1\nv 4 5 6\nvt 0 0\nv 7 8 9\nvn 0 1 0\nvn 1 0 0\n",  # runs of v lines
])
def test_fast_points_equal_the_line_parser(tmp_path, body):
    p = tmp_path / "s.obj"
    p.write_text(body + "f 1 2 3\n")
    points, _n, _faces, count = read_obj_points(p)
    np.testing.assert_array_equal(points, parse_obj(body + "f 1 2 3\n").points)
    assert count == 1


@pytest.mark.parametrize("line, col, fragment", [
    ("v 1 abc 3", 5, "got 'abc'"),
    ("v 1 2 1e999", 7, "got '1e999'"),
    ("v 1 2", None, "expected 3 to 7 numbers"),
    ("v 1 nan 3", 5, "got 'nan'"),
    ("v 1.2.3 0 3", 3, "got '1.2.3'"),
])
def test_bad_vertex_in_a_shape_is_located(tmp_path, line, col, fragment):
    p = tmp_path / "s.obj"
    p.write_text(f"v 0 0 0\n{line}\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(FormatError, match=fragment) as err:
        read_obj_points(p)
    assert str(err.value).startswith(f"{p}:2:{col}:" if col else f"{p}:2:")


def test_lines_of_uneven_length_are_not_read_as_rows_of_three(tmp_path):
    # 16 numbers on 4 lines, four tokens a line on average: still a located error
    p = tmp_path / "s.obj"
    p.write_text("v 0 0 0\nv 1 2 3 4\nv 5 6\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(FormatError, match="expected 3 to 7 numbers") as err:
        read_obj_points(p)
    assert str(err.value).startswith(f"{p}:3:")


def test_face_index_beyond_64_bits_is_located():
    with pytest.raises(FormatError, match=r"x.obj:4:7: vertex index out of range .* got "
                                          r"18446744073709551616"):
        parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 18446744073709551616\n", "x.obj")


def test_cached_entry_without_its_packing_is_packed_again(tmp_path, monkeypatch):
    from facer.io.facecache import read_arrays, write_arrays

    cache = tmp_path / "cache"
    monkeypatch.setenv("FACER_CACHE_DIR", str(cache))
    folder = ict_like(tmp_path / "ict")
    first = load_obj_set(folder)
    (entry,) = cache.glob("objset-*.arrays")
    arrays = read_arrays(entry)
    assert {"packed_P_data", "packed_N_indptr", "packed_C_indices"} <= set(arrays)
    write_arrays(entry, {k: v for k, v in arrays.items() if k != "packed_N_data"})
    again = load_obj_set(folder)
    np.testing.assert_array_equal(again.evaluate({"jawOpen": 1.0}).normals,
                                  first.evaluate({"jawOpen": 1.0}).normals)
