"""An identity space for the built-in face: many believable people on one topology and rig.

    import facer
    face = facer.builtin_face(identity="random:7")          # or "elder_woman", a TOML file,
    face.identity                                            # "sex=0.8,age=60", a mapping
    face.evaluate({"AU12": 0.8})                             # AUs act on every identity

``params`` (the parameters, their ranges and meanings, specs, random identities), ``warp``
(the landmark-driven space warp), ``apply`` (the warp over rest points, normals, morph targets,
in-betweens, correctives, skeleton and landmarks; age at rest), ``appearance`` (colours of
skin, lips, iris, brows and hair through materials; colour-science lazily) and ``cache``
(identity faces by spec, in memory and on disk), ``morph`` (a DOF morphing one identity into
another), ``hairstyle`` (the identity's hair style on the built face, before the warp). Reference: docs/identity.md.
"""

from facer.identity.params import (PARAM_NAMES, PARAMS, Identity, Param, parse_spec,
                                   random_identity, shipped_identities)

__all__ = ["Identity", "Param", "PARAMS", "PARAM_NAMES", "parse_spec", "random_identity",
           "shipped_identities", "identity_face", "apply_identity"]


def apply_identity(face, identity, materials=None):
    """``face`` as ``identity`` (see :mod:`facer.identity.apply`)."""
    from facer.identity.apply import apply_identity as apply

    return apply(face, parse_spec(identity), materials)


def identity_face(identity, resolution: int | None = None):
    """The built-in face as ``identity`` (a spec, see :func:`parse_spec`), cached; a spec
    ``"A>B"`` gives face A with the DOF ``identity_morph`` morphing it into B
    (:mod:`facer.identity.morph`)."""
    from facer.identity.cache import identity_face as build

    if isinstance(identity, str) and ">" in identity:
        from facer.face import builtin_face
        from facer.identity.morph import identity_morph

        first, _, second = identity.partition(">")
        ia, ib = parse_spec(first), parse_spec(second)
        a, b = build(ia, resolution), build(ib, resolution)
        return identity_morph(a, b, path=_hair_path(builtin_face(resolution), a, b, ia, ib))
    return build(parse_spec(identity), resolution)


#: Weights at which a morph between two hair styles passes through the style between them.
HAIR_PATH = (0.25, 0.5, 0.75)


def _hair_path(base, a, b, ia, ib):
    """In-between rest shapes of the morph from face ``a`` (identity ``ia`` of the built face
    ``base``) to ``b``: the blended shape with the blended hair style laid over it (see
    :func:`facer.identity.hairstyle.hair_between`); empty when the styles are one."""
    import numpy as np

    from facer.identity.hairstyle import hair_between

    pa, pb = a.morphs.base_points, b.morphs.base_points
    na, nb = a.morphs.base_normals, b.morphs.base_normals
    path = []
    for w in HAIR_PATH:
        n = na + w * (nb - na)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        got = hair_between(base, ia, ib, w, pa + w * (pb - pa), n)
        if got is None:
            return []
        path.append((w, *got))
    return path
