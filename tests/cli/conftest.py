import pytest

from facer import testrig


@pytest.fixture
def rig_face(monkeypatch):
    """Make ``--face``/the built-in face the small test rig (fast to build and render), whatever
    options (``--neutral``, ``--identity``) the command passes on."""
    rig = testrig.test_rig(16)
    monkeypatch.setattr("facer.io.faces.load_face",
                        lambda path=None, neutral=None, identity=None: rig)
    return rig


#: A one-second nod with a smile on the test rig (head.rx, smile), 10 fps.
NOD_CLIP = """\
name = "nod"
fps = 10
[[channel]]
target = "head.rx"
keys = [[0.0, 0.0], [0.5, 0.3], [0.9, 0.0]]
[[channel]]
target = "smile"
keys = [[0.0, 0.0], [0.9, 1.0]]
"""


@pytest.fixture
def clip(tmp_path):
    """The nod clip (:data:`NOD_CLIP`) as a file."""
    path = tmp_path / "nod.toml"
    path.write_text(NOD_CLIP)
    return path
