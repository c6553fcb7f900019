"""Hair styles of identities: geometry on the built face, motion, the random model, masks."""

from __future__ import annotations

import numpy as np
import pytest

from facer.face import hair as hair_mod
from facer.face.build import geometry_of, part_vertices
from facer.identity import apply_identity, parse_spec, random_identity
from facer.identity.hairstyle import hair_style

STYLES = ("hair_length=0", "hair_length=0.25", "hair_length=1", "hair_recession=0.5",
          "hair_recession=1", "hair_length=0.85,hair_recession=0.4")


def _lift(rows):
    return np.broadcast_to(np.asarray(rows._decal.lift, float), rows.index.shape)


def test_the_default_style_is_the_built_face_s_hair(base):
    assert hair_style(base, parse_spec("sex=0.5,age=60")) is None
    d0 = next(d for d, _ in geometry_of(base).decals if d.part == "hair")
    d1 = hair_mod.hair_decal(geometry_of(base).skin, style=hair_mod.HairStyle(0.5, 0.0))
    assert np.array_equal(d0.tri, d1.tri) and np.array_equal(d0.bary, d1.bary)
    assert np.array_equal(d0.lift, d1.lift)


@pytest.mark.parametrize("spec", STYLES)
def test_every_style_keeps_the_hair_topology_and_lies_on_or_under_the_scalp(base, spec):
    rows = hair_style(base, parse_spec(spec))
    d0 = next(d for d, _ in geometry_of(base).decals if d.part == "hair")
    assert np.array_equal(rows._decal.triangles, d0.triangles)
    assert np.all(np.isfinite(rows.points)) and np.allclose(np.linalg.norm(rows.normals, axis=1),
                                                            1.0, atol=1e-6)
    lift = _lift(rows)
    assert lift.max() < 2.6 and lift.min() >= hair_mod.HIDE - 1e-9
    face = apply_identity(base, parse_spec(spec))
    assert np.array_equal(face.mesh.triangles, base.mesh.triangles)


def test_styles_change_the_hair_as_documented(base):
    p0 = base.mesh.points
    idx = part_vertices(base, "hair")
    rest = _lift(hair_style(base, parse_spec("hair_length=0.5,hair_recession=0.01")))
    shaved = _lift(hair_style(base, parse_spec("hair_length=0")))
    crop = _lift(hair_style(base, parse_spec("hair_length=0.25")))
    assert shaved.max() <= hair_mod.STUBBLE + 1e-9 and shaved.min() > 0.05   # stubble
    assert 0.15 < crop.max() < 0.5 * rest.max()
    longer = hair_style(base, parse_spec("hair_length=1"))
    back = p0[idx, 2] < -3.0
    # longer hair: down to the nape at the back, thicker at the crown
    assert longer.points[back & (_lift(longer) > 0.1), 1].min() < \
        p0[idx][back & (rest > 0.1), 1].min() - 3.0
    assert _lift(longer).max() > 1.4 * rest.max()
    # recession 1: nothing over the top of the head and the forehead shows; a fringe round
    # the back stays
    bald = hair_style(base, parse_spec("hair_recession=1"))
    assert np.all(_lift(bald)[bald.points[:, 1] > 9.0] < 0)
    assert np.all(rest[p0[idx, 1] > 9.0] > 0)
    assert np.count_nonzero(_lift(bald)[back] > 0.2) > 0.3 * np.count_nonzero(back)
    receded = hair_style(base, parse_spec("hair_recession=0.4"))
    front = (p0[idx, 2] > 4.0)
    edge = lambda r: r.points[front & (_lift(r) > 0.02), 1].min()  # noqa: E731
    assert edge(receded) > edge(hair_style(base, parse_spec("hair_recession=0.01"))) + 1.0


@pytest.mark.parametrize("spec", ["hair_recession=1", "hair_length=1", "hair_length=0",
                                  "hair_length=0.9,hair_recession=0.45"])
def test_the_styled_hair_moves_with_the_forehead(base, spec):
    """Every visible styled hair vertex a muscle moves is in that muscle's target (the target
    keeps the built face's vertices), and follows the skin there: the frontalis lifts it."""
    g = geometry_of(base)
    ns = g.n_skin
    identity = parse_spec(spec)
    rows = hair_style(base, identity)
    seen = _lift(rows) > 0
    face = apply_identity(base, identity)
    lifted = 0.0
    for t in base.morphs.targets:
        d = np.zeros((base.morphs.n_vertices, 3))
        d[t.indices] = t.positions
        if not np.any(d[:ns]):
            continue
        moved = np.linalg.norm(rows.over(g.points[:ns] + d[:ns])[0] - rows.points, axis=1)
        kept = np.isin(rows.index, t.indices)
        assert moved[seen & ~kept].max(initial=0.0) < 1e-3, (spec, t.name)
        if t.name.startswith("frontalis"):
            lifted = max(lifted, moved[seen & kept].max(initial=0.0))
    if identity["hair_recession"] < 0.5:        # a hairline on the forehead
        assert lifted > 0.005
        hair = part_vertices(base, "hair")
        up = face.evaluate(face.au_map.to_pose({"AU1": 1.0, "AU2": 1.0}, face.dofs)).points[0]
        rest = face.evaluate(None).points[0]
        assert (up[hair, 1] - rest[hair, 1]).max() > 0.005


def test_random_styles_follow_sex_and_age():
    people = [random_identity(s) for s in range(400)]
    assert random_identity(11).values == random_identity(11).values
    men = [p for p in people if p["sex"] < 0]
    women = [p for p in people if p["sex"] > 0]
    young_men = [p for p in men if p["age"] < 35]
    old_men = [p for p in men if p["age"] > 55]
    bald = lambda group: np.mean([p["hair_recession"] > 0.3 for p in group])  # noqa: E731
    assert bald(old_men) > 0.4 and bald(old_men) > 2.0 * bald(young_men)
    assert bald(women) < 0.05
    assert np.mean([p["hair_length"] for p in women]) > 0.75
    assert np.mean([p["hair_length"] for p in men]) < 0.5
    styles = {round(p["hair_length"] * 4) for p in men}
    assert {0, 1, 2} <= styles                     # shaved, close crop and short all occur
    assert all(p["hair_length"] <= 0.5 + 1e-9 for p in men if p["hair_recession"] >= 0.5)


def test_the_shipped_identities_have_their_styles():
    from facer.identity.params import load_identity_file, shipped_identities

    got = {name: load_identity_file(path)[0] for name, path in shipped_identities().items()}
    assert got["old_man"]["hair_recession"] > 0.7
    assert got["redhead"]["hair_length"] > 0.8 and got["young_man"]["hair_length"] < 0.3
    assert {round(i["hair_length"], 2) for i in got.values()} != {0.5}


def test_a_shaved_head_is_stubble_coloured():
    from facer.identity.appearance import colours_lab

    short, shaved = colours_lab(parse_spec("hair_melanin=1")), \
        colours_lab(parse_spec("hair_melanin=1,hair_length=0"))
    # black hair shaved: between the hair and the skin
    assert short["hair"][0] < shaved["hair"][0] < short["skin"][0]
    assert np.allclose(colours_lab(parse_spec("hair_length=0.3"))["hair"],
                       colours_lab(parse_spec(None))["hair"])


@pytest.mark.render
def test_every_style_masks_as_hair(base):
    """Batch masks name the styled hair "hair" where it shows: a shaved head's stubble still
    covers the scalp, a bald top shows skin, longer hair covers more of the back."""
    from facer.render import Scene
    from facer.render.masks import PART_IDS, PartMasks

    def hair_pixels(spec, camera):
        face = base if spec is None else apply_identity(base, parse_spec(spec))
        scene = Scene(face, camera=camera, size=(72, 72), aa="none", wrinkle_map_size=32)
        try:
            ids, _ = PartMasks(scene).render(face.evaluate(None))
        finally:
            scene.close()
        return np.count_nonzero(ids == PART_IDS["hair"])

    front = {s: hair_pixels(s, "front") for s in (None, "hair_length=0", "hair_recession=1")}
    assert front[None] > 100
    assert front["hair_length=0"] > 0.7 * front[None]
    assert front["hair_recession=1"] < 0.25 * front[None]
    back0, back1 = hair_pixels(None, "180,0"), hair_pixels("hair_length=1", "180,0")
    assert back1 > 1.2 * back0


@pytest.mark.render
def test_the_longest_hair_falls_over_the_ears_and_frames_the_face(base):
    """hair_length 1 is a bob: from either side, from behind and from 60 and 130 degrees no ear
    shows (the hair stands off the head over them), and from the front the hair comes down
    beside the cheeks (hair below the eyes' level, where the short style has none); at 0.5
    the ears show."""
    from facer.render import Scene
    from facer.render.masks import PART_IDS, PartMasks

    def ids(face, camera):
        scene = Scene(face, camera=camera, size=(96, 96), aa="none", wrinkle_map_size=32)
        try:
            got, _ = PartMasks(scene).render(face.evaluate(None))
            return got.reshape(96, 96)
        finally:
            scene.close()

    long = apply_identity(base, parse_spec("sex=0.9,hair_length=1"))
    short = apply_identity(base, parse_spec("sex=0.9,hair_length=0.5"))
    for camera in ("90,0", "-90,0", "180,0", "130,0", "60,10"):
        assert np.count_nonzero(ids(short, camera) == PART_IDS["ears"]) > 40, camera
        assert np.count_nonzero(ids(long, camera) == PART_IDS["ears"]) == 0, camera
    bald = apply_identity(base, parse_spec("hair_length=1,hair_recession=1"))
    for camera in ("90,0", "180,0"):   # a bald top's long fringe covers them too
        assert np.count_nonzero(ids(bald, camera) == PART_IDS["ears"]) == 0, camera
    lower = slice(48, 96)   # the front view's lower half: below the eyes
    beside = {name: np.count_nonzero(ids(f, "front")[lower] == PART_IDS["hair"])
              for name, f in (("long", long), ("short", short))}
    assert beside["short"] == 0 and beside["long"] > 150, beside


@pytest.mark.parametrize("length, gone_by", [(0.5, 0.7), (1.0, 0.75)])
def test_receding_hair_leaves_no_speck(base, length, gone_by):
    """From a full hairline to bald, the hair that shows (above the skin's rim lift) is one
    piece, except for the forelock: as the bald crown meets the receding temples (recession
    ~0.6) the hair on the front of the top is left as an island, which shrinks and thins away
    as the band closes, gone by 0.7 (0.75 for the longest hair, whose band is wider: a narrow
    band sinks into the skin; at length 1 a speck of 8 vertices stayed at 0.75): never a
    full-thickness speck."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    skin = geometry_of(base).skin
    phi = np.degrees(np.linspace(-np.pi, np.pi, hair_mod.COLUMNS, endpoint=False))
    last = None
    for rec in np.arange(0.0, 1.0001, 0.01):
        decal = hair_mod.hair_decal(skin, style=hair_mod.HairStyle(length, float(rec)))
        lift = np.broadcast_to(np.asarray(decal.lift, float), (decal.n,))
        up = lift > hair_mod.H0 + 0.005        # above the rim's lift: the hair shows
        shown = np.flatnonzero(up)
        t = decal.triangles
        a = np.concatenate([t[:, 0], t[:, 1], t[:, 2]])
        b = np.concatenate([t[:, 1], t[:, 2], t[:, 0]])
        keep = up[a] & up[b]
        graph = coo_matrix((np.ones(keep.sum()), (a[keep], b[keep])), shape=(decal.n, decal.n))
        _, label = connected_components(graph, directed=False)
        pieces = sorted((shown[label[shown] == k] for k in np.unique(label[shown])), key=len)
        where = f"hair_length={length},hair_recession={rec:.2f}"
        assert len(pieces) <= 2, where
        if len(pieces) == 2:
            island = pieces[0]
            assert round(rec, 2) < gone_by, where
            assert np.abs(phi[(island - 1) % hair_mod.COLUMNS]).max() < 40.0, where
            assert last is None or len(island) <= last, where          # it only shrinks
            if len(island) < 150:
                assert lift[island].max() < 2 / 3 * lift[pieces[1]].max(), where
            last = len(island)
        elif last is not None:
            last = 0


def test_a_bald_fringe_tapers_down_toward_the_temple(base):
    """Bald on top (recession 1), the fringe's upper edge falls toward its front end before
    the ear, down to the sideburn, instead of rising to a tuft at the temple."""
    from facer.face.sculpt import RAY_ORIGIN

    rows = hair_style(base, parse_spec("hair_recession=1"))
    shown = _lift(rows) > 0.05
    q = rows.points - np.asarray(RAY_ORIGIN, float)
    phi = np.abs(np.degrees(np.arctan2(q[:, 0], q[:, 2])))

    def top(lo, hi):
        return rows.points[shown & (phi >= lo) & (phi < hi), 1].max()

    assert top(55, 80) < top(85, 100) - 0.5
    assert top(85, 100) < 7.5


@pytest.mark.render
def test_a_morph_from_a_crop_to_a_bob_keeps_the_hair_on_the_head(base):
    """Blending a crop's hair vertices into a bob's along straight lines cuts into the head
    (the bob's rows reach the jaw): from the side, skin showed through the hair mid-morph (704,
    581 and 118 pixels of 128x128 at 0.3, 0.5, 0.7). The morph passes through the style
    between the two instead: no skin inside the hair's outline."""
    from face_helpers import part_ids
    from scipy import ndimage

    from facer.identity import HAIR_PATH, _hair_path
    from facer.identity.morph import MORPH_DOF, identity_morph
    from facer.render.masks import PART_IDS

    ia, ib = parse_spec("hair_length=0.2"), parse_spec("sex=0.8,hair_length=1")
    a, b = apply_identity(base, ia), apply_identity(base, ib)
    path = _hair_path(base, a, b, ia, ib)
    assert [w for w, _, _ in path] == list(HAIR_PATH)
    face = identity_morph(a, b, path=path)
    for m in (0.3, 0.5, 0.7):
        v = face.dofs.defaults.copy()
        v[face.dofs.index(MORPH_DOF)] = m
        ids = part_ids(face, face.evaluate(v[None]), "90,0", 128)
        hair = ids == PART_IDS["hair"]
        assert np.count_nonzero(hair) > 1500, m      # the hair is there (3745..5256 px)
        inside = ndimage.binary_fill_holes(hair) & (ids == PART_IDS["skin"])
        assert np.count_nonzero(inside) == 0, m      # (an ear may show inside: not skin)
    # the ends are the two faces; one style on both sides needs no path
    assert _hair_path(base, a, apply_identity(base, ia), ia, ia) == []
