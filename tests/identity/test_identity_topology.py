"""Every identity of the built-in face shares its topology, so a new identity's scene finds
the open-edge rings of the last one (facer.render.topology) instead of computing them."""

from __future__ import annotations

import numpy as np

RESOLUTION = 4000  # the identity tests' resolution (tests/identity/conftest.py)


def test_a_new_identity_hits_the_open_edge_rings_of_the_last(base):
    from facer.identity import identity_face
    from facer.render import topology

    other = identity_face("old_man", RESOLUTION)
    assert not np.allclose(other.mesh.points, base.mesh.points)
    parts = topology.split_parts(base.mesh, len(base.mesh.triangles))
    theirs = topology.split_parts(other.mesh, len(other.mesh.triangles))
    assert theirs.keys() == parts.keys()
    topology.clear_memory()
    try:
        for name, index in parts.items():
            first = topology.near_open_edges(base.mesh.triangles[index], topology.OPEN_EDGE_RINGS)
            again = topology.near_open_edges(other.mesh.triangles[theirs[name]],
                                             topology.OPEN_EDGE_RINGS)
            assert again is first, name
    finally:
        topology.clear_memory()
