"""The emotion plane: exactness, neutral origin, continuity, convexity, outside rules, speed path
== reference, presets on a character."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from facer.emotion import (
    DEFAULT_METHOD,
    METHODS,
    EmotionPlane,
    Preset,
    load_presets,
    preset_values,
    presets_values,
)
from facer.errors import NonFiniteError, UnknownNameError

# the shipped coordinates (docs/facs.md), neutral first
POINTS = np.array([
    (0.0, 0.0), (0.8, 0.45), (0.6, 0.75), (0.15, 0.85), (-0.4, 0.7), (-0.55, 0.6),
    (-0.65, -0.3), (-0.6, -0.6), (0.1, -0.7), (0.6, -0.45), (0.75, 0.05), (-0.65, 0.3),
    (-0.45, 0.15),
])
K = 7
RNG = np.random.default_rng(7)
MINS = np.array([0, 0, 0, -0.2, 0, -1, 0.0])
MAXS = np.array([1, 1, 1, 0.6, 1, 1, 2.0])
VALUES = RNG.uniform(MINS, MAXS, (len(POINTS), K))
VALUES[0] = [0, 0, 0, 0, 0, 0, 1.0]  # neutral: the rest pose
NAMES = [f"d{i}" for i in range(K)]


@pytest.fixture(scope="module", params=METHODS)
def plane(request):
    return EmotionPlane(POINTS, VALUES, NAMES, request.param)


PLANES = {m: EmotionPlane(POINTS, VALUES, NAMES, m) for m in METHODS}
coords = st.floats(-3.0, 3.0, allow_nan=False)
points = st.tuples(coords, coords)


def test_default_method_is_documented():
    assert DEFAULT_METHOD == "polar" and EmotionPlane(POINTS, VALUES, NAMES).method == "polar"


def test_exact_at_every_preset_and_neutral_at_origin(plane):
    np.testing.assert_allclose(plane.blend(POINTS), VALUES, rtol=0, atol=1e-12)
    np.testing.assert_allclose(plane.weights(POINTS), np.eye(len(POINTS)), atol=1e-12)
    np.testing.assert_allclose(plane.blend([0.0, 0.0])[0], VALUES[0], atol=1e-15)


def test_shapes_and_blocks(plane):
    assert plane.blend(np.zeros((0, 2))).shape == (0, K)
    assert plane.blend([0.3, 0.1]).shape == (1, K)
    q = RNG.uniform(-1.2, 1.2, (3 * plane.CHUNK + 17, 2))  # several blocks and a remainder
    full = plane.blend(q)
    parts = np.vstack([plane.blend(q[i:i + 100]) for i in range(0, len(q), 100)])
    np.testing.assert_array_equal(full, parts)
    np.testing.assert_allclose(full, plane.weights(q) @ VALUES, atol=1e-12)


def test_dofs_no_preset_moves_are_copied_exactly():
    vals = np.hstack([VALUES, np.full((len(POINTS), 2), [0.1, 0.3])])
    plane = EmotionPlane(POINTS, vals, [*NAMES, "c1", "c2"])
    q = RNG.uniform(-1.5, 1.5, (2 * plane.CHUNK + 5, 2))
    got = plane.blend(q)
    assert (got[:, -2] == 0.1).all() and (got[:, -1] == 0.3).all()
    np.testing.assert_allclose(got[:, :K], PLANES["polar"].blend(q), atol=0)


def test_vectorised_equals_the_per_point_reference(plane):
    q = np.vstack([RNG.uniform(-1.5, 1.5, (400, 2)), POINTS * 0.5, POINTS * 1.7,
                   [[-0.7, 0.0], [-0.7, -0.0], [0.0, -0.5], [1e-9, 1e-9]]])
    ref = np.array([plane.reference_weights(p) for p in q])
    np.testing.assert_allclose(plane.weights(q), ref, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.lists(points, min_size=1, max_size=20), st.sampled_from(METHODS))
def test_weights_are_convex_and_values_in_range(pts, method):
    plane = PLANES[method]
    w = plane.weights(np.array(pts))
    assert (w >= 0).all()
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-12)
    v = plane.blend(np.array(pts))
    assert (v >= MINS).all() and (v <= MAXS).all()
    assert (v >= VALUES.min(0)).all() and (v <= VALUES.max(0)).all()


def _lipschitz(method: str) -> float:
    # generous bound on |d blend / d q| for these presets; a jump would exceed it by far
    return 2e3 * float(np.ptp(VALUES, axis=0).max())


@settings(max_examples=300, deadline=None)
@given(points, st.floats(0, 2 * math.pi), st.floats(1e-9, 1e-6), st.sampled_from(METHODS))
def test_continuous_small_moves_make_small_changes(p, angle, step, method):
    plane = PLANES[method]
    q0 = np.array([p])
    q1 = q0 + step * np.array([[math.cos(angle), math.sin(angle)]])
    change = np.abs(plane.blend(q1) - plane.blend(q0)).max()
    assert change <= _lipschitz(method) * step


@pytest.mark.parametrize("method", METHODS)
def test_continuous_at_the_dangerous_places(method):
    plane = PLANES[method]
    eps = 1e-9
    places = [(-0.7, 0.0), (-0.7, -1e-300), (-2.0, 0.0), (0.0, 0.0), (1e-12, 0.0)]
    # every preset's ray, just before and after, and the hull edges
    for x, y in POINTS[1:]:
        places += [(0.5 * x, 0.5 * y), (x, y), (1.5 * x, 1.5 * y)]
    for a, b in zip(POINTS[1:], np.roll(POINTS[1:], 1, axis=0)):
        places.append(tuple((a + b) / 2))
    for x, y in places:
        here = plane.blend([[x, y]])
        for dx, dy in ((eps, 0), (-eps, 0), (0, eps), (0, -eps)):
            near = plane.blend([[x + dx, y + dy]])
            assert np.abs(near - here).max() <= _lipschitz(method) * eps, (x, y, dx, dy)


def test_polar_radius_is_intensity():
    plane = PLANES["polar"]
    for i in range(1, len(POINTS)):
        t = np.linspace(0, 1, 11)[:, None]
        got = plane.blend(t * POINTS[i])
        np.testing.assert_allclose(got, VALUES[0] + t * (VALUES[i] - VALUES[0]), atol=1e-12)


def test_polar_outside_the_rim_keeps_the_rim_face():
    plane = PLANES["polar"]
    for i in range(1, len(POINTS)):
        far = np.array([c * POINTS[i] for c in (1.0, 1.3, 5.0, 1e6)])
        np.testing.assert_allclose(plane.blend(far), np.repeat(VALUES[i:i + 1], 4, 0),
                                   atol=1e-12)
    q = RNG.uniform(-1, 1, (200, 2))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    np.testing.assert_allclose(plane.blend(q), plane.blend(3 * q), atol=1e-12)


def test_polar_is_smooth_across_preset_rays():
    """The smoothstep makes the angular derivative of W vanish on each ray: the weight changes
    by O(dθ²) there, not O(dθ)."""
    plane = PLANES["polar"]
    for x, y in POINTS[1:]:
        r, th = math.hypot(x, y) * 0.6, math.atan2(y, x)
        here = plane.weights([[r * math.cos(th), r * math.sin(th)]])
        for d in (1e-4, -1e-4):
            near = plane.weights([[r * math.cos(th + d), r * math.sin(th + d)]])
            assert np.abs(near - here).max() < 1e-5


def test_polar_presets_on_one_ray_form_a_chain():
    pts = np.vstack([POINTS, [(0.4, 0.225), (-0.9, 0.0), (-0.3, 0.0)]])
    vals = np.vstack([VALUES, RNG.uniform(MINS, MAXS, (3, K))])
    plane = EmotionPlane(pts, vals, NAMES, "polar")
    np.testing.assert_allclose(plane.blend(pts), vals, atol=1e-12)
    # along happiness's ray: neutral -> inner preset -> happiness, piecewise linear
    mid = plane.blend([0.5 * (pts[-3] + pts[1])])[0]
    np.testing.assert_allclose(mid, 0.5 * (vals[-3] + vals[1]), atol=1e-12)
    q = RNG.uniform(-1.2, 1.2, (300, 2))
    np.testing.assert_allclose(plane.weights(q),
                               [plane.reference_weights(p) for p in q], atol=1e-12)


def _hull_projection(q):
    """Nearest point on the hull boundary by dense sampling of its edges (independent check)."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(POINTS)
    t = np.linspace(0, 1, 20001)[:, None]
    samples = np.vstack([POINTS[a] + t * (POINTS[b] - POINTS[a]) for a, b in hull.simplices])
    return samples[np.argmin(((samples - q) ** 2).sum(axis=1))]


def test_barycentric_outside_the_hull_takes_the_nearest_hull_point():
    plane = PLANES["barycentric"]
    for q in [(1.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (0.95, -0.95), (3.0, 0.2), (-0.1, 0.99)]:
        proj = _hull_projection(np.array(q))
        np.testing.assert_allclose(plane.blend([q]), plane.blend([proj]), atol=2e-4)


def test_gradient_band_far_away_saturates_on_outer_presets():
    plane = PLANES["gradient_band"]
    d = RNG.normal(size=(200, 2))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    w = plane.weights(1e6 * d)
    # far along d the preset that reaches furthest in that direction dominates
    assert (w.argmax(axis=1) == np.argmax(d @ POINTS.T, axis=1)).all()
    assert w[:, 0].max() == 0.0  # neutral has no say far away


def test_plane_refusals():
    with pytest.raises(ValueError, match="neutral preset at the origin"):
        EmotionPlane(POINTS[1:], VALUES[1:], NAMES)
    with pytest.raises(ValueError, match="at one point"):
        EmotionPlane(np.vstack([POINTS, POINTS[3:4]]), np.vstack([VALUES, VALUES[:1]]), NAMES)
    with pytest.raises(ValueError, match=r"\[-1, 1\]"):
        EmotionPlane(np.vstack([POINTS, [(1.5, 0)]]), np.vstack([VALUES, VALUES[:1]]), NAMES)
    with pytest.raises(UnknownNameError, match="known: polar, barycentric, gradient_band"):
        EmotionPlane(POINTS, VALUES, NAMES, "rbf")
    with pytest.raises(ValueError, match="one line"):
        EmotionPlane([(0, 0), (0.5, 0), (-0.5, 0)], VALUES[:3], NAMES, "barycentric")
    with pytest.raises(NonFiniteError, match="row 1"):
        PLANES["polar"].blend([(0, 0), (np.nan, 0.2)])
    with pytest.raises(Exception, match="shape"):
        PLANES["polar"].blend(np.zeros((3, 3)))
    with pytest.raises(NonFiniteError):
        EmotionPlane(POINTS, np.where(VALUES > 0.5, np.inf, VALUES), NAMES)


def test_collinear_presets_still_blend_by_polar_and_gradient_band():
    pts = [(0, 0), (0.5, 0), (-0.5, 0)]
    for method in ("polar", "gradient_band"):
        plane = EmotionPlane(pts, VALUES[:3], NAMES, method)
        np.testing.assert_allclose(plane.blend(pts), VALUES[:3], atol=1e-12)


# ------------------------------------------------------------------------------------------
# presets on a character
# ------------------------------------------------------------------------------------------


def test_preset_checks_and_variants():
    p = Preset("x", (0.2, 0.3), {"AU6": 0.55, "AU12": 0.75}, "src",
               variants={"open": {"AU6": 0.55, "AU12": 0.75, "AU25": 1.0}})
    assert p.code == "6C+12D"
    v = p.variant("open")
    assert v.aus["AU25"] == 1.0 and v.at == p.at and v.variants == {}
    with pytest.raises(UnknownNameError, match="open"):
        p.variant("closed")
    with pytest.raises(ValueError, match=r"\[-1, 1\]"):
        Preset("x", (1.2, 0), {})
    with pytest.raises(ValueError, match="0..1"):
        Preset("x", (0, 0), {"AU12": 2.0})
    with pytest.raises(UnknownNameError):
        Preset("x", (0, 0), {"AU3": 0.5})


def test_plane_for_the_test_rig():
    from facer.testrig import test_rig

    face = test_rig()
    presets = load_presets()
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        plane = EmotionPlane.for_character(face, presets)
    assert any("no entries for" in str(w.message) for w in got)  # the rig has few AUs
    assert plane.dof_names == face.dofs.names and plane.method == DEFAULT_METHOD
    assert set(plane.presets) == set(presets)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        happy = preset_values(presets["happiness"], face)
        stack = presets_values(list(presets.values()), face)
    np.testing.assert_allclose(plane.blend([presets["happiness"].at])[0], happy, atol=1e-12)
    np.testing.assert_allclose(plane.preset_values("happiness"), happy)
    np.testing.assert_allclose(plane.blend(np.array([p.at for p in presets.values()])), stack,
                               atol=1e-12)
    np.testing.assert_allclose(plane.blend([(0, 0)])[0], face.dofs.defaults, atol=1e-15)
    i = face.dofs.index("smile_L")
    assert happy[i] == pytest.approx(0.95)  # AU12 at E through the rig's AU12L gain 1.0
    # half-way to happiness is half the smile (radius is intensity)
    half = plane.blend([(0.4, 0.225)])[0]
    assert half[i] == pytest.approx(0.475)
    frame = face.evaluate(plane.blend(RNG.uniform(-1, 1, (4, 2))))
    assert len(frame) == 4


def test_plane_adds_the_rest_pose_when_no_preset_is_at_the_origin():
    from facer.testrig import test_rig

    face = test_rig()
    presets = {k: v for k, v in load_presets().items() if k in ("happiness", "surprise")}
    with pytest.warns(UserWarning, match="no entries for AU5, AU6"):
        plane = EmotionPlane.for_character(face, presets, method="gradient_band")
    assert "neutral" in plane.names and plane.presets["neutral"].aus == {}
    np.testing.assert_allclose(plane.blend([(0, 0)])[0], face.dofs.defaults)
    with pytest.raises(TypeError, match="method="):
        EmotionPlane.for_character(face, "barycentric")
