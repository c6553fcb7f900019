"""``facer render``: argument handling, the pose sources, and a real offscreen PNG."""

from __future__ import annotations

import numpy as np
import pytest

from facer.cli import main
from facer.cli.render import parse_pose
from facer.errors import FormatError
from facer import testrig


@pytest.fixture
def rig_face(monkeypatch):
    """Make ``--face``/the built-in face the small test rig (fast to build and render)."""
    rig = testrig.test_rig(16)
    monkeypatch.setattr("facer.io.faces.load_face", lambda path=None, **options: rig)
    return rig


def test_parse_pose():
    assert parse_pose("") == {}
    assert parse_pose("jaw.rx=0.3, smile = 1") == {"jaw.rx": 0.3, "smile": 1.0}
    with pytest.raises(FormatError, match="column 12"):
        parse_pose("jaw.rx=0.3,smile")
    with pytest.raises(FormatError, match="expected a number after 'smile='"):
        parse_pose("smile=big")
    with pytest.raises(FormatError, match="twice"):
        parse_pose("smile=1,smile=0")


@pytest.mark.render
def test_render_writes_a_png_and_prints_its_path(tmp_path, rig_face, capsys):
    import imageio.v3 as iio

    out = tmp_path / "face.png"
    code = main(["render", "--pose", "smile=1,jaw.rx=0.3", "--size", "96x64", "--aa", "none",
                 "-q", "-o", str(out)])
    assert code == 0
    assert capsys.readouterr().out.strip() == str(out)
    image = iio.imread(out)
    assert image.shape == (64, 96, 3) and image.std() > 10
    # a different pose gives a different picture
    other = tmp_path / "rest.png"
    assert main(["render", "--size", "96x64", "--aa", "none", "-q", "-o", str(other)]) == 0
    assert np.abs(iio.imread(other).astype(int) - image).mean() > 0.5


@pytest.mark.render
def test_render_from_aus(tmp_path, rig_face, capsys):
    out = tmp_path / "aus.png"
    assert main(["render", "--aus", "1C+2C+12C", "--size", "64x48", "--aa", "none", "-q",
                 "-o", str(out)]) == 0
    assert out.exists()


def test_unknown_dof_is_listed_with_the_known_ones(tmp_path, rig_face, capsys):
    code = main(["render", "--pose", "jwa.rx=0.3", "-q", "-o", str(tmp_path / "x.png")])
    assert code == 2
    err = capsys.readouterr().err
    assert "jwa.rx" in err and "jaw.rx" in err
    assert not (tmp_path / "x.png").exists()


def test_bad_camera_and_size_fail_before_rendering(tmp_path, rig_face, capsys):
    assert main(["render", "--camera", "above", "-q", "-o", str(tmp_path / "x.png")]) == 2
    assert "camera" in capsys.readouterr().err
    assert main(["render", "--size", "big", "-q", "-o", str(tmp_path / "x.png")]) == 2
    assert "WIDTHxHEIGHT" in capsys.readouterr().err


def test_sources_are_exclusive(capsys):
    with pytest.raises(SystemExit):
        main(["render", "--preset", "happy", "--aus", "12C"])
    assert "not allowed with" in capsys.readouterr().err
