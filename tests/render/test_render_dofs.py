"""Render DOFs (facer.renderdofs): lights, skin tint and camera keyed by clips, read by the
scene per frame; the identity morph's colours through the same path."""

from __future__ import annotations

import numpy as np
import pytest

from facer.channel import Channel
from facer.character import Character, Frame, Mesh
from facer.clip import Clip
from facer.errors import UnknownNameError
from facer.player import Player
from facer.renderdofs import RENDER_DOF_NAMES, with_render_dofs

SIZE = (96, 96)


@pytest.fixture(scope="module")
def dof_rig(rig):
    return with_render_dofs(rig)


@pytest.fixture(scope="module")
def front(rig):
    from facer.render.scene import Scene

    with Scene(rig, camera="front", size=SIZE, aa="none") as sc:
        yield sc


def _subject(image: np.ndarray, background: np.ndarray) -> np.ndarray:
    """(H, W) bool: pixels that differ from the empty background."""
    return np.abs(image.astype(int) - background.astype(int)).max(axis=2) > 3


def test_the_render_dofs_are_controls_added_once(rig, dof_rig):
    assert set(RENDER_DOF_NAMES) <= set(dof_rig.dofs.names)
    assert set(dof_rig.dofs.of_kind("control")) >= set(RENDER_DOF_NAMES)
    assert dof_rig.dofs.names[:len(rig.dofs)] == rig.dofs.names
    assert with_render_dofs(dof_rig) is dof_rig
    frame = dof_rig.evaluate({"light.key": np.array([0.5, 9.0])})
    assert frame.dof_values.shape == (2, len(dof_rig.dofs))
    k = frame.dof_names.index("light.key")
    assert frame.dof_values[:, k].tolist() == [0.5, 4.0]       # clamped to its range
    assert frame[1].dof_values.shape == (1, len(dof_rig.dofs))


def test_defaults_render_exactly_as_without_render_dofs(rig, dof_rig, front):
    plain = rig.evaluate()
    bare = Frame(plain.points, plain.normals, plain.channels, plain.channel_names)
    reference = front.render(bare)                 # a frame that carries no DOF values
    assert np.array_equal(front.render(plain), reference)
    assert np.array_equal(front.render(dof_rig.evaluate()), reference)
    # after a frame that moves every render DOF, the defaults come back bit for bit
    moved = {"light.key": 0.3, "light.fill_r": 0.2, "light.rim": 2.0, "skin.tint": 0.7,
             "camera.azimuth": 20.0, "camera.elevation": -10.0, "camera.distance": 1.5}
    assert not np.array_equal(front.render(dof_rig.evaluate(moved)), reference)
    assert np.array_equal(front.render(dof_rig.evaluate()), reference)
    assert front.look(bare) == front.look(dof_rig.evaluate())


def test_a_keyed_key_light_dims_the_face_monotonically(dof_rig, front):
    clip = Clip({"light.key": Channel([(0.0, 1.0), (1.0, 0.0)])}, fps=4.0, range=(0.0, 1.0))
    player = Player(dof_rig, clip)
    means = []
    empty = None
    for _, frame in player:
        image = front.render(frame)
        if empty is None:
            empty = front.render(Frame(frame.points * 0.0 + 1e4, frame.normals,
                                       frame.channels, frame.channel_names))
            mask = _subject(front.render(frame), empty)
        means.append(float(image[mask].astype(float).mean()))
    assert len(means) == 5
    assert all(b < a - 1.0 for a, b in zip(means, means[1:])), means
    # the fill and rim still light the face with the key off
    assert means[-1] > 10.0


def test_light_colour_dofs_tint_the_light(dof_rig, front):
    warm = front.render(dof_rig.evaluate({"light.key_b": 0.2, "light.fill_b": 0.2}))
    base = front.render(dof_rig.evaluate())
    face = np.abs(warm.astype(int) - base.astype(int)).max(axis=2) > 0
    assert face.sum() > 500
    d = warm[face].astype(float).mean(axis=0) - base[face].astype(float).mean(axis=0)
    assert d[2] < -5.0 and abs(d[0]) < 1.0                   # less blue, red untouched


@pytest.mark.parametrize("az, el", [(35.0, 6.0), (-60.0, 20.0)])
def test_camera_dofs_match_the_camera_option(rig, dof_rig, front, az, el):
    from facer.render.scene import Scene

    with Scene(rig, camera=f"{az:g},{el:g}", size=SIZE, aa="none") as sc:
        expected = sc.render(rig.evaluate())
        projected = sc.project(rig.mesh.points[:50])
    frame = dof_rig.evaluate({"camera.azimuth": az, "camera.elevation": el})
    assert np.array_equal(front.render(frame), expected)
    assert np.allclose(front.project(rig.mesh.points[:50]), projected)
    assert front.camera == (0.0, 0.0)                         # the scene's own camera stays


def test_camera_distance_shrinks_the_subject(dof_rig, front):
    near = dof_rig.evaluate()
    far = dof_rig.evaluate({"camera.distance": 2.0})
    empty = front.render(Frame(near.points * 0.0 + 1e4, near.normals, near.channels,
                               near.channel_names))
    a = _subject(front.render(near), empty).sum()
    b = _subject(front.render(far), empty).sum()
    assert 0.15 * a < b < 0.4 * a                            # about a quarter of the area


def test_skin_tint_turns_the_skin_toward_its_colour(dof_rig, front):
    base = front.render(dof_rig.evaluate())
    half = front.render(dof_rig.evaluate({"skin.tint": 0.5}))
    green = front.render(dof_rig.evaluate({"skin.tint": 1.0}))
    face = np.abs(green.astype(int) - base.astype(int)).max(axis=2) > 8
    assert face.sum() > 500
    g = [im[face].astype(float).mean(axis=0) for im in (base, half, green)]
    assert g[0][0] > g[1][0] > g[2][0]                       # red falls
    assert g[2][1] > g[2][0] and g[2][1] > g[2][2]           # green dominates


def test_an_unknown_render_dof_is_refused_with_the_known_ones(dof_rig):
    clip = Clip({"light.kye": Channel([(0.0, 1.0)])})
    with pytest.raises(UnknownNameError) as err:
        clip.bind(dof_rig)
    assert "light.kye" in str(err.value) and "light.key" in str(err.value)


def _recoloured(rig, skin, sclera) -> Character:
    m = rig.mesh
    mats = {"skin": {"color": skin}, "sclera": {"color": sclera}}
    mesh = Mesh(m.points, m.normals, m.triangles, m.uv, m.parts, mats)
    return Character("b", mesh, rig.morphs, rig.skeleton, rig.skin, rig.rig, rig.au_map,
                     rig.landmarks)


def test_the_identity_morph_blends_the_colours(rig):
    from facer.identity.morph import identity_morph
    from facer.render.scene import Scene

    b = _recoloured(rig, (0.35, 0.22, 0.16), (0.80, 0.85, 0.95))
    morph = identity_morph(rig, b)
    pose = {"smile_L": 0.6}
    with Scene(rig, camera="front", size=SIZE) as sa, Scene(b, camera="front", size=SIZE) as sb:
        first, second = sa.render(rig.evaluate(pose)), sb.render(b.evaluate(pose))
    assert np.abs(first.astype(int) - second.astype(int)).max() > 60
    with Scene(morph, camera="front", size=SIZE) as sc:
        at = [sc.render(morph.evaluate({**pose, "identity_morph": m})) for m in (0, 0.5, 1)]
    assert np.array_equal(at[0], first)
    assert np.abs(at[2].astype(int) - second.astype(int)).max() <= 1
    lo, hi = np.minimum(first, second).astype(int), np.maximum(first, second).astype(int)
    mid = at[1].astype(int)
    assert ((mid >= lo - 1) & (mid <= hi + 1)).all()          # between the two, per pixel
    assert np.abs(mid - first).mean() > 5 and np.abs(mid - second).mean() > 5
