"""The built-in face's proportions, its eyes at rest, and the reach of its AUs by region.

Proportions are adult anthropometric norms (facer.face.anthropometry cites the tables);
reach is in units of E, the distance between the eyeball centres, as measured on scanned
heads through the same presets (the smile lifts the cheek and pulls the corners back, AU9 and
AU10 lift the whole upper lip and the alae, AU6 leaves the brows, AU2 the lids).
"""

from __future__ import annotations

import numpy as np
import pytest

from facer.face import anthropometry
from facer.face.build import eye_slit_vertices, part_vertices
from facer.face.sculpt import EYE_CENTRES

from face_helpers import part_ids, tooth_clearances

E = float(np.linalg.norm(EYE_CENTRES[0] - EYE_CENTRES[1]))

#: Landmarks are skin vertices: at the shared 4 000-vertex face the grid (about 3 mm apart)
#: quantises widths like the nose's by more than their norms' spread, so the norms are
#: measured at 12 000 vertices (every resolution above gives the same within a millimetre).
PROPORTION_RESOLUTION = 12_000


@pytest.fixture(scope="module")
def fine_face():
    from facer.face import builtin_face

    return builtin_face(PROPORTION_RESOLUTION)


@pytest.fixture(scope="module")
def measures(fine_face):
    return anthropometry.measure(fine_face)


@pytest.mark.parametrize("name", sorted(anthropometry.NORMS))
def test_the_face_meets_adult_norms(measures, name):
    lo, hi = anthropometry.NORMS[name]
    assert lo <= measures[name] <= hi, f"{name} = {measures[name]:.3f}, norm {lo}..{hi}"


def test_the_lower_face_is_as_long_as_a_scanned_heads(fine_face):
    # a scan: mouth 1.12 E and chin 1.56 E below the eyes (the face was 1.22 E and 1.70 E)
    h = anthropometry.eye_units(fine_face)
    assert 1.04 < h["mouth"] < 1.15
    assert 1.48 < h["chin"] < 1.62
    assert h["menton"] > h["chin"] + 0.1


def _iris(face, points, side):
    """(x, y) of the iris' outline in the front view: (k, 2)."""
    iris_v = np.unique(face.mesh.triangles[face.mesh.parts["iris"]])
    iris_v = np.intersect1d(iris_v, part_vertices(face, f"eye_{side}"))
    return points[iris_v, :2]


@pytest.mark.parametrize("side", "LR")
def test_at_rest_the_lids_cover_the_top_of_the_iris_and_meet_its_lower_edge(face, rest, side):
    """The upper lid covers the top 1.5-2.6 mm of the iris, with no sclera above it; the lower
    lid's margin lies within 0.8 mm of the iris' lower edge."""
    iris = _iris(face, rest, side)
    cx = 0.5 * (iris[:, 0].min() + iris[:, 0].max())
    top, bottom = iris[:, 1].max(), iris[:, 1].min()
    upper, lower = eye_slit_vertices(face, side)
    ou, ol = np.argsort(rest[upper, 0]), np.argsort(rest[lower, 0])
    up_y = np.interp(cx, rest[upper[ou], 0], rest[upper[ou], 1])
    lo_y = np.interp(cx, rest[lower[ol], 0], rest[lower[ol], 1])
    assert 0.15 < top - up_y < 0.26, f"upper lid covers {10 * (top - up_y):.1f} mm"
    assert abs(lo_y - bottom) < 0.08, f"lower lid {10 * (lo_y - bottom):+.1f} mm from the iris"
    # over the middle of the iris (where a lid covering 2 mm of a 12 mm iris crosses it,
    # 0.75 of its radius from the centre) the upper margin stays below the iris' outline:
    # no sclera shows above the iris
    r = 0.5 * (iris[:, 0].max() - iris[:, 0].min())
    xs = cx + np.linspace(-0.6 * r, 0.6 * r, 15)
    outline = 0.5 * (top + bottom) + np.sqrt(np.maximum(r * r - (xs - cx) ** 2, 0.0))
    margin = np.interp(xs, rest[upper[ou], 0], rest[upper[ou], 1])
    assert (margin < outline).all()


def test_the_eyes_fixate_a_point_in_front_of_the_face(face, rest):
    """The pupils' axes converge on the midline about 60 cm ahead (the front camera), not at
    infinity (a parallel gaze reads as a stare past the viewer)."""
    from facer.face.eyes import EYES

    axes = []
    for eye in EYES:
        v = part_vertices(face, f"eye_{eye.side}")
        pupil = np.unique(face.mesh.triangles[face.mesh.parts["pupil"]])
        pupil = np.intersect1d(pupil, v)
        g = rest[pupil].mean(axis=0) - eye.centre
        axes.append(g / np.linalg.norm(g))
    # where each axis crosses the midline (x = 0)
    for eye, g in zip(EYES, axes):
        t = -eye.centre[0] / g[0]
        meet = eye.centre + t * g
        assert 40.0 < meet[2] < 90.0 and abs(meet[1] - eye.centre[1]) < 1.5


# ------------------------------------------------------------------------------------------
# reach of the AUs by region (units of E)


def _d(face, rest, au_frame, code):
    return (au_frame(code).points[0].astype(np.float64) - rest) / E


def _gap(face, p, side="L"):
    upper, lower = eye_slit_vertices(face, side)
    return float(np.abs(p[upper, 1] - p[lower, 1]).max())


def test_au12_lifts_the_cheek_and_pulls_the_corners_back(face, rest, au_frame):
    lm = face.landmarks
    d = _d(face, rest, au_frame, "12")
    for side, sign in (("L", 1.0), ("R", -1.0)):
        corner = d[lm[f"lip_corner_{side}"]]
        assert corner[1] > 0.1 and sign * corner[0] > 0.05
        assert corner[2] < -0.06                        # back along the teeth (was -0.02)
        cheek = d[lm[f"cheek_{side}"]]
        assert cheek[1] > 0.05                          # the apple of the cheek rises
        assert d[lm[f"nose_wing_{side}"], 1] > 0.02     # and the skin beside the nose
    # the smile moves the whole lower mid-face, not the corners alone
    skin = face.mesh.part_vertices("skin")
    moving = skin[np.linalg.norm(d[skin], axis=1) > 0.03]
    assert np.ptp(rest[moving, 1]) > 0.75 * E


def test_au6_narrows_the_eye_from_below_and_leaves_the_brows(face, rest, au_frame):
    lm = face.landmarks
    p = au_frame("6").points[0].astype(np.float64)
    d = (p - rest) / E
    assert (_gap(face, p) - _gap(face, rest)) / E < -0.03
    for side in "LR":
        assert d[lm[f"lid_lower_{side}"], 1] > 0.025
        assert d[lm[f"cheekbone_{side}"], 1] > 0.05
        for tag in ("inner", "mid", "outer"):
            assert np.linalg.norm(d[lm[f"brow_{tag}_{side}"]]) < 0.01, tag


@pytest.mark.parametrize("code", ["9", "10"])
def test_au9_and_au10_lift_the_whole_upper_lip_and_the_alae(face, rest, au_frame, code):
    lm = face.landmarks
    d = _d(face, rest, au_frame, code)
    assert d[lm["lip_upper"], 1] > 0.07                 # a scan: 0.13 E (was 0.04-0.07 E)
    for side in "LR":
        assert d[lm[f"nose_wing_{side}"], 1] > 0.08
    assert d[lm["lip_lower"], 1] < 0.03                 # the lower lip stays


def test_au2_lifts_the_outer_brow_without_opening_the_lids(face, rest, au_frame):
    lm = face.landmarks
    p = au_frame("2").points[0].astype(np.float64)
    d = (p - rest) / E
    assert d[lm["brow_outer_L"], 1] > 0.12
    # a scan: 0.005 E (was 0.09 E)
    assert abs(_gap(face, p) - _gap(face, rest)) / E < 0.01
    assert abs(d[lm["lid_upper_L"], 1]) < 0.01


def test_au4_moves_the_whole_brow_down_in_and_forward(face, rest, au_frame):
    lm = face.landmarks
    d = _d(face, rest, au_frame, "4")
    for side, sign in (("L", 1.0), ("R", -1.0)):
        for tag in ("inner", "mid", "outer"):
            v = d[lm[f"brow_{tag}_{side}"]]
            assert v[1] < -0.02 and sign * v[0] < 0.0 and v[2] > 0.0, (side, tag, v)
        # the inner brow drops about 0.07 E (a scan's; it was 0.16 E)
        assert -0.11 < d[lm[f"brow_inner_{side}"], 1] < -0.04


def test_both_eyes_have_the_same_canthal_tilt(face, rest):
    """The outer canthus sits 1-4 mm above the inner on both sides (the right eye's fissure was
    once parameterised from its outer corner, tilting it the other way)."""
    lm = face.landmarks
    tilts = [rest[lm[f"eye_outer_{s}"], 1] - rest[lm[f"eye_inner_{s}"], 1] for s in "LR"]
    for t in tilts:
        assert 0.1 < t < 0.4
    assert abs(tilts[0] - tilts[1]) < 0.02
    upper_l, lower_l = eye_slit_vertices(face, "L")
    upper_r, lower_r = eye_slit_vertices(face, "R")
    # and the same fissure: the mirrored margins match
    for a, b in ((upper_l, upper_r), (lower_l, lower_r)):
        pa, pb = rest[a], rest[b] * np.array([-1.0, 1.0, 1.0])
        oa, ob = np.argsort(pa[:, 0]), np.argsort(pb[:, 0])
        assert np.abs(pa[oa] - pb[ob]).max() < 0.01


def test_the_design_map_is_smooth_monotone_and_inverted_exactly():
    """sculpt.to_design places the lower face's features: identity above the nose and down
    the neck, monotone in between (no fold of the skin), inverted by from_design."""
    from facer.face import sculpt

    rng = np.random.default_rng(3)
    p = rng.uniform([-8.0, -22.0, -10.0], [8.0, 14.0, 12.0], (20000, 3))
    q = sculpt.to_design(p)
    np.testing.assert_allclose(sculpt.from_design(q), p, atol=1e-9)
    outside = (p[:, 1] >= 0.0) | (p[:, 1] <= -14.8)
    np.testing.assert_array_equal(q[outside], p[outside])
    # monotone: heights keep their order on every vertical line, widths on every row
    ys = np.linspace(-16.0, 1.0, 800)
    for x in (0.0, 1.5, 2.6, 4.0):
        line = sculpt.to_design(np.stack([np.full_like(ys, x), ys, np.zeros_like(ys)], 1))
        assert (np.diff(line[:, 1]) > 0.0).all()
    xs = np.linspace(0.0, 8.0, 800)
    for y in (-4.5, -5.85, -7.0):
        row = sculpt.to_design(np.stack([xs, np.full_like(xs, y), np.zeros_like(xs)], 1))
        assert (np.diff(row[:, 0]) > 0.0).all()
    # the stretch bound the field is divided by stays modest (sphere tracing stays exact)
    assert 1.0 <= sculpt.design_jacobian(p).min() and sculpt.design_jacobian(p).max() < 1.6


@pytest.mark.parametrize("code", ["12", "6+12", "12+25", "20"])
def test_corners_pulled_back_stay_out_of_the_teeth(face, au_frame, code):
    """A smile or a stretch pulls the lips back along the dental arch, never into a tooth
    (superellipsoid |q / r|^3.2 summed < 1 inside)."""
    from facer.face.build import geometry_of

    g = geometry_of(face)
    p_all = au_frame(code).points[0].astype(np.float64)
    lining = next(index for decal, index in g.decals if decal.part == "mouth")
    p = p_all[np.concatenate([face.mesh.part_vertices("skin"), lining])]
    for x, clearance in tooth_clearances(g.mouth, p):
        assert clearance > 1.0, f"{code}: skin inside the tooth at x={x:.2f}"


# ------------------------------------------------------------------------------------------
# what reads as an expression at rest and in a smile


def test_at_rest_the_mouth_corners_are_level_with_the_middle_of_the_slit(face, rest):
    """Corners lower than the middle of the slit read as a frown (they were 0.8 mm below):
    at rest they sit level, within a millimetre above it."""
    lm = face.landmarks
    mid = 0.5 * (rest[lm["stomion_upper"], 1] + rest[lm["stomion_lower"], 1])
    for side in "LR":
        assert 0.0 <= rest[lm[f"lip_corner_{side}"], 1] - mid < 0.1


def test_at_rest_the_brow_rises_from_its_head_to_its_tail(face, rest):
    """A brow whose head sits above its tail is the oblique brow of sadness (it was 0.2 cm
    above it): at rest the head is lowest, the arch peaks further out and the tail ends above
    the head. Measured on the brow decal's outline (the mean height of each tenth of its
    length), both sides."""
    brows = np.unique(face.mesh.triangles[face.mesh.parts["brows"]])
    for sign in (1.0, -1.0):
        v = brows[sign * rest[brows, 0] > 0.0]
        x, y = np.abs(rest[v, 0]), rest[v, 1]
        edges = np.linspace(x.min(), x.max(), 11)
        band = np.array([y[(x >= a) & (x <= b)].mean() for a, b in zip(edges[:-1], edges[1:])])
        head, tail, peak = band[0], band[-1], int(np.argmax(band))
        assert head < tail and head < band.max() - 0.2
        assert 3 <= peak <= 7


def test_the_smile_lifts_and_widens_the_mouth(face, rest, au_frame):
    """At the closed smile's intensity (12D) the corners rise more than 0.12 E and the
    mouth widens by more than 0.13 E (they rose 0.114 E and widened 0.118 E, and the smile
    read as a smirk); AU6 narrows the eye from below by more than 0.06 E (it was 0.052 E)."""
    lm = face.landmarks
    p = au_frame("6C+12D").points[0].astype(np.float64)
    d = (p - rest) / E
    for side in "LR":
        assert d[lm[f"lip_corner_{side}"], 1] > 0.12
    width = lambda q: q[lm["lip_corner_L"], 0] - q[lm["lip_corner_R"], 0]  # noqa: E731
    assert (width(p) - width(rest)) / E > 0.13
    assert (_gap(face, au_frame("6").points[0].astype(np.float64)) - _gap(face, rest)) / E < -0.06


def test_the_happiness_preset_smiles_with_the_upper_teeth_showing(face, rest, au_frame):
    """The happiness preset is the open Duchenne smile (6+12+25 with the jaw let down a
    little): the lips part in the middle by more than 0.8 cm and the upper incisors' tips come
    down more than 3 mm below the upper lip's edge, with the corners higher than at rest; its
    closed_smile variant keeps the lips together. (With the closed smile a photo-trained
    expression classifier read 2 of 8 faces as happy, with the open one 5.)"""
    from facer.emotion import load_presets

    lm = face.landmarks
    preset = load_presets()["happiness"]
    upper = part_vertices(face, "teeth_upper")
    incisors = upper[np.abs(rest[upper, 0]) < 0.5]
    for code, parted in ((preset.code, True), (preset.variant("closed_smile").code, False)):
        p = au_frame(code).points[0].astype(np.float64)
        gap = p[lm["stomion_upper"], 1] - p[lm["stomion_lower"], 1]
        shown = p[lm["stomion_upper"], 1] - p[incisors, 1].min()
        if parted:
            assert gap > 0.8 and shown > 0.3, (gap, shown)
        else:
            assert gap < 0.05, gap
        for side in "LR":
            assert p[lm[f"lip_corner_{side}"], 1] > rest[lm[f"lip_corner_{side}"], 1] + 0.5


@pytest.mark.parametrize("code", ["26C", "26E"])
def test_a_jaw_drop_keeps_the_lower_lip_over_the_lower_incisors(face, rest, au_frame, code):
    """AU26 drops the jaw with the lips relaxed: the lower lip's top stays more than 1.5 mm above
    the lower incisors' tips in the middle (on the jaw alone the lip, further from the pivot,
    fell to the tips at 26C and below them at 26E: the bared lower teeth of fear), while the
    lips part by more than 0.8 cm."""
    lm = face.landmarks
    p = au_frame(code).points[0].astype(np.float64)
    teeth = part_vertices(face, "teeth_lower")
    incisors = teeth[np.abs(p[teeth, 0]) < 0.5]
    assert p[lm["stomion_lower"], 1] - p[incisors, 1].max() > 0.15
    assert p[lm["stomion_upper"], 1] - p[lm["stomion_lower"], 1] > 0.8


@pytest.mark.render
@pytest.mark.parametrize("code", ["26D", "26E"])
def test_a_jaw_drop_hides_the_lower_teeth_beside_the_middle(face, au_frame, code):
    """With the lips relaxed the lower lip rides up over the lower teeth across the mouth, not
    only over the incisors: from the front (256x256, part ids) the teeth in the lower half and
    outer thirds of the opening are under 10 % of its pixels (7-9 %; with the lip lifted in the
    middle alone the canines and premolars stood above it at both corners, 15 %, the bared
    teeth of fear)."""
    from facer.render.masks import PART_IDS

    ids = part_ids(face, au_frame(code))
    opening = np.isin(ids, [PART_IDS[k] for k in ("teeth", "tongue", "mouth", "gums")])
    rows, cols = np.nonzero(opening)
    x0, x1, middle = cols.min(), cols.max(), 0.5 * (rows.min() + rows.max())
    r, c = np.indices(ids.shape)
    outer = (c < x0 + 0.3 * (x1 - x0)) | (c > x1 - 0.3 * (x1 - x0))
    lower_side_teeth = int(((ids == PART_IDS["teeth"]) & outer & (r > middle)).sum())
    assert opening.sum() > 500, f"{code}: the mouth opens {opening.sum()} pixels"
    assert lower_side_teeth < 0.1 * opening.sum(), (code, lower_side_teeth, opening.sum())


def test_both_lips_show_their_red(fine_face):
    """From the front the red of each lip is a band of about a lip's height, not a line: the
    upper vermilion (labrale superius to stomion) 0.6 .. 0.9 cm and the lower a little more
    (Farkas et al., "Anthropometric proportions in the upper lip-lower lip-chin area of the
    lower face in young white adults", Am. J. Orthod. 86 (1984): more vermilion on the lower
    lip than on the upper), under 1.1 cm. Measured at the midline on the lips' red; the upper
    red was 0.48 cm and faced down, a dark line over the lower lip."""
    p = fine_face.mesh.points.astype(np.float64)
    red = p[part_vertices(fine_face, "lips")]
    mid = red[np.abs(red[:, 0]) < 0.2]
    sto = p[fine_face.landmarks["stomion_upper"], 1]
    upper, lower = mid[:, 1].max() - sto, sto - mid[:, 1].min()
    assert 0.6 < upper < 0.9, f"upper vermilion {upper:.2f} cm"
    assert upper < lower < 1.1, f"lower vermilion {lower:.2f} cm (upper {upper:.2f})"


@pytest.mark.render
@pytest.mark.parametrize("code, most", [("23E", 0.5), ("24E", 0.6), ("28E", 0.6)])
def test_tightened_pressed_and_sucked_lips_thin_their_red(face, au_frame, code, most):
    """The lip tightener, presser and suck narrow the red of the lips as seen from the front
    (the red's pixels of a 256x256 front view, part ids): at E to under half of the rest's
    (AU23; 43 % here) or under 60 % (AU24, AU28; 54 %). With the taller lips and the old pull
    toward the slit they kept 70-82 %, and anger's pressed mouth read as a neutral one."""
    from facer.render.masks import PART_IDS

    def red(frame):
        return int((part_ids(face, frame) == PART_IDS["lips"]).sum())

    rest, pressed = red(face.evaluate(None)), red(au_frame(code))
    assert pressed < most * rest, f"{code}: {pressed} of the rest's {rest} red pixels"
