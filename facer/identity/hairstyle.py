"""An identity's hair style on the built face, before the warp.

The built-in face's scalp hair is a shell decal (``facer.face.hair``) whose vertices and
triangles are the same for every :class:`~facer.face.hair.HairStyle`; a style changes where
they lie. :func:`hair_style` re-binds the hair to the built face's rest skin for the
identity's ``hair_length`` and ``hair_recession`` and gives, for any shape of the skin, the
hair's positions and normals over it; :func:`facer.identity.apply.apply_identity` puts them in
the rest shape and in every morph shape that moves hair, before the identity's warp, so the
styled hair is warped and animated like the rest of the face::

    rest                 hair_k = place(style decal, rest skin)
    morph shape s        hair_k(s) = place(style decal, skin of s)   (for the hair vertices
                                                                     the shape moves)

A shape moves the hair vertices the built face's shape moved (its sparse index set is kept,
so every identity shares the face's targets): the frontalis and the brows' muscles move the
hair on the forehead, and the hair of a style lies on the same scalp. Numeric only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from facer.errors import FacerError
from facer.identity.params import Identity

__all__ = ["HairRows", "hair_style", "hair_between", "style_of"]


def style_of(identity: Identity):
    """The :class:`~facer.face.hair.HairStyle` of an identity."""
    from facer.face.hair import HairStyle

    return HairStyle(identity["hair_length"], identity["hair_recession"])


@dataclass
class HairRows:
    """The styled hair of one face: ``index`` (k,) its vertices in the face, ``points``,
    ``normals`` (k, 3) at rest (built face, before the warp)."""

    index: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    _geometry: object
    _decal: object

    def over(self, skin_points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(k, 3) hair points and normals over skin positions (n_skin, 3)."""
        from facer.face.decals import place

        g = self._geometry
        return place(self._decal, skin_points, g.skin_normals(skin_points))

    def fix_shape(self, p0: np.ndarray, idx: np.ndarray, points: np.ndarray,
                  normals: np.ndarray) -> None:
        """Put the style's hair into one shape in place: ``points``, ``normals`` (s, 3) of the
        shape at its vertices ``idx`` (s,), ``p0`` (n, 3) the rest points of the built face.
        Only the hair vertices in ``idx`` change."""
        ns = self._geometry.n_skin
        at = np.searchsorted(idx, self.index)
        at = np.minimum(at, len(idx) - 1)
        hit = idx[at] == self.index
        if not hit.any():
            return
        skin = idx < ns
        shape = p0[:ns].copy()
        shape[idx[skin]] = points[skin]
        hp, hn = self.over(shape)
        points[at[hit]] = hp[hit]
        normals[at[hit]] = hn[hit]


def hair_style(face, identity: Identity) -> HairRows | None:
    """The identity's styled hair on ``face`` (a face built by ``facer.face.build_face``), or
    None when the identity has the built face's style."""
    from facer.face import hair as hair_mod

    style = style_of(identity)
    if style == hair_mod.DEFAULT_STYLE:
        return None
    built = _built_hair(face)
    if built is None:
        raise FacerError(f"identity {identity.name!r}: a hair style (hair_length, "
                         f"hair_recession) needs the built-in face's scalp, got a face "
                         f"{face.name!r} that was not built by facer")
    g, decal0, index = built
    if decal0 is None:
        return None
    decal, p, n = _laid(g, decal0, style, g.points, g.normals)
    return HairRows(np.asarray(index), p, n, g, decal)


def hair_between(face, a: Identity, b: Identity, weight: float, points: np.ndarray,
                 normals: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The hair on the way from identity ``a``'s style to ``b``'s, at ``weight`` (0..1).

    ``points``, ``normals`` (n, 3): the face's rest shape at that weight (the two identities'
    rest shapes blended). Their hair is replaced by the style at that weight between the two
    (length and recession blended) laid over that shape's skin, so the hair stays on the scalp
    all the way (blending two styles' hair vertices along straight lines cuts into the head
    where one style's rows lie far from the other's: a bob's rows reach the jaw, a crop's stop
    above the ears). Returns new (points, normals), or None when the two styles are one (a straight
    blend is exact) or ``face`` was not built by facer.
    """
    from facer.face import hair as hair_mod

    sa, sb = style_of(a), style_of(b)
    built = _built_hair(face)
    if sa == sb or built is None or built[1] is None:
        return None
    g, decal0, index = built
    w = float(weight)
    style = hair_mod.HairStyle(sa.length + w * (sb.length - sa.length),
                               sa.recession + w * (sb.recession - sa.recession))
    p = np.array(points, dtype=np.float64)
    n = np.array(normals, dtype=np.float64)
    _, p[index], n[index] = _laid(g, decal0, style, p, n)
    return p, n


def _laid(g, decal0, style, points: np.ndarray, normals: np.ndarray):
    """(decal, points, normals) of hair ``style`` laid over the skin of ``points``,
    ``normals`` (n, 3) (the face's vertices; the skin's come first), checked against the built
    face's hair decal ``decal0`` (a style moves the rows, never the topology)."""
    from facer.face import hair as hair_mod
    from facer.face.decals import place

    decal = hair_mod.hair_decal(g.skin, style=style)
    if decal.n != decal0.n or not np.array_equal(decal.triangles, decal0.triangles):
        raise FacerError("hair style: expected the built face's hair topology")
    ns = g.n_skin
    return (decal, *place(decal, points[:ns], normals[:ns]))


def _built_hair(face):
    """(geometry, hair decal, its vertex indices) of a face built by facer (decal and indices
    None when it has no scalp hair), or None for any other face."""
    from facer.face.build import geometry_of

    try:
        g = geometry_of(face)
    except ValueError:
        return None
    found = [(d, i) for d, i in g.decals if d.part == "hair"]
    return (g, *found[0]) if found else (g, None, None)
