"""FACS layer: catalogue, letters, code parsing/formatting, TOML positions, AU maps."""

from __future__ import annotations

import re
import tomllib
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from facer.dof import DOF, DOFSet, Pose
from facer.errors import FormatError, NonFiniteError, ShapeError, UnknownNameError
from facer.facs import (
    AU_CATALOGUE,
    EXCLUSIVE_PAIRS,
    AUMap,
    CodeError,
    LetterTable,
    au_key,
    format_code,
    parse_code,
    split_key,
)
from facer.tomlpos import TomlPositions, toml_error

# ------------------------------------------------------------------------------------------
# catalogue
# ------------------------------------------------------------------------------------------


def test_catalogue_rows_follow_the_facs_table():
    assert AU_CATALOGUE[12].name == "lip corner puller"
    assert AU_CATALOGUE[12].muscles == "zygomaticus major"
    assert AU_CATALOGUE[12].sided
    assert not AU_CATALOGUE[17].sided and AU_CATALOGUE[17].muscles == "mentalis"
    assert AU_CATALOGUE[26].name == "jaw drop"
    assert AU_CATALOGUE[46].sided and not AU_CATALOGUE[45].sided
    assert 3 not in AU_CATALOGUE and 36 not in AU_CATALOGUE
    assert list(AU_CATALOGUE) == sorted(AU_CATALOGUE)
    assert AU_CATALOGUE[12].key == "AU12"


def test_exclusive_pairs_are_symmetric_and_only_those():
    for a, b in EXCLUSIVE_PAIRS:
        assert AU_CATALOGUE[a].excludes == b and AU_CATALOGUE[b].excludes == a
    paired = {n for pair in EXCLUSIVE_PAIRS for n in pair}
    assert all(AU_CATALOGUE[n].excludes is None for n in AU_CATALOGUE if n not in paired)


def test_keys_split_and_join():
    assert split_key("AU12L") == (12, "L")
    assert split_key("AU26") == (26, "")
    assert au_key(12, "R") == "AU12R"
    with pytest.raises(FormatError, match="expected an AU key"):
        split_key("au12")
    with pytest.raises(UnknownNameError, match="AU3"):
        split_key("AU3")


# ------------------------------------------------------------------------------------------
# letters
# ------------------------------------------------------------------------------------------


def test_letter_table_default_and_nearest():
    t = LetterTable()
    assert dict(t) == {"A": 0.15, "B": 0.35, "C": 0.55, "D": 0.75, "E": 0.95}
    assert t.nearest(0.0) == "A" and t.nearest(1.0) == "E"
    assert t.nearest(0.44) == "B" and t.nearest(0.46) == "C"
    assert t.nearest(0.45) == "B"  # the midpoint goes to the lower letter
    assert list(t.nearest_many(np.array([0.15, 0.36, 0.7, 0.9]))) == ["A", "B", "D", "E"]


def test_letter_table_is_editable_and_keeps_its_order():
    t = LetterTable(C=0.6)
    assert t["C"] == 0.6 and t["c"] == 0.6
    t["E"] = 1.0
    assert t["E"] == 1.0
    with pytest.raises(ValueError, match="increase"):
        t["B"] = 0.8
    assert t["B"] == 0.35  # a refused edit leaves the table as it was
    with pytest.raises(ValueError, match=r"\(0, 1\]"):
        t["A"] = 0.0
    with pytest.raises(KeyError):
        t["F"] = 0.5
    with pytest.raises(TypeError):
        del t["A"]
    assert parse_code("5C", letters=t) == {"AU5": 0.6}
    assert parse_code("5C", letters={"C": 0.5}) == {"AU5": 0.5}


# ------------------------------------------------------------------------------------------
# codes
# ------------------------------------------------------------------------------------------


def test_parse_code_examples():
    assert parse_code("1C+2C+5B+26") == {"AU1": 0.55, "AU2": 0.55, "AU5": 0.35, "AU26": 1.0}
    assert parse_code("R12A+R14A") == {"AU12R": 0.15, "AU14R": 0.15}
    assert parse_code("L12") == {"AU12L": 1.0}
    assert parse_code("AU12L:0.4") == {"AU12L": 0.4}
    assert parse_code("  6c + 12 E  ".replace(" E", "E")) == {"AU6": 0.55, "AU12": 0.95}
    assert parse_code("L12 + R12 : 0.25") == {"AU12L": 1.0, "AU12R": 0.25}
    assert parse_code("AU45") == {"AU45": 1.0}
    assert parse_code("") == {} and parse_code(" 0 ") == {}


@pytest.mark.parametrize("code, column, fragment", [
    ("1C+2F", 5, "unknown intensity letter 'F'"),
    ("1C++2", 4, "between '+' signs"),
    ("1C+", 4, "between '+' signs"),
    ("3", 1, "unknown AU 3"),
    ("1C+AU36", 6, "unknown AU 36"),
    ("L17", 2, "AU17 (chin raiser) has no sides"),
    ("12+L12", 4, "both bilaterally and on one side"),
    ("L12+L12B", 5, "AU12L is scored twice"),
    ("51+52", 4, "excludes AU51"),
    ("12C:0.4", 3, "expected an intensity letter"),
    ("AU12L:1.4", 7, "intensity in 0..1"),
    ("AU12L:x", 7, "expected a number after ':'"),
    ("AUL", 3, "expected an AU number"),
    ("L12R", 4, "side is given twice"),
    ("12 C", 3, "expected an intensity letter"),
])
def test_parse_code_refusals_name_the_column(code, column, fragment):
    with pytest.raises(CodeError) as info:
        parse_code(code)
    err = info.value
    assert err.column == column, str(err)
    assert fragment in str(err)
    # the caret sits under the column
    lines = str(err).splitlines()
    assert lines[-1].index("^") - 4 == column - 1 and lines[-2].strip() == code


def test_parse_code_in_a_file_reports_file_line_col():
    with pytest.raises(CodeError) as info:
        parse_code("1C+2F", path="x.toml", line=3, col=8)
    assert str(info.value).startswith("x.toml:3:12: unknown intensity letter 'F'")


def test_format_code_forms_and_order():
    au = {"AU26": 1.0, "AU12R": 0.15, "AU1": 0.55, "AU12L": 0.42, "AU5": 0.0}
    assert format_code(au) == "1C+L12:0.42+R12A+26"
    assert format_code(au, exact=False) == "1C+L12B+R12A+26"
    assert format_code({}) == "0"
    with pytest.raises(ValueError):
        format_code({"AU1": 1.5})
    with pytest.raises(UnknownNameError):
        format_code({"AU3": 0.5})


_SIDED = [n for n, a in AU_CATALOGUE.items() if a.sided]
_UNSIDED = [n for n, a in AU_CATALOGUE.items() if not a.sided]


@st.composite
def au_dicts(draw):
    letters = list(LetterTable().values())
    value = st.one_of(st.sampled_from(letters + [1.0]),
                      st.floats(0.001, 1.0, allow_nan=False))
    numbers = draw(st.lists(st.sampled_from(list(AU_CATALOGUE)), unique=True, max_size=8))
    out = {}
    for n in numbers:
        partner = AU_CATALOGUE[n].excludes
        if partner is not None and any(split_key(k)[0] == partner for k in out):
            continue
        if n in _SIDED:
            forms = draw(st.sampled_from([("",), ("L",), ("R",), ("L", "R")]))
        else:
            forms = ("",)
        for side in forms:
            out[au_key(n, side)] = draw(value)
    return out


@settings(max_examples=150, deadline=None)
@given(au_dicts())
def test_code_round_trip(au):
    assert parse_code(format_code(au)) == au


@settings(max_examples=60, deadline=None)
@given(au_dicts(), st.floats(0.05, 0.2), st.floats(0.02, 0.2))
def test_code_round_trip_with_an_edited_table(au, a, step):
    table = LetterTable({k: min(a + i * step, 1.0 - (4 - i) * 1e-3)
                         for i, k in enumerate("ABCDE")})
    assert parse_code(format_code(au, table), table) == au


# ------------------------------------------------------------------------------------------
# TOML positions
# ------------------------------------------------------------------------------------------

DOC = '''# comment
name = "x"     # trailing
at = [0.1,
  -0.2]
aus = "1C+2F"
"quoted key" = 'lit'
dotted.key = {inner = 1, arr = [1, 2]}
text = """multi
line = "not a key"
"""
[variants]
open = "1+2"
[[runs]]
k = 1
[[runs]]
k = 2
[runs.sub]
z = 3
'''


def test_toml_positions_of_keys_values_and_items():
    pos = TomlPositions(DOC)
    assert pos.key(("name",)) == (2, 1) and pos.value(("name",)) == (2, 8)
    assert pos.value(("at", 0)) == (3, 7) and pos.value(("at", 1)) == (4, 3)
    assert pos.key(("quoted key",)) == (6, 1)
    assert pos.key(("dotted", "key", "inner")) == (7, 15)
    assert pos.value(("dotted", "key", "arr", 1)) == (7, 36)
    assert ("line",) not in pos.keys  # inside a multi-line string
    assert pos.key(("variants", "open")) == (12, 1)
    assert pos.key(("runs", 0, "k")) == (14, 1) and pos.key(("runs", 1, "k")) == (16, 1)
    assert pos.key(("runs", 1, "sub", "z")) == (18, 1)
    assert pos.string_column(("aus",), 4) == (5, 12)  # the 'F' of "1C+2F"
    # every key of the document is found, and nothing else
    data = tomllib.loads(DOC)

    def leaves(d, path=()):
        for k, v in d.items():
            if isinstance(v, dict):
                yield from leaves(v, (*path, k))
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for i, item in enumerate(v):
                    yield from leaves(item, (*path, k, i))
            else:
                yield (*path, k)

    for path in leaves(data):
        assert path in pos.keys, path


def test_toml_positions_point_at_the_key_text():
    text = open("presets/au/arkit52.toml", encoding="utf-8").read()
    pos = TomlPositions(text)
    lines = text.splitlines()
    data = tomllib.loads(text)
    for table, entries in data.items():
        line, col = pos.key((table,))
        assert lines[line - 1][col - 1:].startswith(f"[{table}]")
        for key in entries:
            line, col = pos.key((table, key))
            assert lines[line - 1][col - 1:].startswith(key)


def test_toml_error_location():
    bad = "a = 1\nb = [1,\n2 3]"
    try:
        tomllib.loads(bad)
    except tomllib.TOMLDecodeError as err:
        e = toml_error(err, "f.toml", bad)
    assert (e.path, e.line) == ("f.toml", 3) and "invalid TOML" in str(e)
    text = "a = [1,\n"
    try:
        tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        e = toml_error(err, "f.toml", text)
    assert e.line == 1 and e.col is not None


# ------------------------------------------------------------------------------------------
# AU maps
# ------------------------------------------------------------------------------------------


@pytest.fixture
def dofs():
    return DOFSet([DOF.morph("smile_L"), DOF.morph("smile_R"), DOF.morph("brow"),
                   DOF.joint("jaw", -0.1, 0.5), DOF("tense", 0.2, 0.0, 1.0)])


MAP_TOML = """name = "demo"
description = "a demo map"

[AU12L]
smile_L = 1.0

[AU12R]
smile_R = 1.0

[AU1]
brow = 0.5
tense = 0.5

[AU26]
jaw = 0.4
"""


@pytest.fixture
def au_map(tmp_path):
    path = tmp_path / "demo.toml"
    path.write_text(MAP_TOML)
    return AUMap.from_toml(path)


def test_au_map_from_toml(au_map):
    assert au_map.name == "demo" and au_map.description == "a demo map"
    assert au_map.keys == ("AU1", "AU12L", "AU12R", "AU26")
    assert au_map.entries["AU26"] == {"jaw": 0.4}
    assert au_map.dof_names == ("brow", "tense", "smile_L", "smile_R", "jaw")


def test_au_map_side_rules(au_map):
    assert au_map.gains("AU12") == {"smile_L": 1.0, "smile_R": 1.0}
    assert au_map.gains("AU1L") == {"brow": 0.25, "tense": 0.25}
    assert "AU12" in au_map and "AU1R" in au_map and "AU26L" in au_map
    assert "AU14" not in au_map and "nonsense" not in au_map and "AU3" not in au_map
    with pytest.raises(UnknownNameError, match="AU14"):
        au_map.gains("AU14")


def test_au_map_matrix_and_values(au_map, dofs):
    g = au_map.matrix(["AU12", "AU1L", "AU26"], dofs)
    np.testing.assert_array_equal(g, [[1, 1, 0, 0, 0], [0, 0, 0.25, 0, 0.25],
                                      [0, 0, 0, 0.4, 0]])
    v = au_map.to_values({"AU12": np.array([0.0, 0.5, 1.0]), "AU26": 2.0, "AU1": 1.0}, dofs)
    assert v.shape == (3, 5)
    np.testing.assert_allclose(v[:, 0], [0, 0.5, 1.0])
    np.testing.assert_allclose(v[:, 3], 0.5)         # 0.8 rad clamped to the jaw's max
    np.testing.assert_allclose(v[:, 4], 0.2 + 0.5)   # default + gain
    # L12X + R12X is 12X; a bilateral-only AU at one side is half
    np.testing.assert_allclose(au_map.to_values("L1C+R1C", dofs), au_map.to_values("1C", dofs))
    pose = au_map.to_pose({"AU12L": 0.3}, dofs)
    assert isinstance(pose, Pose) and pose.names == dofs.names and pose["smile_L"][0] == 0.3


def test_au_map_missing_modes(au_map, dofs):
    with pytest.raises(UnknownNameError, match="AU14"):
        au_map.matrix(["AU14"], dofs)
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        g = au_map.matrix(["AU14", "AU12L"], dofs, missing="warn")
    assert any("AU14" in str(w.message) for w in got)
    np.testing.assert_array_equal(g[0], 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        au_map.matrix(["AU14"], dofs, missing="ignore")


def test_au_map_value_refusals(au_map, dofs):
    with pytest.raises(NonFiniteError, match="AU12"):
        au_map.to_values({"AU12": np.array([0.0, np.nan])}, dofs)
    with pytest.raises(ShapeError, match="different lengths"):
        au_map.to_values({"AU12": np.zeros(3), "AU26": np.zeros(4)}, dofs)
    with pytest.raises(ShapeError):
        au_map.to_values({"AU12": np.zeros((2, 2))}, dofs)


def test_au_map_unknown_dofs_are_listed_with_file_line(tmp_path, dofs):
    path = tmp_path / "m.toml"
    path.write_text(MAP_TOML + "\n[AU4]\nbrow_down = 1.0\nfrown = 0.5\n")
    m = AUMap.from_toml(path)
    with pytest.raises(UnknownNameError) as info:
        m.validate(dofs)
    text = str(info.value)
    assert text.startswith(f"{path}:18:1: in [AU4]: unknown DOFs 'brow_down', 'frown'")
    assert "known: smile_L, smile_R, brow, jaw, tense" in text
    assert info.value.unknown == ["brow_down", "frown"]


@pytest.mark.parametrize("body, line, fragment", [
    ('[AU12L]\nsmile_L = "big"\n', 2, "expected a number (gain)"),
    ("[AU3]\nsmile_L = 1.0\n", 1, "unknown AU"),
    ("[AU12X]\nsmile_L = 1.0\n", 1, "expected an AU key"),
    ("scale = 2\n", 1, "expected a table"),
    ("[AU12L\n", 1, "invalid TOML"),
    ('name = 3\n', 1, "name: expected a string"),
])
def test_au_map_toml_refusals_are_located(tmp_path, body, line, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    with pytest.raises((FormatError, UnknownNameError)) as info:
        AUMap.from_toml(path)
    text = str(info.value)
    assert fragment in text
    assert re.search(rf"{re.escape(str(path))}:{line}(:\d+)?:", text), text


def test_au_map_rejects_non_finite_gain():
    with pytest.raises(NonFiniteError):
        AUMap({"AU12": {"smile": float("inf")}})


def test_au_map_file_problems_are_located(tmp_path):
    with pytest.raises(FormatError, match="file not found"):
        AUMap.from_toml(tmp_path / "missing.toml")
    with pytest.raises(FormatError, match=r"expected a file \(AU map\), got a folder"):
        AUMap.from_toml(tmp_path)
    path = tmp_path / "latin.toml"
    path.write_bytes(b"[AU12]\nsourire\xe9 = 1.0\n")
    with pytest.raises(FormatError, match=rf"^{re.escape(str(path))}:2:8: expected UTF-8"):
        AUMap.from_toml(path)
