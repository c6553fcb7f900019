"""The built-in face as built: resolution, determinism, AU map file, landmarks, weights."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from facer.face import DEFAULT_RESOLUTION, au, builtin_face
from facer.face import geometry as geo
from facer.face import mouth
from facer.face.build import build_face, geometry_of

from face_helpers import part_ids, seen_through_eye_corners, tooth_clearances


ROOT = Path(__file__).resolve().parents[2]
LANDMARKS = [
    *(f"brow_{k}_{s}" for k in ("inner", "mid", "outer") for s in "LR"),
    *(f"eye_{k}_{s}" for k in ("inner", "outer") for s in "LR"),
    *(f"lid_{k}_{s}" for k in ("upper", "lower") for s in "LR"),
    "nose_tip", "nose_wing_L", "nose_wing_R", "lip_corner_L", "lip_corner_R", "philtrum",
    "chin", "cheekbone_L", "cheekbone_R", "jaw_angle_L", "jaw_angle_R", "eye_L", "eye_R",
]


@pytest.mark.parametrize("resolution", [3000, DEFAULT_RESOLUTION, 50_000, 100_000])
def test_the_grid_has_the_vertices_asked_for(resolution):
    n = geo.make_grid(resolution).n_vertices
    assert abs(n - resolution) < 0.03 * resolution


def test_the_default_face_has_at_least_15k_skin_vertices():
    assert geo.make_grid(DEFAULT_RESOLUTION).n_vertices >= 15_000


def test_the_built_face_has_the_skin_vertices_asked_for(face, face_resolution):
    n_skin = geometry_of(face).n_skin
    assert abs(n_skin - face_resolution) < 0.03 * face_resolution
    assert face.mesh.part_vertices("skin").size <= n_skin


def test_building_is_deterministic(face, face_resolution):
    again = build_face(face_resolution)
    assert again is not face
    np.testing.assert_array_equal(again.mesh.points, face.mesh.points)
    np.testing.assert_array_equal(again.mesh.triangles, face.mesh.triangles)
    assert again.morphs.names == face.morphs.names
    for a, b in zip(again.morphs.targets, face.morphs.targets):
        np.testing.assert_array_equal(a.indices, b.indices)
        np.testing.assert_array_equal(a.positions, b.positions)
    assert again.landmarks == face.landmarks


def test_builtin_face_is_cached_and_checks_its_argument(face_resolution):
    from facer.errors import FacerError

    assert builtin_face(face_resolution) is builtin_face(face_resolution)
    with pytest.raises(FacerError, match="resolution"):
        builtin_face(10)
    with pytest.raises(TypeError):
        builtin_face(4000.0)


def test_the_au_map_file_is_the_faces_au_map(face):
    from facer.facs import AUMap

    path = ROOT / "presets" / "au" / "builtin.toml"
    assert path.read_text(encoding="utf-8") == au.to_toml()
    loaded = AUMap.from_toml(path)
    assert loaded.entries == face.au_map.entries
    loaded.validate(face.dofs)


def test_landmarks_are_where_their_names_say(face):
    p = face.mesh.points
    lm = face.landmarks
    for name in LANDMARKS:
        assert name in lm, name
        if name.endswith("_L"):
            assert p[lm[name], 0] > 0.5, name
        if name.endswith("_R"):
            assert p[lm[name], 0] < -0.5, name
    y = {k: p[lm[k], 1] for k in lm}
    assert y["brow_mid_L"] > y["lid_upper_L"] > y["lid_lower_L"] > y["nose_tip"]
    assert y["nose_tip"] > y["philtrum"] > y["lip_corner_L"] > y["chin"]
    assert p[lm["nose_tip"], 2] == p[:, 2].max()


def test_parts_and_uv(face):
    parts = face.mesh.parts
    for name in ("skin", "brows", "lips", "sclera", "iris", "pupil", "teeth", "gums", "tongue",
                 "mouth"):
        assert parts[name].size, name
    uv = face.mesh.uv
    assert uv.shape == (face.mesh.n_vertices, 2)
    skin = face.mesh.part_vertices("skin")
    assert uv[skin].min() >= 0.0 and uv[skin].max() <= 1.0
    # the uv map does not depend on the resolution: the nose tip lands on the same texel
    other = builtin_face(3000)
    a = face.mesh.uv[face.landmarks["nose_tip"]]
    b = other.mesh.uv[other.landmarks["nose_tip"]]
    assert np.abs(a - b).max() < 0.01


def test_skin_normals_point_outward(face):
    g = geometry_of(face)
    p = g.points[: g.n_skin]
    n = g.normals[: g.n_skin]
    out = p - np.array([0.0, -2.0, 0.0])
    front = p[:, 2] > 8.5  # the face, where the normal must face the viewer
    assert (np.einsum("ij,ij->i", n[front], out[front]) > 0).mean() > 0.99


def test_jaw_weights_are_smooth_away_from_the_lips(face):
    g = geometry_of(face)
    p = g.points[: g.n_skin]
    w = mouth.jaw_weights(p, g.skin.side("mouth"), g.mouth)
    tri = g.skin.triangles
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    step = np.abs(w[edges[:, 0]] - w[edges[:, 1]])
    length = np.linalg.norm(p[edges[:, 0]] - p[edges[:, 1]], axis=1)
    mid = p[edges].mean(axis=1)
    fr = g.mouth
    away = (np.abs(mid[:, 0]) > fr.corner + 0.6) | (np.abs(mid[:, 1] - fr.y_mid) > 1.5)
    assert (step[away] / length[away]).max() < 2.5  # per cm
    # and the lips go to different bones
    up, lo = face.landmarks["stomion_upper"], face.landmarks["stomion_lower"]
    assert w[up] < 0.05 and w[lo] > 0.95


@pytest.mark.parametrize("part", ["skin", "brows", "sclera", "iris", "pupil", "teeth", "gums",
                                  "tongue", "socket"])
def test_triangles_are_wound_like_their_normals(face, part):
    """Renderers may cull back faces: a part's winding must agree with its normals."""
    p, n = face.mesh.points, face.mesh.normals
    t = face.mesh.triangles[face.mesh.parts[part]]
    fn = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    agree = np.einsum("ij,ij->i", fn, n[t].mean(axis=1)) > 0
    assert agree.mean() > 0.999, f"{part}: {np.count_nonzero(~agree)} of {len(t)} reversed"


def test_the_mouths_lining_stays_out_of_the_teeth(face):
    """The lining turns up and down in front of the front teeth and runs back outside the
    dental arch: no lining vertex is inside a tooth (superellipsoid |q / r|^3.2 summed < 1)."""
    g = geometry_of(face)
    lining = next(index for decal, index in g.decals if decal.part == "mouth")
    p = g.points[lining]
    for x, clearance in tooth_clearances(g.mouth, p):
        assert clearance > 1.0, f"lining inside the tooth at x={x:.2f}"


def test_the_gums_go_with_their_teeth(face, rest, au_frame):
    from facer.face.build import part_vertices

    d = au_frame("26").points[0] - rest
    assert np.abs(d[part_vertices(face, "gums_upper")]).max() < 1e-5
    lower = d[part_vertices(face, "gums_lower")]
    teeth = d[part_vertices(face, "teeth_lower")]
    assert abs(lower[:, 1].mean() - teeth[:, 1].mean()) < 0.2 and lower[:, 1].mean() < -0.8


def _hollow(s: np.ndarray, h: np.ndarray) -> float:
    """How far a profile h(s) sinks below its upper convex hull (cm): 0 for a convex bulge."""
    hull: list[int] = []
    for i in range(len(s)):  # Andrew's monotone chain, upper half
        while len(hull) >= 2:
            a, b = hull[-2], hull[-1]
            if (s[b] - s[a]) * (h[i] - h[a]) - (h[b] - h[a]) * (s[i] - s[a]) >= 0:
                hull.pop()
            else:
                break
        hull.append(i)
    return float((np.interp(s, s[hull], h[hull]) - h).max())


def _depth(origins: np.ndarray, direction) -> np.ndarray:
    from facer.face.sculpt import head_field

    d = np.broadcast_to(np.asarray(direction, float), origins.shape)
    return geo.raycast(origins, np.ascontiguousarray(d), head_field)


def test_the_cheeks_and_temples_are_full():
    """No gaunt hollows: down the cheek (under the cheekbone, over the buccal fat) and across
    the temple the skin's profile stays within 2 mm of its convex hull."""
    ys = np.linspace(-8.5, -1.2, 36)
    for x in (3.5, 4.0, 4.5):
        o = np.stack([np.full_like(ys, x), ys, np.full_like(ys, -2.0)], axis=1)
        assert _hollow(ys, _depth(o, (0.0, 0.0, 1.0))) < 0.2, f"cheek hollow at x={x}"
    zs = np.linspace(0.0, 6.5, 30)
    for y in (1.5, 2.5, 3.5):
        o = np.stack([np.zeros_like(zs), np.full_like(zs, y), zs], axis=1)
        assert _hollow(zs, _depth(o, (1.0, 0.0, 0.0))) < 0.15, f"temple hollow at y={y}"


def test_the_jaw_line_shows():
    """Under the mandible's lower border the skin turns in to the neck, so the jaw line shows
    from the side and the lower face does not run into the neck as one round mass: beside the
    chin (x = 3.5 cm) the front of the skin recedes by more than 3 cm from 2 cm above the
    menton's height to 0.5 cm above it (2.5 cm when the jaw and neck were blended wider), and
    under the chin (x = 0) by more than 2 cm over the half centimetre below the menton (1.3)."""
    def front(x, y0, y1):
        o = np.array([[x, y0, -2.0], [x, y1, -2.0]])
        return _depth(o, (0.0, 0.0, 1.0)) - 2.0

    z = front(3.5, -8.0, -9.5)
    assert z[0] - z[1] > 3.0, f"beside the chin the skin recedes {z[0] - z[1]:.2f} cm"
    z = front(0.0, -9.5, -10.0)
    assert z[0] - z[1] > 2.0, f"under the chin the skin recedes {z[0] - z[1]:.2f} cm"


def test_the_side_of_the_face_runs_smoothly_to_the_jaw_angle():
    """Seen from the side, at heights through the lower face, the skin from behind the jaw's
    angle to the cheek in front stays within 5.5 mm of its convex hull: the masseter fills the
    side of the face down to the angle (without it the angle stood out under the ear as a knob
    behind a hollow 6-8 mm deep)."""
    zs = np.linspace(-1.0, 6.0, 36)
    for y in (-4.5, -5.5, -6.0, -6.5):
        o = np.stack([np.zeros_like(zs), np.full_like(zs, y), zs], axis=1)
        assert _hollow(zs, _depth(o, (1.0, 0.0, 0.0))) < 0.55, f"hollow at y={y}"


@pytest.mark.parametrize("key", ["AU53", "AU54", "AU57", "AU58"])
def test_nodding_never_folds_the_skin_under_the_chin(face, rest, au_frame, key):
    """The head / neck weights blend along the underside of the jaw: under the chin no skin
    triangle turns over (more than 90 degrees) when the head nods or juts."""
    g = geometry_of(face)
    tri = g.skin.triangles
    p = au_frame({key: 1.0}).points[0].astype(np.float64)

    def normals(q):
        return np.cross(q[tri[:, 1]] - q[tri[:, 0]], q[tri[:, 2]] - q[tri[:, 0]])

    n0, n1 = normals(rest), normals(p)
    c = rest[tri].mean(axis=1)
    under = (c[:, 1] < -8.5) & (c[:, 1] > -15.0) & (c[:, 2] > 1.0)
    turned = np.einsum("ij,ij->i", n0, n1)[under] <= 0.0
    assert not turned.any(), f"{key}: {turned.sum()} triangles under the chin turn over"


@pytest.mark.render
def test_nothing_shows_through_the_corners_of_the_eyes(face, au_frame):
    """Past the eyeball's edge at the fissure's corners a view runs between the lids and the
    eyeball into the head: there the eye's socket shows (a shadowed lining), not the background
    or the far ear through the head: at most 5 pixels of 256x256 per view (without the socket
    14 to 23 at these views; at 512x512 the masks named 98 pixels of background at the front
    view's outer corners). Checked from six views, looking aside (AU61) and with the lids
    closed (AU43: no socket shows)."""
    from facer.render.masks import PART_IDS

    socket = 0
    for code, cameras in (("0", ("front", "25,0", "35,6", "60,0", "35,-15", "35,20")),
                          ("61", ("front", "35,6")), ("43", ("front", "35,6"))):
        frame = au_frame(code) if code != "0" else face.evaluate(None)
        for camera in cameras:
            ids = part_ids(face, frame, camera)
            seen = seen_through_eye_corners(ids)
            assert seen <= 5, (code, camera, seen)
            shown = np.count_nonzero(ids == PART_IDS["socket"])
            if code == "43":
                assert shown == 0, camera
            socket += shown
    assert socket > 50


def test_socket_rays_meet_a_sphere_at_its_radius():
    """The socket's ray casting against a closed mesh it did not make: from an eyeball's
    centre every ray meets the eyeball's own sphere mesh at its radius (within the facets'
    sag), and a ray from outside pointing away meets nothing."""
    from facer.face.eyes import EYES, _ray_reach, eyeball_mesh
    from facer.face.sculpt import EYE_RADIUS

    eye = EYES[0]
    p, _, tri, _ = eyeball_mesh(eye)
    d = np.random.default_rng(3).normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    reach = _ray_reach(eye.centre, d, p, tri)
    assert np.all(reach <= EYE_RADIUS + 1e-9) and np.all(reach > 0.985 * EYE_RADIUS)
    outside = eye.centre + np.array([0.0, 0.0, 3.0])
    assert np.isinf(_ray_reach(outside, np.array([[0.0, 0.0, 1.0]]), p, tri)).all()
