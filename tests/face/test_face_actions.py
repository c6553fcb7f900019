"""Geometric facts of the built-in face's action units (issue: the built-in face)."""

from __future__ import annotations

import numpy as np
import pytest

from facer.face import au as au_mod
from facer.face.sculpt import EYE_CENTRES, EYE_RADIUS

REQUIRED = [1, 2, 4, 5, 6, 7, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 20, 22, 23, 24, 25, 26, 27,
            28, 43, 45, 46, 51, 52, 53, 54, 55, 56, 57, 58, 61, 62, 63, 64]
BILATERAL = [1, 2, 4, 5, 6, 7, 9, 10, 11, 12, 13, 14, 15, 16, 20, 43, 46]


def moved(frame, rest):
    return frame.points[0].astype(np.float64) - rest


def test_every_required_au_is_mapped(face):
    for n in REQUIRED:
        assert face.au_map.gains(f"AU{n}", missing="none"), f"AU{n} has no gains"
    for n in BILATERAL:
        for side in "LR":
            assert f"AU{n}{side}" in face.au_map.keys, f"AU{n}{side} missing"


def test_au12_pulls_the_corners_up_and_out(face, rest, au_frame):
    d = moved(au_frame("12"), rest)
    left, right = d[face.landmarks["lip_corner_L"]], d[face.landmarks["lip_corner_R"]]
    assert left[1] > 0.6 and right[1] > 0.6          # up (cm)
    assert left[0] > 0.3 and right[0] < -0.3          # outward: +x on the left, -x on the right


def test_au15_pulls_the_corners_down(face, rest, au_frame):
    d = moved(au_frame("15"), rest)
    for side in "LR":
        assert d[face.landmarks[f"lip_corner_{side}"], 1] < -0.5


@pytest.mark.parametrize("side", "LR")
def test_au1_raises_the_inner_brow_more_than_the_outer(face, rest, au_frame, side):
    d = moved(au_frame("1"), rest)
    inner = d[face.landmarks[f"brow_inner_{side}"], 1]
    outer = d[face.landmarks[f"brow_outer_{side}"], 1]
    assert inner > 0.5 and inner > outer + 0.3


@pytest.mark.parametrize("side", "LR")
def test_au2_raises_the_outer_brow_more_than_the_inner(face, rest, au_frame, side):
    d = moved(au_frame("2"), rest)
    inner = d[face.landmarks[f"brow_inner_{side}"], 1]
    outer = d[face.landmarks[f"brow_outer_{side}"], 1]
    assert outer > 0.4 and outer > inner + 0.2


def test_au4_lowers_and_draws_the_whole_brow_together(face, rest, au_frame):
    # as on a scanned head: the whole brow comes down, in and forward, the inner brow about
    # 0.4 cm (not 1 cm), the tail too (not a V pivoting on a still tail)
    lm = face.landmarks
    p = au_frame("4").points[0]
    d = p - rest
    for side, sign in (("L", 1.0), ("R", -1.0)):
        inner, mid = d[lm[f"brow_inner_{side}"]], d[lm[f"brow_mid_{side}"]]
        outer = d[lm[f"brow_outer_{side}"]]
        assert -0.65 < inner[1] < -0.25 and sign * inner[0] < -0.15  # down, toward the midline
        assert mid[1] < -0.35 and sign * mid[0] < -0.4
        assert outer[1] < -0.12                                      # the tail comes down too
        assert inner[2] > 0.05 and mid[2] > 0.05                     # and forward
    gap0 = rest[lm["brow_inner_L"], 0] - rest[lm["brow_inner_R"], 0]
    gap = p[lm["brow_inner_L"], 0] - p[lm["brow_inner_R"], 0]
    assert gap < gap0 - 0.35


def test_au1_with_au4_raises_the_inner_brows_and_draws_them_together(face, rest, au_frame):
    # the oblique brow of sadness and fear: AU4 draws in, but does not cancel AU1's raise
    lm = face.landmarks
    d = moved(au_frame("1+4"), rest)
    for side, sign in (("L", 1.0), ("R", -1.0)):
        inner, mid = d[lm[f"brow_inner_{side}"]], d[lm[f"brow_mid_{side}"]]
        assert inner[1] > 0.35 and sign * inner[0] < -0.15
        assert inner[1] > mid[1] + 0.3


def test_au9_au10_and_au16_move_the_nose_and_lips(face, rest, au_frame):
    lm = face.landmarks
    d = moved(au_frame("9"), rest)        # nose wrinkler: the alae up, the upper lip a little
    for side in "LR":
        assert d[lm[f"nose_wing_{side}"], 1] > 0.4
    assert d[lm["lip_upper"], 1] > 0.15
    d = moved(au_frame("10"), rest)       # upper lip raiser: the whole upper lip, the middle too
    assert d[lm["lip_upper"], 1] > 0.3 and d[lm["stomion_upper"], 1] > 0.35
    d = moved(au_frame("16"), rest)       # lower lip depressor: the middle of the lower lip down
    assert d[lm["lip_lower"], 1] < -0.35 and d[lm["stomion_lower"], 1] < -0.4


def _sag(points, upper, lower):
    """How far the lower lid's margin sags below the line between the canthi (cm)."""
    a, b = points[upper[0]], points[upper[-1]]
    t = (points[lower, 0] - a[0]) / (b[0] - a[0])
    return float((a[1] + t * (b[1] - a[1]) - points[lower, 1]).max())


def test_au7_tightens_and_straightens_the_lower_lid(face, rest, au_frame):
    # the lower lid rises about 0.27 cm (a scanned head's; it was 1.8 times that) and its
    # margin straightens: it sags less below the line between the canthi
    p = au_frame("7").points[0].astype(np.float64)
    d = p - rest
    for side in "LR":
        assert 0.2 < d[face.landmarks[f"lid_lower_{side}"], 1] < 0.4
        upper, lower = face_slit(face, side)
        assert _sag(p, upper, lower) < 0.7 * _sag(rest, upper, lower)


def test_au23_narrows_the_red_of_the_lips(face, rest, au_frame):
    lm = face.landmarks
    d = moved(au_frame("23"), rest)
    assert d[lm["lip_upper"], 1] < -0.15 and d[lm["lip_lower"], 1] > 0.1  # toward the slit
    assert d[lm["lip_upper"], 2] < -0.4 and d[lm["lip_lower"], 2] < -0.15  # rolled in
    assert d[lm["lip_corner_L"], 0] < -0.2 and d[lm["lip_corner_R"], 0] > 0.2


def _fissure_gap(face, points, side):
    """Largest distance between the upper and lower lid margins along the fissure (cm)."""
    upper, lower = face_slit(face, side)
    return float(np.linalg.norm(points[upper] - points[lower], axis=1).max())


def face_slit(face, side):
    from facer.face.build import eye_slit_vertices

    return eye_slit_vertices(face, side)


@pytest.mark.parametrize("key", ["AU43", "AU45", "AU43L", "AU46R"])
def test_closing_aus_close_the_lid_gap(face, rest, au_frame, key):
    sides = [key[-1]] if key[-1] in "LR" else ["L", "R"]
    closed = au_frame({key: 1.0}).points[0]
    for side in sides:
        open_gap = _fissure_gap(face, rest, side)
        assert open_gap > 0.8
        assert _fissure_gap(face, closed, side) < 0.02 * open_gap


@pytest.mark.parametrize("key", ["AU43", "AU45"])
def test_lids_never_enter_the_eyeball(face, au_frame, key):
    skin = face.mesh.part_vertices("skin")
    for value in np.linspace(0.0, 1.0, 11):
        p = au_frame({key: float(value)}).points[0][skin].astype(np.float64)
        for centre in EYE_CENTRES:
            r = np.linalg.norm(p - centre, axis=1)
            assert r.min() >= EYE_RADIUS, f"{key}={value:.1f}: a lid vertex is {r.min():.4f} cm " \
                                          f"from the eye centre (eyeball radius {EYE_RADIUS})"


def test_au5_and_au7_open_and_narrow_the_eye(face, rest, au_frame):
    open_gap = _fissure_gap(face, rest, "L")
    assert _fissure_gap(face, au_frame("5").points[0], "L") > open_gap + 0.15
    assert _fissure_gap(face, au_frame("7").points[0], "L") < open_gap - 0.15


def test_au26_and_au27_open_the_lips(face, rest, au_frame):
    up, lo = face.landmarks["stomion_upper"], face.landmarks["stomion_lower"]
    gap0 = np.linalg.norm(rest[up] - rest[lo])
    assert gap0 < 0.02  # the lips meet at rest
    gaps = []
    for code in ("25", "26", "27"):
        p = au_frame(code).points[0]
        gaps.append(np.linalg.norm(p[up] - p[lo]))
    assert gaps[0] > 0.4 and gaps[1] > 1.5 and gaps[2] > gaps[1] + 1.0


def test_au26_opens_the_mouth_to_an_oval(face, rest, au_frame):
    """The corners come in as the jaw drops (the opening rounds instead of staying a slit):
    at full AU26 the mouth is 8-14 % narrower than at rest, and the lips' gap is a third of
    its width."""
    cl, cr = face.landmarks["lip_corner_L"], face.landmarks["lip_corner_R"]
    up, lo = face.landmarks["stomion_upper"], face.landmarks["stomion_lower"]
    w0 = np.linalg.norm(rest[cl] - rest[cr])
    p = au_frame("26").points[0]
    w = np.linalg.norm(p[cl] - p[cr])
    assert 0.86 * w0 < w < 0.92 * w0
    assert np.linalg.norm(p[up] - p[lo]) > 0.33 * w


def test_the_jaw_carries_the_lower_teeth_and_not_the_upper(face, rest, au_frame):
    from facer.face.build import part_vertices

    d = moved(au_frame("26"), rest)
    assert np.abs(d[part_vertices(face, "teeth_upper")]).max() < 1e-5
    assert d[part_vertices(face, "teeth_lower"), 1].mean() < -0.8


@pytest.mark.parametrize("number", BILATERAL + [34])
def test_a_left_only_au_leaves_the_right_half_still(face, rest, au_frame, number):
    # the side mask of a left muscle is zero from 0.5 cm right of the midline; decal vertices
    # (lips, brows) blend their triangle's vertices, so allow them one triangle more
    d = moved(au_frame({f"AU{number}L": 1.0}), rest)
    skin = np.zeros(len(rest), bool)
    skin[face.mesh.part_vertices("skin")] = True
    right = (rest[:, 0] < -1.0) & skin | (rest[:, 0] < -1.5)
    assert np.abs(d[right]).max() < 1e-5
    assert np.abs(d[~right]).max() > 0.05  # and it does move something


def test_eye_and_head_joints(face, rest, au_frame):
    lm = face.landmarks
    for code, axis, sign in (("61", 0, 1), ("62", 0, -1), ("63", 1, 1), ("64", 1, -1)):
        d = moved(au_frame(code), rest)
        for side in "LR":
            assert sign * d[lm[f"eye_{side}"], axis] > 0.3, code
    for code, axis, sign in (("51", 0, 1), ("52", 0, -1), ("53", 1, 1), ("54", 1, -1)):
        d = moved(au_frame(code), rest)
        assert sign * d[lm["nose_tip"], axis] > 1.0, code
    d = moved(au_frame("55"), rest)  # tilt toward the left shoulder: the crown moves to +x
    top = int(np.argmax(rest[:, 1]))
    assert d[top, 0] > 1.0


# where each AU's wrinkle and blush may rise: (|x| range, y range) boxes, cm, in the sculpt's
# design space (sculpt.to_design: the lower face's features are placed from there)
FOREHEAD_MEDIAL = ((0.0, 3.6), (1.5, 8.5))
FOREHEAD_LATERAL = ((1.4, 6.8), (1.5, 8.5))
GLABELLA = ((0.0, 2.2), (0.0, 4.9))
CROWS_FEET = [((3.0, 6.8), (-1.2, 3.0)), ((1.3, 5.5), (-0.9, 0.7))]
NOSE_BRIDGE = ((0.0, 2.2), (-1.3, 2.6))
NASOLABIAL = ((0.7, 4.2), (-7.7, -1.3))
CHIN = ((0.0, 2.9), (-11.2, -7.4))
CHEEKS = ((0.2, 7.2), (-5.3, 1.3))
WRINKLE_REGIONS = {
    "AU1": [FOREHEAD_MEDIAL], "AU2": [FOREHEAD_LATERAL, FOREHEAD_MEDIAL], "AU4": [GLABELLA],
    "AU6": CROWS_FEET, "AU46": CROWS_FEET, "AU9": [NOSE_BRIDGE, GLABELLA],
    "AU10": [NASOLABIAL], "AU11": [NASOLABIAL], "AU12": [NASOLABIAL], "AU13": [NASOLABIAL],
    "AU17": [CHIN],
}
BLUSH_REGIONS = {"AU6": [CHEEKS], "AU46": [CHEEKS], "AU12": [CHEEKS]}


def _inside(points, regions, margin=0.5):
    """Points inside any box, grown by ``margin`` (decal vertices take the values of the skin
    triangle under them: edges up to 0.32 cm beside the upper lip, stretched 1.3 times in the
    design space the boxes are in)."""
    from facer.face.sculpt import to_design

    design = to_design(points)
    ax, y = np.abs(design[:, 0]), design[:, 1]
    ok = np.zeros(len(points), bool)
    for (x0, x1), (y0, y1) in regions:
        ok |= (ax >= x0 - margin) & (ax <= x1 + margin) & (y >= y0 - margin) & (y <= y1 + margin)
    return ok & (points[:, 2] > 3.0)


def test_wrinkles_and_blush_rise_only_where_stated(face, rest, au_frame):
    frame0 = face.evaluate(None)
    assert np.abs(frame0.channels).max() == 0.0
    for key in au_mod.all_keys():
        if key[-1] in "LR":
            continue
        fr = au_frame({key: 1.0})
        for channel, regions in (("wrinkle", WRINKLE_REGIONS), ("blush", BLUSH_REGIONS)):
            values = fr.channel(channel)[0]
            where = regions.get(key)
            if where is None:
                assert values.max() < 0.05, f"{key} raises {channel} ({values.max():.2f})"
                continue
            # blush is soft and low (see test_the_smile_blush_is_a_soft_gradient)
            rise = 0.15 if channel == "blush" else 0.3
            assert values.max() > rise, f"{key}: {channel} should rise"
            outside = ~_inside(rest, where)
            assert values[outside].max() == 0.0, (
                f"{key}: {channel} {values[outside].max():.2f} outside its region at "
                f"{rest[outside][np.argmax(values[outside])].round(1)}")


def test_the_smile_blush_is_a_soft_gradient(face, rest, au_frame):
    """AU6 + AU12 flush the apples of the cheeks in a wide, soft gradient: never saturated
    (no flat disc with an edge), half its peak over several centimetres of the cheek, and
    fading gently (no step between neighbouring vertices)."""
    b = au_frame("6+12").channel("blush")[0]
    skin = face.mesh.part_vertices("skin")
    left = skin[rest[skin, 0] > 0.0]
    peak = b[left].max()
    assert 0.35 < peak < 0.8
    half = left[b[left] > 0.5 * peak]
    assert np.ptp(rest[half, 0]) > 2.5 and np.ptp(rest[half, 1]) > 2.0
    from facer.face.build import geometry_of

    tri = geometry_of(face).skin.triangles
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    length = np.linalg.norm(rest[edges[:, 0]] - rest[edges[:, 1]], axis=1)
    slope = np.abs(b[edges[:, 0]] - b[edges[:, 1]]) / np.maximum(length, 1e-6)
    assert slope.max() < 0.45  # per cm


def test_blush_dof_flushes_without_moving(face, rest):
    fr = face.evaluate({"blush": 1.0})
    assert np.abs(fr.points[0] - rest).max() < 1e-6
    b = fr.channel("blush")[0]
    assert b[face.landmarks["cheekbone_L"]] > 0.5 and b[face.landmarks["nose_tip"]] > 0.3
    assert np.abs(fr.channel("wrinkle")).max() == 0.0


def test_au_control_dofs_match_the_au_map(face, au_frame):
    direct = face.evaluate({"AU12": 0.7, "AU1L": 0.4, "AU26": 1.0}).points
    mapped = au_frame({"AU12": 0.7, "AU1L": 0.4, "AU26": 1.0}).points
    np.testing.assert_allclose(direct, mapped, atol=1e-5)


def test_muscles_are_sparse_targets(face):
    n = face.mesh.n_vertices
    for t in face.morphs.targets:
        assert 0 < len(t) < n // 2, f"{t.name}: {len(t)} of {n} vertices"


def test_the_upper_lid_follows_the_gaze(face, rest, au_frame):
    lid = face.landmarks["lid_upper_L"]
    assert moved(au_frame("64"), rest)[lid, 1] < -0.15   # looking down lowers the lid
    assert moved(au_frame("63"), rest)[lid, 1] > 0.1     # looking up raises it
    closed = au_frame({"AU43": 1.0, "AU64": 1.0}).points[0]
    assert _fissure_gap(face, closed, "L") < 0.02 * _fissure_gap(face, rest, "L")
