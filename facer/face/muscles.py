"""Artificial muscles: deformers over local regions of the skin, baked into morph targets.

Linear muscle (Waters 1987). Attachment A (on bone), insertion I (in the skin), L = |I - A|.
For a skin point p with v = p - A, D = |v| and mu the angle between v and I - A::

    ang(mu) = cos^2(pi/2 mu / Omega)                   mu < Omega, else 0
    rad(D)  = cos^2(pi/2 (1 - D / L))                  D <= L     (0 at A, 1 at I)
            = cos^2(pi/2 (D - L) / F)                  L < D < L + F, else 0
    d(p)    = k ang rad (A - p) / D                    pulled toward the attachment

(Waters' cosines squared, so the field is C1 at the edges of its zone and leaves no crease.)
k is the contraction at full activation (cm). The skin slides over the skull, so most of the
normal component is removed, ``d <- d - tau (d.n) n``, and the belly bulges,
``+ b ang sin(pi D / L) n`` for D < L.

Sphincter (after Waters' elliptic sphincter). Centre c, semi-axes (a_x, a_y) in the face
plane; with s = (p - c)_x / a_x, t = (p - c)_y / a_y, rho = |(s, t)|::

    d(p) = -k f(rho) w(s, t) ((p - c)_xy / |(p - c)_xy|) + h g(rho) n

f rises from 0 at ``rho_in`` to 1 at ``rho_peak`` and falls to 0 at ``rho_out``; w weights the
sectors (the orbicularis oculi lifts the cheek more than it lowers the brow).

Orbicularis oris and its neighbours act on the lips in the mouth frame: x across the mouth
(corners at +-x_c), e the height above or below the slit and ``side`` (-1 upper lip, +1 lower
lip). Each action (pucker, funnel, tighten, press, suck, part) is written out in
:class:`LipAction`.

Coordinates are the sculpt's design space (``sculpt.to_design``): the deformers act on the
design-space skin and the moved points are mapped back to the face, so the muscles of the
lower face follow its proportions. Every deformer is written for the subject's left; the right
is the mirror image (the left
deformer evaluated on the mirrored skin, its x displacement negated). A sided deformer is
multiplied by a side mask ``S((x + 0.5) / 1.0)`` (zero 0.5 cm past the midline), so a
one-sided action leaves the other half of the face still. A gate restricts deformers to one
lip ("upper", "lower"): the mouth's lower-side gate is sharp along the slit and smooth beyond
the corners. Around the eyes displaced skin keeps its distance from the eyeball centre, so lids
slide over the eyeball instead of entering it.

Wrinkle and blush channels: each deformer lists compact blobs ``(centre, radii, amount)``
(for the left side, zero beyond twice the radii); the channel delta is the sum, clipped to 0..1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from facer.face.eyes import LidState
from facer.face.mouth import MouthFrame, inward, lower_gate
from facer.face.sculpt import EYE_CENTRES, EYE_RADIUS, LID_RADIUS, from_design, to_design

__all__ = ["Context", "LinearMuscle", "Sphincter", "LipAction", "Bump", "Compound", "Blob",
           "side_mask", "evaluate", "MUSCLES"]


def _smooth(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


@dataclass
class Context:
    """What deformers read about the rest skin (n skin vertices).

    points, normals : (n, 3); mouth_side : (n,) -1 over the lip slit, +1 under it;
    frame : the mouth frame; lid_side : {"L"|"R": (n,)} the same for each eye's slit.
    """

    points: np.ndarray
    normals: np.ndarray
    mouth_side: np.ndarray
    frame: MouthFrame
    lid_side: dict

    def mirrored(self) -> Context:
        flip = np.array([-1.0, 1.0, 1.0])
        return Context(self.points * flip, self.normals * flip, self.mouth_side, self.frame,
                       {k: self.lid_side[o] for k, o in (("L", "R"), ("R", "L"))
                        if o in self.lid_side})

    def design(self) -> Context:
        """This context in the sculpt's design space (``sculpt.to_design``; the map is
        left-right symmetric, so the frame's slit maps with it). Computed once."""
        cached = self.__dict__.get("_design")
        if cached is None or cached[0] is not self.points:
            fr = self.frame
            slit = to_design(np.stack([fr.x, fr.y, fr.z], axis=1))
            d = Context(to_design(self.points), self.normals, self.mouth_side,
                        MouthFrame(slit), self.lid_side)
            d.__dict__["_mirrored"] = (d.points, d.mirrored())
            cached = (self.points, d)
            self.__dict__["_design"] = cached
        return cached[1]

    @property
    def lower(self) -> np.ndarray:
        """(n,) 1 on the lower lip and the jaw side of the mouth, 0 on the upper side."""
        return lower_gate(self.points, self.mouth_side, self.frame)


def side_mask(x: np.ndarray) -> np.ndarray:
    """(n,) weight of a left-side deformer: 1 on the left, 0 from 0.5 cm right of the midline."""
    return _smooth((x + 0.5) / 1.0)


@dataclass(frozen=True)
class Blob:
    """A compact bump: amount * (1 - r^2 / 4)^3 for r = |(p - centre) / radii| < 2, else 0.

    Close to amount * exp(-r^2) near its centre, but exactly zero from twice ``radii`` on, so
    a channel rises only inside the blob's box ``centre +- 2 radii``.
    """

    centre: tuple[float, float, float]
    radii: tuple[float, float, float]
    amount: float = 1.0

    def __call__(self, p: np.ndarray) -> np.ndarray:
        q = (p - np.asarray(self.centre)) / np.asarray(self.radii)
        u = np.clip(1.0 - 0.25 * np.einsum("ij,ij->i", q, q), 0.0, None)
        return self.amount * u * u * u


@dataclass(frozen=True)
class LinearMuscle:
    """Waters' linear muscle; see the module docstring. Lengths in cm, ``zone`` in degrees."""

    attachment: tuple[float, float, float]
    insertion: tuple[float, float, float]
    strength: float
    zone: float = 25.0
    fall: float = 1.5
    tangential: float = 0.8
    bulge: float = 0.0

    def displacement(self, ctx: Context) -> np.ndarray:
        p, n = ctx.points, ctx.normals
        a = np.asarray(self.attachment, float)
        axis = np.asarray(self.insertion, float) - a
        length = np.linalg.norm(axis)
        axis /= length
        v = p - a
        dist = np.maximum(np.linalg.norm(v, axis=1), 1e-9)
        mu = np.arccos(np.clip((v @ axis) / dist, -1.0, 1.0))
        omega = np.radians(self.zone)
        ang = np.where(mu < omega, np.cos(0.5 * np.pi * mu / omega), 0.0) ** 2
        rad = np.where(dist <= length, np.cos(0.5 * np.pi * (1.0 - dist / length)),
                       np.where(dist < length + self.fall,
                                np.cos(0.5 * np.pi * (dist - length) / self.fall), 0.0)) ** 2
        d = (self.strength * ang * rad / dist)[:, None] * -v
        d -= self.tangential * np.einsum("ij,ij->i", d, n)[:, None] * n
        if self.bulge:
            belly = np.where(dist < length, np.sin(np.pi * dist / length), 0.0)
            d += (self.bulge * ang * belly)[:, None] * n
        return d


@dataclass(frozen=True)
class Sphincter:
    """An elliptic sphincter in the face plane; see the module docstring.

    ``sectors`` = (below, above, lateral, medial) weights; ``bulge`` lifts the skin along its
    normal where ``bulge_where`` (a Blob) says; with ``top`` (cm) nothing above
    ``centre_y + top`` moves (the pull fades out over the next 0.8 cm).
    """

    centre: tuple[float, float, float]
    axes: tuple[float, float]
    strength: float
    rho_in: float = 0.5
    rho_peak: float = 0.95
    rho_out: float = 1.8
    sectors: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    bulge: float = 0.0
    bulge_where: Blob | None = None
    depth: float = 4.0
    top: float | None = None

    def displacement(self, ctx: Context) -> np.ndarray:
        p, n = ctx.points, ctx.normals
        c = np.asarray(self.centre, float)
        rel = p - c
        s, t = rel[:, 0] / self.axes[0], rel[:, 1] / self.axes[1]
        rho = np.hypot(s, t)
        f = np.where(rho < self.rho_peak,
                     _smooth((rho - self.rho_in) / (self.rho_peak - self.rho_in)),
                     1.0 - _smooth((rho - self.rho_peak) / (self.rho_out - self.rho_peak)))
        below, above, lateral, medial = self.sectors
        cs, ct = s / np.maximum(rho, 1e-9), t / np.maximum(rho, 1e-9)
        w = (np.where(ct < 0, below, above) * ct * ct
             + np.where(cs > 0, lateral, medial) * cs * cs)
        front = _smooth(1.0 - np.abs(rel[:, 2]) / self.depth) * _smooth((n[:, 2] + 0.4) / 0.6)
        if self.top is not None:   # no pull above centre + top (fading over 0.8 cm)
            front = front * (1.0 - _smooth((rel[:, 1] - self.top) / 0.8))
        planar = rel.copy()
        planar[:, 2] = 0.0
        d = -(self.strength * f * w * front)[:, None] * _unit(planar)
        if self.bulge and self.bulge_where is not None:
            d += (self.bulge * self.bulge_where(p) * front)[:, None] * n
        return d


@dataclass(frozen=True)
class Bump:
    """Skin pushed along its normal (or along ``direction``) inside a blob: a dimple, a bulge."""

    where: Blob
    amount: float
    direction: tuple[float, float, float] | None = None
    gate: str | None = None

    def displacement(self, ctx: Context) -> np.ndarray:
        w = self.amount * self.where(ctx.points)
        if self.direction is None:
            return w[:, None] * ctx.normals
        return w[:, None] * np.asarray(self.direction, float)


@dataclass(frozen=True)
class LipAction:
    """The lips in the mouth frame (orbicularis oris, incisivii, mentalis' push, lips part).

    Coefficients (cm at full activation; positive as named):
    ``inward`` corners toward the middle, ``protrude`` lips forward, ``close`` each lip toward
    the slit (negative: away from it, everting), ``roll`` the red of the lips into the mouth,
    ``lift_lower`` the lower lip up, ``part_lower`` / ``part_upper`` lips apart in the middle,
    ``bulge`` the skin just outside the red pushed out (a pressed mouth). The parting's
    weight across the mouth is ``(1 - |x / x_c|^spread)^0.8``: 2 peaks in the middle, larger
    values hold over the side teeth and still fall to 0 at the corners.
    """

    inward: float = 0.0
    protrude: float = 0.0
    close: float = 0.0
    roll: float = 0.0
    lift_lower: float = 0.0
    part_lower: float = 0.0
    part_upper: float = 0.0
    bulge: float = 0.0
    height: float = 0.9
    spread: float = 2.0

    def displacement(self, ctx: Context) -> np.ndarray:
        p, n, fr = ctx.points, ctx.normals, ctx.frame
        x, y = p[:, 0], p[:, 1]
        xc = np.clip(x, fr.x[0], fr.x[-1])
        e = np.abs(y - fr.y_slit(xc))
        a = np.abs(x) / fr.corner
        front = _smooth((p[:, 2] - (fr.z_front - 3.5)) / 1.5)
        across = np.exp(-np.maximum(a - 0.8, 0.0) ** 2 / 0.35)
        w = np.exp(-(e / (1.4 * self.height)) ** 2) * across * front      # lips and surround
        red = np.exp(-(e / self.height) ** 2) * np.exp(-np.maximum(a - 0.9, 0.0) ** 2 / 0.1)
        red = red * front
        mid = np.clip(1.0 - a ** self.spread, 0.0, 1.0) ** 0.8
        side = ctx.mouth_side.astype(float)
        inn = inward(p)
        d = np.zeros_like(p)
        d[:, 0] -= self.inward * (x / fr.corner) * w
        d[:, 2] += self.protrude * w * (1.0 - 0.3 * a * a)
        # toward the slit: the upper lip down (side -1), the lower lip up (side +1)
        reach = np.clip(e / 0.5, 0.0, 1.0)
        d[:, 1] += self.close * side * reach * red
        d += (self.roll * red * (1.0 - 0.4 * a * a))[:, None] * inn
        d[:, 1] += self.lift_lower * (side > 0) * w
        low = (side > 0) * np.exp(-(e / 0.9) ** 2) * mid * front
        up = (side < 0) * np.exp(-(e / 0.6) ** 2) * mid * front
        d[:, 1] += self.part_upper * up - self.part_lower * low
        d -= ((0.25 * self.part_lower * low + 0.15 * self.part_upper * up))[:, None] * inn
        if self.bulge:
            ring = np.exp(-((e - 1.05 * self.height) / (0.45 * self.height)) ** 2) * across
            d += (self.bulge * ring * front)[:, None] * n
        return d


@dataclass(frozen=True)
class Compound:
    """Several deformers acting as one muscle."""

    parts: tuple

    def displacement(self, ctx: Context) -> np.ndarray:
        return sum(part.displacement(ctx) for part in self.parts)


@dataclass(frozen=True)
class Muscle:
    """A named muscle: its deformer, sides, gate and channel blobs.

    name : the morph target (``_L`` / ``_R`` appended when sided).
    sided : True for a left/right pair (the deformer is written for the left).
    gate : None, "upper" (over the lip slit) or "lower" (under it, with the jaw).
    wrinkle, blush : channel blobs (left-side coordinates).
    lids : the lid state this muscle adds (eyes.LidState), evaluated by the lid mapping.
    spare_lids : the deformer leaves the lids (within ``LID_RADIUS`` of an eyeball centre)
    still, fading in over the next 0.7 cm: a brow raised by the frontalis stretches the skin
    above the lid fold without opening the eye.
    """

    name: str
    deformer: object | None
    sided: bool = True
    gate: str | None = None
    wrinkle: tuple[Blob, ...] = ()
    blush: tuple[Blob, ...] = ()
    lids: object | None = None
    description: str = ""
    spare_lids: bool = False

    def target_names(self) -> tuple[str, ...]:
        return (f"{self.name}_L", f"{self.name}_R") if self.sided else (self.name,)


def _lid_keep(p0: np.ndarray, p1: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Displaced skin near an eye keeps its distance from the eyeball centre."""
    out = p1.copy()
    moving = np.flatnonzero(np.abs(p1 - p0).max(axis=1) > 0.0)
    out[moving] = _keep(p0[moving], p1[moving], centre)
    return out


def _keep(p0: np.ndarray, p1: np.ndarray, centre: np.ndarray) -> np.ndarray:
    r0 = np.linalg.norm(p0 - centre, axis=1)
    v1 = p1 - centre
    r1 = np.maximum(np.linalg.norm(v1, axis=1), 1e-9)
    w = (1.0 - _smooth((r0 - LID_RADIUS - 0.1) / 1.0)) * _smooth((p0[:, 2] - centre[2] + 1.0) / 0.8)
    kept = centre + v1 * (r0 / r1)[:, None]
    out = p1 + w[:, None] * (kept - p1)
    # never inside the eyeball, whatever the weight
    v = out - centre
    r = np.maximum(np.linalg.norm(v, axis=1), 1e-9)
    inside = (r < EYE_RADIUS + 0.03) & (p0[:, 2] > centre[2] - 0.5)
    out[inside] = centre + v[inside] * ((EYE_RADIUS + 0.03) / r[inside])[:, None]
    return out


def evaluate(muscle: Muscle, side: str, ctx: Context):
    """Displacement (n, 3) and channel deltas {"wrinkle", "blush": (n,)} of one side.

    ``ctx`` is in face space; deformers, gates, masks and blobs act in the sculpt's design
    space (their coordinates are the sculpt's) and the moved points are mapped back."""
    design = ctx.design()
    local = design.__dict__["_mirrored"][1] if side == "R" else design
    if muscle.deformer is None:
        d = np.zeros_like(ctx.points)
    else:
        d = muscle.deformer.displacement(local)
    pts = local.points
    wrinkle = np.clip(sum((b(pts) for b in muscle.wrinkle), np.zeros(len(pts))), 0.0, 1.0)
    blush = np.clip(sum((b(pts) for b in muscle.blush), np.zeros(len(pts))), 0.0, 1.0)
    if muscle.gate == "upper":
        d = d * (1.0 - local.lower)[:, None]
    elif muscle.gate == "lower":
        d = d * local.lower[:, None]
    if muscle.spare_lids:
        for centre in EYE_CENTRES:
            r = np.linalg.norm(ctx.points - centre, axis=1)
            d = d * _smooth((r - LID_RADIUS - 0.05) / 0.7)[:, None]
    if muscle.sided:
        m = side_mask(pts[:, 0])
        d, wrinkle, blush = d * m[:, None], wrinkle * m, blush * m
    if side == "R":
        d[:, 0] = -d[:, 0]
    # back to the face (only the moving points, so a target stays sparse)
    moved = ctx.points.copy()
    moving = np.flatnonzero(np.abs(d).max(axis=1) > 0.0)
    moved[moving] = from_design(design.points[moving] + d[moving])
    # lids slide over the eyeballs
    for centre in EYE_CENTRES:
        moved = _lid_keep(ctx.points, moved, centre)
    return moved - ctx.points, {"wrinkle": wrinkle, "blush": blush}


# ------------------------------------------------------------------------------------------
# The muscles of the built-in face (left side; cm; +x left, +y up, +z forward)

E = tuple(EYE_CENTRES[0])
_EYE_FRONT = (E[0], E[1], E[2] + 1.4)

#: Blush over the apple of the cheek: low, wide blobs along the cheekbone that fade out
#: over centimetres (a smile's two sum to about 0.6, so the colour never saturates into a
#: disc with an edge).
CHEEK_APPLE_BLUSH = (Blob((3.3, -1.9, 7.8), (1.9, 1.5, 2.4), 0.3),
                     Blob((4.5, -1.1, 7.0), (1.4, 1.2, 2.0), 0.18))
SMILE_BLUSH = (Blob((3.5, -2.6, 7.5), (2.0, 1.45, 2.2), 0.28),
               Blob((2.7, -3.3, 8.0), (1.4, 1.0, 2.4), 0.12))
#: cm each lip corner comes in at a full jaw drop (AU26E): the commissures move toward the
#: middle as the mandible opens, and the opening rounds to an oval.
INWARD = 0.3

MUSCLES: tuple[Muscle, ...] = (
    Muscle("frontalis_medialis",
           LinearMuscle((1.1, 9.0, 6.0), (1.35, 2.75, 9.0), 0.95, zone=17.0, fall=1.8,
                        tangential=0.5),
           wrinkle=(Blob((1.2, 5.0, 9.0), (1.2, 1.6, 4.0)),), spare_lids=True,
           description="frontalis, pars medialis: raises the inner brow (AU1)"),
    Muscle("frontalis_lateralis",
           LinearMuscle((4.0, 9.0, 6.0), (4.25, 2.3, 7.9), 1.4, zone=30.0, fall=2.4,
                        tangential=0.45),
           wrinkle=(Blob((4.0, 5.0, 8.0), (1.3, 1.6, 4.0)),), spare_lids=True,
           description="frontalis, pars lateralis: raises the outer brow (AU2)"),
    Muscle("corrugator",
           Compound((
               LinearMuscle((0.2, 2.0, 9.3), (2.7, 2.95, 9.0), 0.6, zone=34.0, fall=2.6,
                            tangential=0.8, bulge=0.06),
               # the whole brow comes down, in and forward with it (the lateral orbicularis
               # and the brow's own weight), not the inner brow alone
               Bump(Blob((3.2, 2.6, 8.8), (2.1, 0.75, 3.0)), 0.4,
                    direction=(-0.32, -0.91, 0.27)),
           )),
           spare_lids=True,
           wrinkle=(Blob((0.55, 2.6, 9.2), (0.75, 1.1, 3.0)),),
           description="corrugator supercilii: draws the brows together and down (AU4)"),
    Muscle("depressor_supercilii",
           Compound((
               LinearMuscle((1.0, -0.6, 9.2), (1.9, 2.9, 9.2), 0.22, zone=36.0, fall=1.8,
                            tangential=0.8, bulge=0.08),
               LinearMuscle((0.15, -0.9, 9.6), (0.2, 2.9, 9.3), 0.15, zone=22.0, fall=1.2,
                            tangential=0.9),
           )),
           wrinkle=(Blob((0.0, 1.3, 9.4), (0.9, 0.6, 3.0), 0.8),),
           description="depressor supercilii and procerus: lower the inner brows (AU4)"),
    Muscle("levator_palpebrae", None, lids=LidState(raise_up=0.3),
           description="levator palpebrae superioris: raises the upper lid (AU5)"),
    Muscle("orbicularis_oculi_orbital",
           Sphincter(_EYE_FRONT, (2.4, 1.95), 0.75, rho_in=0.3, rho_peak=1.1, rho_out=2.0,
                     sectors=(1.0, 0.35, 0.9, 0.4), bulge=0.36,
                     bulge_where=Blob((3.3, -1.1, 8.0), (1.6, 0.8, 3.0)), top=0.5),
           lids=LidState(raise_lo=0.26, raise_up=-0.03),
           wrinkle=(Blob((4.9, 0.9, 7.0), (0.9, 1.0, 3.0)), Blob((3.4, -0.1, 8.0),
                                                               (1.0, 0.35, 3.0), 0.5)),
           blush=CHEEK_APPLE_BLUSH,
           description="orbicularis oculi, pars orbitalis: raises the cheeks (AU6)"),
    Muscle("orbicularis_oculi_palpebral",
           Sphincter(_EYE_FRONT, (1.6, 1.1), 0.24, rho_in=0.5, rho_peak=0.9, rho_out=1.5,
                     sectors=(1.0, 0.4, 0.6, 0.3), bulge=0.12,
                     bulge_where=Blob((3.15, 0.2, 8.0), (0.85, 0.28, 2.0))),
           lids=LidState(raise_lo=0.19, raise_up=-0.08),
           description="orbicularis oculi, pars palpebralis: tightens the lids (AU7)"),
    Muscle("lid_close", None, lids=LidState(close=1.0),
           description="relaxed levator / orbicularis oculi: closes the eye (AU43, AU45, AU46)"),
    Muscle("levator_labii_alaeque_nasi",
           Compound((
               LinearMuscle((0.85, 0.9, 8.9), (1.2, -4.9, 9.3), 1.6, zone=24.0, fall=1.8,
                            tangential=0.7, bulge=0.25),
               LinearMuscle((0.45, -0.6, 9.4), (0.4, 2.6, 9.2), 0.35, zone=25.0, fall=1.0,
                            tangential=0.8),
               # its lip slip lifts the upper lip beside the philtrum with the alae
               LinearMuscle((1.5, -1.0, 8.7), (1.0, -6.0, 9.0), 0.7, zone=20.0, fall=1.0,
                            tangential=0.7),
               LipAction(part_upper=0.4),
           )),
           gate="upper",
           wrinkle=(Blob((0.55, 0.3, 9.8), (0.8, 0.75, 3.0)),),
           description="levator labii superioris alaeque nasi: wrinkles the nose (AU9)"),
    Muscle("levator_labii",
           Compound((
               LinearMuscle((1.9, -1.1, 8.4), (1.05, -6.1, 9.0), 1.35, zone=24.0, fall=1.0,
                            tangential=0.7, bulge=0.05),
               # the alae and the skin beside them rise with the lip
               LinearMuscle((1.6, -0.4, 8.7), (1.3, -3.9, 9.1), 0.5, zone=28.0, fall=1.0,
                            tangential=0.7, bulge=0.05),
               LipAction(part_upper=0.5),
           )),
           gate="upper",
           wrinkle=(Blob((2.2, -4.0, 8.8), (0.7, 1.3, 3.0), 0.6),),
           description="levator labii superioris: raises the upper lip (AU10)"),
    Muscle("zygomaticus_minor",
           LinearMuscle((3.3, -1.4, 7.6), (1.75, -6.1, 8.6), 0.5, zone=16.0, fall=1.0,
                        tangential=0.7, bulge=0.06),
           gate="upper",
           wrinkle=(Blob((2.5, -4.3, 8.6), (0.6, 1.3, 3.0), 0.8),),
           description="zygomaticus minor: deepens the nasolabial furrow (AU11)"),
    Muscle("zygomaticus_major",
           Compound((
               # the corners up, out and back along the muscle's line (the lips stretch back
               # over the teeth)
               LinearMuscle((5.6, -1.2, 4.2), (2.35, -6.7, 7.9), 2.2, zone=17.0, fall=1.5,
                            tangential=0.15, bulge=0.12),
               # the cheek and the infraorbital triangle pushed up (the malar fat bunches
               # under the eye; the nasolabial fold deepens in front of it)
               LinearMuscle((4.9, 0.6, 6.6), (3.3, -2.7, 8.1), 0.85, zone=35.0, fall=1.6,
                            tangential=0.6, bulge=0.3),
               LinearMuscle((2.7, -0.5, 8.4), (2.45, -3.5, 8.7), 0.6, zone=30.0, fall=1.0,
                            tangential=0.6, bulge=0.12),
           )),
           wrinkle=(Blob((2.75, -4.6, 8.4), (0.7, 1.5, 3.0)),),
           blush=SMILE_BLUSH,
           description="zygomaticus major: pulls the lip corner up and out (AU12)"),
    Muscle("levator_anguli_oris",
           LinearMuscle((2.3, -3.4, 8.3), (2.15, -6.7, 8.0), 0.85, zone=22.0, fall=1.1,
                        tangential=0.7, bulge=0.1),
           wrinkle=(Blob((2.6, -4.8, 8.4), (0.6, 1.2, 3.0), 0.6),),
           description="levator anguli oris (caninus): sharp lip corner raise (AU13)"),
    Muscle("buccinator",
           Compound((
               LinearMuscle((4.3, -6.3, 4.8), (2.2, -6.6, 7.95), 1.0, zone=20.0, fall=1.1,
                            tangential=0.6),
               Bump(Blob((2.8, -6.7, 7.7), (0.4, 0.45, 2.0)), -0.4),
           )),
           description="buccinator: pulls the corners back, dimples (AU14)"),
    Muscle("depressor_anguli_oris",
           LinearMuscle((3.0, -10.2, 6.6), (2.2, -6.65, 7.95), 0.95, zone=18.0, fall=1.3,
                        tangential=0.8, bulge=0.05),
           description="depressor anguli oris (triangularis): pulls the corners down (AU15)"),
    Muscle("depressor_labii",
           Compound((
               LinearMuscle((1.9, -10.0, 7.6), (0.9, -7.1, 9.1), 0.55, zone=20.0, fall=0.9,
                            tangential=0.5),
               LipAction(part_lower=0.6, close=-0.08),
           )),
           gate="lower",
           description="depressor labii inferioris: lowers the lower lip (AU16)"),
    Muscle("mentalis",
           Compound((
               LinearMuscle((0.0, -7.4, 6.6), (0.0, -9.7, 8.9), 0.55, zone=40.0, fall=1.2,
                            tangential=1.0, bulge=0.3),
               LipAction(lift_lower=0.35, protrude=0.25, close=0.1, height=0.7),
           )),
           sided=False,
           wrinkle=(Blob((0.0, -9.3, 9.0), (1.4, 0.9, 3.0)),),
           description="mentalis: raises the chin and pushes up the lower lip (AU17)"),
    Muscle("incisivii", LipAction(inward=0.9, protrude=0.8, close=0.05), sided=False,
           description="incisivii labii: pucker the lips (AU18)"),
    Muscle("risorius",
           LinearMuscle((5.6, -7.0, 3.6), (2.2, -6.65, 7.95), 1.15, zone=16.0, fall=1.4,
                        tangential=0.8),
           description="risorius with platysma: stretches the lips sideways (AU20)"),
    Muscle("orbicularis_oris_funnel",
           LipAction(inward=0.45, protrude=0.8, close=-0.2, part_lower=0.35, part_upper=0.22),
           sided=False, description="orbicularis oris: funnels the lips (AU22)"),
    Muscle("orbicularis_oris_tight",
           LipAction(inward=0.35, close=0.8, roll=0.6, bulge=0.12, height=0.95),
           sided=False, description="orbicularis oris: tightens and thins the lips (AU23)"),
    Muscle("orbicularis_oris_press",
           LipAction(close=0.7, roll=0.45, bulge=0.25, lift_lower=0.12, height=0.95),
           sided=False, description="orbicularis oris: presses the lips together (AU24)"),
    Muscle("lips_part", LipAction(part_lower=0.42, part_upper=0.14), sided=False,
           description="depressor labii relaxed / orbicularis oris: parts the lips (AU25)"),
    Muscle("lower_lip_rest", LipAction(part_lower=-0.6, spread=6.0, inward=INWARD), sided=False,
           description="the lips relaxed as the jaw drops (AU26): the lower lip lags the "
                       "lower teeth over the whole front of the arch, nearly level out to the "
                       "premolars and falling to nothing at the corners (on the jaw alone it "
                       "would bare the incisors, and the canines and premolars beside them) "
                       "and the corners come in, so the mouth opens to an oval, not a slit"),
    Muscle("orbicularis_oris_suck", LipAction(roll=0.75, close=0.6, height=0.95), sided=False,
           description="orbicularis oris: sucks the lips in (AU28)"),
    Muscle("buccal_puff", Bump(Blob((3.7, -5.7, 6.6), (1.5, 1.5, 2.5)), 0.95),
           description="the cheek blown out by air in the mouth (AU33, AU34)"),
    Muscle("buccal_suck", Bump(Blob((3.8, -5.2, 6.7), (1.1, 1.2, 2.5)), -0.55),
           description="the cheek sucked in between the teeth (AU35)"),
    Muscle("nasalis_alar", Bump(Blob((1.3, -3.5, 9.1), (0.55, 0.55, 1.5)), 0.25,
                                direction=(1.0, 0.15, 0.0)),
           description="nasalis, pars alaris: flares the nostrils (AU38)"),
    Muscle("nasalis_transverse", Bump(Blob((1.25, -3.4, 9.2), (0.55, 0.6, 1.5)), -0.1,
                                      direction=(1.0, 0.0, 0.0)),
           description="nasalis, pars transversa: narrows the nostrils (AU39)"),
)
