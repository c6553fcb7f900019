"""``facer identity new/show/list``, ``facer identities`` and ``--identity`` on the commands."""

from __future__ import annotations

import numpy as np
import pytest

from facer.cli import main


def test_identity_list_and_show(capsys):
    assert main(["identity", "list"]) == 0
    out = capsys.readouterr().out
    assert "young_woman" in out and "old_man" in out
    assert main(["identity", "list", "--params"]) == 0
    assert "melanin" in capsys.readouterr().out
    assert main(["identity", "show", "random:5"]) == 0
    out = capsys.readouterr().out
    assert "identity random:5" in out and "colours (sRGB): skin #" in out and "spec: sex=" in out


def test_identity_new_validates_and_writes_atomically(tmp_path, capsys):
    out = tmp_path / "ids"
    assert main(["identity", "new", "aunt", "--set", "sex=0.9,age=58", "--set", "melanin=0.4",
                 "--description", "an aunt", "--dir", str(out)]) == 0
    text = (out / "aunt.toml").read_text()
    assert 'description = "an aunt"' in text and "age = 58" in text
    from facer.identity import parse_spec

    assert parse_spec(str(out / "aunt.toml")).changed() == {"sex": 0.9, "age": 58.0,
                                                             "melanin": 0.4}
    capsys.readouterr()
    assert main(["identity", "new", "aunt", "--set", "age=60", "--dir", str(out)]) == 2
    assert "exists already" in capsys.readouterr().err
    assert main(["identity", "new", "x", "--set", "agee=60", "--dir", str(out)]) == 2
    err = capsys.readouterr().err
    assert "unknown identity parameter 'agee'" in err and "did you mean age" in err
    assert main(["identity", "new", "x", "--set", "age=99", "--dir", str(out)]) == 2
    assert "expected a value in 18..85, got 99" in capsys.readouterr().err
    assert not (out / "x.toml").exists()


def test_identity_on_a_face_file_is_refused(tmp_path, capsys):
    f = tmp_path / "face.glb"
    f.write_bytes(b"glTF")
    assert main(["render", "--face", str(f), "--identity", "random:1", "-q",
                 "-o", str(tmp_path / "x.png")]) == 2
    assert "--identity applies to the built-in face" in capsys.readouterr().err


@pytest.mark.render
def test_identities_sheet_and_render_with_an_identity(tmp_path, capsys):
    from PIL import Image

    sheet = tmp_path / "people.png"
    assert main(["identities", "--count", "2", "--seed", "4", "--resolution", "4000",
                 "--size", "64x80", "-q", "-o", str(sheet)]) == 0
    img = np.asarray(Image.open(sheet))
    assert img.shape[0] > 2 * 80 and img.shape[1] > 2 * 64
    left, right = img[10:80, 10:60].astype(float), img[10:80, 78:128].astype(float)
    assert np.abs(left - right).mean() > 3  # two different people
    capsys.readouterr()
