"""ARKit names: spellings, the shape -> AU table and the AU map of an ARKit-named face."""

from __future__ import annotations

import pytest

from facer.errors import FacerError
from facer.io.arkit import ARKIT_NAMES, arkit_au_entries, arkit_name, load_arkit_table


def test_approximations_are_separate_from_the_capture_table():
    direct = load_arkit_table()
    played = load_arkit_table(approximations=True)
    assert direct["mouthPressLeft"] == {"AU24": 1.0}
    assert played["mouthPressLeft"] == {"AU24": 1.0, "AU23": 0.5}
    assert played["eyeBlinkLeft"] == {"AU45L": 1.0, "AU41L": 0.4, "AU43L": 1.0}
    approximated = {au for row in played.values() for au in row} - {
        au for row in direct.values() for au in row}
    assert approximated == {"AU11L", "AU11R", "AU23", "AU25", "AU27", "AU41L", "AU41R",
                            "AU43L", "AU43R"}


def test_table_has_the_52_names_exactly():
    table = load_arkit_table()
    assert len(ARKIT_NAMES) == 52 == len(set(ARKIT_NAMES))
    assert set(table) == set(ARKIT_NAMES)
    assert table["mouthSmileLeft"] == {"AU12L": 1.0}
    assert table["browInnerUp"] == {"AU1L": 1.0, "AU1R": 1.0}
    assert table["eyeLookOutLeft"] == {"AU61": 1.0} and table["eyeLookInRight"] == {"AU61": 1.0}
    assert table["eyeLookOutRight"] == {"AU62": 1.0} and table["eyeLookInLeft"] == {"AU62": 1.0}
    for none in ("mouthClose", "mouthLeft", "mouthRight"):
        assert table[none] == {}
    assert all(key.startswith("AU") for row in table.values() for key in row)


@pytest.mark.parametrize("spelling, expected", [
    ("mouthSmileLeft", ("mouthSmileLeft", None)),
    ("mouthSmile_L", ("mouthSmileLeft", None)),
    ("MouthSmile_L", ("mouthSmileLeft", None)),
    ("mouthSmile.L", ("mouthSmileLeft", None)),
    ("mouth_smile_left", ("mouthSmileLeft", None)),
    ("mouthSmileL", ("mouthSmileLeft", None)),
    ("eyeBlink-R", ("eyeBlinkRight", None)),
    ("L_eyeBlink", ("eyeBlinkLeft", None)),
    ("blendShape1.jawOpen", ("jawOpen", None)),
    ("head:eyeLookOut_L", ("eyeLookOutLeft", None)),
    ("browInnerUp_L", ("browInnerUp", "L")),
    ("cheekPuffRight", ("cheekPuff", "R")),
    ("mouthLeft", ("mouthLeft", None)),
    ("mouthRoll", None),
    ("smile", None),
    ("jawOpen2", None),
])
def test_arkit_spellings(spelling, expected):
    assert arkit_name(spelling) == expected


def test_every_arkit_name_recognises_itself_and_its_underscore_form():
    for name in ARKIT_NAMES:
        assert arkit_name(name) == (name, None)
        for word, short in (("Left", "_L"), ("Right", "_R")):
            if name.endswith(word):
                assert arkit_name(name[: -len(word)] + short) == (name, None)


def test_au_entries_sides_and_wholes():
    entries = arkit_au_entries(["mouthSmile_L", "mouthSmile_R", "browInnerUp", "cheekPuff_L",
                                "cheekPuff_R", "eyeLookOut_L", "eyeLookIn_R", "mouthClose",
                                "notAShape"])
    assert entries["AU12L"] == {"mouthSmile_L": 1.0}
    assert entries["AU12R"] == {"mouthSmile_R": 1.0}
    assert entries["AU1"] == {"browInnerUp": 1.0} and "AU1L" not in entries
    assert entries["AU34L"] == {"cheekPuff_L": 1.0} and entries["AU34R"] == {"cheekPuff_R": 1.0}
    assert entries["AU61"] == {"eyeLookOut_L": 1.0, "eyeLookIn_R": 1.0}
    assert not any("mouthClose" in row or "notAShape" in row for row in entries.values())


def test_halves_are_dropped_when_the_whole_exists():
    entries = arkit_au_entries({"browInnerUp": "brow", "browInnerUp_L": "brow_L"})
    assert entries == {"AU1": {"brow": 1.0}}


def test_full_arkit_face_serves_every_emotion_prototype_au():
    from facer.dof import DOF, DOFSet
    from facer.facs import AUMap

    au_map = AUMap(arkit_au_entries(ARKIT_NAMES))
    dofs = DOFSet(DOF.morph(n) for n in ARKIT_NAMES)
    prototypes = ["6+12+25", "1+4+15+17", "4+15+11", "1+2+5B+26", "1+2+4+5+7+20+26",
                  "4+5+7+23", "4+5+7+24", "9+15+16", "9+10+17", "R12A+R14A"]
    for code in prototypes:
        values = au_map.to_values(code, dofs)
        assert values.shape == (1, 52) and values.max() > 0, code
    happy = dict(zip(dofs.names, au_map.to_values("6+12", dofs)[0]))
    assert happy["mouthSmileLeft"] == happy["mouthSmileRight"] == 1.0
    assert happy["cheekSquintLeft"] == 1.0 and happy["jawOpen"] == 0.0
    contempt = dict(zip(dofs.names, au_map.to_values("R12A+R14A", dofs)[0]))
    assert contempt["mouthSmileRight"] > 0 and contempt["mouthSmileLeft"] == 0


def test_arkit_obj_face_plays_every_shipped_preset_and_the_plane(tmp_path):
    """An OBJ set with the 52 ARKit shapes (sides spelt _L/_R) plays every emotion preset
    (prototype and variants) through its AU map with no AU missing, and the plane."""
    import numpy as np

    from facer.emotion import EmotionPlane, load_presets, preset_values
    from facer.io.objload import load_obj_set

    n = 60
    grid = np.array([(i % 10, i // 10, 0.0) for i in range(n)])
    faces = "".join(f"f {i + 1} {i + 2} {i + 12} {i + 11}\n" for i in range(49) if i % 10 != 9)

    def obj(points):
        return "".join(f"v {x:g} {y:g} {z:g}\n" for x, y, z in points) + faces

    (tmp_path / "neutral.obj").write_text(obj(grid))
    for k, name in enumerate(ARKIT_NAMES):
        moved = grid.copy()
        moved[k, 2] = 1.0
        file = name.replace("Left", "_L").replace("Right", "_R")
        (tmp_path / f"{file}.obj").write_text(obj(moved))
    face = load_obj_set(tmp_path)
    assert set(face.morphs.names) == set(ARKIT_NAMES)
    presets = load_presets()
    assert len(presets) >= 10
    for preset in presets.values():
        for variant in [None, *preset.variants]:
            values = preset_values(preset, face, variant, missing="error")
            if preset.aus and variant is None:
                assert values.max() > 0, preset.name
    plane = EmotionPlane.for_character(face, presets, missing="error")
    q = np.array([[0.8, 0.45], [-0.65, -0.3], [0.0, 0.0], [0.3, -0.9]])
    blend = plane.blend(q)
    assert blend.shape == (4, len(face.dofs)) and np.isfinite(blend).all()
    happy = dict(zip(face.dofs.names, blend[0]))
    assert happy["mouthSmileLeft"] > 0.5 and happy["mouthSmileRight"] > 0.5
    assert np.allclose(blend[2], 0)
    frame = face.evaluate(blend)
    assert frame.points.shape == (4, n, 3)


@pytest.mark.parametrize("body, where, fragment", [
    ('[jawOpen]\nAU26 = 1.0\n[mouthSmileLeft]\nAU12L = "x"\n', "4:9", "expected a number (gain)"),
    ("[jawOpen]\nAU26 = 1.0\napproximates = 3\n", "3:16", "[jawOpen.approximates]"),
    ("jawOpen = 2\n", "1:11", "expected a table [jawOpen]"),
    ("[jawOpn]\nAU26 = 1.0\n", "1:1", "did you mean jawOpen"),
    ("[jawOpen]\nAU26 = [1.0,\n", "2:13", "invalid TOML"),
])
def test_table_refusals_name_file_line_col(tmp_path, body, where, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    with pytest.raises(FacerError) as info:
        load_arkit_table(path)
    assert str(info.value).startswith(f"{path}:{where}: ") and fragment in str(info.value)
