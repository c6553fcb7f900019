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
