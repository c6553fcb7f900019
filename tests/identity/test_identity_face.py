"""Identity faces: the warp, its Jacobian, and expressions that stay right on every face."""

from __future__ import annotations

import numpy as np
import pytest

from facer.face.build import eye_slit_vertices, part_vertices
from facer.identity import apply_identity, parse_spec, random_identity
from facer.identity.apply import eye_centres, warp_of

SEEDS = range(20)


@pytest.fixture(scope="module")
def people(base):
    """20 random identities of the low-resolution face."""
    return [apply_identity(base, random_identity(s)) for s in SEEDS]


def _au(face, aus):
    return face.evaluate(face.au_map.to_pose(aus, face.dofs)).points[0].astype(np.float64)


def test_the_default_identity_is_the_built_in_face(base):
    w = warp_of(base, parse_spec(None))
    assert np.abs(w(base.mesh.points) - base.mesh.points).max() < 1e-12
    face = apply_identity(base, parse_spec("default"))
    assert np.abs(face.mesh.points - base.mesh.points).max() < 1e-12
    assert np.abs(face.mesh.normals - base.mesh.normals).max() < 1e-9
    for t0, t1 in zip(base.morphs.targets, face.morphs.targets):
        assert np.abs(t0.positions - t1.positions).max(initial=0) < 1e-12


def test_the_warp_is_smooth_and_folds_nothing(base):
    p = base.mesh.points
    for seed in SEEDS:
        w = warp_of(base, random_identity(seed))
        J = w.jacobian(p)
        assert np.linalg.det(J).min() > 0.4, seed
        sample = p[:: 23]
        assert np.abs(w.jacobian(sample) - w.numeric_jacobian(sample)).max() < 1e-5
    extreme = parse_spec("sex=-1,age=85,adiposity=1,lip_fullness=-1,eye_size=-1,jaw_width=1,"
                         "chin=1,nose_length=1,head_height=1.1,head_width=0.9")
    assert np.linalg.det(warp_of(base, extreme).jacobian(p)).min() > 0.3


def test_identities_differ_and_normals_follow(base, people):
    p0 = base.mesh.points
    moves = [np.abs(f.mesh.points - p0).max() for f in people]
    assert min(moves) > 0.2
    a, b = people[0].mesh.points, people[1].mesh.points
    assert np.abs(a - b).max() > 0.2
    for f in people[:3]:
        n = f.mesh.normals
        assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-6)
        # a normal stays perpendicular to its triangles' edges after the warp
        tri = f.mesh.triangles[f.mesh.parts["skin"]]
        e = f.mesh.points[tri[:, 1]] - f.mesh.points[tri[:, 0]]
        e /= np.linalg.norm(e, axis=1, keepdims=True)
        dots = np.abs(np.einsum("ij,ij->i", e, n[tri[:, 0]]))
        dots0 = np.abs(np.einsum("ij,ij->i", (base.mesh.points[tri[:, 1]] - p0[tri[:, 0]]) /
                                 np.linalg.norm(p0[tri[:, 1]] - p0[tri[:, 0]], axis=1)[:, None],
                                 base.mesh.normals[tri[:, 0]]))
        assert np.median(dots) < np.median(dots0) + 0.02


def test_joints_and_landmarks_move_with_the_face(base, people):
    for face in people[:5]:
        w = warp_of(base, face.identity)
        world = face.skeleton.bind_world()[:, :3, 3]
        assert np.allclose(world, w(base.skeleton.bind_world()[:, :3, 3]), atol=1e-9)
        rest = face.evaluate(None).points[0]
        assert np.abs(rest - face.mesh.points).max() < 1e-4  # skinning at rest is the identity
        assert face.landmarks == base.landmarks


@pytest.mark.parametrize("key", ["AU1", "AU4", "AU9", "AU12", "AU15", "AU20", "AU24", "AU43"])
def test_each_au_moves_only_its_region_on_every_identity(base, people, key):
    rest0 = base.evaluate(None).points[0].astype(np.float64)
    d0 = np.linalg.norm(_au(base, {key: 1.0}) - rest0, axis=1)
    region = d0 > 2e-5
    for face in people:
        rest = face.evaluate(None).points[0].astype(np.float64)
        d = np.linalg.norm(_au(face, {key: 1.0}) - rest, axis=1)
        assert d[~region].max(initial=0) < 5e-5, (key, face.identity.name)
        # and it moves its region about as far as on the built-in face
        assert 0.6 < d[region].max() / d0[region].max() < 1.6, (key, face.identity.name)


def test_au43_closes_the_lids_of_every_identity(base, people):
    for face in people:
        closed = _au(face, {"AU43": 1.0})
        rest = face.evaluate(None).points[0].astype(np.float64)
        centres = eye_centres(face)
        skin = face.mesh.part_vertices("skin")
        for side in "LR":
            up, lo = eye_slit_vertices(base, side)        # the same topology
            gap0 = np.linalg.norm(rest[up] - rest[lo], axis=1).max()
            gap = np.linalg.norm(closed[up] - closed[lo], axis=1).max()
            assert gap0 > 0.6 and gap < 0.02 * gap0, (face.identity.name, side, gap0, gap)
            c, r = centres[side]
            eye = part_vertices(base, f"eye_{side}")
            radius = np.linalg.norm(face.mesh.points[eye] - c, axis=1).max()
            for pts in (rest, closed, _au(face, {"AU43": 0.5})):
                assert np.linalg.norm(pts[skin] - c, axis=1).min() >= radius - 1e-3, \
                    (face.identity.name, side)


def test_au26_and_au27_open_the_jaw_of_every_identity(base, people):
    lm = base.landmarks
    up, lo = lm["stomion_upper"], lm["stomion_lower"]
    teeth_lower = part_vertices(base, "teeth_lower")
    for face in people:
        rest = face.evaluate(None).points[0].astype(np.float64)
        assert np.linalg.norm(rest[up] - rest[lo]) < 0.02  # the lips still meet at rest
        g26 = np.linalg.norm(np.diff(_au(face, {"AU26": 1.0})[[up, lo]], axis=0))
        p27 = _au(face, {"AU27": 1.0})
        g27 = np.linalg.norm(p27[up] - p27[lo])
        assert g26 > 1.2 and g27 > g26 + 0.8, face.identity.name
        assert (p27[teeth_lower, 1] - rest[teeth_lower, 1]).mean() < -0.8


def test_au12_pulls_the_corners_up_and_out_on_every_identity(people):
    for face in people:
        rest = face.evaluate(None).points[0]
        d = _au(face, {"AU12": 1.0}) - rest
        for side, sx in (("L", 1), ("R", -1)):
            c = face.landmarks[f"lip_corner_{side}"]
            assert d[c, 1] > 0.2 and d[c, 0] * sx > 0.1, face.identity.name


def test_age_adds_lines_at_rest(base):
    young = apply_identity(base, parse_spec("age=25"))
    old = apply_identity(base, parse_spec("age=80"))
    wy = young.evaluate(None).channel("wrinkle")[0]
    wo = old.evaluate(None).channel("wrinkle")[0]
    assert wy.max() == 0.0 and 0.3 < wo.max() <= 0.6
    lm = base.landmarks
    p = base.mesh.points
    forehead = (p[:, 1] > p[lm["brow_mid_L"], 1] + 1.0) & (p[:, 2] > 6) & (np.abs(p[:, 0]) < 3)
    assert wo[forehead].mean() > 0.1 and wo[p[:, 2] < 0].max() < 0.01  # the face, not the back
    # thinner lips with age: the red of the lips is lower
    a = old.mesh.points[lm["lip_upper"], 1] - old.mesh.points[lm["lip_lower"], 1]
    b = young.mesh.points[lm["lip_upper"], 1] - young.mesh.points[lm["lip_lower"], 1]
    assert a < b - 0.1


def test_cached_identity_loads_the_same_face(base, monkeypatch):
    from facer.identity import cache

    identity = random_identity(3)
    cache.clear_memory()
    built = cache.identity_face(identity, 4000)
    assert cache.cache_path(identity, 4000).exists()
    cache.clear_memory()
    monkeypatch.setattr("facer.identity.apply.apply_identity",
                        lambda *a: pytest.fail("the cached face was rebuilt"))
    loaded = cache.identity_face(identity, 4000)
    assert loaded is not built and loaded.identity.values == identity.values
    assert cache.identity_face(random_identity(3), 4000) is loaded   # in memory by its values
    pose = {"AU12": 0.7, "AU26": 0.5, "AU43": 0.6, "jaw.rx": 0.2}
    a, b = built.evaluate(pose), loaded.evaluate(pose)
    assert np.abs(a.points - b.points).max() == 0.0 and np.abs(a.normals - b.normals).max() == 0
    assert loaded.mesh.materials == built.mesh.materials


def test_a_dof_morphs_one_identity_into_another(base):
    from facer.identity.morph import identity_morph
    from facer.io.clips import load_clip
    from facer.player import Player

    a, b = apply_identity(base, random_identity(1)), apply_identity(base, random_identity(2))
    both = identity_morph(a, b)
    pose = {"AU12": 1.0, "AU43": 1.0}
    for m, ref in ((0.0, a), (1.0, b)):
        got = both.evaluate({**pose, "identity_morph": m}).points[0]
        assert np.abs(got - ref.evaluate(pose).points[0]).max() < 1e-4
    half = both.evaluate({**pose, "identity_morph": 0.5}).points[0]
    mid = 0.5 * (a.evaluate(pose).points[0] + b.evaluate(pose).points[0])
    assert np.abs(half - mid).max() < 1e-3            # AUs interpolate with the face
    clip = load_clip("clips/ageing_smile.toml", both)
    pose = Player(both, clip).pose_at(np.array([0.0, 3.0, 5.9]))
    m = pose.values[:, list(pose.names).index("identity_morph")]
    assert m[0] == 0.0 and 0.2 < m[1] < 0.8 and m[2] == 1.0


def test_au24_presses_the_lips_no_deeper_than_on_the_built_in_face(base, people):
    from facer.face.build import geometry_of

    up, lo = geometry_of(base).skin.slit_vertices("mouth")

    def crossing(face):  # how far the upper lip margin goes below the lower one (cm)
        p = _au(face, {"AU24": 1.0})
        return float(-(p[up, 1] - p[lo, 1]).min())

    ref = crossing(base)
    for face in people:
        assert crossing(face) < ref + 0.03, face.identity.name


def test_identity_travels_with_a_gltf_export(base, tmp_path):
    import json

    from facer.io.faces import describe_face
    from facer.io.gltf import write_glb

    face = apply_identity(base, random_identity(5))
    assert describe_face(face)["identity"]["changed"] == face.identity.changed()
    path = tmp_path / "person.glb"
    write_glb(path, face)
    data = path.read_bytes()
    length = int.from_bytes(data[12:16], "little")
    doc = json.loads(data[20:20 + length])
    extras = doc["extras"]["facer"]["identity"]
    assert extras["name"] == "random:5" and extras["values"]["age"] == face.identity["age"]
    from facer.io.gltf import load_gltf

    back = load_gltf(path)  # a facer re-import is the same person
    assert back.identity.name == "random:5" and back.identity.values == face.identity.values


def test_au26_and_au27_keep_the_teeth_out_of_the_lips_of_every_identity(base, people):
    """The jaw opens on every identity without a tooth passing through the lips, the skin round
    the mouth or the mouth's lining (each tooth's superellipsoid carried to the identity's open
    jaw by its vertices' affine map: no such point inside, ``sum |q / r|^3.2 > 1``)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "face"))
    from face_helpers import tooth_clearances

    from facer.face.build import geometry_of

    g = geometry_of(base)
    teeth = np.concatenate([part_vertices(base, "teeth_upper"),
                            part_vertices(base, "teeth_lower")])
    lining = next(index for decal, index in g.decals if decal.part == "mouth")
    skin = base.mesh.part_vertices("skin")
    p0 = base.mesh.points
    near = skin[(np.abs(p0[skin, 0]) < 4.0) & (np.abs(p0[skin, 1] - g.mouth.y_mid) < 3.0)
                & (p0[skin, 2] > g.mouth.z_front - 4.0)]
    soft = np.concatenate([near, part_vertices(base, "lips"), lining])
    # on the built-in face at rest the carried frames are the built ones
    built = tooth_clearances(g.mouth, p0[soft])
    carried = tooth_clearances(g.mouth, p0[soft], (p0[teeth], p0[teeth]))
    assert np.allclose([c for _, c in built], [c for _, c in carried], rtol=1e-6)
    for face in people:
        for aus in ({"AU26": 1.0}, {"AU27": 1.0}, {"AU26": 0.5}, {"AU25": 1.0, "AU26": 1.0}):
            p = _au(face, aus)
            carried = (p0[teeth], p[teeth])
            for x, clearance in tooth_clearances(g.mouth, p[soft], carried):
                assert clearance > 1.0, (face.identity.name, aus, f"x={x:.2f}", clearance)


@pytest.mark.parametrize("fold", [-1.0, 1.0])
def test_the_lid_fold_shapes_the_lid_and_the_lids_still_close(base, fold):
    """lid_fold at its extremes (with age and adiposity adding to it): the skin between the
    crease and the brow comes down (hooded) or goes up and back (deep-set); the warp stays a
    diffeomorphism with its analytic Jacobian; AU43 still closes the lids, AU5 still opens
    them, and no lid enters the eyeball."""
    spec = f"lid_fold={fold},age={85 if fold > 0 else 18},adiposity={fold}"
    w = warp_of(base, parse_spec(spec))
    p = base.mesh.points
    assert np.linalg.det(w.jacobian(p)).min() > 0.3
    sample = p[:: 7]
    assert np.abs(w.jacobian(sample) - w.numeric_jacobian(sample)).max() < 1e-5
    plain = warp_of(base, parse_spec(f"age={85 if fold > 0 else 18},adiposity={fold}"))
    face = apply_identity(base, parse_spec(spec))
    centres = eye_centres(face)
    skin = face.mesh.part_vertices("skin")
    rest = face.evaluate(None).points[0].astype(np.float64)
    for side in "LR":
        c, r = centres[side]
        lid = base.mesh.points[base.landmarks[f"lid_upper_{side}"]]
        brow = base.mesh.points[base.landmarks[f"brow_mid_{side}"]]
        fold_zone = skin[(np.abs(p[skin, 0] - lid[0]) < 0.6) & (p[skin, 1] > lid[1] + 0.5)
                         & (p[skin, 1] < brow[1] - 0.4) & (p[skin, 2] > lid[2] - 0.4)]
        dy = (w(p[fold_zone]) - plain(p[fold_zone]))[:, 1]
        assert (dy.min() < -0.07) if fold > 0 else (dy.max() > 0.07), (side, dy.min(), dy.max())
        up, lo = eye_slit_vertices(base, side)
        shut = _au(face, {"AU43": 1.0})
        gap0 = np.linalg.norm(rest[up] - rest[lo], axis=1).max()
        assert np.linalg.norm(shut[up] - shut[lo], axis=1).max() < 0.02 * gap0
        wide = _au(face, {"AU5": 1.0})
        assert np.linalg.norm(wide[up] - wide[lo], axis=1).max() > gap0 + 0.1
        radius = np.linalg.norm(face.mesh.points[part_vertices(base, f"eye_{side}")] - c,
                                axis=1).max()
        for pts in (rest, shut, wide, _au(face, {"AU43": 0.5})):
            assert np.linalg.norm(pts[skin] - c, axis=1).min() >= radius - 1e-3, side


def test_the_neck_varies_below_the_jaw_and_the_head_joint_stays(base):
    """neck_width scales the neck about its axis below the jaw, neck_length lowers its base;
    the head above the jaw, the head and jaw joints stay where the rest of the identity puts
    them, and skinning at rest is still the identity; sex and adiposity drive the neck too."""
    p = base.mesh.points
    skin = base.mesh.part_vertices("skin")
    neck = skin[p[skin, 1] < -15.0]
    head = np.flatnonzero(p[:, 1] > -7.0)
    names = base.skeleton.names

    def width(face):
        q = face.mesh.points[neck]
        return np.ptp(q[:, 0])

    w0 = width(base)
    thick = apply_identity(base, parse_spec("neck_width=1"))
    slender = apply_identity(base, parse_spec("neck_width=-1"))
    assert width(thick) > 1.08 * w0 and width(slender) < 0.92 * w0
    long = apply_identity(base, parse_spec("neck_length=1"))
    assert long.mesh.points[neck, 1].min() < p[neck, 1].min() - 1.0
    for face in (thick, slender, long):
        assert np.abs(face.mesh.points[head] - p[head]).max() < 1e-9
        world = face.skeleton.bind_world()[:, :3, 3]
        base_world = base.skeleton.bind_world()[:, :3, 3]
        for j in ("head", "jaw", "eye_L", "eye_R"):
            assert np.allclose(world[names.index(j)], base_world[names.index(j)], atol=1e-9)
        rest = face.evaluate(None).points[0]
        assert np.abs(rest - face.mesh.points).max() < 1e-4
        turned = face.evaluate(face.au_map.to_pose({"AU51": 1.0}, face.dofs)).points[0]
        assert np.all(np.isfinite(turned)) and np.abs(turned - rest).max() > 0.5
    w = warp_of(base, parse_spec("neck_width=1,neck_length=1,adiposity=1,sex=-1,age=85"))
    assert np.linalg.det(w.jacobian(p)).min() > 0.3
    sample = p[:: 7]
    assert np.abs(w.jacobian(sample) - w.numeric_jacobian(sample)).max() < 1e-5
    man = apply_identity(base, parse_spec("sex=-1,adiposity=0.5"))
    woman = apply_identity(base, parse_spec("sex=1"))
    assert width(man) > 1.1 * width(woman)


def _width(face, y: float) -> float:
    """The face's width (cm) at height ``y``: its front half's skin within 3 mm of ``y``."""
    p = face.mesh.points.astype(np.float64)
    q = p[face.mesh.part_vertices("skin")]
    s = q[(np.abs(q[:, 1] - y) < 0.3) & (q[:, 2] > 2.0)]
    return float(2.0 * np.abs(s[:, 0]).max())


def test_a_feminine_face_tapers_to_the_chin(base):
    """Below the mouth a feminine face is narrow for its cheekbones (width 1.5 cm below the
    stomion over the bizygomatic width: 0.72 at sex=1, against 0.86 for the default face); a
    masculine one is broader there than the default (0.95), and sex=0 warps nothing."""
    lm = base.landmarks

    def taper(face):
        p = face.mesh.points
        zy = abs(p[lm["zygion_L"], 0] - p[lm["zygion_R"], 0])
        return _width(face, p[lm["stomion_upper"], 1] - 1.5) / zy

    feminine = apply_identity(base, parse_spec("sex=1"))
    masculine = apply_identity(base, parse_spec("sex=-1"))
    assert taper(feminine) < 0.78 < taper(base) - 0.05
    assert taper(masculine) > taper(base) + 0.05
    w = warp_of(base, parse_spec("sex=0"))
    assert np.abs(w(base.mesh.points) - base.mesh.points).max() < 1e-12


def test_feminine_brows_are_finer_and_arched(base):
    """The brows' height (top to bottom edge) at the middle and two thirds out: at sex=1 under
    0.85 and 0.92 of the default face's, at sex=-1 over it; the feminine tail falls more from
    the peak than the default's (the middle's scaling alone thinned them less and left them
    straight)."""
    brows = part_vertices(base, "brows")

    def profile(face):
        p = face.mesh.points.astype(np.float64)[brows]
        p = p[p[:, 0] > 0]
        near = [p[np.abs(p[:, 0] - x) < 0.15] for x in (3.2, 4.0, 4.6)]
        return [float(np.ptp(n[:, 1])) for n in near], [float(n[:, 1].mean()) for n in near]

    (h0, y0), (h1, y1), (hm, _) = (profile(apply_identity(base, parse_spec(s)))
                                   for s in ("sex=0", "sex=1", "sex=-1"))
    assert h1[0] < 0.85 * h0[0] and h1[1] < 0.92 * h0[1], (h0, h1)
    assert hm[0] > h0[0] and hm[1] > h0[1], (h0, hm)   # masculine ones heavier
    assert y1[0] - y1[2] > (y0[0] - y0[2]) + 0.05


@pytest.mark.render
def test_the_eye_sockets_follow_every_identity(base):
    """The eye's socket is warped with the face: on large, hooded, aged eyes nothing shows
    through the fissure's corners (at most 5 pixels of 256x256 per view) and the closed lids
    cover the socket."""
    from face_helpers import part_ids, seen_through_eye_corners

    from facer.render.masks import PART_IDS

    face = apply_identity(base, parse_spec("eye_size=1,lid_fold=1,age=85"))
    for aus, camera in (({}, "35,6"), ({}, "35,20"), ({"AU43": 1.0}, "front")):
        frame = face.evaluate(face.au_map.to_pose(aus, face.dofs) if aus else None)
        ids = part_ids(face, frame, camera)
        assert seen_through_eye_corners(ids, ("ears", "hair", "mouth")) <= 5, camera
        shown = np.count_nonzero(ids == PART_IDS["socket"])
        assert shown == 0 if aus else shown > 10, (camera, shown)   # at the open eyes' corners
