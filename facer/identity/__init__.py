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
        from facer.identity.morph import identity_morph

        first, _, second = identity.partition(">")
        return identity_morph(build(parse_spec(first), resolution),
                              build(parse_spec(second), resolution))
    return build(parse_spec(identity), resolution)
