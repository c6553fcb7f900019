"""The head as a sculpted signed-distance field.

The skin of the built-in face is the zero level set of a field ``F(p)`` (negative inside),
built from ellipsoids and tapered capsules joined by polynomial smooth minimum::

    smin(a, b; k) = min(a, b) - h^2 k / 4,     h = max(k - |a - b|, 0) / k
    smax(a, b; k) = -smin(-a, -b; k)            (smooth subtraction: smax(a, -b; k))

    ellipsoid(p; c, r) ~= k0 (k0 - 1) / k1,    k0 = |(p - c) / r|,  k1 = |(p - c) / r^2|
    capsule(p; a, b, ra, rb) = |p - (a + h (b - a))| - (ra + h (rb - ra)),
                               h = clip((p - a).(b - a) / |b - a|^2, 0, 1)

The field is only ever sampled along rays from :data:`RAY_ORIGIN` (see ``geometry.py``), so it
need not be an exact distance: it must be negative inside, positive outside, and bounded by
the true distance up to a factor (sphere tracing steps by ``0.8 |F|``).

Units are centimetres; +x is the subject's left, +y up, +z out of the face. All the sculpted
proportions live in this module (and the eye and mouth constants in ``eyes.py`` / ``mouth.py``
are read from here), so the face's shape is changed in one place.
"""

from __future__ import annotations

import numpy as np

__all__ = ["head_field", "RAY_ORIGIN", "EYE_CENTRES", "EYE_RADIUS", "LID_RADIUS"]

#: Every skin vertex is where a ray from this point leaves the head.
RAY_ORIGIN = np.array([0.0, -1.0, 0.0])

#: The skin ends in a flat cut this low (cm), below the collarbones.
NECK_BASE = -21.5

#: Eyeball centres (left, right) and radii; the lids lie on a sphere of LID_RADIUS.
EYE_CENTRES = np.array([[3.1, 1.0, 6.6], [-3.1, 1.0, 6.6]])
EYE_RADIUS = 1.25
LID_RADIUS = 1.42


def _len(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("...i,...i->...", v, v))


def ellipsoid(p: np.ndarray, c, r) -> np.ndarray:
    """Approximate signed distance of ellipsoid (centre c, radii r). p : (n, 3) -> (n,)."""
    q = (p - np.asarray(c, float)) / np.asarray(r, float)
    k0 = _len(q)
    k1 = _len(q / np.asarray(r, float))
    return k0 * (k0 - 1.0) / np.maximum(k1, 1e-9)


def capsule(p: np.ndarray, a, b, ra: float, rb: float) -> np.ndarray:
    """Signed distance of a capsule from a (radius ra) to b (radius rb), linearly tapered."""
    a = np.asarray(a, float)
    ba = np.asarray(b, float) - a
    h = np.clip(((p - a) @ ba) / (ba @ ba), 0.0, 1.0)
    return _len(p - (a + h[:, None] * ba)) - (ra + h * (rb - ra))


def smin(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth minimum (smooth union) with blend width k."""
    h = np.maximum(k - np.abs(a - b), 0.0) / k
    return np.minimum(a, b) - h * h * k * 0.25


def smax(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth maximum (smooth intersection; smax(a, -b) subtracts b)."""
    return -smin(-a, -b, k)


def _mirror(p: np.ndarray) -> np.ndarray:
    """Fold the subject's right onto the left (|x|): the head is left-right symmetric."""
    q = p.copy()
    q[:, 0] = np.abs(q[:, 0])
    return q


def head_field(p: np.ndarray) -> np.ndarray:
    """The head-and-neck field. p : (n, 3) cm -> (n,) (negative inside)."""
    p = np.asarray(p, dtype=np.float64)
    q = _mirror(p)

    d = _cranium(p, q)

    # face mass (maxilla and cheeks) and the jaw
    mid = ellipsoid(p, (0.0, -2.0, 2.6), (5.6, 5.0, 6.4))
    d = smin(d, mid, 2.2)
    cheek = ellipsoid(q, (4.1, -0.5, 5.2), (2.2, 1.5, 2.1))
    d = smin(d, cheek, 1.8)
    # the soft tissue over the cheekbone (malar fat) and the buccal fat pad under it
    malar = ellipsoid(q, (2.95, -2.4, 7.1), (1.95, 1.6, 1.35))
    d = smin(d, malar, 1.8)
    buccal = ellipsoid(q, (3.95, -4.8, 5.35), (2.2, 2.25, 2.3))
    d = smin(d, buccal, 2.4)
    # temples: the temporalis and its fat fill the hollow behind the orbit
    temple = ellipsoid(q, (5.15, 2.3, 3.4), (1.3, 2.1, 2.4))
    d = smin(d, temple, 2.0)
    # mandible: body from the jaw angle to the chin, ramus up to the ear
    body = capsule(q, (4.6, -7.2, -0.4), (1.9, -9.4, 5.3), 1.0, 1.05)
    ramus = capsule(q, (5.0, -1.6, -1.4), (4.7, -7.1, -0.6), 1.2, 1.05)
    jaw = smin(body, ramus, 1.5)
    d = smin(d, jaw, 3.4)
    # the soft lower face over the jaw beside the mouth (no hollow above the jaw line)
    lower_cheek = ellipsoid(q, (3.9, -7.1, 4.5), (1.7, 1.5, 2.1))
    d = smin(d, lower_cheek, 2.4)
    chin = ellipsoid(p, (0.0, -9.45, 7.1), (2.0, 1.6, 1.8))
    d = smin(d, chin, 2.2)
    # muzzle: the round of the dental arches under the lips
    muzzle = ellipsoid(p, (0.0, -5.9, 5.6), (3.35, 2.8, 3.4))
    d = smin(d, muzzle, 2.2)

    # brow ridge, the lid domes and the hollow above them
    brow = ellipsoid(q, (2.6, 2.55, 7.35), (2.55, 0.8, 1.45))
    d = smin(d, brow, 1.6)
    # the orbit: near the eye the surface becomes the lid dome (a sphere about the eyeball
    # centre), blending into brow and cheek further out
    lid = _len(q - EYE_CENTRES[0]) - LID_RADIUS
    rho = _len((q - EYE_CENTRES[0]) / np.array([2.5, 2.1, 3.0]))
    w = 1.0 - np.clip((rho - 0.55) / 0.45, 0.0, 1.0)
    w = w * w * (3.0 - 2.0 * w)
    d = d + w * (smin(lid, d + 0.35, 0.9) - d)
    d = smin(d, lid, 0.6)

    # nose: bridge, tip, alae and the columella
    bridge = capsule(q, (0.0, 1.7, 8.2), (0.0, -2.6, 10.45), 0.62, 0.7)
    d = smin(d, bridge, 1.2)
    tip = ellipsoid(q, (0.0, -2.95, 10.35), (0.95, 0.82, 0.95))
    d = smin(d, tip, 0.7)
    ala = ellipsoid(q, (1.05, -3.55, 9.2), (0.62, 0.58, 0.85))
    d = smin(d, ala, 0.9)
    # the alar-facial groove: wide and soft enough for the grid to follow (a narrow groove
    # between two grid columns shades as a staircase)
    crease = capsule(q, (1.95, -2.9, 8.95), (1.95, -4.15, 8.8), 0.2, 0.2)
    d = smax(d, -crease, 0.6)

    # lips: upper (with a cupid's bow) and lower, the philtrum groove between nose and lip
    upper = capsule(q, (0.0, -5.95, 9.1), (2.25, -6.45, 7.85), 0.52, 0.2)
    bow = ellipsoid(q, (0.42, -5.9, 9.2), (0.7, 0.5, 0.55))
    upper = smin(upper, bow, 0.35)
    lower = capsule(q, (0.0, -7.0, 8.95), (2.05, -6.6, 7.85), 0.6, 0.2)
    lips = smin(upper, lower, 0.2)
    d = smin(d, lips, 0.5)
    philtrum = capsule(q, (0.0, -4.65, 9.63), (0.0, -5.35, 9.87), 0.3, 0.34)
    d = smax(d, -philtrum, 0.45)
    fold = capsule(q, (0.0, -8.25, 9.15), (1.7, -7.95, 8.1), 0.2, 0.2)
    d = smax(d, -fold, 0.9)

    # (the ears are their own meshes: ears.py)
    return _neck(p, q, d)


def _cranium(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The braincase. p : (n, 3) points, q : the same mirrored (|x|) -> (n,) field.

    A vault (glabella to opisthocranion ~20 cm, vertex ~11.5 cm above the eyes), widened
    over the parietal eminences (the head's greatest breadth, ~15 cm, above and behind the
    ears), the occipital curve bulging behind and tucking in above the nape, and the
    forehead: upright low down, curving back into the vault above the frontal eminences.
    """
    vault = ellipsoid(p, (0.0, 4.0, -1.9), (7.0, 8.45, 9.2))
    parietal = ellipsoid(q, (3.4, 6.4, -3.9), (4.05, 4.6, 5.0))
    d = smin(vault, parietal, 3.0)
    occiput = ellipsoid(p, (0.0, 2.9, -7.3), (5.6, 5.3, 3.85))
    d = smin(d, occiput, 2.6)
    forehead = ellipsoid(p, (0.0, 4.4, 1.9), (5.9, 6.4, 6.9))
    d = smin(d, forehead, 2.5)
    # the frontal eminences: the forehead's two soft domes
    eminence = ellipsoid(q, (2.3, 6.3, 4.6), (2.6, 2.4, 3.4))
    return smin(d, eminence, 2.0)


def _neck(p: np.ndarray, q: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The neck down to the collarbones, joined to the head field ``d`` (n,); p, q as in
    :func:`_cranium`.

    A column leaning slightly forward; the sternocleidomastoids from behind the ears down to
    the top of the breastbone; the inner ends of the collarbones;
    the whole cut flat at ``y = NECK_BASE``. (The shoulders are not sculpted: seen from
    :data:`RAY_ORIGIN` they lie behind the neck, which a ray-cast skin cannot show.)
    """
    y = p[:, 1]
    neck = capsule(p, (0.0, -3.0, -1.9), (0.0, -21.0, -0.4), 5.0, 5.4)
    d = smin(d, neck, 3.8)
    scm = capsule(q, (4.9, -6.6, -2.6), (1.35, -17.6, 3.3), 1.0, 0.75)
    d = smin(d, scm, 1.6)
    clavicle = capsule(q, (1.7, -18.9, 4.05), (7.0, -19.6, 2.2), 0.5, 0.55)
    d = smin(d, clavicle, 0.9)
    larynx = ellipsoid(p, (0.0, -13.4, 3.6), (0.9, 1.2, 0.9))
    d = smin(d, larynx, 1.2)
    # under the chin: the soft tissue that rounds the angle between the chin and the throat
    submental = ellipsoid(p, (0.0, -12.0, 3.9), (2.3, 1.1, 1.6))
    d = smin(d, submental, 1.6)
    return np.maximum(d, -(y - NECK_BASE))
