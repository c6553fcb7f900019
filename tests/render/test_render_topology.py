"""The open-edge rings kept per topology (facer.render.topology): the cached answer is the
computed one, a different topology is computed anew, winding does not matter."""

from __future__ import annotations

import numpy as np
import pytest

from facer.render import topology
from facer.render.topology import OPEN_EDGE_RINGS, near_open_edges, open_edges_key, split_parts


@pytest.fixture
def fresh(tmp_path, monkeypatch):
    """An empty disk cache and an empty memory."""
    monkeypatch.setenv("FACER_CACHE_DIR", str(tmp_path / "cache"))
    topology.clear_memory()
    yield tmp_path / "cache"
    topology.clear_memory()


def _sheet(n: int = 32) -> np.ndarray:
    """(2 (n-1)^2, 3) triangles of an n x n vertex grid: an open sheet, its rim an open edge."""
    v = np.arange(n * n).reshape(n, n)
    a, b, c, d = v[:-1, :-1].ravel(), v[:-1, 1:].ravel(), v[1:, :-1].ravel(), v[1:, 1:].ravel()
    return np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])


def test_a_closed_part_has_no_open_edge(rig, fresh):
    parts = split_parts(rig.mesh, len(rig.mesh.triangles))
    skin = np.asarray(rig.mesh.triangles, np.int64)[parts["skin"]]
    assert not near_open_edges(skin, OPEN_EDGE_RINGS).any()
    assert not near_open_edges(skin, OPEN_EDGE_RINGS, cache=False).any()


def test_the_cached_rings_are_the_computed_ones(fresh):
    tris = _sheet()
    computed = near_open_edges(tris, OPEN_EDGE_RINGS, cache=False)
    assert 0 < computed.sum() < len(tris)          # the rim's rings: some near, most not
    first = near_open_edges(tris, OPEN_EDGE_RINGS)
    assert np.array_equal(first, computed)
    assert near_open_edges(tris, OPEN_EDGE_RINGS) is first       # from memory
    assert not first.flags.writeable                 # shared: nobody may change it
    assert [p.name[:11] for p in fresh.iterdir()] == ["open-edges-"]
    topology.clear_memory()
    from_disk = near_open_edges(tris, OPEN_EDGE_RINGS)
    assert from_disk is not first and np.array_equal(from_disk, computed)


def test_another_topology_is_computed_anew(fresh):
    tris = _sheet()
    a = near_open_edges(tris, OPEN_EDGE_RINGS)
    # the same number of triangles, one in the middle moved onto the first: a hole there
    other = tris.copy()
    other[len(other) // 4] = (0, 1, 33)
    b = near_open_edges(other, OPEN_EDGE_RINGS)
    assert open_edges_key(other, OPEN_EDGE_RINGS).digest() != \
        open_edges_key(tris, OPEN_EDGE_RINGS).digest()
    assert b is not a
    assert np.array_equal(b, near_open_edges(other, OPEN_EDGE_RINGS, cache=False))
    assert not np.array_equal(a, b)
    # fewer rings is another answer too
    c = near_open_edges(tris, 1)
    assert np.array_equal(c, near_open_edges(tris, 1, cache=False)) and c.sum() < a.sum()
    assert len(list(fresh.iterdir())) == 3


def test_winding_and_dtype_share_an_entry(fresh):
    tris = _sheet()
    a = near_open_edges(tris, OPEN_EDGE_RINGS)
    rewound = tris[:, [0, 2, 1]].astype(np.int32)
    assert near_open_edges(rewound, OPEN_EDGE_RINGS) is a
    assert np.array_equal(a, near_open_edges(rewound, OPEN_EDGE_RINGS, cache=False))


def test_a_damaged_entry_is_recomputed(fresh):
    tris = _sheet()
    near_open_edges(tris, OPEN_EDGE_RINGS)
    (entry,) = fresh.iterdir()
    entry.write_bytes(b"not an array")
    topology.clear_memory()
    assert np.array_equal(near_open_edges(tris, OPEN_EDGE_RINGS),
                          near_open_edges(tris, OPEN_EDGE_RINGS, cache=False))


def test_caching_off_still_answers(monkeypatch):
    monkeypatch.setenv("FACER_CACHE_DIR", "")
    topology.clear_memory()
    tris = _sheet()
    assert np.array_equal(near_open_edges(tris, OPEN_EDGE_RINGS),
                          near_open_edges(tris, OPEN_EDGE_RINGS, cache=False))
    topology.clear_memory()
