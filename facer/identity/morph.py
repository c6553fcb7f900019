"""A DOF that morphs one identity into another: ``identity_morph`` (0: the first, 1: the
second), animated by clips like any DOF.

All identities share one topology, rig and AU map, so the morph is morph targets::

    identity_morph          rest points, normals and rest channels (age lines): B - A
    <target>*identity_morph a corrective for every AU target k (product activation):
                            d_k^B - d_k^A, so AU k on the morphed face is
                            w_k (d_k^A + m (d_k^B - d_k^A)): the expression is interpolated
                            with the face it acts on

The colours morph through the same DOF: the character carries ``material_morph = (name,
b's part materials)``, and :class:`facer.render.scene.Scene` reads the DOF's value from each
frame (``Frame.dof_values``) and blends every part's colour and opacity from A's to B's (a
skin part's per-vertex colours between A's and B's blush tables, so the flush is each
identity's), in sRGB.

Two hair styles do not blend along straight lines (a bob's rows reach the jaw, a crop's
stop above the ears: the straight path cuts into the head); :func:`facer.identity.identity_face`
gives the morph in-betweens at :data:`facer.identity.HAIR_PATH` where the blended shape wears
the style between the two (``path``).

What stays the first identity's: the joints (pivots of jaw, eyes, neck), skin weights, the
in-between shapes of the lids and the antagonist correctives (their differences between two
identities are millimetres), and per-vertex colours read from a file.
Spec form: ``"A>B"`` (each side any identity spec), e.g.
``facer play clips/ageing_smile.toml --identity "young_woman>old_woman"``.
"""

from __future__ import annotations

from facer.character import Character, Mesh
from facer.dof import DOF, DOFSet
from facer.errors import FacerError
from facer.morph import Combination, InBetween, MorphSet, MorphTarget

__all__ = ["identity_morph", "MORPH_DOF"]

MORPH_DOF = "identity_morph"
_TOL = 1e-6


def identity_morph(a: Character, b: Character, name: str = MORPH_DOF,
                   path=()) -> Character:
    """``a`` with a DOF ``name`` (0..1) that morphs it into ``b`` (same topology and targets).

    path : optional ``(weight, points (n, 3), normals (n, 3))`` rest shapes the morph passes
        through at those weights in (0, 1) (in-betweens of the morph target; the age lines
        blend straight), where a straight blend between the two would be wrong.
    """
    ma, mb = a.morphs, b.morphs
    if ma.n_vertices != mb.n_vertices or ma.names != mb.names:
        raise FacerError(f"identity morph: expected two faces with the same vertices and "
                         f"targets, got {ma.n_vertices} / {mb.n_vertices} vertices")
    channels = {c: mb.base_channels[:, i] - ma.base_channels[:, i]
                for i, c in enumerate(ma.channel_names)}
    morph = MorphTarget.from_dense(name, ma.base_points, mb.base_points, ma.base_normals,
                                   mb.base_normals, channels, tol=_TOL)
    inbetweens = list(ma.inbetweens)
    for weight, points, normals in path:
        shape = MorphTarget.from_dense(f"{name}@{weight:g}", ma.base_points, points,
                                       ma.base_normals, normals,
                                       {c: weight * v for c, v in channels.items()}, tol=_TOL)
        inbetweens.append(InBetween(name, float(weight), shape))
    combos = list(ma.combinations)
    for ta, tb in zip(ma.targets, mb.targets):
        dn = None
        if ta.normals is not None:
            dn = tb.normals - ta.normals
        shape = MorphTarget(f"{ta.name}*{name}", ta.indices, tb.positions - ta.positions, dn)
        combos.append(Combination(shape.name, (ta.name, name), shape))
    base_channels = {c: ma.base_channels[:, i] for i, c in enumerate(ma.channel_names)}
    morphs = MorphSet(ma.base_points, ma.base_normals, list(ma.targets) + [morph],
                      base_channels, inbetweens, combos)
    from facer.rig import Rig

    rig = a.rig
    dofs = DOFSet(list(rig.dofs) + [DOF(name, 0.0, 0.0, 1.0, "morph")])
    new_rig = Rig(dofs, rig.groups, rig.named_expressions(),
                  {**rig.morph_bindings, name: name}, rig.joint_bindings)
    m = a.mesh
    mesh = Mesh(m.points, m.normals, m.triangles, m.uv, m.parts, m.materials)
    out = Character(a.name, mesh, morphs, a.skeleton, a.skin, new_rig, a.au_map, a.landmarks)
    # the materials morph too: the renderer reads the DOF from each frame and blends every
    # part's colour (and a skin part's blush table) from a's toward b's
    out.material_morph = (name, {k: dict(v) for k, v in b.mesh.materials.items()})
    out.identity = getattr(a, "identity", None)
    out.identity_target = getattr(b, "identity", None)
    return out
