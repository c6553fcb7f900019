"""The identity morph morphs the colours: the scene reads identity_morph from each frame."""

from __future__ import annotations

import numpy as np
import pytest

RESOLUTION = 4000  # the identity tests' resolution (tests/identity/conftest.py)

SIZE = (80, 64)


@pytest.mark.render
def test_a_morph_ends_in_the_second_identitys_colours():
    from facer.identity import identity_face
    from facer.render.scene import Scene

    morph = identity_face("young_woman>old_man", RESOLUTION)
    old = identity_face("old_man", RESOLUTION)
    name, materials = morph.material_morph
    assert name == "identity_morph"
    assert materials["skin"]["color"] == old.mesh.materials["skin"]["color"]
    pose = {"AU12": 0.6}
    with Scene(old, size=SIZE) as so:
        so.render(old.evaluate(old.au_map.to_values(pose, old.dofs)))
        expected = _skin_colours(so)
    with Scene(morph, size=SIZE) as sc:
        values = morph.au_map.to_values(pose, morph.dofs)
        young = sc.render(morph.evaluate(values)).astype(int)
        k = morph.dofs.index("identity_morph")
        values[:, k] = 1.0
        end = sc.render(morph.evaluate(values)).astype(int)
        colours = {p.name: p.actor.GetProperty().GetColor() for p in sc._parts}
        got = _skin_colours(sc)
    for part in ("iris", "hair", "brows", "skin", "lips"):
        assert np.allclose(colours[part], old.mesh.materials[part]["color"]), part
    # the skin's per-vertex colours (its blush look-up, the smile's flush) are the old man's
    assert "skin" in got and got.keys() == expected.keys()
    for part in got:
        assert np.abs(got[part] - expected[part]).max() <= 1, part
    assert np.abs(young - end).mean() > 3


def _skin_colours(scene) -> dict[str, np.ndarray]:
    """{part: (v, 3) int colours by vertex index} of the parts coloured per vertex."""
    out: dict[str, dict[int, np.ndarray]] = {}
    for p in scene._parts:
        if p.colors is not None:
            out.setdefault(p.name, {}).update(zip(p.vid.tolist(), p.colors.astype(int)))
    return {k: np.array([v[i] for i in sorted(v)]) for k, v in out.items()}


@pytest.mark.render
def test_the_hair_strands_follow_a_morph_between_hair_styles():
    """The strands' noise is laid over the hair's rest shape; a morph from a bald head to
    long hair lays it over the rest shape morphed as far (at 1: the long style's own, not the
    bald rows' stretched over the long hair), and the picture's hair is the long style's."""
    from facer.identity import identity_face
    from facer.render.scene import Scene

    morph = identity_face("hair_recession=1>hair_length=1", RESOLUTION)
    bald, long = (identity_face(s, RESOLUTION) for s in ("hair_recession=1", "hair_length=1"))
    k = morph.dofs.index("identity_morph")

    def rest_rel(face, vid):
        q = face.mesh.points[vid]
        return q - q.mean(axis=0)

    with Scene(morph, size=SIZE) as sc:
        for m, face in ((0.0, bald), (0.5, None), (1.0, long)):
            values = morph.dofs.defaults.copy()[None]
            values[:, k] = m
            sc.render(morph.evaluate(values))
            for p in sc._parts:
                if p.name != "hair":
                    continue
                assert p.strands is not None
                got = p.strands[1]
                if face is not None:
                    assert np.abs(got - rest_rel(face, p.vid)).max() < 1e-4, m
                else:
                    half = 0.5 * (rest_rel(bald, p.vid) + rest_rel(long, p.vid))
                    assert np.abs(got - half).max() < 1e-4
