"""TOML clips: schema, located errors, round trip, dispatch by file kind."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from facer.clip import Clip, ClipWarning
from facer.errors import DuplicateNameError, FormatError, UnknownNameError
from facer.io.clips import clip_to_toml, load_clip, parse_clip_toml, save_clip
from facer.testrig import test_rig

GOOD = """\
# a small clip
name = "wave"
fps = 24
range = [0.0, 2.0]
loop = true
letters = { C = 0.6 }

[[channel]]
target = "AU12L"
extrapolate = "cycle"
keys = [
  [0.0, 0.0],
  [1.0, "C", "flat"],
  [2.0, 0.0, "smooth", "linear"],
]

[[channel]]
target = "jaw.rx"
extrapolate = ["constant", "bounce"]
tangents = "linear"
keys = [[0.0, 0.0], [0.5, 0.2, "step", "step"], [1.0, 0.1]]
"""


@pytest.fixture(scope="module")
def rig():
    return test_rig(12)


def write(tmp_path: Path, text: str, name: str = "clip.toml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text), encoding="utf-8")
    return p


def test_reads_the_schema(tmp_path, rig):
    clip = load_clip(write(tmp_path, GOOD), rig)
    assert clip.name == "wave" and clip.fps == 24.0 and clip.loop and clip.range == (0.0, 2.0)
    smile, jaw = clip["AU12L"], clip["jaw.rx"]
    assert smile.values.tolist() == [0.0, 0.6, 0.0]              # the edited letter C
    assert [k.tangent_in for k in smile.keys] == ["smooth", "flat", "smooth"]
    assert [k.tangent_out for k in smile.keys] == ["smooth", "flat", "linear"]
    assert smile.extrapolate == ("cycle", "cycle")
    assert jaw.extrapolate == ("constant", "bounce")
    assert [k.tangent_out for k in jaw.keys] == ["linear", "step", "linear"]
    assert clip.channels[0].where.endswith("clip.toml:9:10")


def test_round_trip(tmp_path, rig):
    clip = load_clip(write(tmp_path, GOOD), rig)
    out = tmp_path / "saved" / "again.toml"
    save_clip(clip, out)
    back = load_clip(out, rig)
    assert back.targets == clip.targets and back.range == clip.range and back.loop
    t = np.linspace(-1, 3, 41)
    np.testing.assert_array_equal(back.evaluate(t, rig).values, clip.evaluate(t, rig).values)
    assert [p.name for p in out.parent.iterdir()] == ["again.toml"]   # no temporary left
    assert clip_to_toml(back) == clip_to_toml(clip)


def err_at(tmp_path, text, exc=FormatError, character=None):
    path = write(tmp_path, text)
    with pytest.raises(exc) as info:
        load_clip(path, character)
    return str(info.value)


def test_unknown_keys_list_the_known(tmp_path):
    msg = err_at(tmp_path, 'fps = 30\nspeed = 2\n', UnknownNameError)
    assert "clip.toml:2:1" in msg and "'speed'" in msg and "fps" in msg and "range" in msg
    msg = err_at(tmp_path, '[[channel]]\ntarget = "AU1"\nkey = [[0, 1]]\n', UnknownNameError)
    assert "clip.toml:3:1" in msg and "'key'" in msg and "did you mean keys" in msg


def test_keys_out_of_order_and_duplicates_name_the_line(tmp_path):
    text = '[[channel]]\ntarget = "AU1"\nkeys = [\n  [0.0, 0.1],\n  [1.0, 0.5],\n  [0.5, 0.2],\n]\n'
    msg = err_at(tmp_path, text)
    assert "clip.toml:6:4" in msg and "comes before" in msg
    text = '[[channel]]\ntarget = "AU1"\nkeys = [[0.0, 0.1], [0.0, 0.5]]\n'
    msg = err_at(tmp_path, text)
    assert "clip.toml:3:22" in msg and "duplicate time" in msg


def test_bad_words_name_the_line_and_column(tmp_path):
    msg = err_at(tmp_path, '[[channel]]\ntarget = "AU1"\nkeys = [[0, 0, "smoth"]]\n',
                 UnknownNameError)
    assert "clip.toml:3:16" in msg and "did you mean smooth" in msg and "clamped" in msg
    msg = err_at(tmp_path, '[[channel]]\ntarget = "AU1"\nextrapolate = ["cycle", "loop"]\n',
                 UnknownNameError)
    assert "clip.toml:3:25" in msg and "cycle_offset" in msg
    msg = err_at(tmp_path, '[[channel]]\ntarget = "jaw.rx"\nkeys = [[0, "C"]]\n')
    assert "clip.toml:3:13" in msg and "letters are for AU channels" in msg
    msg = err_at(tmp_path, '[[channel]]\ntarget = "AU1"\nkeys = [[0, "F"]]\n')
    assert "clip.toml:3:13" in msg and "A 0.15" in msg
    msg = err_at(tmp_path, '[[channel]]\ntarget = "AU1"\nkeys = [[0, 1, 2, 3, 4]]\n')
    assert "clip.toml:3:9" in msg


def test_structure_errors(tmp_path):
    assert "clip.toml:2:1" in err_at(tmp_path, 'fps = 30\n[[channel]]\nkeys = []\n')
    assert "clip.toml:1:7" in err_at(tmp_path, 'fps = -1\n')
    assert "clip.toml:1:9" in err_at(tmp_path, 'range = [2, 1]\n')
    assert "clip.toml:1:8" in err_at(tmp_path, 'loop = "yes"\n')
    assert "clip.toml:2" in err_at(tmp_path, 'fps = 30\nrange = [0, \n')  # invalid TOML
    msg = err_at(tmp_path, '[[channel]]\ntarget = "valence"\nkeys = [[0, 0.5]]\n',
                 FormatError)
    assert "clip.toml:2:10" in msg and "arousal" in msg
    msg = err_at(tmp_path, '[[channel]]\ntarget = "AU1"\n[[channel]]\ntarget = "AU1"\n',
                 DuplicateNameError)
    assert "clip.toml:4:10" in msg and "clip.toml:2:10" in msg


def test_names_checked_against_the_character(tmp_path, rig):
    text = ('[[channel]]\ntarget = "AU1L"\nkeys = [[0, 1]]\n\n'
            '[[channel]]\ntarget = "jaw_open"\nkeys = [[0, 1]]\n')
    msg = err_at(tmp_path, text, UnknownNameError, rig)
    assert "clip.toml:6:10" in msg and "'jaw_open'" in msg and "jaw.rx" in msg
    with pytest.warns(ClipWarning, match=r"AU9 \(\S*clip.toml:2:10\)"):
        load_clip(write(tmp_path, '[[channel]]\ntarget = "AU9"\nkeys = [[0, 1]]\n'), rig)
    # without a character the DOF name cannot be checked; the AU number still is
    assert isinstance(load_clip(write(tmp_path, text)), Clip)
    msg = err_at(tmp_path, '[[channel]]\ntarget = "AU3"\nkeys = [[0, 1]]\n', UnknownNameError)
    assert "clip.toml:2:10" in msg
    msg = err_at(tmp_path, '[[channel]]\ntarget = "preset:joy"\nkeys = [[0, 1]]\n',
                 UnknownNameError)
    assert "clip.toml:2:10" in msg and "happiness" in msg


def test_parse_text_directly():
    clip = parse_clip_toml('[[channel]]\ntarget = "AU1"\nkeys = [[0, 1], [1, 0]]\n', "mem")
    assert clip.range == (0.0, 1.0) and clip.name == "mem"


def test_dispatch_by_kind(tmp_path):
    one = " channel {{ extrapolate constant constant keys 1 {{ 0 {} flat flat }} }}\n"
    anim = write(tmp_path, "animation {\n range 0 1\n numchannels 6\n"
                 + "".join(one.format(c) for c in range(6)) + "}\n", "walk.anim")
    write(tmp_path, "balljoint root { }\n", "walk.skel")
    clip = load_clip(anim)
    assert clip.targets == ("root.tx", "root.ty", "root.tz", "root.rx", "root.ry", "root.rz")
    csv = write(tmp_path, "frame, face_id, timestamp, confidence, success, AU01_r, AU12_r\n"
                "1, 0, 0.0, 0.9, 1, 0.0, 5.0\n2, 0, 0.1, 0.9, 1, 2.5, 0.0\n", "take.csv")
    clip = load_clip(csv)
    assert clip.targets == ("AU1", "AU12")
    same = write(tmp_path, (tmp_path / "take.csv").read_text(), "take.data")
    assert load_clip(same).targets == ("AU1", "AU12")


CLIPS = sorted((Path(__file__).resolve().parents[2] / "clips").glob("*.toml"))


def test_the_example_clips():
    import warnings

    import facer
    from facer.player import Player
    from facer.renderdofs import with_render_dofs

    names = {p.stem for p in CLIPS}
    assert {"blink", "smile", "emotion_tour", "surprise_to_fear", "speech",
            "head_turn"} <= names
    built_in = facer.builtin_face()
    for path in CLIPS:
        clip = load_clip(path)
        # a clip that morphs identities plays on an identity morph ("A>B", facer.identity)
        morphs = any(c.target == "identity_morph" for c in clip.channels)
        face = facer.builtin_face(identity="redhead>old_man") if morphs else built_in
        face = with_render_dofs(face)  # as facer play gives them: lights, tint, camera
        assert path.read_text().startswith("#")              # each documents itself
        with warnings.catch_warnings():
            warnings.simplefilter("error")                   # every AU served by the face
            bound = clip.bind(face, missing="error")
        player = Player(face, clip)
        values = bound.evaluate(player.times()).values
        assert values.shape == (len(player), len(face.dofs))
        moving = np.ptp(values, axis=0) > 1e-6
        assert moving.any(), f"{path.name} moves nothing"


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from facer.channel import EXTRAPOLATION_MODES, TANGENT_RULES, Channel  # noqa: E402
from facer.clip import ClipChannel  # noqa: E402

_tangent = st.one_of(st.sampled_from(TANGENT_RULES), st.floats(-5, 5, allow_subnormal=False))


@st.composite
def clips(draw):
    targets = draw(st.lists(st.sampled_from(["AU1", "AU12L", "AU26", "jaw.rx", "smile_L",
                                             "preset:fear"]), unique=True, max_size=4))
    channels = []
    for target in targets:
        k = draw(st.integers(0, 5))
        times = np.cumsum(draw(st.lists(st.floats(0.01, 2.0), min_size=k, max_size=k)))
        values = draw(st.lists(st.floats(-2, 2, allow_subnormal=False), min_size=k,
                               max_size=k))
        tin = draw(st.lists(_tangent, min_size=k, max_size=k))
        tout = draw(st.lists(_tangent, min_size=k, max_size=k))
        modes = (draw(st.sampled_from(EXTRAPOLATION_MODES)),
                 draw(st.sampled_from(EXTRAPOLATION_MODES)))
        channels.append(ClipChannel(target, Channel.from_arrays(times, np.array(values, float),
                                                                tin, tout, modes)))
    return Clip(channels, fps=draw(st.sampled_from([24.0, 30.0, 12.5])),
                range=(0.0, draw(st.floats(0.0, 10.0))), loop=draw(st.booleans()),
                name=draw(st.text("abc_ -", max_size=8)))


@settings(max_examples=40, deadline=None)
@given(clips())
def test_save_load_round_trip_property(clip):
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.toml"
        save_clip(clip, path)
        back = load_clip(path)
    assert back.targets == clip.targets and back.range == clip.range
    assert back.fps == clip.fps and back.loop == clip.loop and back.name == clip.name
    for a, b in zip(clip.channels, back.channels):
        assert b.channel.keys == a.channel.keys
        assert b.channel.extrapolate == a.channel.extrapolate


def test_unreadable_and_cut_files_are_located(tmp_path):
    with pytest.raises(FormatError, match="file not found"):
        load_clip(tmp_path / "missing.toml")
    path = tmp_path / "clip.toml"
    path.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(FormatError, match=r"clip\.toml:1:12: expected UTF-8 text"):
        load_clip(path)
    # tomllib says "at end of document": the error sits after the last character written
    msg = err_at(tmp_path, '[[channel]]\ntarget = "AU1"\nkeys = [[0.0, 0.1],\n\n')
    assert "clip.toml:3:20: invalid TOML" in msg
