"""Identities on the batch identity axis: every spec the other commands take, seeded random
identities per sampled item, labels with the identity's values, kept faces, the on-disk
identity cache, and the same bytes on both engines."""

from __future__ import annotations

import hashlib
import json
import textwrap

import pytest

from batch_helpers import tree, write_sweep

AUNT = textwrap.dedent("""\
    description = "a woman in her late fifties"
    [identity]
    sex = 0.9
    age = 58
    melanin = 0.45
    """)


def _load(folder, text):
    from facer.batch.sweep import load_sweep

    return load_sweep(write_sweep(folder, text))


def test_every_identity_spec_on_the_axes(tmp_path, monkeypatch):
    """NAME, FILE.toml (relative to the sweep, whatever the working folder), random:SEED and
    key=value name the identities `--identity` names; the identity file enters the hash."""
    from facer.batch.items import expand
    from facer.batch.sweep import identity_of
    from facer.identity import parse_spec

    (tmp_path / "ids").mkdir()
    (tmp_path / "ids" / "aunt.toml").write_text(AUNT)
    monkeypatch.chdir(tmp_path / "ids")            # not the sweep's folder
    text = ('name = "x"\n[axes]\nidentity = ["builtin", "old_woman", "ids/aunt.toml", '
            '"random:7", "age=70,melanin=0.8"]\n')
    sweep = _load(tmp_path, text)
    assert [it.identity for it in expand(sweep)] == list(sweep.axes["identity"])
    kinds = [identity_of(spec, sweep.base) for spec in sweep.axes["identity"]]
    assert [k for k, _, _ in kinds] == ["builtin"] + ["identity"] * 4
    _, aunt, path = kinds[2]
    assert path == tmp_path / "ids" / "aunt.toml"
    assert aunt.values == parse_spec(path).values and aunt["age"] == 58.0
    for spec, (_, ident, _) in zip(["old_woman", "random:7", "age=70,melanin=0.8"],
                                   [kinds[1], kinds[3], kinds[4]]):
        assert ident.values == parse_spec(spec).values
    before = sweep.sha256
    (tmp_path / "ids" / "aunt.toml").write_text(AUNT.replace("age = 58", "age = 59"))
    assert _load(tmp_path, text).sha256 != before


def test_sampled_random_identities_follow_the_stated_rule(tmp_path):
    """`identity = "random"` gives item i the spec random:N, N the first 31 bits of
    sha256("SEED:i"); a larger count keeps the items, another seed changes them."""
    from facer.batch.items import expand

    text = 'name = "x"\n[sample]\ncount = {n}\nseed = {seed}\nidentity = {ids}\n'
    items = expand(_load(tmp_path, text.format(n=40, seed=7, ids='"random"')))
    for it in items:
        n = int.from_bytes(hashlib.sha256(f"7:{it.index}".encode()).digest()[:4], "big") >> 1
        assert it.identity == f"random:{n}"
    assert len({it.identity for it in items}) == 40
    assert expand(_load(tmp_path, text.format(n=10, seed=7, ids='"random"'))) == items[:10]
    other = expand(_load(tmp_path, text.format(n=10, seed=8, ids='"random"')))
    assert not {it.identity for it in other} & {it.identity for it in items}
    mixed = expand(_load(tmp_path, text.format(n=200, seed=1,
                                               ids='["random", "young_man", "builtin"]')))
    counts = {"random": 0, "young_man": 0, "builtin": 0}
    for it in mixed:
        counts["random" if it.identity.startswith("random:") else it.identity] += 1
    assert all(40 < c < 95 for c in counts.values()), counts


@pytest.fixture()
def fresh_cache(tmp_path, monkeypatch):
    """An empty on-disk identity cache, no faces kept in this process (nor after)."""
    from facer.batch.worker import clear_caches
    from facer.identity.cache import clear_memory

    cache = tmp_path / "cache"
    monkeypatch.setenv("FACER_CACHE_DIR", str(cache))
    clear_caches()
    clear_memory()
    yield cache
    clear_caches()
    clear_memory()


IDENTITY_SWEEP = textwrap.dedent("""\
    name = "ids"
    size = [48, 48]
    aa = "none"
    resolution = 2000
    [axes]
    expression = ["aus:12C+26", "neutral"]
    identity = ["random:3", "old_woman", "builtin"]
    """)


@pytest.mark.render
def test_labels_kept_faces_and_the_disk_cache(tmp_path, fresh_cache, monkeypatch):
    """Labels carry the identity's name and every parameter; a worker builds each identity
    once (and with only one face kept, rebuilds without changing a byte); a fresh worker
    loads the identity from the disk cache instead of warping it, with the same bytes."""
    import facer.identity.apply as apply_mod
    from facer.batch import worker
    from facer.batch.items import expand
    from facer.identity import parse_spec
    from facer.identity.cache import clear_memory
    from facer.render.masks import read_mask_png

    built = []
    real = apply_mod.apply_identity

    def counting(face, identity, materials=None):
        built.append(identity.name)
        return real(face, identity, materials)

    monkeypatch.setattr(apply_mod, "apply_identity", counting)
    sweep = _load(tmp_path, IDENTITY_SWEEP)
    items = expand(sweep)
    first = {it.id: worker.render_item(sweep, it) for it in items}
    assert sorted(built) == ["old_woman", "random:3"]       # once each, for two items each
    faces = [p for p in fresh_cache.glob("identity-*.npy") if "colours" not in p.name]
    assert len(faces) == 2                                   # their warped arrays, on disk
    labels = {it.identity: json.loads(first[it.id][f"labels/{it.id}.json"]) for it in items}
    for spec, name in [("random:3", "random:3"), ("old_woman", "old_woman"),
                       ("builtin", "builtin")]:
        ident = labels[spec]["identity"]
        want = parse_spec(None if spec == "builtin" else spec).values
        assert ident["name"] == name and ident["resolution"] == 2000
        assert ident["values"].keys() == want.keys()
        assert all(abs(ident["values"][k] - v) <= 5e-5 for k, v in want.items())
        assert labels[spec]["render"]["face_resolution"] == 2000
    assert labels["old_woman"]["identity"]["values"]["age"] == 72.0
    pictures = {it.identity: first[it.id][f"images/{it.id}.png"] for it in items
                if it.expression == "neutral"}
    assert len(set(pictures.values())) == 3                  # three people, three pictures
    for it in items:                                         # every mask sees a face
        ids = read_mask_png(first[it.id][f"masks/{it.id}.png"])
        assert ids[24, 24] != 0 and ids[0, 0] == 0

    monkeypatch.setattr(worker, "KEEP_FACES", 1)             # evicted between every item
    worker.clear_caches()
    some = [items[1], items[0], items[4]]                     # old_woman, random:3, old_woman
    assert [it.identity for it in some] == ["old_woman", "random:3", "old_woman"]
    assert {it.id: worker.render_item(sweep, it) for it in some} == \
        {it.id: first[it.id] for it in some}
    worker.clear_caches()
    clear_memory()                                           # a new process, a warm disk
    built.clear()
    assert worker.render_item(sweep, items[3]) == first[items[3].id]   # random:3, neutral
    assert built == []

    from facer.batch.run import dry_run                      # the estimate counts identities

    worker.clear_caches()
    est = dry_run(sweep, tmp_path / "ds", workers=1)
    assert (est.to_render, est.identities) == (6, 3) and est.identity_seconds > 0
    assert est.seconds == pytest.approx(est.setup_seconds + 6 * est.seconds_per_item
                                        + 2 * est.identity_seconds)
    assert not (tmp_path / "ds").exists()


@pytest.mark.render
def test_identities_give_the_same_bytes_on_both_engines(tmp_path, fresh_cache):
    """A sampled sweep with random identities: a Dask LocalCluster of 2 (gathering the
    bytes; its workers load the identities from the disk cache the first run filled) writes
    the folder the local engine writes (test_batch_engines compares a process pool)."""
    from facer.batch.run import run_batch

    sweep = _load(tmp_path, IDENTITY_SWEEP.split("[axes]")[0] + textwrap.dedent("""\
        [sample]
        count = 2
        seed = 5
        identity = "random"
        aus = { AU12 = [0, 1] }
        """))
    ref = tmp_path / "one"
    assert run_batch(sweep, ref, engine="local", workers=1).rendered == 2
    specs = [json.loads(line)["spec"]["identity"]
             for line in (ref / "labels.jsonl").read_text().splitlines()]
    assert len(set(specs)) == 2 and all(s.startswith("random:") for s in specs)
    pytest.importorskip("dask.distributed", reason="the dask extra is not installed")
    dask = tmp_path / "dask"
    assert run_batch(sweep, dask, engine="dask", workers=2, gather=True).rendered == 2
    assert tree(dask) == tree(ref)


def test_chunks_keep_an_identity_together(tmp_path):
    """Work goes out with the items of one identity together, every item exactly once."""
    from facer.batch.engines import chunked
    from facer.batch.items import expand

    sweep = _load(tmp_path, 'name = "x"\n[axes]\nexpression = ["neutral", "aus:12C", "aus:4B"]\n'
                            'identity = ["builtin", "random:1", "old_man"]\n'
                            'camera = ["front", "profile"]\n')
    items = expand(sweep)
    chunks = chunked(items, 6)
    assert [{it.identity for it in c} for c in chunks] == [{"builtin"}, {"random:1"},
                                                           {"old_man"}]
    assert sorted(it.index for c in chunks for it in c) == list(range(18))
    assert [it.index for it in chunks[1]] == [2, 3, 8, 9, 14, 15]


def test_a_pool_of_random_people(tmp_path):
    """`identity = { random = N }`: every item is one of N people, person k being
    random:<first 31 bits of sha256("SEED:pool:k")>; a bad pool is a located error."""
    from facer.batch.items import expand
    from facer.errors import FacerError

    text = 'name = "x"\n[sample]\ncount = 300\nseed = 4\nidentity = {pool}\n'
    items = expand(_load(tmp_path, text.format(pool="{ random = 5 }")))
    people = {f"random:{int.from_bytes(hashlib.sha256(f'4:pool:{k}'.encode()).digest()[:4], 'big') >> 1}"
              for k in range(5)}
    seen = [it.identity for it in items]
    assert set(seen) == people and min(seen.count(p) for p in people) > 30
    for bad, where in [("{ random = 0 }", ":5:23:"), ("{ randm = 5 }", ":5:14:")]:
        with pytest.raises(FacerError) as info:
            _load(tmp_path, text.format(pool=bad))
        assert "sweep.toml" + where in str(info.value), str(info.value)


@pytest.mark.render
def test_masks_come_from_the_picture_pass_unless_the_face_has_translucent_parts(tmp_path):
    """The built-in face and an aged identity (brows thinned, drawn opaque) get their masks
    from the picture's pass; a face with a translucent part gets the separate mask pass.
    Either way the mask names the brows."""
    import copy
    import dataclasses

    import numpy as np

    from facer.batch import worker
    from facer.batch.items import expand
    from facer.render.masks import PART_IDS, PartMasks, read_mask_png

    sweep = _load(tmp_path, 'name = "m"\nsize = [96, 96]\naa = "none"\nresolution = 2000\n'
                            '[axes]\nidentity = ["builtin", "age=80"]\n')
    for it in expand(sweep):
        kept, _ = worker._kept(sweep, it.identity)
        scene, masks = worker._scene(sweep, kept, sweep.size)
        assert masks is None and scene.ids is not None
        ids = read_mask_png(worker.render_item(sweep, it)[f"masks/{it.id}.png"])
        assert np.count_nonzero(ids == PART_IDS["brows"]) > 20
    face = copy.copy(kept.face)
    face.mesh = dataclasses.replace(face.mesh, materials={**face.mesh.materials,
                                                          "hair": {"opacity": 0.7}})
    scene, masks = worker._scene(sweep, worker._Kept(face, {}), sweep.size)
    assert isinstance(masks, PartMasks) and scene.ids is None
    scene.render(face.evaluate(None))
    ids, _ = worker._ids_and_depth(sweep, scene, masks, face.evaluate(None))
    assert np.count_nonzero(ids == PART_IDS["brows"]) > 20
