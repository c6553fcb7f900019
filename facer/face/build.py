"""Build the built-in face: geometry -> muscle targets -> skeleton, skin, rig, AU map.

Targets. Each muscle (``muscles.MUSCLES``) is evaluated on the rest skin, per side, and baked
into a sparse :class:`~facer.morph.MorphTarget` with position, normal and channel deltas::

    p_k = p_0 + d_k(p_0)          n_k = normals(p_k)          dn_k = n_k - n_0

Lid actions re-run the lid mapping (``eyes.lid_positions``) from the skin before lids; the lid
closure also stores in-between shapes at 0.2, 0.4, 0.6 and 0.8 so a half-closed lid stays on
its sphere around the eyeball, and combination correctives with the other lid muscles (see
:func:`muscle_targets`) so that a wink or a squeezed blink stays shut. The brow's raiser and
lowerers antagonise through correctives too (:data:`BROW_ANTAGONISTS`): with the inner
frontalis active, a share of their downward pull is held back.

Skeleton: root (base of the neck) -> neck -> head -> jaw, eye_L, eye_R. Skin weights are
smooth partitions: neck / root along the neck, head / neck from the base of the skull (under
the jaw in front) :data:`HEAD_BLEND` cm down the neck, so a head turn twists the whole upper
neck, jaw / head from the mouth's lower gate (see ``mouth.jaw_weights``). Eyeballs and corneas
follow their eye joints, the ears, upper teeth and gums the head, the lower teeth, gums and
tongue the jaw; decals (brows, lips, hair) blend the weights of the skin under them.

Rig: one morph DOF per muscle target (0..1), ``blush`` (0..1, a face-wide flush), the joint
DOFs ``<joint>.rx|ry|rz`` that move, the root's translation ``root.tx|ty|tz`` (±30 cm: the
whole head moves), and one control DOF per AU key (``AU12``, ``AU12L`` ...)
that drives the muscles of its AU through a group (``AU12L`` -> ``zygomaticus_major_L``), so
``face.evaluate({"AU12": 0.8})`` smiles. The upper lids follow the gaze: groups on the eye
pitch add to ``lid_close_*`` looking down and to ``levator_palpebrae_*`` looking up
(:data:`LID_FOLLOW`; each is clamped to 0..1, so only one of them acts).
"""

from __future__ import annotations

import weakref
from dataclasses import replace

import numpy as np

from facer.character import Character, Mesh
from facer.dof import DOF, DOFSet
from facer.face import au as au_mod
from facer.face import eyes as eyes_mod
from facer.face import mouth as mouth_mod
from facer.face.assembly import FaceGeometry, assemble
from facer.face.decals import brow_centre
from facer.face.muscles import MUSCLES, Blob, Context, Muscle, evaluate
from facer.face.sculpt import EYE_CENTRES, to_design
from facer.morph import Combination, InBetween, MorphSet, MorphTarget
from facer.skeleton import Joint, Skeleton
from facer.skinning import Skin

__all__ = ["build_face", "geometry_of", "eye_slit_vertices", "part_vertices", "JOINT_LIMITS",
           "LID_INBETWEENS", "BLUSH", "BROW_ANTAGONISTS"]

# Character -> the FaceGeometry it was built from (slits, lid rigs, parts' vertices)
_GEOMETRY: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

LID_INBETWEENS = (0.2, 0.4, 0.6, 0.8)
#: lid_close and levator_palpebrae per radian of eye pitch (+rx looks down); each clamps at 0
LID_FOLLOW = (1.0, -1.2)
_TOL = 1e-5

# joint name -> (world pivot, parent, limits (x, y, z) radians)
_JOINTS = (
    ("root", (0.0, -20.0, -0.6), -1, ((0, 0), (0, 0), (0, 0))),
    ("neck", (0.0, -15.0, -1.0), 0, ((-0.6, 0.6), (-0.9, 0.9), (-0.5, 0.5))),
    ("head", (0.0, -4.5, -1.8), 1, ((-0.6, 0.6), (-0.9, 0.9), (-0.5, 0.5))),
    ("jaw", (0.0, -1.3, -0.6), 2, ((-0.05, 0.55), (-0.18, 0.18), (0, 0))),
    ("eye_L", tuple(EYE_CENTRES[0]), 2, ((-0.6, 0.6), (-0.75, 0.75), (0, 0))),
    ("eye_R", tuple(EYE_CENTRES[1]), 2, ((-0.6, 0.6), (-0.75, 0.75), (0, 0))),
)
JOINT_LIMITS = {name: np.array(lim, float) for name, _, _, lim in _JOINTS}
#: range of the root's translation DOFs root.tx|ty|tz, centimetres
ROOT_TRAVEL = 30.0

#: (raiser, lowerer, share): with both active, the inner frontalis holds back this share of
#: the lowerer's downward pull (AU1+4: the inner brows rise and draw together, the oblique
#: brow of sadness and fear, instead of AU4 cancelling AU1).
BROW_ANTAGONISTS = (
    ("frontalis_medialis", "depressor_supercilii", 0.85),
    ("frontalis_medialis", "corrugator", 0.6),
)

#: The flush of embarrassment or anger: cheeks, nose, ears, forehead (left side; mirrored).
BLUSH = (
    Blob((3.6, -1.7, 7.6), (2.0, 1.8, 4.0), 1.0),
    Blob((0.0, -2.0, 10.5), (1.3, 1.6, 3.0), 0.55),
    Blob((7.1, 0.0, -1.6), (1.2, 3.0, 2.5), 0.7),
    Blob((1.5, 5.5, 8.0), (3.5, 2.5, 4.0), 0.3),
    Blob((0.0, -9.2, 8.5), (1.6, 1.2, 3.0), 0.3),
)


def _skeleton() -> Skeleton:
    world = {name: np.array(pos, float) for name, pos, _, _ in _JOINTS}
    names = [name for name, _, _, _ in _JOINTS]
    joints = []
    for name, pos, parent, lim in _JOINTS:
        offset = world[name] - (world[names[parent]] if parent >= 0 else 0.0)
        joints.append(Joint(name, parent, offset, limits=np.array(lim, float)))
    return Skeleton(joints)


def _target(name: str, g: FaceGeometry, d_skin: np.ndarray, channels=None) -> MorphTarget:
    ns = g.n_skin
    points, normals = g.with_skin(g.points[:ns] + d_skin)
    dense_ch = None
    if channels:
        dense_ch = {}
        for cname, values in channels.items():
            full = np.zeros(g.points.shape[0])
            full[:ns] = values
            for decal, index in g.decals:
                if decal.skin_channels:
                    full[index] = (values[decal.tri] * decal.bary).sum(axis=1)
            dense_ch[cname] = full
    return MorphTarget.from_dense(name, g.points, points, g.normals, normals, dense_ch,
                                  tol=_TOL)


def _lid_delta(g: FaceGeometry, side: str, state) -> np.ndarray:
    rig = g.lid_rigs[side]
    out = np.zeros((g.n_skin, 3))
    out[rig.region] = (eyes_mod.lid_positions(rig, state)
                       - eyes_mod.lid_positions(rig, eyes_mod.OPEN))
    return out


def muscle_targets(g: FaceGeometry, ctx: Context, muscles=MUSCLES):
    """(targets, inbetweens, combinations) of every muscle and side.

    Lid closure combines with the other lid muscles through correctives: a muscle acting on
    closed lids is the muscle evaluated on the closed eye (so the closed margins, which
    coincide, move together and the eye stays shut), and the upper lid's raise has nothing
    left to raise. With product activation the corrective is that shape minus the sum of the
    two targets' deltas.
    """
    targets, inbetweens, combinations = [], [], []
    deltas: dict[str, np.ndarray] = {}
    by_name = {m.name: m for m in muscles}
    for m in muscles:
        for side in ("L", "R") if m.sided else ("",):
            name = f"{m.name}_{side}" if side else m.name
            d, ch = evaluate(m, side or "L", ctx)
            if m.lids is not None:
                d = d + _lid_delta(g, side, m.lids)
                if m.lids.close:
                    for w in LID_INBETWEENS:
                        state = eyes_mod.LidState(close=m.lids.close * w)
                        shape = _target(f"{name}@{w:g}", g, _lid_delta(g, side, state))
                        inbetweens.append(InBetween(name, w, shape))
            deltas[name] = d
            channels = {k: v for k, v in ch.items() if np.any(v > _TOL)}
            targets.append(_target(name, g, d, channels))
    for side in "LR":
        close = f"lid_close_{side}"
        shut = ctx.points + deltas[close]
        closed_ctx = replace(ctx, points=shut, normals=g.skin_normals(shut))
        for muscle in ("levator_palpebrae", "orbicularis_oculi_palpebral",
                       "orbicularis_oculi_orbital"):
            m = by_name[muscle]
            other = f"{muscle}_{side}"
            if m.deformer is None:
                wanted = np.zeros_like(shut)      # nothing left to raise
            else:
                wanted, _ = evaluate(replace(m, lids=None), side, closed_ctx)
            shape = _target(f"{close}*{other}", g, wanted - deltas[other])
            combinations.append(Combination(shape.name, (close, other), shape))
    for side in "LR":
        for raiser, lowerer, share in BROW_ANTAGONISTS:
            a, b = f"{raiser}_{side}", f"{lowerer}_{side}"
            d = np.zeros_like(ctx.points)
            d[:, 1] = -share * np.minimum(deltas[b][:, 1], 0.0)
            shape = _target(f"{a}*{b}", g, d)
            combinations.append(Combination(shape.name, (a, b), shape))
    flush = Muscle("blush", None, sided=False, blush=BLUSH)
    pts = to_design(ctx.points)
    amount = np.zeros(len(pts))
    for mirror in (1.0, -1.0):
        q = pts * np.array([mirror, 1.0, 1.0])
        amount = np.maximum(amount, np.clip(sum(b(q) for b in flush.blush), 0.0, 1.0))
    targets.append(_target("blush", g, np.zeros_like(pts), {"blush": amount}))
    return targets, inbetweens, combinations


#: where the skin is the head's alone (y at the back, y under the chin; cm) and the length of
#: the head / neck blend below that (cm)
HEAD_TOP = (-4.8, -8.5)
HEAD_BLEND = 11.0


def _skin_weights(g: FaceGeometry, skeleton: Skeleton) -> Skin:
    n, ns = g.points.shape[0], g.n_skin
    J = {name: i for i, name in enumerate(skeleton.names)}
    idx = np.zeros((n, 4), dtype=np.int64)
    w = np.zeros((n, 4))
    p = g.points[:ns]
    y, z = to_design(p)[:, 1], p[:, 2]   # the boundary follows the sculpt's jaw line

    def s(x):
        x = np.clip(x, 0.0, 1.0)
        return x * x * (3.0 - 2.0 * x)

    # the head / neck blend starts at the base of the skull at the back and under the jaw in
    # front (sloping over 6 cm of depth, so that a nod blends smoothly along the underside of
    # the jaw instead of folding it) and runs HEAD_BLEND cm down the neck: a turn of the head
    # twists the whole upper neck instead of shearing the skin under the jaw line
    front = s((z + 1.0) / 6.0)
    top = HEAD_TOP[0] + (HEAD_TOP[1] - HEAD_TOP[0]) * front
    head = s((y - (top - HEAD_BLEND)) / HEAD_BLEND)
    neck = s((y + 18.5) / 4.0)
    ctx = Context(p, g.normals[:ns], g.skin.side("mouth"), g.mouth, {}).design()
    jaw = mouth_mod.jaw_weights(ctx.points, ctx.mouth_side, ctx.frame)
    idx[:ns] = [J["root"], J["neck"], J["head"], J["jaw"]]
    w[:ns, 0] = (1.0 - head) * (1.0 - neck)
    w[:ns, 1] = (1.0 - head) * neck
    w[:ns, 2] = head * (1.0 - jaw)
    w[:ns, 3] = head * jaw
    vp = g.vertex_part
    for side in "LR":
        idx[vp[f"eye_{side}"], 0] = J[f"eye_{side}"]
        w[vp[f"eye_{side}"], 0] = 1.0
    for part, joint in (("teeth_upper", "head"), ("teeth_lower", "jaw"), ("gums_upper", "head"),
                        ("gums_lower", "jaw"), ("tongue", "jaw"), ("ear_L", "head"),
                        ("ear_R", "head"), ("socket_L", "head"), ("socket_R", "head")):
        idx[vp[part], 0] = J[joint]
        w[vp[part], 0] = 1.0
    for decal, index in g.decals:
        idx[index] = idx[decal.tri[:, 0]]
        w[index] = (w[decal.tri] * decal.bary[:, :, None]).sum(axis=1)
    inner = vp["mouth_interior"]
    wj = s((g.mouth.y_mid - g.points[inner, 1]) / 1.2 + 0.4)
    idx[inner, 0], idx[inner, 1] = J["head"], J["jaw"]
    w[inner, 0], w[inner, 1] = 1.0 - wj, wj
    inverse = np.linalg.inv(skeleton.bind_world())
    return Skin(idx, w, inverse)


def _rig(targets, skeleton: Skeleton):
    from facer.rig import Group, Rig

    morph_names = [t.name for t in targets]
    dofs = [DOF.morph(name) for name in morph_names]
    joint_bindings = {}
    for name, _, _, lim in _JOINTS:
        for a, axis in enumerate(("rx", "ry", "rz")):
            lo, hi = lim[a]
            if lo == hi:
                continue
            dofs.append(DOF(f"{name}.{axis}", 0.0, lo, hi, "joint"))
            joint_bindings[f"{name}.{axis}"] = (name, a)
    for a, axis in enumerate(("tx", "ty", "tz")):    # the whole head moves with the root
        dofs.append(DOF(f"root.{axis}", 0.0, -ROOT_TRAVEL, ROOT_TRAVEL, "joint"))
        joint_bindings[f"root.{axis}"] = ("root", 3 + a)
    groups = []
    # the upper lid follows the gaze: down with the eye (lid_close), up with it (levator)
    for side in "LR":
        groups.append(Group(f"eye_{side}.rx", {f"lid_close_{side}": LID_FOLLOW[0],
                                               f"levator_palpebrae_{side}": LID_FOLLOW[1]}))
    for key in au_mod.all_keys():
        dofs.append(DOF(key, 0.0, 0.0, 1.0, "control"))
        groups.append(Group(key, au_mod.gains_of(key)))
    rig = Rig(DOFSet(dofs), groups=groups, morph_bindings={t: t for t in morph_names},
              joint_bindings=joint_bindings)
    return rig


def _front_nearest(points: np.ndarray, candidates: np.ndarray, x: float, y: float) -> int:
    """The candidate nearest to (x, y) in the front view."""
    d = np.hypot(points[candidates, 0] - x, points[candidates, 1] - y)
    return int(candidates[np.argmin(d)])


def _nearest(points: np.ndarray, candidates: np.ndarray, target) -> int:
    d = np.linalg.norm(points[candidates] - np.asarray(target, float), axis=1)
    return int(candidates[np.argmin(d)])


def _brow_line(ax: np.ndarray) -> np.ndarray:
    """Height of the eyebrow's centre at |x| (cm), as drawn by ``decals.brow_outline``."""
    t = np.clip((ax - 1.15) / 3.85, 0.0, 1.0)
    return brow_centre(t)


def _parts_and_landmarks(g: FaceGeometry):
    ns = g.n_skin
    # landmarks are chosen in the sculpt's design space (its coordinates below)
    p = g.points.copy()
    p[:ns] = to_design(g.points[:ns])
    fr = Context(g.points[:ns], g.normals[:ns], g.skin.side("mouth"), g.mouth, {}).design().frame
    parts = {name: g.parts[name] for name in ("skin", "brows", "eyelashes", "lips", "sclera",
                                              "iris", "pupil", "teeth", "gums",
                                              "tongue", "cornea", "hair", "ears", "socket")}
    parts["mouth"] = np.concatenate([g.parts["mouth"], g.parts["mouth_interior"]])

    front = np.flatnonzero(p[:ns, 2] > 4.0)
    mid = front[np.abs(p[front, 0]) < 0.05]
    lm: dict[str, int] = {}
    up, lo = g.skin.slit_vertices("mouth")
    order = np.argsort(p[up, 0])
    lm["lip_corner_R"], lm["lip_corner_L"] = int(up[order[0]]), int(up[order[-1]])
    lm["mouth_corner_R"], lm["mouth_corner_L"] = lm["lip_corner_R"], lm["lip_corner_L"]
    k = len(up) // 2
    lm["stomion_upper"], lm["stomion_lower"] = int(up[k]), int(lo[k])
    y0 = fr.y_mid
    lm["lip_upper"] = _nearest(p, mid, (0.0, y0 + 0.45, p[up[k], 2] + 0.5))
    lm["lip_lower"] = _nearest(p, mid, (0.0, y0 - 0.55, p[up[k], 2] + 0.6))
    lm["philtrum"] = _nearest(p, mid, (0.0, y0 + 1.35, 9.7))
    lm["nose_tip"] = int(mid[np.argmax(p[mid, 2])])
    low = mid[p[mid, 1] < y0 - 1.6]
    lm["chin"] = int(low[np.argmax(p[low, 2] - 0.2 * np.abs(p[low, 1] - (y0 - 3.0)))])
    # anthropometric landmarks (facer.face.anthropometry): nasion, the deepest point of the
    # bridge between the eyes; subnasale, where the columella meets the upper lip (deepest
    # under the chord from the nose tip to the upper lip); menton, the chin's lowest point
    bridge = mid[(p[mid, 1] > 0.0) & (p[mid, 1] < 3.0)]
    lm["nasion"] = int(bridge[np.argmin(p[bridge, 2])])
    tip, lab = p[lm["nose_tip"]], p[lm["lip_upper"]]
    between = mid[(p[mid, 1] < tip[1]) & (p[mid, 1] > lab[1])]
    chord = np.array([0.0, lab[2] - tip[2], -(lab[1] - tip[1])])
    chord /= np.linalg.norm(chord)
    lm["subnasale"] = int(between[np.argmin((p[between] - tip) @ chord)])
    under = mid[(p[mid, 2] > p[lm["chin"], 2] - 2.0) & (p[mid, 1] < p[lm["chin"], 1])]
    lm["menton"] = int(under[np.argmin(p[under, 1])])
    for s, sx in (("L", 1.0), ("R", -1.0)):
        side_front = front[p[front, 0] * sx > 0]
        u, l = g.skin.slit_vertices(f"eye_{s}")
        ends = u[[0, -1]]
        inner, outer = (ends if abs(p[ends[0], 0]) < abs(p[ends[1], 0]) else ends[::-1])
        lm[f"eye_inner_{s}"], lm[f"eye_outer_{s}"] = int(inner), int(outer)
        lm[f"lid_upper_{s}"], lm[f"lid_lower_{s}"] = int(u[len(u) // 2]), int(l[len(l) // 2])
        eye_v = g.vertex_part[f"eye_{s}"]
        lm[f"eye_{s}"] = int(eye_v[np.argmax(p[eye_v, 2])])
        for tag, x in (("inner", 1.45), ("mid", 3.0), ("outer", 4.6)):
            lm[f"brow_{tag}_{s}"] = _front_nearest(p, side_front, sx * x,
                                                   float(_brow_line(np.array([x]))[0]))
        lm[f"brow_{s}"] = lm[f"brow_mid_{s}"]
        ala = side_front[(np.abs(p[side_front, 1] + 3.55) < 0.4)
                         & (np.abs(p[side_front, 0]) < 1.9) & (p[side_front, 2] > 8.3)]
        lm[f"nose_wing_{s}"] = int(ala[np.argmax(np.abs(p[ala, 0]))])
        lm[f"cheekbone_{s}"] = _front_nearest(p, side_front, sx * 4.4, -0.9)
        # the apple of the cheek (malar fat) and the infraorbital triangle beside the nose
        lm[f"cheek_{s}"] = _front_nearest(p, side_front, sx * 3.4, -2.5)
        lm[f"infraorbital_{s}"] = _front_nearest(p, side_front, sx * 2.3, -1.6)
        lm[f"jaw_angle_{s}"] = _nearest(p, np.arange(ns), (sx * 5.7, -7.6, -0.6))
        # zygion: the most lateral point of the cheekbone's arch, at the level of the orbit's
        # floor and in front of the temple and the ear (z > 1.5: 3 cm before the ear's centre)
        arch = np.flatnonzero((p[:ns, 0] * sx > 0) & (p[:ns, 1] > -1.5) & (p[:ns, 1] < -0.2)
                              & (p[:ns, 2] > 1.5))
        lm[f"zygion_{s}"] = int(arch[np.argmax(np.abs(p[arch, 0]))])
    return parts, lm


def build_face(resolution: int, name: str = "builtin") -> Character:
    """Build the face at ``resolution`` (approximate skin vertex count). See the module docs."""
    g = assemble(resolution)
    ns = g.n_skin
    ctx = Context(g.points[:ns], g.normals[:ns], g.skin.side("mouth"), g.mouth,
                  {"L": g.skin.side("eye_L"), "R": g.skin.side("eye_R")})
    targets, inbetweens, combinations = muscle_targets(g, ctx)
    n = g.points.shape[0]
    morphs = MorphSet(g.points, g.normals, targets,
                      base_channels={"wrinkle": np.zeros(n), "blush": np.zeros(n)},
                      inbetweens=inbetweens, combinations=combinations)
    skeleton = _skeleton()
    skin = _skin_weights(g, skeleton)
    rig = _rig(targets, skeleton)
    parts, landmarks = _parts_and_landmarks(g)
    mesh = Mesh(g.points, g.normals, g.triangles, g.uv, parts=parts)
    from facer.facs import AUMap

    au_map = AUMap(au_mod.AU_TABLE, name=au_mod.NAME, description=au_mod.DESCRIPTION)
    face = Character(name, mesh, morphs, skeleton, skin, rig, au_map, landmarks)
    _GEOMETRY[face] = g
    return face


def geometry_of(face: Character) -> FaceGeometry:
    """The :class:`~facer.face.assembly.FaceGeometry` a built-in face was built from."""
    try:
        return _GEOMETRY[face]
    except KeyError:
        raise ValueError(f"{face!r} was not built by facer.face.build_face") from None


def eye_slit_vertices(face: Character, side: str) -> tuple[np.ndarray, np.ndarray]:
    """(upper, lower) vertex indices of one eye's lid margins, corner to corner (the lid
    lines); the corners are shared."""
    return geometry_of(face).skin.slit_vertices(f"eye_{side}")


def part_vertices(face: Character, name: str) -> np.ndarray:
    """Vertex indices of a component: "eye_L", "eye_R" (eyeball and cornea), "socket_L",
    "socket_R", "ear_L", "ear_R",
    "teeth_upper", "teeth_lower", "gums_upper", "gums_lower", "tongue", "mouth_interior",
    "brows", "lips", "hair"."""
    return geometry_of(face).vertex_part[name]
