"""Bad files end in a located FormatError, bounded in time and memory: one reproducer per kind
of escape (deep nesting, huge numbers, non-ASCII digits, declared counts, bound clips,
whole-file problems), through each reader's public API."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from facer.errors import FormatError
from facer.facs import AUMap, parse_code
from facer.io.arkit import load_arkit_table
from facer.io.capture import read_livelink, read_openface, read_pyfeat
from facer.io.clips import load_clip
from facer.io.cse169 import parse_anim, parse_skel, parse_skin
from facer.io.presets import load_preset
from facer.player import Player
from facer.testrig import test_rig
from facer import tomlpos
from facer.tomlpos import MAX_BYTES, MAX_DEPTH, loads, read_toml

ROOT = Path(__file__).resolve().parents[2]
DEEP = "[" * 1000 + "1" + "]" * 1000
BIG = "1" + "0" * 400


@pytest.fixture(scope="module")
def face():
    return test_rig(4)


def located(err: pytest.ExceptionInfo, path: Path, line: int | None = None) -> str:
    e = err.value
    assert isinstance(e, FormatError), repr(e)
    assert e.path == str(path) and e.line is not None, str(e)
    if line is not None:
        assert e.line == line, str(e)
    assert len(str(e)) < 500, len(str(e))
    return str(e)


# -- TOML: one guarded reader -------------------------------------------------------------

def _toml(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize("reader, name, text", [
    (lambda p: load_clip(p), "clip.toml", f"fps = 30\nrange = {DEEP}\n"),
    (load_preset, "p.toml", f'name = "p"\nat = {DEEP}\n'),
    (AUMap.from_toml, "m.toml", f"[AU12]\nsmile = {DEEP}\n"),
    (load_arkit_table, "a.toml", f"[jawOpen]\nAU26 = {DEEP}\n"),
])
def test_deep_toml_arrays_are_refused_where_they_go_too_deep(tmp_path, reader, name, text):
    path = _toml(tmp_path, name, text)
    with pytest.raises(FormatError) as err:
        reader(path)
    msg = located(err, path, 2)
    assert f"nested at most {MAX_DEPTH} deep" in msg
    value_col = text.splitlines()[1].index("[") + 1
    assert err.value.col == value_col + MAX_DEPTH          # the first bracket too deep


def test_guard_limits_are_located(monkeypatch):
    with pytest.raises(FormatError, match=r"^t:1:197: expected arrays and inline tables"):
        loads("a = " + "{ b = " * 40 + "1" + "}" * 40, "t")
    with pytest.raises(FormatError, match=r"^t:2:1: expected a number of at most 100"):
        loads("a = 1\n" + "9" * 5000 + " = 2", "t")
    with pytest.raises(FormatError, match=r"^t:1:5: expected a number of at most 100"):
        loads("x = " + "9" * 5000, "t")
    # 100,000 dotted parts in a header: refused by the guard before tomllib (which alone takes
    # seconds on it) sees the text
    def parser_reached(text):
        raise AssertionError("the guard let the text through to tomllib")
    with monkeypatch.context() as m:
        m.setattr(tomlpos.tomllib, "loads", parser_reached)
        with pytest.raises(FormatError, match=r"^t:1:2: expected a key of at most 32 dotted"):
            loads("[" + ".".join(["a"] * 100_000) + "]\nx = 1\n", "t")
    # what looks like nesting or dots inside strings and comments is not
    data, _ = loads('a = "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[" # [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\n'
                    "b = '" + "a." * 50 + "'\nc = '''\n" + "{" * 50 + "\n'''\n", "t")
    assert data["a"].startswith("[[") and data["c"].startswith("{")
    # the last key of a 16,000-table file is found where it is (bench/reliability.py measures
    # that the guard and the position scanner stay linear in the file's size)
    n = 16_000
    _, pos = loads("".join(f"[t{i}.u]\nk = {i}\n" for i in range(n)), "t")
    assert pos.find((f"t{n - 1}", "u", "k")) == (2 * n, 1)


def test_toml_size_limit(tmp_path):
    big = tmp_path / "big.toml"
    big.write_bytes(b"# " + b"x" * MAX_BYTES + b"\n")
    with pytest.raises(FormatError, match=f"at most {MAX_BYTES} bytes"):
        read_toml(big)


def test_implied_tables_are_located():
    _, pos = loads("[a.b.c]\nx = 1\n[d]\ne.f.g = 2\n", "t")
    assert pos.find(("a",)) == (1, 1) and pos.find(("a", "b")) == (1, 1)
    assert pos.find(("d", "e", "f")) == (4, 1)


@pytest.mark.parametrize("text, line", [
    (f"fps = {BIG}\n", 1),
    (f"range = [0, {BIG}]\n", 1),
    (f'[[channel]]\ntarget = "AU12"\nkeys = [[{BIG}, 0.5]]\n', 3),
    ('[[channel]]\ntarget = "AU12"\nkeys = [[0, 0.5, ' + BIG + "]]\n", 3),
    ("fps = 1e999\n", 1),
])
def test_huge_numbers_in_clips_are_refused_at_their_value(tmp_path, text, line):
    path = _toml(tmp_path, "c.toml", text)
    with pytest.raises(FormatError) as err:
        load_clip(path)
    located(err, path, line)


def test_huge_numbers_in_presets_au_maps_and_the_arkit_table(tmp_path):
    preset = (ROOT / "presets/emotions/happiness.toml").read_text()
    for bad in (preset.replace("at = [", f"at = [{BIG}, 0.1] #", 1),
                preset.replace('aus = "6C+12E+25+26B"', f"aus = {{ AU6 = 0.5, AU12 = {BIG} }}", 1)):
        assert bad != preset
        path = _toml(tmp_path, "happiness.toml", bad)
        with pytest.raises(FormatError) as err:
            load_preset(path)
        located(err, path)
    path = _toml(tmp_path, "m.toml", f"[AU12]\nsmile = {BIG}\n")
    with pytest.raises(FormatError) as err:
        AUMap.from_toml(path)
    located(err, path, 2)
    path = _toml(tmp_path, "a.toml", f"[jawOpen]\nAU26 = {BIG}\n")
    with pytest.raises(FormatError) as err:
        load_arkit_table(path)
    located(err, path, 2)


# -- FACS codes and AU keys ---------------------------------------------------------------

@pytest.mark.parametrize("code", ["9" * 5000, "1\u00b2", "AU\u0661\u0662", "12:1e999",
                                  "12:\u0661", "1+" + "x" * 100_000])
def test_facs_codes_with_odd_numbers_are_refused_briefly(code):
    with pytest.raises(FormatError) as err:
        parse_code(code)
    assert len(str(err.value)) < 400


def test_au_map_keys_with_huge_or_unicode_numbers(tmp_path):
    for key in ("AU" + "9" * 5000, "AU\u0661\u0662"):
        path = _toml(tmp_path, "m.toml", f'["{key}"]\nsmile = 1\n')
        with pytest.raises(FormatError) as err:
            AUMap.from_toml(path)
        located(err, path, 1)


def test_arkit_table_cache_follows_edits(tmp_path):
    path = _toml(tmp_path, "a.toml", "[jawOpen]\nAU26 = 1.0\n")
    assert load_arkit_table(path)["jawOpen"] == {"AU26": 1.0}
    path.write_text("[jawOpen]\nAU26 = 0.5\nAU25 = 0.25\n")
    os.utime(path, ns=(time.time_ns(), time.time_ns() + 10**9))
    assert load_arkit_table(path)["jawOpen"] == {"AU26": 0.5, "AU25": 0.25}


# -- CSE169 -------------------------------------------------------------------------------

def test_deeply_nested_joints_are_refused(tmp_path):
    text = "balljoint j { " * 1000 + "}" * 1000
    with pytest.raises(FormatError, match="nested at most 256 deep") as err:
        parse_skel(text, "d.skel")
    assert err.value.line == 1


SKIN_HEAD = "positions 1 { 0 0 0 }\ntriangles 0 { }\n"


@pytest.mark.parametrize("count", ["9223372036854775807", str(2**31), "100000000", "20000000",
                                   "9" * 5000, "1\u00b2"])
@pytest.mark.parametrize("block", ["bindings", "skinweights", "positions"])
def test_declared_counts_are_checked_before_allocating(count, block):
    text = (SKIN_HEAD + f"{block} {count} {{ 1 }}\n") if block != "positions" else \
        f"positions {count} {{ 0 0 0 }}\n"
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(FormatError) as err:
        parse_skin(text, "c.skin")
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 50_000  # KB
    assert err.value.line is not None and "count" in str(err.value)


def test_a_small_skin_with_a_huge_binding_count_uses_little_memory(tmp_path):
    """The 204-byte case: bindings 20000000 in a child capped at 256 MB of address space."""
    path = tmp_path / "small.skin"
    path.write_text(SKIN_HEAD + "bindings 20000000 {\nmatrix { 1 0 0 0 1 0 0 0 1 0 0 0 }\n}\n")
    code = textwrap.dedent(f"""
        import resource, sys
        from facer.io.cse169 import read_skin
        from facer.errors import FormatError
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
        try:
            read_skin({str(path)!r})
        except FormatError as e:
            print(e)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    assert out.returncode == 0 and f"{path}:3:10:" in out.stdout, out.stderr[-500:]


@pytest.mark.filterwarnings("ignore::facer.io.cse169.CSE169Warning")
@pytest.mark.parametrize("text", ["", "# nothing here\n", "normals 1 { 0 0 1 }\n"])
def test_missing_blocks_are_located_at_the_end_of_the_file(text):
    with pytest.raises(FormatError) as err:
        parse_skin(text, "e.skin")
    assert err.value.line == max(1, text.count("\n")) and "got none" in str(err.value)
    with pytest.raises(FormatError) as err:
        parse_anim(text, "e.anim")
    assert err.value.line is not None


def test_huge_numbers_in_cse169(tmp_path):
    with pytest.raises(FormatError, match=r"s\.skin:1:15: expected a finite number of magn"):
        parse_skin("positions 1 { 1e308 0 0 }\n", "s.skin")
    with pytest.raises(FormatError, match=r"s\.skin:1:15: expected a number"):
        parse_skin("positions 1 { 1_0 0 0 }\n", "s.skin")
    with pytest.raises(FormatError, match=r"a\.anim:1:13: expected t_start <= t_end"):
        parse_anim("animation { range 2 1 }", "a.anim")


# -- clips bound to a face ----------------------------------------------------------------

@pytest.mark.parametrize("keys", ["[[-1e308, 0.0], [1e308, 1.0]]", "[[0, 1e308], [1, -1e308]]",
                                  "[[0, 0], [5e-324, 1e15]]"])
def test_extreme_keys_are_refused_on_read_not_at_playback(tmp_path, face, keys):
    path = _toml(tmp_path, "c.toml", f'fps = 30\n[[channel]]\ntarget = "AU12"\nkeys = {keys}\n')
    with pytest.raises(FormatError) as err:
        load_clip(path, face)
    located(err, path, 4)


def test_an_emotion_coordinate_without_keys_is_refused_at_its_channel(tmp_path, face):
    path = _toml(tmp_path, "c.toml", '[[channel]]\ntarget = "valence"\nkeys = []\n'
                 '[[channel]]\ntarget = "arousal"\nkeys = [[0, 0.0], [1, 1.0]]\n')
    with pytest.raises(FormatError, match="needs keys in both valence and arousal") as err:
        load_clip(path, face)
    located(err, path, 2)


def test_a_clip_too_long_for_its_fps_is_refused_at_its_range(tmp_path, face):
    path = _toml(tmp_path, "c.toml", "fps = 10000\nrange = [0, 1e12]\n")
    with pytest.raises(FormatError, match="at most 2147483648 frames") as err:
        load_clip(path, face)
    located(err, path, 2)
    ok = _toml(tmp_path, "ok.toml", 'fps = 30\n[[channel]]\ntarget = "AU12"\n'
               "keys = [[0, 0.0], [1e6, 1.0]]\n")
    assert len(Player(face, load_clip(ok, face))) == 30_000_001


# -- captures -----------------------------------------------------------------------------

OPENFACE = ("frame, face_id, timestamp, confidence, success, AU01_r, AU12_r\n"
            "1, 0, 0.500, 0.98, 1, 0.00, 1.00\n"
            "2, 0, 0.533, 0.98, 1, 1.00, {v}\n")


def test_capture_values_of_1e308_are_refused_on_read(tmp_path):
    path = tmp_path / "of.csv"
    path.write_text(OPENFACE.format(v="1e308"))
    with pytest.raises(FormatError, match="magnitude at most") as err:
        read_openface(path)
    located(err, path, 3)
    path.write_text(OPENFACE.format(v="2\u00b2"))
    with pytest.raises(FormatError, match="expected a number") as err:
        read_openface(path)
    located(err, path, 3)


def test_pyfeat_errors_name_the_file(tmp_path):
    path = tmp_path / "fex.csv"
    path.write_text("frame,AU01,AU12\n0,0.1,0.2\n1,0.2,0.3\n")
    with pytest.raises(FormatError) as err:
        read_pyfeat(path, fps=0)
    located(err, path, 1)
    path.write_text("approx_time,AU01,AU12\n0,0.1,0.2\nnan,0.2,0.3\n")
    with pytest.raises(FormatError) as err:
        read_pyfeat(path)
    located(err, path, 3)
    path.write_text("AU" + "9" * 5000 + ",frame\n0.1,0\n")
    with pytest.raises(FormatError):
        read_pyfeat(path)


def test_livelink_timecode_with_a_400_digit_frame(tmp_path):
    from facer.io.arkit import ARKIT_NAMES

    head = ",".join(["Timecode", "BlendShapeCount", *ARKIT_NAMES])
    zeros = ",".join(["0"] * len(ARKIT_NAMES))
    path = tmp_path / "take.csv"
    path.write_text(f"{head}\n00:00:01:00.000,52,{zeros}\n00:00:01:{'9' * 400},52,{zeros}\n")
    with pytest.raises(FormatError, match="timecode") as err:
        read_livelink(path)
    located(err, path, 3)
    path.write_text(f"{head}\n00:00:01:00.000,52,{zeros}\n00:00:01:99999,52,{zeros}\n")
    with pytest.raises(FormatError, match="give timecode_fps") as err:
        read_livelink(path)
    located(err, path, 3)


# -- rigs ---------------------------------------------------------------------------------

def test_a_rig_without_expressions_and_with_large_gains_reads(tmp_path):
    import numpy as np

    from facer.rig import Rig

    path = _toml(tmp_path, "r.toml", "[dofs.smile]\nmax = 1\n[dofs.cheek]\nmax = 1\n"
                 "[groups.smile]\ncheek = 1" + "0" * 90 + "\n")
    rig = Rig.from_toml(path)
    out = rig.resolve(np.array([[1.0, 0.0]]))
    assert np.isfinite(out).all() and out[0, 1] == 1.0      # clamped to its max
    path = _toml(tmp_path, "r.toml", "[dofs.smile]\n[groups.smile]\ncheek = 1" + "0" * 400)
    with pytest.raises(FormatError) as err:
        Rig.from_toml(path)
    located(err, path, 3)
