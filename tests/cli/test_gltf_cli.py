"""``facer export``, ``facer play FILE.glb``, ``facer info`` on glTF, ``--au-map``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "io"))
from gltf_consumers import assert_valid  # noqa: E402
from test_gltf import good_doc, write  # noqa: E402
from test_gltf_consumers import skinned_doc  # noqa: E402

from facer.cli import main  # noqa: E402

def test_export_writes_a_valid_file_that_plays_back(rig_face, clip, tmp_path, capsys):
    out = tmp_path / "rig.glb"
    assert main(["export", str(clip), "-o", str(out), "-q"]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    assert_valid(out)
    assert main(["info", "--json", str(out)]) == 0
    info = json.loads(capsys.readouterr().out)
    assert [(a["name"], a["key_rate"], a["duration"]) for a in info["animations"]] == \
        [("nod", 10.0, pytest.approx(0.9))]
    assert info["targets"] == list(rig_face.morphs.names)
    frames = tmp_path / "frames"
    assert main(["play", str(out), "--animation", "nod", "-o", f"{frames}/", "--size",
                 "64x48", "-q"]) == 0
    assert len(list(frames.glob("*.png"))) == 10          # 0 .. 0.9 s at the key rate, 10 fps
    assert main(["play", str(out), "--animation", "3", "-o", f"{frames}/", "-q"]) == 2
    err = capsys.readouterr().err
    assert "unknown animation '3'" in err and "0: nod" in err, err


def test_export_refuses_other_suffixes(rig_face, clip, tmp_path, capsys):
    assert main(["export", str(clip), "-o", str(tmp_path / "rig.obj")]) == 2
    assert "expected a name ending in .glb or .gltf" in capsys.readouterr().err


def test_info_says_what_was_not_used(tmp_path, capsys):
    path = write(tmp_path, skinned_doc(translation_channel=True, scale_channel=True), "arm.glb")
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    # wave: the bulge, 2 joints x 3 rotations, the elbow's 3 translations; slide: 2 x 3
    assert "0: wave (1.5 s, 10 channels, keys at 2 fps); 1: slide (1.4 s, 6 channels" in out, out
    assert "not used    1:" in out and "scale of node 'elbow'" in out, out
    assert "translation" not in out, out
    assert main(["info", "--json", str(path)]) == 0
    info = json.loads(capsys.readouterr().out)
    (x0, y0, z0), (x1, y1, z1) = info["bounds_cm"]
    assert x1 - x0 > 50 and info["joints"] == ["Armature", "shoulder", "elbow"]
    assert [u for u in info["unused"] if "no scale" in u] == info["unused"]
    # the translation-only animation plays (the shoulder's and elbow's node translations)
    frames = tmp_path / "slide"
    assert main(["play", str(path), "--animation", "slide", "--fps", "5", "-o", f"{frames}/",
                 "--size", "64x48", "-q"]) == 0
    shots = sorted(frames.glob("*.png"))
    assert len(shots) == 8                               # 0 .. 1.4 s at 5 fps
    import imageio.v3 as iio
    import numpy as np

    first, mid = (iio.imread(p).astype(float) for p in (shots[0], shots[3]))
    assert np.abs(first - mid).mean() > 1.0              # the arm moved in the picture


def test_a_face_without_an_au_map_says_what_it_has_and_takes_one(tmp_path, capsys):
    face = write(tmp_path, good_doc(), "plain.glb")        # one target, "a"; no ARKit names
    png = tmp_path / "x.png"
    assert main(["render", "--face", str(face), "--aus", "12", "-o", str(png), "-q"]) == 2
    err = capsys.readouterr().err
    assert "has no AU map" in err and "1 morph targets (a)" in err and "--au-map FILE" in err
    amap = tmp_path / "map.toml"
    amap.write_text('name = "mine"\n[AU12]\na = 1.0\n')
    assert main(["render", "--face", str(face), "--aus", "12", "--au-map", str(amap),
                 "-o", str(png), "--size", "64x64", "-q"]) == 0
    assert png.is_file()
    amap.write_text('[AU12]\nsmile = 1.0\n')
    assert main(["render", "--face", str(face), "--aus", "12", "--au-map", str(amap),
                 "-o", str(png), "-q"]) == 2
    assert "smile" in capsys.readouterr().err
