"""Apply an identity to a built face: one warp for every point the face has, age at rest.

:func:`apply_identity(face, identity)` returns a new :class:`~facer.character.Character` on
the same topology, rig and AU map::

    points, normals        p' = W(p0)           n' = cof(J_W(p0)) n0 (normalised)
    morph target k         d' = W(p0 + d) - W(p0)        (AUs act on the warped face)
                           dn' = N'(p0 + d, n0 + dn) - n0'
    in-between             the same, from its own shape
    combination a*b        c' = W(p0+da+db+dc) - W(p0+da) - W(p0+db) + W(p0)
    joints                 world pivots warped; offsets and inverse binds recomputed
    landmarks              the same vertices (they moved with the warp)
    wrinkle channel        at rest: forehead, nasolabial and crow's-feet lines from age
    materials              skin, lips, iris, brows, eyelashes, hair (facer.identity.appearance)

The face gets ``face.identity`` (the :class:`~facer.identity.params.Identity`). Numeric only
(appearance colours come from colour-science, imported lazily there and cached on disk).
"""

from __future__ import annotations

import functools

import numpy as np

from facer.character import Character, Mesh
from facer.identity.hairstyle import hair_style
from facer.identity.params import Identity
from facer.identity.warp import IdentityWarp, age_share
from facer.morph import Combination, InBetween, MorphSet, MorphTarget
from facer.skeleton import Joint, Skeleton
from facer.skinning import Skin

__all__ = ["apply_identity", "assemble", "warp_of", "eye_centres", "rest_wrinkle",
           "combination_indices"]


def eye_centres(face: Character) -> dict[str, tuple[np.ndarray, float]]:
    """{"L"|"R": (centre (3,), radius)} of the eyeballs: the eye joints' bind pivots, the radius
    to the ``eye_<side>`` landmark (the cornea's apex)."""
    out = {}
    if face.skeleton is None:
        return out
    world = face.skeleton.bind_world()[:, :3, 3]
    for s in "LR":
        joint, mark = f"eye_{s}", f"eye_{s}"
        if joint in face.skeleton.names and mark in face.landmarks:
            c = world[face.skeleton.names.index(joint)]
            r = float(np.linalg.norm(face.mesh.points[face.landmarks[mark]] - c))
            out[s] = (c, r)
    return out


def warp_of(face: Character, identity: Identity) -> IdentityWarp:
    """The identity's warp over ``face`` (from its landmarks and eye joints)."""
    lm = {k: face.mesh.points[v] for k, v in face.landmarks.items()}
    return IdentityWarp(identity, lm, eye_centres(face))


def rest_wrinkle(face: Character, identity: Identity) -> np.ndarray:
    """(n,) wrinkle channel at rest: lines of age (forehead, nasolabial, crow's feet), 0..0.6."""
    old, _ = age_share(identity["age"])
    n = face.mesh.n_vertices
    if old <= 0.0:
        return np.zeros(n)
    p = face.mesh.points
    lm = {k: p[v] for k, v in face.landmarks.items()}
    blobs = []
    if "brow_inner_L" in lm and "brow_inner_R" in lm:
        g = (lm["brow_inner_L"] + lm["brow_inner_R"]) / 2
        # the forehead's lines 2.3 cm above the brows' heads (which sit lowest on the brow)
        blobs.append((g + (0, 2.3, -0.5), (3.8, 1.4, 2.5), 1.0))
        blobs.append((g + (0, 0.2, 0.0), (0.6, 0.6, 1.0), 0.6))
    for s, sx in (("L", 1.0), ("R", -1.0)):
        if f"nose_wing_{s}" in lm and f"lip_corner_{s}" in lm:
            a, b = lm[f"nose_wing_{s}"], lm[f"lip_corner_{s}"]
            blobs.append(((a + b) / 2 + (0.5 * sx, 0, -0.2), (0.7, 1.5, 1.2), 1.0))
        if f"eye_outer_{s}" in lm:
            blobs.append((lm[f"eye_outer_{s}"] + (0.7 * sx, -0.1, -0.4), (0.5, 0.7, 0.8), 0.8))
    w = np.zeros(n)
    for c, r, k in blobs:
        q = (p - np.asarray(c, float)) / np.asarray(r, float)
        w = np.maximum(w, k * np.exp(-0.5 * np.einsum("ij,ij->i", q, q)))
    return np.clip(0.6 * old * w, 0.0, 1.0)


def _lookup(t: MorphTarget, idx: np.ndarray, attr: str) -> np.ndarray:
    """(len(idx), 3) values of ``t.positions`` / ``t.normals`` at vertices ``idx`` (0 where
    the target has no entry or no normals)."""
    out = np.zeros((len(idx), 3))
    values = getattr(t, attr)
    if values is None or not len(t):
        return out
    where = np.searchsorted(t.indices, idx)
    hit = (where < len(t)) & (t.indices[np.minimum(where, len(t) - 1)] == idx)
    out[hit] = values[where[hit]]
    return out


def combination_indices(morphs: MorphSet, combo: Combination) -> np.ndarray:
    """(s,) vertices of a corrective's warped shape: its own, and those every driver moves
    (where a single driver acts alone the warped corrective is exactly zero)."""
    dense = {t.name: t for t in morphs.targets}
    shared = functools.reduce(np.intersect1d, [dense[d].indices for d in combo.drivers])
    return np.union1d(combo.shape.indices, shared)


def apply_identity(face: Character, identity: Identity, materials: dict | None = None
                   ) -> Character:
    """``face`` as ``identity`` (a new Character; see the module docstring).

    materials : part materials to merge over the face's (None: computed from the identity's
    appearance by :func:`facer.identity.appearance.materials_for`).
    """
    warp = warp_of(face, identity)
    ms = face.morphs
    p0, n0 = ms.base_points, ms.base_normals
    n = p0.shape[0]
    dense = {t.name: t for t in ms.targets}
    hair = hair_style(face, identity)
    built = p0
    if hair is not None:      # the identity's hair style, on the built face before the warp
        p0, n0 = p0.copy(), n0.copy()
        p0[hair.index], n0[hair.index] = hair.points, hair.normals

    # every shape's points and normals, gathered for one evaluation of the warp
    chunks_p, chunks_n, rows = [p0], [n0], []
    start = n

    def add(idx, points, normals):
        nonlocal start
        if hair is not None:
            hair.fix_shape(built, idx, points, normals)
        chunks_p.append(points)
        chunks_n.append(normals)
        rows.append((idx, slice(start, start + len(points))))
        start += len(points)

    shapes = list(ms.targets) + [ib.shape for ib in ms.inbetweens]
    for t in shapes:
        idx = t.indices
        add(idx, p0[idx] + t.positions, n0[idx] + _lookup(t, idx, "normals"))
    for combo in ms.combinations:
        idx = combination_indices(ms, combo)
        parts = [combo.shape] + [dense[d] for d in combo.drivers]
        add(idx, p0[idx] + sum(_lookup(t, idx, "positions") for t in parts),
            n0[idx] + sum(_lookup(t, idx, "normals") for t in parts))

    all_p, all_n = warp.points_and_normals(np.concatenate(chunks_p), np.concatenate(chunks_n))
    P, N = all_p[:n], all_n[:n]
    deltas = []
    for k, (idx, s) in enumerate(rows):
        has_n = k >= len(shapes) or shapes[k].normals is not None
        deltas.append((idx, all_p[s] - P[idx], all_n[s] - N[idx] if has_n else None))
    nt, ni = len(ms.targets), len(ms.inbetweens)
    # correctives: subtract the drivers' warped deltas (product activation adds them back)
    warped = {t.name: deltas[i] for i, t in enumerate(ms.targets)}
    for k, combo in enumerate(ms.combinations):
        idx, dp, dn = deltas[nt + ni + k]
        for d in combo.drivers:
            didx, ddp, ddn = warped[d]
            where = np.minimum(np.searchsorted(didx, idx), len(didx) - 1)
            hit = didx[where] == idx
            dp[hit] -= ddp[where[hit]]
            if ddn is not None:
                dn[hit] -= ddn[where[hit]]

    offsets = None
    if face.skeleton is not None:
        world = warp(face.skeleton.bind_world()[:, :3, 3])
        parents = np.array([j.parent for j in face.skeleton.joints])
        offsets = world - np.where(parents[:, None] >= 0, world[np.maximum(parents, 0)], 0.0)
    channels = ms.base_channels.copy()
    if "wrinkle" in ms.channel_names:
        c = ms.channel_names.index("wrinkle")
        channels[:, c] = np.maximum(channels[:, c], rest_wrinkle(face, identity))
    return assemble(face, identity, P, N, deltas[:nt], deltas[nt:nt + ni], deltas[nt + ni:],
                    offsets, channels, materials)


def assemble(face: Character, identity: Identity, P, N, targets, inbetweens, combinations,
             offsets, channels, materials: dict | None = None) -> Character:
    """The identity face from warped arrays on ``face``'s structure.

    P, N : (n, 3) rest points and normals; targets, inbetweens, combinations : lists of
    ``(indices (s,), dp (s, 3), dn (s, 3) | None)`` in the order of ``face.morphs``;
    offsets : (J, 3) joint offsets or None; channels : (n, C) base channels.
    """
    ms = face.morphs
    new_targets = [MorphTarget(t.name, idx, dp, dn, dict(t.channels))
                   for t, (idx, dp, dn) in zip(ms.targets, targets)]
    new_ibs = [InBetween(ib.target, ib.weight,
                         MorphTarget(ib.shape.name, idx, dp, dn, dict(ib.shape.channels)))
               for ib, (idx, dp, dn) in zip(ms.inbetweens, inbetweens)]
    new_combos = []
    for combo, (idx, dp, dn) in zip(ms.combinations, combinations):
        src = combo.shape
        chans = {}
        for cname, values in src.channels.items():
            full = np.zeros(len(idx))
            full[np.searchsorted(idx, src.indices)] = values
            chans[cname] = full
        new_combos.append(Combination(combo.name, combo.drivers,
                                      MorphTarget(src.name, idx, dp, dn, chans), combo.mode))
    base_channels = {c: channels[:, i] for i, c in enumerate(ms.channel_names)}
    morphs = MorphSet(P, N, new_targets, base_channels, new_ibs, new_combos)

    skeleton, skin = face.skeleton, face.skin
    if skeleton is not None:
        skeleton = Skeleton([Joint(j.name, j.parent, offsets[i], j.limits, j.pose)
                             for i, j in enumerate(face.skeleton.joints)])
        skin = Skin(face.skin.joint_indices, face.skin.weights,
                    np.linalg.inv(skeleton.bind_world()))

    if materials is None:
        from facer.identity.appearance import materials_for

        materials = materials_for(identity, face.mesh.parts)
    mats = {k: dict(v) for k, v in face.mesh.materials.items()}
    for part, m in materials.items():
        if part in face.mesh.parts:
            mats[part] = {**mats.get(part, {}), **m}
    m = face.mesh
    mesh = Mesh(P, N, m.triangles, m.uv, parts=m.parts, materials=mats)
    out = Character(face.name, mesh, morphs, skeleton, skin, face.rig, face.au_map,
                    face.landmarks)
    out.identity = identity
    return out
