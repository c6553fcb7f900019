"""Emotion presets on disk: the shipped library, located validation, round trips, atomic saves."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from facer.emotion import Preset
from facer.errors import FormatError, UnknownNameError
from facer.facs import LetterTable, parse_code
from facer.io import presets as io

SHIPPED = Path(__file__).resolve().parents[2] / "presets" / "emotions"

# (valence, arousal) and the prototype AU numbers from docs/facs.md
EXPECTED = {
    "neutral": ((0.0, 0.0), set()),
    "happiness": ((0.80, 0.45), {6, 12, 25, 26}),
    "sadness": ((-0.65, -0.30), {1, 4, 15}),
    "surprise": ((0.15, 0.85), {1, 2, 5, 26}),
    "fear": ((-0.40, 0.70), {1, 2, 4, 5, 7, 20, 26}),
    "anger": ((-0.55, 0.60), {4, 5, 7, 23}),
    "disgust": ((-0.65, 0.30), {9, 15, 16}),
    "contempt": ((-0.45, 0.15), {12, 14}),
    "excited": ((0.60, 0.75), None),
    "relaxed": ((0.60, -0.45), None),
    "bored": ((-0.60, -0.60), None),
    "tired": ((0.10, -0.70), None),
    "content": ((0.75, 0.05), None),
}


def test_the_shipped_presets():
    presets = io.load_folder(SHIPPED)
    assert set(presets) == set(EXPECTED)
    for name, (at, numbers) in EXPECTED.items():
        p = presets[name]
        assert p.at == at, name
        assert p.source.strip(), f"{name} has no source"
        assert Path(p.path).name == f"{name}.toml"
        if numbers is not None:
            assert {int(k[2:].rstrip("LR")) for k in p.aus} == numbers, name
    assert presets["surprise"].aus["AU5"] == 0.35  # the prototype's 5B
    assert presets["contempt"].variants["trace"] == parse_code("R12A+R14A")  # the prototype
    assert set(presets["contempt"].aus) == {"AU12R", "AU14R"}  # one-sided, as in FACS
    assert "Russell" in presets["happiness"].source and "Ekman" in presets["happiness"].source
    # the open Duchenne smile (6+12+25, lips parted by the jaw); the closed prototype is kept
    assert presets["happiness"].variants["closed_smile"] == parse_code("6C+12D")
    assert "estimate" in presets["disgust"].source
    assert {"chin_raised", "nasolabial"} <= set(presets["sadness"].variants)
    assert presets["sadness"].variants["nasolabial"].keys() == {"AU4", "AU15", "AU11"}


def test_default_folder_rules(monkeypatch, tmp_path):
    monkeypatch.delenv(io.ENV_VAR, raising=False)
    assert io.default_folder() == io.checkout_folder() == SHIPPED
    monkeypatch.setenv(io.ENV_VAR, str(tmp_path))
    assert io.default_folder() == tmp_path
    monkeypatch.setenv(io.ENV_VAR, str(io.packaged_folder()))
    with pytest.raises(FormatError, match="inside the installed package"):
        io.writable_folder()
    assert io.writable_folder(tmp_path) == tmp_path


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


GOOD = 'name = "x"\nat = [0.1, 0.2]\naus = "6C+12D"\nsource = "s"\n'


@pytest.mark.parametrize("text, line, col, fragment", [
    ('name = "x"\nat = [0.1, 0.2]\naus = "1C+2F"\n', 3, 12, "unknown intensity letter 'F'"),
    ('name = "x"\nat = [0.1, 0.2]\naus = "1C+3"\n', 3, 11, "unknown AU 3"),
    ('name = "x"\nat = [0.1, 0.2]\naus = {AU3 = 0.5}\n', 3, 8, "unknown AU 'AU3'"),
    ('name = "x"\nat = [0.1, 0.2]\naus = {AU12 = "Q"}\n', 3, 15, "unknown intensity letter 'Q'"),
    ('name = "x"\nat = [0.1, 1.2]\naus = "12"\n', 2, 12, "coordinate outside the plane: arousal"),
    ('name = "x"\nat = [-3, 0]\naus = "12"\n', 2, 7, "coordinate outside the plane: valence"),
    ('name = "x"\nat = [0.1]\naus = "12"\n', 2, 6, "expected [valence, arousal]"),
    ('name = "x y"\nat = [0.1, 0.2]\naus = "12"\n', 1, 8, "name: expected letters"),
    ('name = "x"\nat = [0.1, 0.2]\naus = "12"\ncolour = 1\n', 4, 1, "unknown key 'colour'"),
    ('name = "x"\naus = "12"\n', 1, 1, "missing required key(s) at"),
    ('name = "x"\nat = [0.1, 0.2]\naus = "12"\n[variants]\nv = "17L"\n', 5, 6,
     "AU17 (chin raiser) has no sides"),
    ('name = "x"\nat = [0.1, 0.2]\naus = "12"\nletters = {C = 2}\n', 4, 12, "letters.C"),
    ('name = "x"\nat = [0.1, 0.2]\naus = "12"\nsource = 3\n', 4, 10, "source: expected"),
    ('name = "x"\nat = [0.1, 0.2\n', 2, 15, "invalid TOML: Unclosed array"),
])
def test_problems_name_file_line_col(tmp_path, text, line, col, fragment):
    path = _write(tmp_path, "x.toml", text)
    preset, errors = io.check_file(path)
    assert preset is None and errors
    e = errors[0]
    assert fragment in e.message, str(e)
    assert (e.path, e.line, e.col) == (str(path), line, col), str(e)
    with pytest.raises(io.PresetError) as info:
        io.load_preset(path)
    assert str(info.value).startswith(f"{path}:{line}:{col}: ")


def test_all_problems_of_a_file_at_once(tmp_path):
    path = _write(tmp_path, "x.toml",
                  'name = "x"\nat = [2, 0]\naus = "1C+2F"\ncolour = 3\n')
    _, errors = io.check_file(path)
    assert [e.line for e in errors] == [4, 2, 3]


def test_problems_across_files(tmp_path):
    _write(tmp_path, "a.toml", 'name = "a"\nat = [0.5, 0.5]\naus = "12"\n')
    _write(tmp_path, "b.toml", 'name = "a"\nat = [0.1, 0.1]\naus = "12"\n')
    _write(tmp_path, "c.toml", '# moved\n\nname = "c"\nat = [0.5, 0.5]\naus = "6"\n')
    _write(tmp_path, ".c.123.part.toml", "garbage")  # an atomic write's temporary file
    presets, errors = io.check_folder(tmp_path)
    assert set(presets) == {"a"}
    dup, point = errors
    assert (Path(dup.path).name, dup.line) == ("b.toml", 1)
    assert "duplicate preset name 'a'" in dup.message and f"{tmp_path / 'a.toml'}:1" in dup.message
    assert (Path(point.path).name, point.line) == ("c.toml", 4)
    assert "'c' and 'a' are at one point (0.5, 0.5)" in point.message
    with pytest.raises(io.PresetError) as info:
        io.load_folder(tmp_path)
    assert len(info.value.errors) == 2 and len(str(info.value).splitlines()) == 2


def test_table_form_letters_and_values(tmp_path):
    path = _write(tmp_path, "t.toml",
                  'name = "t"\nat = [0.1, 0.2]\naus = {AU6 = "c", AU12R = 0.4}\n'
                  'letters = {C = 0.6}\n[variants]\nv = "6C"\n')
    p = io.load_preset(path)
    assert p.aus == {"AU6": 0.6, "AU12R": 0.4} and p.variants == {"v": {"AU6": 0.6}}


presets_st = st.builds(
    Preset,
    name=st.from_regex(r"[a-z][a-z0-9_-]{0,12}", fullmatch=True),
    at=st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
    aus=st.dictionaries(st.sampled_from(["AU1", "AU6", "AU12L", "AU12R", "AU26", "AU45"]),
                        st.one_of(st.sampled_from([0.15, 0.35, 1.0]), st.floats(0.01, 1.0)),
                        max_size=5),
    source=st.text(max_size=40),
    variants=st.dictionaries(st.from_regex(r"[a-z]{1,6}", fullmatch=True),
                             st.dictionaries(st.sampled_from(["AU4", "AU15"]),
                                             st.floats(0.01, 1.0), max_size=2), max_size=2),
    description=st.text(max_size=20),
)


@settings(max_examples=80, deadline=None)
@given(presets_st)
def test_dumps_round_trip(preset):
    back, errors = io.check_text(io.dumps(preset))
    assert errors == []
    assert back == preset


def test_dumps_keeps_an_edited_letter_table():
    table = LetterTable(C=0.6)
    p = Preset("x", (0.1, 0.2), {"AU6": 0.6, "AU12": 0.55})
    text = io.dumps(p, table)
    assert 'aus = "6C+12:0.55"' in text and tomllib.loads(text)["letters"]["C"] == 0.6
    back, errors = io.check_text(text)
    assert errors == [] and back.aus == p.aus


def test_save_is_validated_and_atomic(tmp_path):
    p = Preset("joy", (0.5, 0.4), {"AU6": 0.55, "AU12": 0.75}, "mine")
    path = io.save_preset(p, tmp_path)
    assert path == tmp_path / "joy.toml" and io.load_preset(path) == p
    before = path.read_bytes()
    # an existing file is not overwritten without replace
    with pytest.raises(io.PresetError, match="exists"):
        io.save_preset(p, tmp_path)
    # two presets at one point: nothing written
    q = Preset("glee", (0.5, 0.4), {"AU12": 1.0})
    with pytest.raises(io.PresetError, match="at one point"):
        io.save_preset(q, tmp_path)
    assert not (tmp_path / "glee.toml").exists()
    # a name held by another file: nothing written
    _write(tmp_path, "other.toml", 'name = "calm"\nat = [0.3, -0.3]\naus = "12A"\n')
    with pytest.raises(io.PresetError, match="duplicate preset name 'calm'"):
        io.save_preset(Preset("calm", (0.0, -0.9), {}), tmp_path)
    assert not (tmp_path / "calm.toml").exists()
    # sides FACS does not score are refused before writing
    with pytest.raises(io.PresetError, match="has no sides"):
        io.save_preset(Preset("chin", (0.0, 0.9), {"AU17L": 0.5}), tmp_path)
    assert not (tmp_path / "chin.toml").exists()
    # editing its own file is fine; the point check skips the preset's own old version
    edited = Preset("joy", (0.5, 0.4), {"AU6": 0.55, "AU12": 0.95}, "mine")
    io.save_preset(edited, tmp_path, replace=True)
    assert io.load_preset(path).aus["AU12"] == 0.95 and path.read_bytes() != before
    assert sorted(os.listdir(tmp_path)) == ["joy.toml", "other.toml"]  # no temporaries left


def test_find_preset(tmp_path):
    _write(tmp_path, "a.toml", 'name = "a"\nat = [0.5, 0.5]\naus = "12"\n')
    _write(tmp_path, "b.toml", 'name = "b"\nat = [0.5, 0.5]\naus = "12"\n')  # a clash
    assert io.find_preset("a", tmp_path).name == "a"
    with pytest.raises(UnknownNameError, match="known: a"):
        io.find_preset("zzz", tmp_path)
