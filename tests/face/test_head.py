"""The head around the face: cranium, ears, neck, scalp hair, brows, corneas."""

from __future__ import annotations

import numpy as np
import pytest

from facer.face import ears as ears_mod
from facer.face import eyes as eyes_mod
from facer.face import geometry as geo
from facer.face import hair as hair_mod
from facer.face.build import geometry_of
from facer.face.sculpt import EYE_RADIUS, LID_RADIUS, head_field


def _skin(face):
    g = geometry_of(face)
    return g, face.mesh.points[: g.n_skin]


def test_the_cranium_has_human_proportions(face):
    """Glabella to opisthocranion 18.5-21 cm, breadth 14.5-16 cm (cephalic index 75-85: a
    human braincase, not an egg), the breadth greatest above the ears (parietal), not at the
    cheeks, and the back of the head curving in above the nape (the occiput)."""
    g, s = _skin(face)
    mid = np.abs(s[:, 0]) < 0.35
    glabella = s[mid & (np.abs(s[:, 1] - 2.8) < 0.5), 2].max()
    back = s[mid & (s[:, 1] > -2.0), 2].min()
    length = glabella - back
    assert 18.5 < length < 21.0, length

    def breadth(y0, y1):
        band = (s[:, 1] > y0) & (s[:, 1] < y1) & (s[:, 2] < 2.0)
        return 2.0 * np.abs(s[band, 0]).max()

    top = breadth(4.0, 8.0)
    assert 14.5 < top < 16.0, top
    assert 75.0 < 100.0 * top / length < 85.0
    assert top > breadth(-3.0, 0.0) + 0.5  # widest above the ears, not at the cheeks
    # the occiput: the back bulges out behind the nape (at the ears' height the head reaches
    # at least 2 cm further back than at the hairline of the nape)
    back_at = {y: s[mid & (np.abs(s[:, 1] - y) < 0.4), 2].min() for y in (2.5, -5.5)}
    assert back_at[2.5] < back_at[-5.5] - 2.0, back_at


def test_the_ears_sit_where_ears_sit(face):
    """Top about at brow level, lobe about at the nose's base, behind the jaw joint, 5.5-7 cm
    long, protruding 1.2-2.5 cm from the side of the head; the two are mirror images."""
    g = geometry_of(face)
    p = face.mesh.points
    lm = face.landmarks
    left, right = p[g.vertex_part["ear_L"]], p[g.vertex_part["ear_R"]]
    np.testing.assert_allclose(left * [-1, 1, 1], right, atol=1e-9)
    outside = left[head_field(left) > 0.05]  # the visible ear (its root is inside the head)
    brow = p[lm["brow_mid_L"], 1]
    nose_base = p[lm["nose_wing_L"], 1]
    assert abs(outside[:, 1].max() - brow) < 1.0, (outside[:, 1].max(), brow)
    assert abs(outside[:, 1].min() - nose_base) < 1.0, (outside[:, 1].min(), nose_base)
    length = outside[:, 1].max() - outside[:, 1].min()
    assert 5.5 < length < 7.0, length
    jaw_joint = face.skeleton.bind_world()[face.skeleton.names.index("jaw")][:3, 3]
    assert outside[:, 2].max() < jaw_joint[2] + 0.2
    # protrusion: the helix's distance from the skull side at the same height and depth
    far = outside[np.argmax(outside[:, 0])]
    side = geo.raycast(np.array([0.0, far[1], far[2]]), np.array([[1.0, 0.0, 0.0]]), head_field)
    assert 1.2 < far[0] - side[0] < 2.5, far[0] - side[0]


def test_the_ear_has_its_folds():
    """The relief of the lateral side: the helix's rim and the antihelix stand above the
    scapha between them, the concha is the deepest hollow and the tragus stands in front."""
    def h(u, v, d):
        return float(ears_mod.lateral_height(np.array([[u, v]]), np.array([d]))[0])

    back = ears_mod._outline(np.array([np.pi]))[0]        # the back of the rim
    rim = h(back[0], back[1], 0.0)
    scapha = h(back[0] + 0.62, back[1], 0.62)
    antihelix = h(-0.98, -0.15, 0.6)
    concha = h(0.2, -0.45, 1.2)
    tragus = h(0.88, -0.35, 0.2)
    assert rim > scapha + 0.1 and antihelix > concha + 0.3
    assert concha < 0.25 and tragus > concha + 0.3   # the concha: just over the head
    assert ears_mod.LENGTH == pytest.approx(6.2) and 2.8 < ears_mod.WIDTH < 3.6


def test_the_hair_covers_the_scalp_down_to_its_hairline(face):
    """The crown and the back of the head are covered; the hairline runs 4.5-6 cm above the
    brows at the forehead, over the ears, and down to the nape; no hair on the face."""
    g, s = _skin(face)
    p = face.mesh.points
    hair = p[face.mesh.part_vertices("hair")]
    lm = face.landmarks
    top = s[np.argmax(s[:, 1])]
    # (within the hair's thickness and a row of its grid)
    assert np.linalg.norm(hair - top, axis=1).min() < 1.3
    front = hair[(np.abs(hair[:, 0]) < 0.5) & (hair[:, 2] > 0.0)]
    brow = p[lm["brow_mid_L"], 1]
    assert 4.5 < front[:, 1].min() - brow < 6.0
    nape = hair[(np.abs(hair[:, 0]) < 0.5) & (hair[:, 2] < 0.0)]
    assert nape[:, 1].min() < -4.0   # down to the nape, below the ears' lobes
    ear = p[g.vertex_part["ear_L"]]
    over_ear = hair[(hair[:, 0] > 4.0) & (hair[:, 2] < ear[:, 2].max())
                    & (hair[:, 2] > ear[:, 2].min())]
    assert over_ear[:, 1].min() > ear[:, 1].max() - 0.5   # the hair clears the ear
    # nothing on the face: in front of the ears, hair only above the brows (the sideburn)
    face_side = hair[hair[:, 2] > 3.0]
    assert face_side[:, 1].min() > brow


def test_the_nape_hairline_is_broad(face):
    """Seen from behind, the hair ends in a broad curve across the nape, not a point: halfway
    round from behind the ear to the middle (135-155 degrees of azimuth) it comes down to
    within 2 cm of its lowest point at the middle."""
    from facer.face.sculpt import RAY_ORIGIN

    hair = face.mesh.points[face.mesh.part_vertices("hair")]
    q = hair - np.asarray(RAY_ORIGIN)
    phi = np.abs(np.degrees(np.arctan2(q[:, 0], q[:, 2])))
    middle = hair[phi >= 170, 1].min()
    for lo, hi in ((135, 145), (145, 155)):
        assert hair[(phi >= lo) & (phi < hi), 1].min() < middle + 2.0, (lo, hi)


def test_the_hair_is_a_shell_over_the_skin(face):
    """Every hair vertex stands over the sculpted skin (not under it by more than the chords
    of the coarse test grid's scalp triangles), its full thickness 4-9 mm over the crown,
    tapering to the skin at the hairline."""
    g = geometry_of(face)
    hair = [d for d, _ in g.decals if d.part == "hair"][0]
    p = face.mesh.points[face.mesh.part_vertices("hair")]
    assert head_field(p).min() > -0.05
    lift = np.asarray(hair.lift)
    assert 0.4 < lift.max() < 0.9 and lift.min() <= hair_mod.H0 + 1e-9


def test_the_brows_have_volume(face):
    """Brows are tufts, not paint: 1-3 mm over the skin along their middle, thin at their
    edges, and shaded by their own normals."""
    g = geometry_of(face)
    brows = [d for d, _ in g.decals if d.part == "brows"]
    assert len(brows) == 2
    for d in brows:
        lift = np.asarray(d.lift)
        assert d.shell and 0.1 < lift.max() < 0.3 and lift.min() < 0.04


@pytest.mark.parametrize("part", ["hair", "ears", "cornea", "brows"])
def test_new_parts_are_wound_like_their_normals(face, part):
    p, n = face.mesh.points, face.mesh.normals
    t = face.mesh.triangles[face.mesh.parts[part]]
    fn = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    agree = np.einsum("ij,ij->i", fn, n[t].mean(axis=1)) > 0
    assert agree.mean() > 0.999, f"{part}: {np.count_nonzero(~agree)} of {len(t)} reversed"


def test_the_cornea_stands_over_the_iris_and_under_the_lids(face):
    """The cornea's apex is 0.5-2 mm in front of the eyeball and inside the lids' sphere (so
    the lids close over it); it turns with the eye."""
    g = geometry_of(face)
    p = face.mesh.points
    cornea = np.unique(face.mesh.triangles[face.mesh.parts["cornea"]])
    for eye in eyes_mod.EYES:
        mine = cornea[np.isin(cornea, g.vertex_part[f"eye_{eye.side}"])]
        r = np.linalg.norm(p[mine] - eye.centre, axis=1)
        assert 0.05 < r.max() - EYE_RADIUS < 0.2 and r.max() < LID_RADIUS
    look = face.evaluate({"eye_L.ry": 0.5}).points[0]
    mine = cornea[np.isin(cornea, g.vertex_part["eye_L"])]
    apex = mine[np.argmax(p[mine, 2])]
    assert look[apex, 0] - p[apex, 0] > 0.4   # the gaze turned to the left, the cornea with it


def _against_rig_normals(face, pose, region):
    """Skin triangles in ``region`` (a mask over skin triangles) whose winding turns against
    the rig's blended normals in ``pose`` (folded over), and the least area ratio."""
    g = geometry_of(face)
    tri = g.skin.triangles
    rest = face.evaluate(None).points[0].astype(np.float64)
    fr = face.evaluate(pose)
    p, vn = fr.points[0].astype(np.float64), fr.normals[0].astype(np.float64)

    def cross(q):
        return np.cross(q[tri[:, 1]] - q[tri[:, 0]], q[tri[:, 2]] - q[tri[:, 0]])

    fn = cross(p)
    against = np.einsum("ij,ij->i", fn, vn[tri].sum(axis=1)) <= 0.0
    ratio = np.linalg.norm(fn, axis=1) / np.linalg.norm(cross(rest), axis=1)
    return int(against[region].sum()), float(ratio[region].min())


@pytest.mark.parametrize("pose", [{"head.ry": 0.9}, {"head.ry": -0.9},
                                  {"head.ry": 0.45, "neck.ry": 0.45},
                                  {"head.ry": 0.9, "neck.ry": 0.9},
                                  {"head.ry": 0.9, "head.rx": -0.3}])
def test_a_head_turn_twists_the_neck_without_folding_it(face, rest, pose):
    """Turning the head 0.9 rad (its limit; alone, shared with the neck, or on top of a full
    neck turn) folds no triangle of the neck or under the jaw, and crushes none to under 5 %
    of its area."""
    tri = geometry_of(face).skin.triangles
    c = rest[tri].mean(axis=1)
    neck = (c[:, 1] < -5.0) & (c[:, 1] > -21.0)
    folded, least = _against_rig_normals(face, pose, neck)
    assert folded == 0, f"{pose}: {folded} triangles fold"
    assert least > 0.05, f"{pose}: a triangle keeps {least:.3f} of its area"


def test_the_ears_and_hair_ride_on_the_head(face):
    """Ears follow the head joint rigidly; the hair stays on the skin through a head turn."""
    g = geometry_of(face)
    pose = {"head.ry": 0.9}
    p0 = face.mesh.points
    p1 = face.evaluate(pose).points[0].astype(np.float64)
    head = face.skeleton.names.index("head")
    w = face.skin.weights
    for side in "LR":
        v = g.vertex_part[f"ear_{side}"]
        assert (face.skin.joint_indices[v, 0] == head).all() and np.allclose(w[v, 0], 1.0)
        d0 = np.linalg.norm(p0[v[:, None]] - p0[v[None, :50]], axis=2)
        d1 = np.linalg.norm(p1[v[:, None]] - p1[v[None, :50]], axis=2)
        assert np.abs(d0 - d1).max() < 1e-3
    hair = face.mesh.part_vertices("hair")
    assert np.abs(p1[hair] - p0[hair]).max() > 1.0   # it moved, with the skin under it
