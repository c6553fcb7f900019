"""A small posed test rig: a sphere "head" with eyes, a jaw, morphs and an AU map.

Small enough to build in milliseconds, complete enough to exercise every layer: morph targets
with wrinkle and blush channels, a head / jaw / eye skeleton with smooth jaw weights, a rig
with a group, and an AU map. Units are centimetres, +x the subject's left, +y up, +z forward.
"""

from __future__ import annotations

import functools

import numpy as np

from facer.character import Character, Mesh
from facer.dof import DOF, DOFSet
from facer.morph import MorphSet, MorphTarget
from facer.skeleton import Joint, Skeleton
from facer.skinning import Skin

__all__ = ["test_rig", "uv_sphere"]



def uv_sphere(radius: float, n_lat: int, n_lon: int,
              centre=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A UV sphere with its poles on the z axis (the +z pole faces forward).

    Returns points (n, 3), normals (n, 3), triangles (m, 3), uv (n, 2) with
    n = (n_lat - 1) * n_lon + 2.
    """
    theta = np.linspace(0, np.pi, n_lat + 1)[1:-1]          # from +z
    phi = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    normals = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)
    normals = np.concatenate([[[0, 0, 1.0]], normals.reshape(-1, 3), [[0, 0, -1.0]]])
    uv = np.concatenate([[[0.5, 1.0]], np.stack([ph / (2 * np.pi), 1 - th / np.pi], -1)
                         .reshape(-1, 2), [[0.5, 0.0]]])
    rings, last = n_lat - 1, (n_lat - 1) * n_lon + 1
    tris = []
    ring = lambda r, j: 1 + r * n_lon + (j % n_lon)  # noqa: E731
    for j in range(n_lon):
        tris.append((0, ring(0, j), ring(0, j + 1)))
        tris.append((last, ring(rings - 1, j + 1), ring(rings - 1, j)))
        for r in range(rings - 1):
            a, b, c, d = ring(r, j), ring(r, j + 1), ring(r + 1, j), ring(r + 1, j + 1)
            tris += [(a, c, b), (b, c, d)]
    points = normals * radius + np.asarray(centre)
    return points, normals, np.array(tris), uv


def _bump(points: np.ndarray, centre, radius: float) -> np.ndarray:
    d2 = ((points - np.asarray(centre)) ** 2).sum(axis=1)
    return np.exp(-d2 / (2 * radius**2))


@functools.lru_cache(maxsize=4)
def test_rig(detail: int = 24) -> Character:
    """Build the test rig (cached). ``detail`` sets the sphere's rings (24: ~1.1k vertices)."""
    hp, hn, ht, huv = uv_sphere(10.0, detail, 2 * detail)
    eyes = []
    for side, x in (("L", 3.2), ("R", -3.2)):
        ep, en, et, euv = uv_sphere(1.2, 8, 12, centre=(x, 2.0, 9.0))
        eyes.append((side, ep, en, et, euv))
    points = [hp] + [e[1] for e in eyes]
    normals = [hn] + [e[2] for e in eyes]
    uvs = [huv] + [e[4] for e in eyes]
    offsets = np.cumsum([0] + [len(p) for p in points])
    tris = [ht] + [e[3] + offsets[i + 1] for i, e in enumerate(eyes)]
    m = np.cumsum([0] + [len(t) for t in tris])
    mesh = Mesh(
        np.concatenate(points), np.concatenate(normals), np.concatenate(tris),
        np.concatenate(uvs),
        parts={"skin": np.arange(m[0], m[1]), "sclera": np.arange(m[1], m[3])},
        materials={"skin": {"color": (0.87, 0.69, 0.58)}, "sclera": {"color": (0.95, 0.95, 0.93)}},
    )
    n = mesh.n_vertices
    head = np.arange(offsets[0], offsets[1])
    p = mesh.points

    def target(name, move, where, channels=None):
        dense = np.zeros((n, 3))
        dense[head] = move * where[head, None]
        dense_ch = None
        if channels:
            dense_ch = {}
            for cname, amount in channels.items():
                ch = np.zeros(n)
                ch[head] = amount * where[head]
                dense_ch[cname] = ch
        return MorphTarget.from_dense(name, p, p + dense, channels=dense_ch, tol=1e-4)

    targets = []
    for side, sx in (("L", 1.0), ("R", -1.0)):
        corner = (sx * 3.5, -4.0, 8.7)
        w = _bump(p, corner, 1.6)
        targets.append(target(f"smile_{side}", np.array([sx * 0.5, 0.9, -0.2]), w,
                              {"blush": 0.8}))
        brow = (sx * 2.5, 4.5, 8.6)
        targets.append(target(f"brow_up_{side}", np.array([0.0, 1.0, 0.0]), _bump(p, brow, 1.8),
                              {"wrinkle": 1.0}))
    cheeks = np.maximum(_bump(p, (3.5, -1.0, 8.8), 2.0), _bump(p, (-3.5, -1.0, 8.8), 2.0))
    flush = np.zeros(n)
    flush[head] = cheeks[head]
    targets.append(MorphTarget("flush", np.flatnonzero(flush > 1e-4),
                               np.zeros((int((flush > 1e-4).sum()), 3)),
                               channels={"blush": flush[flush > 1e-4]}))
    morphs = MorphSet(mesh.points, mesh.normals, targets,
                      base_channels={"wrinkle": np.zeros(n), "blush": np.zeros(n)})

    joints = [
        Joint("head", -1, [0.0, 0.0, 0.0], limits=np.radians([[-40, 40], [-70, 70], [-40, 40]])),
        Joint("jaw", 0, [0.0, -1.0, 2.0], limits=np.radians([[-5, 30], [-10, 10], [-5, 5]])),
        Joint("eye_L", 0, [3.2, 2.0, 9.0], limits=np.radians([[-30, 30], [-35, 35], [0, 0]])),
        Joint("eye_R", 0, [-3.2, 2.0, 9.0], limits=np.radians([[-30, 30], [-35, 35], [0, 0]])),
    ]
    skeleton = Skeleton(joints)
    inverse_binds = np.linalg.inv(skeleton.bind_world())
    # jaw weight: smooth in height below the mouth, front half only
    y, z = p[:, 1], p[:, 2]
    jw = np.clip((-2.5 - y) / 3.0, 0.0, 1.0) * np.clip(z / 4.0, 0.0, 1.0)
    jw = jw * jw * (3 - 2 * jw)
    joint_idx = np.zeros((n, 2), dtype=np.int64)
    weights = np.zeros((n, 2))
    joint_idx[:, 1] = 1
    weights[:, 0], weights[:, 1] = 1 - jw, jw
    for i, (side, *_rest) in enumerate(eyes):
        verts = np.arange(offsets[i + 1], offsets[i + 2])
        joint_idx[verts] = [2 + i, 0]
        weights[verts] = [1.0, 0.0]
    skin = Skin(joint_idx, weights, inverse_binds)

    from facer.rig import Group, Rig

    jd = skeleton.dofs()
    dofs = DOFSet([DOF.morph(t.name) for t in targets] + list(jd) + [DOF("smile", 0.0, 0.0, 1.0,
                                                                        "control")])
    joint_bindings = {d: (d.split(".")[0],
                          ("rx", "ry", "rz", "tx", "ty", "tz").index(d.split(".")[1]))
                      for d in jd.names}
    rig = Rig(dofs, groups=[Group("smile", {"smile_L": 1.0, "smile_R": 1.0})],
              morph_bindings={t.name: t.name for t in targets}, joint_bindings=joint_bindings)

    from facer.facs import AUMap

    au_map = AUMap({
        "AU1L": {"brow_up_L": 0.6}, "AU1R": {"brow_up_R": 0.6},
        "AU2L": {"brow_up_L": 0.4}, "AU2R": {"brow_up_R": 0.4},
        "AU12L": {"smile_L": 1.0}, "AU12R": {"smile_R": 1.0},
        "AU26": {"jaw.rx": 0.35},
        "AU51": {"head.ry": 0.6}, "AU52": {"head.ry": -0.6},
        "AU61": {"eye_L.ry": 0.5, "eye_R.ry": 0.5}, "AU62": {"eye_L.ry": -0.5, "eye_R.ry": -0.5},
    }, name="testrig")
    landmarks = {
        "lip_corner_L": int(np.argmin(((p[head] - (3.5, -4.0, 8.7)) ** 2).sum(1))),
        "lip_corner_R": int(np.argmin(((p[head] - (-3.5, -4.0, 8.7)) ** 2).sum(1))),
        "chin": int(np.argmin(((p[head] - (0.0, -8.0, 6.0)) ** 2).sum(1))),
        "brow_L": int(np.argmin(((p[head] - (2.5, 4.5, 8.6)) ** 2).sum(1))),
    }
    return Character("testrig", mesh, morphs, skeleton, skin, rig, au_map, landmarks)


test_rig.__test__ = False  # a builder, not a test, when imported into test modules
