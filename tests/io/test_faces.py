"""load_face: one entry point for glTF, OBJ sets, CSE169 skins (and the built-in face)."""

from __future__ import annotations

import numpy as np
import pytest

from facer.errors import FormatError
from facer.io.faces import describe_face, face_animations, face_kind, load_face

NEUTRAL = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"
SMILE = "v 0 0 0\nv 1 0 0.5\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"


def obj_set(folder):
    folder.mkdir()
    (folder / "neutral.obj").write_text(NEUTRAL)
    (folder / "mouthSmile_L.obj").write_text(SMILE)
    (folder / "jawOpen.obj").write_text(SMILE.replace("0 1 0\n", "0 0.5 0\n"))
    return folder


def cse169_files(folder):
    folder.mkdir()
    (folder / "head.skel").write_text("balljoint root { }\n")
    (folder / "head.skin").write_text(
        "positions 3 { 0 0 0 1 0 0 0 1 0 }\nnormals 3 { 0 0 1 0 0 1 0 0 1 }\n"
        "skinweights 3 { 1 0 1 1 0 1 1 0 1 }\ntriangles 1 { 0 1 2 }\n"
        "bindings 1 { matrix { 1 0 0 0 1 0 0 0 1 0 0 0 } }\n")
    (folder / "head_eyeBlinkLeft.morph").write_text("positions 1 { 2 0 0.5 0 }\n")
    return folder / "head.skin"


def test_obj_folder_and_neutral_file(tmp_path):
    folder = obj_set(tmp_path / "kit")
    for source in (folder, folder / "neutral.obj"):
        face = load_face(source)
        assert face.morphs.names == ("jawOpen", "mouthSmileLeft")
        assert face.mesh.n_vertices == 4
    assert face_kind(folder) == ("obj-set", folder)


def test_skin_with_its_skel_and_morphs(tmp_path):
    skin = cse169_files(tmp_path / "c")
    face = load_face(skin)
    assert face.skeleton.names == ("root",) and face.morphs.names == ("eyeBlinkLeft",)
    assert face.au_map.gains("AU45L") == {"eyeBlinkLeft": 1.0}
    # a folder holding one .skin and no OBJ loads the skin
    assert face_kind(tmp_path / "c") == ("cse169", skin)


def test_gltf_with_animations(tmp_path):
    from facer.channel import Channel
    from facer.io.gltf import WeightsAnimation, write_glb

    source = load_face(obj_set(tmp_path / "kit"))
    path = tmp_path / "face.glb"
    write_glb(path, source, [WeightsAnimation("blink", {"jawOpen": Channel([(0, 0), (1, 1)])})])
    from gltf_consumers import assert_valid

    assert_valid(path)
    face = load_face(path)
    assert face.morphs.names == ("jawOpen", "mouthSmileLeft")
    anims = face_animations(path)
    assert [a.name for a in anims] == ["blink"]
    info = describe_face(face, anims)
    assert info["vertices"] == 4 and info["triangles"] == 2
    assert info["targets"] == ["jawOpen", "mouthSmileLeft"]
    assert "AU26" in info["aus"] and "AU12L" in info["aus"] and "AU12" not in info["aus"]
    assert "AU1" in info["aus_missing"]
    assert info["animations"] == [{"name": "blink", "channels": 2, "span": (0.0, 1.0),
                                   "duration": 1.0, "key_rate": 1.0, "unused": []}]
    assert info["unused"] == []
    np.testing.assert_allclose(info["bounds_cm"], [face.mesh.points.min(0),
                                                   face.mesh.points.max(0)], atol=1e-6)
    np.testing.assert_allclose(face.evaluate({"mouthSmileLeft": 1}).points[0, 1], [1, 0, 0.5],
                               atol=1e-6)


@pytest.mark.parametrize("make, fragment", [
    (lambda p: p / "missing.glb", "file not found"),
    (lambda p: (p / "x.fbx").write_text("") or p / "x.fbx", "expected a face file"),
    (lambda p: (p / "empty").mkdir() or p / "empty", "expected a folder of OBJ shapes"),
])
def test_bad_paths(tmp_path, make, fragment):
    with pytest.raises(FormatError, match=fragment):
        load_face(make(tmp_path))


def test_mismatched_shape_reported_through_load_face(tmp_path):
    folder = obj_set(tmp_path / "kit")
    (folder / "browDown_L.obj").write_text(NEUTRAL.replace("v 0 1 0\n", ""))
    with pytest.raises(FormatError, match=r"shape 'browDown_L'.*expected 4 vertices.*got 3"):
        load_face(folder)
