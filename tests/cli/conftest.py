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
