"""Sweep files: located errors, axes and seeded samples, clips."""

from __future__ import annotations

import copy
import json
import re

import pytest

from batch_helpers import write_sweep


def _load(tmp_path, text):
    from facer.batch.sweep import load_sweep

    return load_sweep(write_sweep(tmp_path, text))


def _error(tmp_path, text):
    from facer.errors import FacerError

    with pytest.raises(FacerError) as info:
        _load(tmp_path, text)
    return str(info.value)


@pytest.mark.parametrize("text, where, words", [
    ('name = "x"\nkind = "movie"\n', ":2:8:", "kind: expected one of still, clip"),
    ('name = "x"\nsize = [512]\n', ":2:8:", "size: expected [width, height]"),
    ('name = "x"\nsizes = [1, 2]\n', ":2:1:", "'sizes'"),
    ('name = "x"\n[axes]\nexpression = ["preset:hapiness"]\n', ":3:15:", "happiness"),
    ('name = "x"\n[axes]\nexpression = ["aus:1C+2Z"]\n', ":3:", "FACS code"),
    ('name = "x"\n[axes]\nexpression = ["neutral", "clip:smile.toml"]\n', ":3:26:",
     'clip expressions need kind = "clip"'),
    ('name = "x"\n[axes]\nidentity = ["builtin", "random"]\n', ":3:24:",
     "belongs in [sample]"),
    ('name = "x"\n[axes]\nidentity = ["elder_f"]\n', ":3:13:", "'elder_f'"),
    ('name = "x"\n[axes]\nidentity = ["elder_f"]\n', ":3:13:", "old_woman"),
    ('name = "x"\n[axes]\nidentity = ["random:x"]\n', ":3:13:", "non-negative integer"),
    ('name = "x"\n[axes]\nidentity = ["age=200"]\n', ":3:13:", "age: expected a value in 18..85"),
    ('name = "x"\n[axes]\nidentity = ["agee=40"]\n', ":3:13:", "melanin"),
    ('name = "x"\n[axes]\nidentity = ["who.toml"]\n', ":3:13:", "identity file not found"),
    ('name = "x"\n[axes]\nidentity = ["old_man>old_woman"]\n', ":3:13:", "morph"),
    ('name = "x"\n[axes]\ncamera = ["front", "sideways"]\n', ":3:20:", "three-quarter"),
    ('name = "x"\n[axes]\ncamera = ["front", "front"]\n', ":3:10:", "listed twice"),
    ('name = "x"\n[sample]\ncount = 10\n', ":2:1:", "seed"),
    ('name = "x"\n[sample]\ncount = 10\nseed = 1\naus = { AU12 = [0, 2] }\n', ":5:16:",
     "sample.aus.AU12: expected 0 <= low <= high <= 1"),
    ('name = "x"\n[sample]\ncount = 10\nseed = 1\naus = { AU99 = [0, 1] }\n', ":5:9:",
     "AU"),
    ('name = "x"\n[sample]\ncount = 1\nseed = 1\nplane = "circle"\n', ":5:9:", "disc"),
    ('name = "x"\n[sample]\ncount = 1\nseed = 1\nidentity = "randm"\n', ":5:12:",
     "did you mean random"),
    ('name = "x"\n[sample]\ncount = 1\nseed = 1\nidentity = ["random", "sex=3"]\n',
     ":5:23:", "sex: expected a value in -1..1"),
    ('kind = "still"\n', ":1:1:", "name"),
    ('name = "x"\nsize = [500, 500]\nkind = "clip"\n', ":2:8:", "multiples of 16"),
])
def test_errors_are_located(tmp_path, text, where, words):
    said = _error(tmp_path, text)
    assert "sweep.toml" + where in said, said
    assert words in said, said


def test_a_bad_face_file_is_reported_at_the_sweep(tmp_path):
    (tmp_path / "notes.txt").write_text("not a face")
    said = _error(tmp_path, 'name = "x"\n[axes]\nidentity = ["notes.txt"]\n')
    assert "sweep.toml:3:13: identity 'notes.txt':" in said and "expected a face file" in said


def test_aus_code_error_points_into_the_string(tmp_path):
    said = _error(tmp_path, 'name = "x"\n[axes]\nexpression = ["aus:1C+2Z"]\n')
    # the code starts at column 20 of line 3 ('"aus:' is 15..19); the bad letter Z is its 5th
    assert re.search(r"sweep\.toml:3:24: unknown intensity letter 'Z'", said), said


def test_axes_product_order_and_ids(tmp_path):
    from facer.batch.items import expand

    s = _load(tmp_path, 'name = "x"\n[axes]\nexpression = ["neutral", "aus:12C"]\n'
                        'camera = ["front", "profile", "20,10"]\n')
    items = expand(s)
    assert [it.id for it in items] == [f"{i:06d}" for i in range(6)]
    assert [(it.expression, it.camera) for it in items[:4]] == [
        ("neutral", "front"), ("neutral", "profile"), ("neutral", "20,10"), ("aus:12C", "front")]
    assert {it.identity for it in items} == {"builtin"}


def test_samples_are_seeded_ranged_and_stable(tmp_path):
    from facer.batch.items import expand
    from facer.batch.sweep import parse_point
    from facer.facs import parse_code
    from facer.render.scene import parse_camera

    text = ('name = "x"\n[axes]\ncamera = ["front"]\n[sample]\ncount = {n}\nseed = 7\n'
            'aus = {{ AU1 = [0, 1], AU12 = [0.5, 0.5] }}\n'
            'camera = {{ azimuth = [-40, 40], elevation = [-10, 15] }}\n')
    small = expand(_load(tmp_path, text.format(n=5)))
    big = expand(_load(tmp_path, text.format(n=50)))
    assert big[:5] == small                      # a larger count keeps the smaller's items
    again = expand(_load(tmp_path, text.format(n=50)))
    assert again == big
    for it in big:
        aus = parse_code(it.expression[4:])
        assert 0 <= aus["AU1"] <= 1 and aus["AU12"] == 0.5
        az, el = parse_camera(it.camera)
        assert -40 <= az <= 40 and -10 <= el <= 15
    assert len({it.expression for it in big}) == 50
    other = expand(_load(tmp_path, text.format(n=5).replace("seed = 7", "seed = 8")))
    assert other != small
    disc = expand(_load(tmp_path, 'name = "x"\n[sample]\ncount = 200\nseed = 3\n'
                                  'plane = "disc"\n'))
    pts = [parse_point(it.expression[3:]) for it in disc]
    assert all(v * v + a * a <= 1.0 + 1e-6 for v, a in pts)
    assert min(v for v, _ in pts) < -0.8 and max(a for _, a in pts) > 0.8


@pytest.mark.render
def test_a_clip_sweep_gives_a_video_per_item_and_per_frame_labels(tmp_path):
    from facer.batch.run import run_batch

    s = _load(tmp_path, 'name = "c"\nkind = "clip"\nsize = [64, 64]\nfps = 10\n'
                        'duration = 0.3\nresolution = 2000\n'
                        '[axes]\nexpression = ["aus:12E"]\ncamera = ["front"]\n')
    out = tmp_path / "ds"
    run_batch(s, out, engine="local", workers=1)
    video = out / "clips" / "000000.mp4"
    assert video.stat().st_size > 1000
    import imageio.v3 as iio

    frames = iio.imread(video)
    assert frames.shape == (3, 64, 64, 3)
    label = json.loads((out / "labels.jsonl").read_text())
    assert label["video"] == "clips/000000.mp4" and label["frame_count"] == 3
    masks = sorted((out / "masks" / "000000").glob("*.png"))
    assert [p.name for p in masks] == ["0000.png", "0001.png", "0002.png"]
    ramp = [f["aus"]["AU12"] for f in label["frames"]]
    assert ramp[0] == 0.0 and ramp[0] < ramp[1] < ramp[2]   # neutral builds up to the pose
    assert [f["t"] for f in label["frames"]] == [0.0, 0.1, 0.2]
    assert set(label["frames"][0]["landmarks_2d"]) >= {"nose_tip", "eye_L", "chin"}


def test_command_help_and_one_line_errors(tmp_path, capsys):
    from facer.cli import build_parser, main

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    text = sub.choices["batch"].format_help()
    assert text.startswith("usage: facer batch") and "--scheduler" in text and "--gather" in text
    bad = write_sweep(tmp_path, 'name = "x"\n[axes]\ncamera = ["front", "sideways"]\n')
    out = tmp_path / "ds"
    assert main(["batch", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("facer batch: error:") and ":3:20:" in err[0]
    assert not out.exists()
    good = write_sweep(tmp_path, 'name = "x"\n', "good.toml")
    assert main(["batch", str(good), "-o", str(out), "--workers", "0"]) == 2
    assert "--workers: expected a whole number >= 1" in capsys.readouterr().err
    assert main(["batch", str(good), "-o", str(out), "--scheduler", "tcp://x:1"]) == 2
    assert "--scheduler is for --engine dask" in capsys.readouterr().err


def test_labels_and_sweeps_import_no_rendering_stack():
    import subprocess
    import sys

    code = ("import sys, facer.batch.sweep, facer.batch.items, facer.batch.labels\n"
            "print(','.join(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('pyvista', 'vtk', 'vtkmodules', 'colour', 'dask', 'distributed'))))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == ""


@pytest.mark.render
def test_a_face_file_is_an_identity(tmp_path):
    """A face file on the identity axis: rendered with its own parts and landmarks, its
    label names the file and its hash; a face without an AU map refuses AU expressions."""
    import hashlib

    from facer.batch.items import expand
    from facer.batch.worker import render_item
    from facer.errors import FacerError
    from facer.io.gltf import write_glb
    from facer.testrig import test_rig

    import warnings

    with warnings.catch_warnings():  # glTF has no place for the rig's channels: said, known
        warnings.simplefilter("ignore")
        rig = copy.copy(test_rig(8))
        rig.au_map = None  # a face file with no AU map (facer's own exports carry theirs)
        write_glb(tmp_path / "rig.glb", rig)
    s = _load(tmp_path, 'name = "f"\nsize = [48, 48]\naa = "none"\n'
                        '[axes]\nidentity = ["rig.glb"]\nexpression = ["neutral", "aus:12C"]\n')
    neutral, aus = expand(s)
    files = render_item(s, neutral)
    label = json.loads(files["labels/000000.json"])
    digest = hashlib.sha256((tmp_path / "rig.glb").read_bytes()).hexdigest()
    assert label["identity"]["file"] == "rig.glb" and label["identity"]["sha256"] == digest
    assert label["render"]["face_resolution"] is None
    from facer.render.masks import read_mask_png

    ids = read_mask_png(files["masks/000000.png"])
    assert ids.shape == (48, 48) and ids[24, 24] != 0 and ids[0, 0] == 0
    with pytest.raises(FacerError, match="no AU map"):
        render_item(s, aus)
