"""CSE169 readers: tokenizer, .skel, .skin, .morph, .anim and the assembled character."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from facer.errors import FormatError
from facer.io import cse169
from facer.io.cse169 import CSE169Warning, Token, parse_anim, parse_morph, parse_skel, parse_skin, tokenize


# -- tokenizer ------------------------------------------------------------------------------
def test_tokenize_line_endings_and_glued_braces():
    text = "a\r\rb\r\r\nc{d}}\r\n e\n\tf"
    assert tokenize(text, "x") == [
        Token("a", 1, 1), Token("b", 3, 1), Token("c", 4, 1), Token("{", 4, 2),
        Token("d", 4, 3), Token("}", 4, 4), Token("}", 4, 5), Token("e", 5, 2),
        Token("f", 6, 2),
    ]


def test_tokenize_glued_brace_after_number():
    assert [t.text for t in tokenize("channel 14{ keys 0 {}}")] == [
        "channel", "14", "{", "keys", "0", "{", "}", "}"]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from(["\n", "\r\n", "\r", "\r\r\n"]), min_size=1, max_size=12),
       st.sampled_from([" ", "\t", "  \t"]))
def test_tokenize_counts_lines_for_every_ending(endings, pad):
    # one token per line; a token after k line ends is on line k + 1
    text = "w0"
    for k, end in enumerate(endings, 1):
        text += end + pad + f"w{k}"
    toks = tokenize(text)
    assert [t.line for t in toks] == list(range(1, len(endings) + 2))
    assert all(t.col == 1 + len(pad) for t in toks[1:])


# -- .skel ----------------------------------------------------------------------------------
SKEL = (
    "balljoint root {\r"
    "\toffset 0 1 0\r"
    "\tboxmin -1 -1 -1\r"
    "\tpos 4 5 6\r"                     # unknown keyword with numbers
    "\trotxlimit -0.5 0.5\r"
    "\tpose 2 0 0\r"                    # outside its x limit on purpose
    "\tballjoint {\r"                   # empty name
    "\t\toffset 1 0 0\r"
    "\t\tjoint end { offset 1 1 1 }\r"  # unknown keyword with a name and a block
    "\t}\r"
    "\tballjoint arm{ offset 0 0 1 balljoint hand { } }\r"
    "\tballjoint arm { rotzlimit -1 1 }\r"  # duplicate name
    "}\r"
)


def test_skel_quirks():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        joints = parse_skel(SKEL, "q.skel")
    messages = [str(w.message) for w in caught if w.category is CSE169Warning]
    assert any(m.startswith("q.skel:4:2: unknown keyword 'pos'") for m in messages)
    assert any(m.startswith("q.skel:9:3: unknown keyword 'joint'") for m in messages)
    assert any(m.startswith("q.skel:6:2: pose 2 0 0 of joint 'root'") for m in messages)
    assert [j.name for j in joints] == ["root", "", "arm", "hand", "arm"]
    assert [j.parent for j in joints] == [-1, 0, 0, 2, 0]
    np.testing.assert_array_equal(joints[0].pose, [0.5, 0, 0])
    np.testing.assert_array_equal(joints[0].limits[0], [-0.5, 0.5])
    assert joints[0].limits[1, 0] == -math.inf and joints[4].limits[2, 1] == 1
    np.testing.assert_array_equal(joints[1].offset, [1, 0, 0])
    np.testing.assert_array_equal(joints[0].boxmin, [-1, -1, -1])
    np.testing.assert_array_equal(joints[0].boxmax, [0.1, 0.1, 0.1])
    assert [j.line for j in joints] == [1, 7, 11, 11, 12]


def test_joint_dof_names_unique_and_deterministic():
    names = ["root", "", "arm", "hand", "arm", "arm_4", "l.eye", "3d"]
    got = cse169.joint_dof_names(names)
    assert got == ["root", "joint1", "arm", "hand", "arm_4", "arm_4_5", "l_eye", "j3d"]
    assert len(set(got)) == len(got)
    assert cse169.joint_dof_names(names) == got


@pytest.mark.parametrize("text, where, fragment", [
    ("balljoint root { offset 1 2 \n}", "s.skel:2:1:", "expected a number in 'offset'"),
    ("balljoint root {\n offset 1 2 3\n", "s.skel:2:", "got the end of the file"),
    ("balljoint root { rotxlimit 1 -1 }", "s.skel:1:18:", "expected min <= max"),
    ("balljoint a { } balljoint b { }", "s.skel:1:17:", "one root joint"),
    ("", "s.skel", "got none"),
    ("balljoint a { { } }", "s.skel:1:15:", "expected a keyword"),
])
def test_skel_errors(text, where, fragment):
    with pytest.raises(FormatError) as err:
        parse_skel(text, "s.skel")
    assert str(err.value).startswith(where) and fragment in str(err.value)


# -- .anim ----------------------------------------------------------------------------------
ANIM = (
    "animation {\r\n"
    "\trange 0 2\r\n"
    "\tnumchannels 2\r\n"
    "\tchannel 0{\r\n"
    "\t\textrapolate constant cycle_offset\r\n"
    "\t\tkeys 3 {\r\n"
    "\t\t\t0 1 flat smooth\r\n"
    "\t\t\t0.5 2 -1.5 linear\r\n"
    "\t\t\t1.5 0 Smooth flat\r\n"
    "\t\t}\r\n"
    "\t}\r\n"
    "\tchannel {\r\n"
    "\t\textrapolate bounce linear\r\n"
    "\t\tkeys 1 { 0 3 flat flat }\r\n"
    "\t}\r\n"
    "}\r\n"
)


def test_anim_raw_channels():
    anim = parse_anim(ANIM, "a.anim")
    assert anim.range == (0.0, 2.0)
    assert len(anim.channels) == 2
    c0, c1 = anim.channels
    assert c0.index == 0 and c1.index is None and c0.line == 4 and c1.line == 12
    assert c0.extrapolate == ("constant", "cycle_offset")
    assert c0.keys == ((0.0, 1.0, "flat", "smooth"), (0.5, 2.0, -1.5, "linear"),
                       (1.5, 0.0, "smooth", "flat"))
    assert c1.extrapolate == ("bounce", "linear") and c1.keys == ((0.0, 3.0, "flat", "flat"),)


@pytest.mark.parametrize("bad, where, fragment", [
    (ANIM.replace("numchannels 2", "numchannels 3"), "a.anim:3:14:", "expected 3 channels"),
    (ANIM.replace("keys 3", "keys 4"), "a.anim:10:3:", "expected 4 keys"),
    (ANIM.replace("keys 3", "keys 2"), "a.anim:9:4:", "more keys than the count"),
    (ANIM.replace("0.5 2 -1.5", "0.5 2 steep"), "a.anim:8:10:", "expected a tangent"),
    (ANIM.replace("cycle_offset", "wrap"), "a.anim:5:24:", "expected an extrapolation"),
    (ANIM.replace("1.5 0 Smooth", "0.5 0 Smooth"), "a.anim:9:4:", "key times to increase"),
    (ANIM[:ANIM.index("0.5 2")], "a.anim:", "truncated"),
])
def test_anim_errors(bad, where, fragment):
    with pytest.raises(FormatError) as err:
        parse_anim(bad, "a.anim")
    assert str(err.value).startswith(where), str(err.value)
    assert fragment in str(err.value)


# -- .skin ----------------------------------------------------------------------------------
def skin_text(eol="\n", glue=False, material=True, texcoords=True, extra=""):
    b = "{" if not glue else "{"
    lines = [
        f"positions 4 {b}", "0 0 0", "1 0 0", "1 1 0", "0 1 0", "}",
        f"normals 4 {b}", "0 0 1", "0 0 1", "0 0 1", "0 0 2", "}",
    ]
    if texcoords:
        lines += ["texcoords 4 {", "0 0", "1 0", "1 1", "0 1", "}"]
    lines += [
        "skinweights 4 {", "1 0 1", "2 0 0.5 1 0.5", "4 0 0.25 1 0.25 0 0.25 1 0.25",
        "1 1 1.0", "}",
    ]
    if material:
        lines += ["material skin { texture head.png }"]
    lines += [extra, "triangles 2 {", "0 1 2", "0 2 3", "}",
              "bindings 2 {",
              "matrix { 1 0 0  0 1 0  0 0 1  0 0 0 }",
              "matrix { 0 1 0  -1 0 0  0 0 1  2 3 4 }",  # rotate 90 deg about z, then move
              "}"]
    text = eol.join(lines) + eol
    if glue:
        text = text.replace(" {", "{").replace("}" + eol + "normals", "}normals")
    return text


@pytest.mark.parametrize("eol", ["\n", "\r\n", "\r", "\r\r\n"])
def test_skin_reads_all_blocks(eol):
    skin = parse_skin(skin_text(eol, glue=True), "h.skin")
    assert skin.positions.shape == (4, 3) and skin.normals.shape == (4, 3)
    np.testing.assert_array_equal(skin.texcoords[2], [1, 1])
    np.testing.assert_array_equal(skin.triangles, [[0, 1, 2], [0, 2, 3]])
    assert skin.materials == {"skin": {"texture": "head.png"}}
    # variable K: padded to the largest count with weight 0
    assert skin.joint_indices.shape == (4, 4)
    np.testing.assert_array_equal(skin.weights[0], [1, 0, 0, 0])
    np.testing.assert_array_equal(skin.joint_indices[1, :2], [0, 1])
    np.testing.assert_array_equal(skin.weights[2], [0.25] * 4)
    # bindings are world matrices in columns; inverse_binds undo them
    w1 = skin.bind_world[1]
    np.testing.assert_allclose(w1 @ [1, 0, 0, 1], [2, 4, 4, 1])  # x axis -> (0, 1, 0) + d
    np.testing.assert_allclose(skin.inverse_binds @ skin.bind_world, np.broadcast_to(np.eye(4), (2, 4, 4)),
                               atol=1e-12)


def test_skin_optional_blocks_absent():
    skin = parse_skin(skin_text(material=False, texcoords=False), "h.skin")
    assert skin.texcoords is None and skin.materials == {}


def test_skin_unknown_block_skipped_with_warning():
    with pytest.warns(CSE169Warning, match=r"h\.skin:\d+:1: unknown keyword 'tangents'"):
        skin = parse_skin(skin_text(extra="tangents 4 { 1 0 0 1 0 0 1 0 0 1 0 0 }"), "h.skin")
    assert len(skin.triangles) == 2


def test_skin_weights_not_summing_to_one_warn_and_keep():
    text = skin_text().replace("1 1 1.0", "1 1 0.5")
    with pytest.warns(CSE169Warning, match="do not sum to 1"):
        skin = parse_skin(text, "h.skin")
    assert skin.weights[3, 0] == 0.5


@pytest.mark.parametrize("edit, fragment", [
    (("positions 4", "positions 5"), "expected a number in 'positions'"),
    (("normals 4", "normals 3"), "more values than normals 3"),
    (("0 2 3", "0 2 4"), "vertex index out of range: expected 0..3, got 4"),
    (("0 2 3", "0 2 -1"), "vertex index out of range"),
    (("0 2 3", "0 2 2.5"), "expected whole numbers"),
    (("1 1 1.0", "1 2 1.0"), "joint index out of range: expected 0..1"),
    (("1 1 1.0", "0 1 1.0"), "influence count >= 1"),
    (("2 0 0.5 1 0.5", "3 0 0.5 1 0.5"), "influence count of vertex 1 right?"),
    (("1 1 1.0", "1 1 1.0 7"), "expected '}' after the skin weights"),
    (("bindings 2", "bindings 3"), "expected 3 binding matrices, got 2"),
    (("0 1 0  -1 0 0  0 0 1  2 3 4", "0 1 0  0 1 0  0 0 1  2 3 4"), "singular"),
    (("texcoords 4 {\n0 0\n", "texcoords 3 {\n"), "expected 4 texcoords"),
])
def test_skin_errors(edit, fragment):
    text = skin_text().replace(*edit, 1)
    with pytest.raises(FormatError) as err:
        parse_skin(text, "h.skin")
    msg = str(err.value)
    assert msg.startswith("h.skin:") and fragment in msg, msg


def test_skin_error_location():
    text = skin_text().replace("0 2 3", "0 2 9")
    with pytest.raises(FormatError) as err:
        parse_skin(text, "h.skin")
    line = text.split("\n").index("0 2 9") + 1
    assert (err.value.line, err.value.col) == (line, 5)


def test_skin_truncated():
    text = skin_text()
    cut = text[: text.index("bindings") + 20]
    with pytest.raises(FormatError, match="truncated"):
        parse_skin(cut, "h.skin")


# -- .morph ---------------------------------------------------------------------------------
def test_morph_absolute_to_sparse_deltas():
    skin = parse_skin(skin_text(), "h.skin")
    morph = parse_morph("positions 2 {\r 2 1 1 0.5\r 3 0 1 0 }\rnormals 1 { 0 0 1 0 }\r", "m")
    target = cse169.morph_target("smile", morph, skin.positions, skin.normals)
    np.testing.assert_array_equal(target.indices, [0, 2, 3])
    np.testing.assert_allclose(target.positions, [[0, 0, 0], [0, 0, 0.5], [0, 0, 0]])
    np.testing.assert_allclose(target.normals, [[0, 1, -1], [0, 0, 0], [0, 0, 0]])
    dropped = cse169.morph_target("smile", morph, skin.positions, skin.normals, tol=1e-9)
    np.testing.assert_array_equal(dropped.indices, [0, 2])


def test_morph_errors():
    skin = parse_skin(skin_text(), "h.skin")
    morph = parse_morph("positions 2 {\n 2 1 1 0.5\n 7 0 1 0 }\n", "m.morph")
    with pytest.raises(FormatError) as err:
        cse169.morph_target("m", morph, skin.positions, skin.normals)
    assert str(err.value).startswith("m.morph:3:2:") and "expected 0..3" in str(err.value)
    with pytest.raises(FormatError, match=r"m\.morph:3:2: vertex index 2 appears twice"):
        parse_morph("positions 2 {\n 2 1 1 0.5\n 2 0 1 0 }\n", "m.morph")
    with pytest.raises(FormatError, match=r"m\.morph:1:25: expected a number"):
        parse_morph("positions 2 { 2 1 1 0.5 }", "m.morph")
    with pytest.raises(FormatError, match="expected whole numbers"):
        parse_morph("positions 1 { 2.5 1 1 0.5 }", "m.morph")


# -- .skin + .skel + .morph -> Character ----------------------------------------------------
ARM_SKEL = ("balljoint {\r"                       # empty root name
            "  offset 0 0 0\r"
            "  balljoint arm {\r  offset 1 0 0\r  rotzlimit -2 2\r  pose 0 0 0\r }\r"
            "  balljoint arm { offset -1 0 0 }\r"  # a duplicate name
            "}\r")

ARM_SKIN = """positions 4 {
0 0 0
2 0 0
-2 0 0
0 1 0
}
normals 4 { 0 0 1 0 0 1 0 0 1 0 0 1 }
skinweights 4 {
1 0 1
1 1 1
2 2 0.5 0 0.5
1 0 1
}
material arm { texture arm.png }
triangles 2 { 0 1 3 0 3 2 }
bindings 3 {
matrix { 1 0 0 0 1 0 0 0 1 0 0 0 }
matrix { 1 0 0 0 1 0 0 0 1 1 0 0 }
matrix { 1 0 0 0 1 0 0 0 1 -1 0 0 }
}
"""


def write_arm(folder, skel=ARM_SKEL, skin=ARM_SKIN):
    folder.mkdir(exist_ok=True)
    (folder / "arm.skel").write_bytes(skel.encode())
    (folder / "arm.skin").write_bytes(skin.encode())
    (folder / "arm_raise.morph").write_text("positions 1 { 3 0 2 0 }\nnormals 1 { 3 0 1 0 }\n")
    (folder / "arm_mouthSmile_L.morph").write_text("positions 1 { 1 2 0.5 0 }\n")
    return folder / "arm.skin"


def test_load_character_skins_and_morphs(tmp_path):
    skin = write_arm(tmp_path / "arm")
    with pytest.warns(CSE169Warning, match=r"renamed by position \(0: '' -> 'joint0', 2: 'arm' -> 'arm_2'\)"):
        face = cse169.load_character(skin)
    assert face.name == "arm"
    assert face.skeleton.names == ("joint0", "arm", "arm_2")
    assert face.morphs.names == ("mouthSmileLeft", "raise")
    assert face.au_map is not None and face.au_map.gains("AU12L") == {"mouthSmileLeft": 1.0}
    assert face.mesh.materials["skin"]["texture"] == str((tmp_path / "arm" / "arm.png").resolve())
    rest = face.evaluate()
    np.testing.assert_allclose(rest.points[0], [[0, 0, 0], [2, 0, 0], [-2, 0, 0], [0, 1, 0]],
                               atol=1e-6)
    # arm.rz = 90 deg: the vertex bound to 'arm' swings from (2, 0, 0) to (1, 1, 0); the vertex
    # shared half-half by the root and 'arm_2' follows arm_2's rotation halfway
    posed = face.evaluate({"arm.rz": np.pi / 2, "arm_2.rz": np.pi / 2})
    np.testing.assert_allclose(posed.points[0, 1], [1, 1, 0], atol=1e-6)
    np.testing.assert_allclose(posed.points[0, 2], 0.5 * np.array([-2, 0, 0]) + 0.5 * np.array([-1, -1, 0]),
                               atol=1e-6)
    # limits from the .skel clamp the DOF: rotzlimit -2 2
    assert face.dofs["arm.rz"].max == 2
    morphed = face.evaluate({"raise": 0.5, "mouthSmileLeft": 1.0})
    np.testing.assert_allclose(morphed.points[0, 3], [0, 1.5, 0], atol=1e-6)
    np.testing.assert_allclose(morphed.points[0, 1], [2, 0.5, 0], atol=1e-6)
    np.testing.assert_allclose(morphed.normals[0, 3], [0, np.sqrt(0.5), np.sqrt(0.5)], atol=1e-6)


def test_load_character_explicit_files_and_no_skeleton(tmp_path):
    skin = write_arm(tmp_path / "a")
    (tmp_path / "a" / "arm.skel").unlink()
    face = cse169.load_character(skin, morphs={"lift": tmp_path / "a" / "arm_raise.morph"},
                                 name="rigid")
    assert face.skeleton is None and face.morphs.names == ("lift",) and face.au_map is None


def test_load_character_binding_count_must_match_skeleton(tmp_path):
    skin = write_arm(tmp_path / "b", skel="balljoint root { balljoint arm { } }")
    with pytest.raises(FormatError, match=r"arm\.skin: expected a \.skel with 3 joints \(one per "
                                          r"binding of the skin\) beside it, got arm\.skel \(2 joints\)"):
        cse169.load_character(skin)
    # named outright, a skeleton of another count is refused as before
    with pytest.raises(FormatError, match=r"expected 2 bindings \(one per joint of arm\.skel\), got 3"):
        cse169.load_character(skin, skel=skin.with_suffix(".skel"))


def test_load_character_morph_out_of_range(tmp_path):
    skin = write_arm(tmp_path / "c")
    (tmp_path / "c" / "arm_raise.morph").write_text("positions 1 {\n 9 0 2 0 }\n")
    with pytest.raises(FormatError, match=r"arm_raise\.morph:2:2: vertex index out of range"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CSE169Warning)
            cse169.load_character(skin, morphs=[tmp_path / "c" / "arm_raise.morph"])


def test_find_morphs_rule(tmp_path):
    (tmp_path / "face.skin").write_text("")
    for stem in ("face_smile", "face-frown", "other"):
        (tmp_path / f"{stem}.morph").write_text("")
    assert list(cse169.find_morphs(tmp_path / "face.skin")) == ["frown", "smile"]
    (tmp_path / "face_smile.morph").unlink()
    (tmp_path / "face-frown.morph").unlink()
    assert list(cse169.find_morphs(tmp_path / "face.skin")) == ["other"]


# -- every reader fails cleanly -------------------------------------------------------------
@settings(max_examples=80, deadline=None)
@given(st.data())
def test_truncated_or_corrupted_files_raise_format_error_only(data):
    text = data.draw(st.sampled_from([skin_text(), ANIM, SKEL]))
    parse = {id(ANIM): parse_anim, id(SKEL): parse_skel}.get(id(text), parse_skin)
    cut = data.draw(st.integers(0, len(text)))
    mutated = text[:cut]
    if data.draw(st.booleans()):
        junk = data.draw(st.sampled_from(["{", "}", "x", "1e999", "-", "nan", "\r", "9999"]))
        mutated += junk + text[cut:]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CSE169Warning)
        try:
            parse(mutated, "f")
        except FormatError as err:
            assert str(err).startswith("f")


def test_read_skel_from_file(tmp_path):
    (tmp_path / "q.skel").write_bytes(SKEL.encode())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CSE169Warning)
        skel = cse169.read_skel(tmp_path / "q.skel")
    assert skel.names == ("root", "", "arm", "hand", "arm")
    np.testing.assert_array_equal(skel.pose[0], [0.5, 0, 0])
    with pytest.raises(FormatError, match="file not found"):
        cse169.read_skel(tmp_path / "none.skel")


@pytest.mark.parametrize("bad", ["nan", "inf", "-1e999"])
def test_non_finite_numbers_refused_with_location(bad):
    text = skin_text().replace("1 1 0\n", f"1 {bad} 0\n", 1)
    with pytest.raises(FormatError, match=rf"h\.skin:4:3: expected a finite number .*'{bad}'"):
        parse_skin(text, "h.skin")
    with pytest.raises(FormatError, match="expected a finite"):
        parse_anim(ANIM.replace("0.5 2 -1.5", f"0.5 {bad} -1.5"), "a.anim")


def test_default_pose_outside_limits_clamped_with_warning():
    with pytest.warns(CSE169Warning, match=r"s\.skel:1:1: pose 0 0 0 of joint 'a' is outside"):
        joints = parse_skel("balljoint a { rotylimit 0.5 1 }", "s.skel")
    np.testing.assert_array_equal(joints[0].pose, [0, 0.5, 0])


def test_morph_index_that_is_not_whole_is_located_at_its_row():
    text = "positions 3 {\n0 1 2 3\n1 1 2 3\n2.5 1 2 3\n}\n"
    with pytest.raises(FormatError, match=r"m\.morph:4:1: expected whole numbers .* got '2\.5'"):
        parse_morph(text, "m.morph")


# -- course folders with several models side by side ----------------------------------------
TUBE_SKEL = """balljoint root {
  offset 0 0 0
  balljoint tip {
    offset 0 1 0
  }
}
"""
TUBE_SKIN = """positions 3 {
0 0 0
0 1 0
1 0 0
}
normals 3 { 0 0 1 0 0 1 0 0 1 }
skinweights 3 {
1 0 1
1 1 1
1 0 1
}
triangles 1 { 0 1 2 }
bindings 2 {
matrix { 1 0 0 0 1 0 0 0 1 0 0 0 }
matrix { 1 0 0 0 1 0 0 0 1 0 1 0 }
}
"""


def test_a_course_folder_picks_what_fits_each_skin(tmp_path):
    folder = tmp_path / "course"
    skin = write_arm(folder)                                  # arm: 4 vertices, 3 joints
    (folder / "tube.skel").write_text(TUBE_SKEL)              # 2 joints
    (folder / "tube.skin").write_text(TUBE_SKIN)              # 3 vertices, 2 bindings
    (folder / "head1.morph").write_text("positions 1 { 120 0 2 0 }\n")   # another model's
    # the arm keeps its own skeleton (stem first) and morphs (its prefix)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CSE169Warning)       # the arm's renamed joints
        arm = cse169.load_character(skin)
    assert len(arm.skeleton) == 3 and set(arm.morphs.names) == {"raise", "mouthSmileLeft"}
    # the tube: its skeleton by stem; of the folder's morphs only those that fit its mesh
    (folder / "arm_raise.morph").rename(folder / "lift.morph")
    (folder / "arm_mouthSmile_L.morph").unlink()
    (folder / "lift.morph").write_text("positions 1 { 1 0 2 0 }\n")
    with pytest.warns(CSE169Warning, match=r"3 vertices; skipped morphs for another mesh: "
                                           r"head1\.morph \(vertex 120\)"):
        tube = cse169.load_character(folder / "tube.skin")
    assert len(tube.skeleton) == 2 and tube.morphs.names == ("lift",)
    # a skin without a skeleton of its stem takes the one whose joints match its bindings
    (folder / "tube.skin").rename(folder / "wasp.skin")
    with pytest.warns(CSE169Warning, match=r"skipped arm\.skel \(3 joints\) for tube\.skel"):
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", ".*3 vertices; skipped morphs", CSE169Warning)
            wasp = cse169.load_character(folder / "wasp.skin")
    assert wasp.skeleton.names == ("root", "tip")
    # nothing fits: refused, naming each skeleton and its joint count
    (folder / "tube.skel").unlink()
    with pytest.raises(FormatError, match=r"expected a \.skel with 2 joints .* got arm\.skel "
                                          r"\(3 joints\)"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CSE169Warning)
            cse169.load_character(folder / "wasp.skin")
