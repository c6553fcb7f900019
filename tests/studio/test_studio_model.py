"""The studio's model without a browser: sliders, FACS code, plane, presets, clips."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from facer.errors import FacerError, FormatError
from facer.facs import CodeError
from facer.io.presets import check_folder, load_preset
from facer.studio.model import REGIONS, StudioModel

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def face():
    from facer.io.faces import load_face

    return load_face(None)


@pytest.fixture
def model(face, tmp_path):
    folder = tmp_path / "presets"
    shutil.copytree(ROOT / "presets" / "emotions", folder)
    presets, problems = check_folder(folder)
    assert problems == []
    return StudioModel(face, folder, presets)


def test_sliders_are_grouped_by_region_with_sides(model):
    groups = model.groups()
    assert list(groups) == [r for r in REGIONS if r in groups]
    keys = {s.key: s for s in model.sliders}
    assert keys["AU12"].region == "mouth" and keys["AU12"].sides == ("AU12L", "AU12R")
    assert keys["AU1"].region == "brows"
    assert keys["AU26"].region == "jaw" and keys["AU26"].sides == ()
    # AU45 has halves in the built-in map, but FACS scores blinks bilaterally only
    assert keys["AU45"].sides == ()
    assert all(model.au_map.gains(s.key, missing="ignore") is not None for s in model.sliders)


def test_code_follows_the_sliders_and_sets_them(model):
    model.set_value("AU6", 0.55)
    model.set_value("AU12", 0.75)
    model.set_value("AU25", 1.0)
    assert model.code() == "6C+12D+25"
    assert model.letter("AU12") == "0.75 D" and model.letter("AU1") == "0"
    model.set_value("AU12L", 0.3)           # moving a half splits the AU
    assert model.split["AU12"] and model.code() == "6C+L12:0.3+R12D+25"
    assert model.set_code("1C+2C+5B+26") is True
    assert model.values["AU1"] == 0.55 and model.values["AU5"] == 0.35
    assert model.values["AU12"] == 0.0 and not model.split["AU12"]
    assert model.set_code("1C + 2C+5B+26") is False  # says what the sliders say


def test_exclusive_partner_goes_to_zero(model):
    model.set_value("AU51", 0.5)
    model.set_value("AU52", 0.4)
    assert model.values["AU51"] == 0.0 and model.code() == "52:0.4"


def test_bad_codes_raise_at_their_column(model):
    with pytest.raises(CodeError) as err:
        model.set_code("6C+12X")
    assert err.value.column == 6 and "unknown intensity letter 'X'" in str(err.value)
    with pytest.raises(CodeError) as err:  # in the catalogue, not in this face's map
        model.set_code("6C+19B")
    assert err.value.column == 4 and "AU19" in str(err.value) and "serves" in str(err.value)
    assert model.code() == "0"  # nothing was changed


def test_au_values_are_the_au_maps(model, face):
    model.set_code("6C+12D")
    want = face.au_map.to_values({"AU6": 0.55, "AU12": 0.75}, face.dofs)
    np.testing.assert_array_equal(model.dof_values(), want)


def test_plane_pick_shows_the_planes_blend_and_weights(model):
    model.pick((0.8, 0.45))  # the happiness preset's point
    assert model.source == "plane"
    assert model.weights == pytest.approx({"happiness": 1.0})
    assert model.code() == "6C+12E+25+26B"
    np.testing.assert_allclose(model.dof_values(), model.plane().blend([[0.8, 0.45]]))
    model.pick((0.5, 0.3))
    assert sum(model.weights.values()) == pytest.approx(1.0)
    assert set(model.weights) <= set(model.plane().names) and len(model.weights) >= 2
    polar = dict(model.weights)
    model.set_method("gradient_band")
    assert model.weights != polar and sum(model.weights.values()) == pytest.approx(1.0)
    model.pick((3.0, -7.0))  # off the plane: clipped to its edge
    assert model.point == (1.0, -1.0)


def test_preset_load_and_variant(model):
    p = model.load_preset("happiness")
    assert model.code() == p.code and model.point == p.at
    model.load_preset("happiness", "closed_smile")
    assert model.code() == "6C+12D"


def test_save_preset_writes_a_valid_file_and_refuses_clashes(model):
    model.set_code("1B+2B+5A+25")
    path = model.save_preset(model.new_preset("wonder", (0.3, 0.6), source="studio test"))
    assert load_preset(path).code == "1B+2B+5A+25"
    _, problems = check_folder(path.parent)
    assert problems == []
    assert "wonder" in model.plane().names
    with pytest.raises(FacerError, match="exists|duplicate"):
        model.save_preset(model.new_preset("wonder", (0.2, 0.2)))
    with pytest.raises(FacerError, match="one point"):
        model.save_preset(model.new_preset("wonder2", (0.3, 0.6)))
    with pytest.raises(FormatError, match=r"\[-1, 1\]"):
        model.new_preset("far", (1.5, 0.0))
    with pytest.raises(FormatError, match="name"):
        model.new_preset("  ", (0.1, 0.1))


def test_clips_open_and_scrub(model):
    player = model.open_clip(str(ROOT / "clips" / "smile.toml"))
    assert model.source == "clip" and len(player) > 10
    first = model.dof_values().copy()
    assert model.set_frame(len(player) // 2) == len(player) // 2
    assert not np.array_equal(first, model.dof_values())
    assert model.set_frame(10**6) == len(player) - 1
    with pytest.raises(FacerError, match="not found"):
        model.open_clip(str(ROOT / "clips" / "nope.toml"))


def test_studio_extra_missing_names_the_install(monkeypatch):
    import importlib.util

    from facer.studio import require

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "trame_vuetify" else real(name, *a))
    with pytest.raises(FacerError, match=r"trame-vuetify.*pip install 'facer\[studio\]'"):
        require()


def test_incremental_rig_matches_a_full_evaluation(face):
    from facer.studio.incremental import IncrementalRig

    inc = IncrementalRig(face)
    rng = np.random.default_rng(7)
    keys = list(face.au_map.keys)  # morph AUs, and head turns and gaze (joints)
    aus: dict[str, float] = {}
    modes = []
    for _ in range(40):
        key = keys[rng.integers(len(keys))]
        if rng.random() < 0.2:
            aus.pop(key, None)
        else:
            aus[key] = float(rng.random())
        values = face.au_map.to_values(aus, face.dofs, missing="ignore")
        got, want = inc.evaluate(values), face.evaluate(values)
        modes.append(inc.last)
        np.testing.assert_allclose(got.points, want.points, atol=2e-5)
        np.testing.assert_allclose(got.normals, want.normals, atol=2e-5)
        np.testing.assert_allclose(got.channels, want.channels, atol=2e-5)
        assert got.channel_names == want.channel_names
        assert got.dof_names == want.dof_names          # the renderer reads render DOFs here
        np.testing.assert_array_equal(got.dof_values, want.dof_values)
    # edits of morph-only AUs went incrementally; head turns (joints) in full
    assert modes.count("incremental") > 10 and modes[0] == "full"


def test_model_and_incremental_rig_import_no_web_or_vtk():
    import subprocess
    import sys

    code = ("import sys, facer.studio.model, facer.studio.incremental; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('trame', 'trame_server', 'vtkmodules', 'pyvista', 'wslink')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, check=True).stdout.strip()
    assert out == "[]"


def test_a_gltf_face_with_one_sided_targets_and_its_own_animation(tmp_path, model):
    from facer.channel import Channel
    from facer.io.faces import face_animations, load_face
    from facer.io.gltf import WeightsAnimation, write_glb

    kit = tmp_path / "kit"
    kit.mkdir()
    quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"
    (kit / "neutral.obj").write_text(quad)
    (kit / "mouthSmile_L.obj").write_text(quad.replace("v 1 0 0\n", "v 1 0 0.5\n"))
    (kit / "jawOpen.obj").write_text(quad.replace("v 0 1 0\n", "v 0 0.5 0\n"))
    path = tmp_path / "face.glb"
    write_glb(path, load_face(kit), [WeightsAnimation("open", {"jawOpen": Channel([(0, 0),
                                                                                   (1, 1)])})])
    face = load_face(path)
    m = StudioModel(face, model.folder, model.presets, face_animations(path))
    keys = {s.key: s for s in m.sliders}
    # the map has a left smile only: that half alone, always apart; the jaw whole
    assert keys["AU12"].keys == ("AU12L",) and not keys["AU12"].bilateral
    assert keys["AU26"].keys == ("AU26",)
    m.set_value("AU12L", 0.75)
    assert m.code() == "L12D"
    assert m.set_code("12C+26") and m.values["AU12L"] == 0.55 and m.code() == "L12C+26"
    with pytest.raises(CodeError) as err:
        m.set_code("26+R12")
    assert err.value.column == 4 and "AU12R" in str(err.value)
    m.pick((0.8, 0.45))  # happiness: its AU6 and 25 are not in this face, AU12E shows on the left
    assert m.values["AU12L"] == 0.95 and m.values["AU26"] == 0.35
    player = m.open_clip("open")
    assert m.source == "clip" and player.clip.name == "open"
    start = m.dof_values().copy()
    m.set_frame(len(player) - 1)
    assert m.dof_values()[0, face.dofs.index("jawOpen")] > start[0, face.dofs.index("jawOpen")]


RENDER_CLIP = """name = "lights"
fps = 10
range = [0.0, 1.0]

[[channel]]
target = "light.key"
keys = [[0.0, 1.0], [1.0, 0.3]]

[[channel]]
target = "camera.azimuth"
keys = [[0.0, 0.0], [1.0, 30.0]]

[[channel]]
target = "skin.tint"
keys = [[0.0, 0.0], [1.0, 0.5]]
"""


@pytest.fixture(scope="module")
def render_face(face):
    from facer.renderdofs import with_render_dofs

    return with_render_dofs(face)


def test_view_scales_the_render_dofs_of_the_pose_and_the_clip(render_face, tmp_path):
    m = StudioModel(render_face, None, {})
    key, dist = (render_face.dofs.index(n) for n in ("light.key", "camera.distance"))
    assert m.view == {"camera.distance": 1.0, "light.key": 1.0}
    rest = m.dof_values()
    assert rest[0, key] == 1.0 and rest[0, dist] == 1.0
    assert m.set_view("light.key", 0.5) and not m.set_view("light.key", 0.5)
    m.set_view("camera.distance", 2.0)
    shown = m.dof_values()
    assert shown[0, key] == 0.5 and shown[0, dist] == 2.0
    others = [k for k in range(len(render_face.dofs)) if k not in (key, dist)]
    np.testing.assert_array_equal(shown[:, others], rest[:, others])
    (tmp_path / "lights.toml").write_text(RENDER_CLIP)
    m.open_clip(str(tmp_path / "lights.toml"))
    m.set_frame(10)                          # the clip dims the key to 0.3; the view halves it
    assert m.dof_values()[0, key] == pytest.approx(0.15)
    m.set_view("camera.distance", 100.0)     # clamped to the DOF's range
    assert m.dof_values()[0, dist] == render_face.dofs["camera.distance"].max
    for bad in (float("nan"), -1.0, "x"):
        with pytest.raises(FormatError, match="light.key"):
            m.set_view("light.key", bad)
    with pytest.raises(FacerError, match="camera.distance"):
        m.set_view("camera.zoom", 1.0)


def test_a_face_without_render_dofs_has_no_view_scales(face):
    m = StudioModel(face, None, {})
    assert m.view == {}
    np.testing.assert_array_equal(m.dof_values(), m.au_values())


@pytest.mark.render
def test_a_clip_keying_render_dofs_draws_in_the_studio_as_facer_play(render_face, tmp_path):
    from facer.render.scene import Scene
    from facer.studio.pipeline import FacePipeline

    (tmp_path / "lights.toml").write_text(RENDER_CLIP)
    m = StudioModel(render_face, None, {})
    player = m.open_clip(str(tmp_path / "lights.toml"))
    size = (96, 80)
    # facer play: the player's frames, one scene at the camera asked for
    frames = dict(enumerate(frame for _, frame in player))
    with Scene(render_face, camera="front", size=size) as scene:
        played = {i: scene.render(frames[i]) for i in (0, 10)}
        looks = {i: scene.look(frames[i]) for i in (0, 10)}
    pipe = FacePipeline(render_face, size=size, camera="front")
    try:
        for i in (0, 10):
            m.set_frame(i)
            got = pipe.image(m.dof_values())
            assert pipe.look == pytest.approx(looks[i])
            assert np.abs(got.astype(int) - played[i].astype(int)).max() <= 2, i
        assert pipe.look["light.key"] == pytest.approx(0.3)
        assert pipe.view() == pytest.approx((30.0, 0.0, 1.0))
    finally:
        pipe.close()
    assert np.abs(played[10].astype(int) - played[0].astype(int)).mean() > 3
