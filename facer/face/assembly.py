"""Assembling the face's geometry: skin with slits, lids, lips, eyes, ears, hair, teeth.

:func:`assemble` returns a :class:`FaceGeometry`: one vertex array holding every part (the
skin first, then the decals riding on it: brows with their tufts' volume, lashes, lips, the
mouth's lining, the scalp hair; then eyeballs with their corneas, the eyes' sockets, ears,
teeth, gums, tongue and the mouth interior), the triangles of each part, and what the muscles
and the rig need (slit sides, the lid rigs, the mouth frame).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from facer.face import cornea as cornea_mod
from facer.face import decals as decal_mod
from facer.face import ears as ears_mod
from facer.face import eyes as eyes_mod
from facer.face import geometry as geo
from facer.face import hair as hair_mod
from facer.face import mouth as mouth_mod
from facer.face import sculpt
from facer.face.sculpt import LID_RADIUS

__all__ = ["FaceGeometry", "assemble"]

MOUTH_CORNER_X = 2.3


@dataclass
class FaceGeometry:
    """Geometry of the face at rest.

    points, normals : (n, 3) every vertex (skin first: ``skin.n`` of them); uv : (n, 2);
    triangles : (m, 3); parts : {name: triangle indices}; weld : (n,) canonical vertex of
    each vertex (seam and pole copies; slit copies are their own);
    skin : geometry.SkinSurface (bookkeeping of the skin vertices, raw positions);
    pre_lid : (n_skin, 3) skin positions before the lids are shaped (lid targets start here);
    lid_rigs : {"L"|"R": eyes.LidRig}; mouth : mouth.MouthFrame;
    vertex_part : {part name: vertex indices} for the non-skin parts;
    decals : [(decal, vertex indices)] meshes riding on the skin (brows, lips).
    """

    points: np.ndarray
    normals: np.ndarray
    uv: np.ndarray
    triangles: np.ndarray
    parts: dict[str, np.ndarray]
    weld: np.ndarray
    skin: geo.SkinSurface
    pre_lid: np.ndarray
    lid_rigs: dict
    mouth: mouth_mod.MouthFrame
    vertex_part: dict[str, np.ndarray] = field(default_factory=dict)
    decals: list = field(default_factory=list)

    @property
    def n_skin(self) -> int:
        return self.skin.n

    def with_skin(self, skin_points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n, 3) points and normals of every vertex with the skin moved to ``skin_points``:
        the decals follow (those whose skin moved), the other parts stay."""
        points = self.points.copy()
        normals = self.normals.copy()
        ns = self.n_skin
        points[:ns] = skin_points
        normals[:ns] = self.skin_normals(skin_points)
        # (normals are recomputed by the same function as the rest normals: unchanged where
        # no vertex of the umbrella moved, bit for bit)
        moved = np.any((points[:ns] != self.points[:ns]) | (normals[:ns] != self.normals[:ns]),
                       axis=1)
        for decal, index in self.decals:
            if moved[decal.tri].any():
                points[index], normals[index] = decal_mod.place(decal, points[:ns],
                                                                normals[:ns])
        return points, normals

    def skin_normals(self, skin_points: np.ndarray) -> np.ndarray:
        """(n_skin, 3) normals of the skin for given skin positions."""
        tri = self.triangles[self.parts["skin"]]
        return geo.vertex_normals(skin_points, tri, self.weld[: self.n_skin])


def _mouth_slit(grid: geo.Grid, raw: np.ndarray) -> tuple[int, int, int]:
    body = raw[: grid.n_grid].reshape(grid.nv, grid.nu + 1, 3)
    j0 = grid.nu // 2  # phi = 0
    col = sculpt.to_design(body[:, j0])  # found in the sculpt's design space
    rows = np.flatnonzero((col[:, 1] > -7.0) & (col[:, 1] < -5.9))
    # the lips' crease: the most recessed row between the lips
    r = int(rows[np.argmin(col[rows, 2])])
    line = sculpt.to_design(body[r])
    front = line[:, 2] > 4.0
    ja = int(np.argmin(np.where(front, np.abs(line[:, 0] + MOUTH_CORNER_X), np.inf)))
    jb = int(np.argmin(np.where(front, np.abs(line[:, 0] - MOUTH_CORNER_X), np.inf)))
    return r, min(ja, jb), max(ja, jb)


def _eye_slit(grid: geo.Grid, raw: np.ndarray, eye: eyes_mod.Eye) -> tuple[int, int, int]:
    body = raw[: grid.n_grid].reshape(grid.nv, grid.nu + 1, 3)
    flat = body.reshape(-1, 3)
    alpha, beta, r = eye.local(flat)
    alpha, beta, r = (a.reshape(grid.nv, grid.nu + 1) for a in (alpha, beta, r))
    near = r < 2.6
    # the row crossing the gaze axis closest to the eye's horizontal
    score = np.where(near & (np.abs(beta) < 0.25), np.abs(alpha), np.inf)
    row = int(np.unravel_index(np.argmin(score), score.shape)[0])
    b = np.where(near[row], beta[row], np.nan)
    ja = int(np.nanargmin(np.abs(b - eyes_mod.BETA_IN)))
    jb = int(np.nanargmin(np.abs(b - eyes_mod.BETA_OUT)))
    return row, min(ja, jb), max(ja, jb)


def _extend(values: np.ndarray, copies_of: np.ndarray) -> np.ndarray:
    return np.concatenate([values, values[copies_of]])


def _smooth(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _relax_weight(grid: geo.Grid, raw: np.ndarray) -> np.ndarray:
    """(nv, nu + 1) where the grid is relaxed: where the rays graze the surface. The sides of
    the nose, its wings and their grooves (not the midline, whose rays meet the bridge and the
    tip squarely), and the underside of the brow over the upper lid (not the lid itself)."""
    p = sculpt.to_design(raw[: grid.n_grid]).reshape(grid.nv, grid.nu + 1, 3)
    ax, y, z = np.abs(p[..., 0]), p[..., 1], p[..., 2]
    nose = (_smooth((2.7 - ax) / 0.6) * _smooth((ax - 0.35) / 0.45) * _smooth((y + 4.9) / 0.5)
            * _smooth((0.6 - y) / 0.8) * _smooth((z - 7.4) / 0.6))
    q = np.stack([ax, y, z], axis=-1)
    r = np.linalg.norm(q - eyes_mod.EYES[0].centre, axis=-1)
    brow = (_smooth((r - LID_RADIUS - 0.2) / 0.4) * _smooth((y - 1.45) / 0.35)
            * _smooth((3.6 - y) / 0.5) * _smooth((ax - 0.9) / 0.5) * _smooth((5.9 - ax) / 0.6)
            * _smooth((z - 6.2) / 0.6))
    return np.maximum(nose, brow)


def build_skin(resolution: int) -> tuple[geo.SkinSurface, mouth_mod.MouthFrame]:
    grid = geo.make_grid(resolution)
    raw = geo.shoot_grid(grid)
    raw = geo.relax(grid, raw, _relax_weight(grid, raw))
    slits = {"mouth": _mouth_slit(grid, raw)}
    for eye in eyes_mod.EYES:
        slits[f"eye_{eye.side}"] = _eye_slit(grid, raw, eye)
    tri, copies = geo.cut_slits(grid, geo.grid_triangles(grid, raw), slits)
    originals = np.concatenate([grid.index(r, np.arange(ja + 1, jb))
                                for (r, ja, jb) in slits.values()])
    n0 = grid.n_vertices
    row = np.full(n0, -1)
    col = np.full(n0, -1)
    row[: grid.n_grid] = np.repeat(np.arange(grid.nv), grid.nu + 1)
    row[grid.bottom_pole(np.arange(grid.nu + 1))] = grid.nv  # under every row
    col[: grid.n_grid] = np.tile(np.arange(grid.nu + 1), grid.nv)
    # welding: the seam column onto column 0, each pole row onto its first vertex
    weld = np.arange(n0)
    seam = grid.index(np.arange(grid.nv), grid.nu)
    weld[seam] = grid.index(np.arange(grid.nv), 0)
    weld[grid.top_pole(np.arange(grid.nu + 1))] = grid.top_pole(0)
    weld[grid.bottom_pole(np.arange(grid.nu + 1))] = grid.bottom_pole(0)
    n = n0 + originals.size
    skin = geo.SkinSurface(
        grid=grid,
        points=_extend(raw, originals),
        triangles=tri,
        uv=_extend(geo.texture_coordinates(grid, raw), originals),
        weld=np.concatenate([weld, np.arange(n0, n)]),
        row=_extend(row, originals),
        col=_extend(col, originals),
        below=np.arange(n) >= n0,
        slits={name: (*slits[name], copies[name]) for name in slits},
    )
    upper, _ = skin.slit_vertices("mouth")
    frame = mouth_mod.MouthFrame(skin.points[upper])
    return skin, frame


def assemble(resolution: int) -> FaceGeometry:
    skin, frame = build_skin(resolution)
    # the mouth corners come level and the lips roll in (part of the rest shape)
    pts = skin.points + mouth_mod.level_corners(skin.points, frame)
    upper, _ = skin.slit_vertices("mouth")
    frame = mouth_mod.MouthFrame(pts[upper])
    pts = pts + mouth_mod.roll_in(pts, frame)
    pre_lid = pts.copy()
    lid_rigs = {}
    for eye in eyes_mod.EYES:
        name = f"eye_{eye.side}"
        upper, _ = skin.slit_vertices(name)
        rig = eyes_mod.lid_rig(eye, pre_lid, skin.side(name), upper)
        pts[rig.region] = eyes_mod.lid_positions(rig, eyes_mod.OPEN)
        lid_rigs[eye.side] = rig
    n_skin = skin.n
    blocks_p = [pts]
    blocks_n = [None]
    blocks_uv = [skin.uv]
    triangles = [skin.triangles]
    parts = {"skin": np.arange(skin.triangles.shape[0])}
    vertex_part: dict[str, list[np.ndarray]] = {}
    offset = n_skin
    n_tri = skin.triangles.shape[0]

    def add(part: str, p, nrm, tri, part_map=None):
        nonlocal offset, n_tri
        blocks_p.append(p)
        blocks_n.append(nrm)
        blocks_uv.append(np.zeros((p.shape[0], 2)))
        triangles.append(tri + offset)
        vertex_part.setdefault(part, []).append(offset + np.arange(p.shape[0]))
        if part_map is None:
            part_map = {part: np.arange(tri.shape[0])}
        for name, idx in part_map.items():
            parts[name] = np.concatenate([parts.get(name, np.zeros(0, int)), n_tri + idx])
        offset += p.shape[0]
        n_tri += tri.shape[0]

    skin_n = geo.vertex_normals(pts, skin.triangles, skin.weld)
    decals = []
    for decal in _decals(pts, skin_n, skin, frame) + [hair_mod.hair_decal(skin)]:
        p, nrm = decal_mod.place(decal, pts, skin_n)
        decals.append((decal, offset + np.arange(decal.n)))
        uv = (skin.uv[decal.tri] * decal.bary[:, :, None]).sum(axis=1)
        add(decal.part, p, nrm, decal.triangles)
        blocks_uv[-1] = uv
    for eye in eyes_mod.EYES:
        p, nrm, tri, eye_parts = eyes_mod.eyeball_mesh(eye)
        add(f"eye_{eye.side}", p, nrm, tri, eye_parts)
        p, nrm, tri = cornea_mod.cornea_mesh(eye)
        add(f"eye_{eye.side}", p, nrm, tri, {"cornea": np.arange(tri.shape[0])})
    # the sockets stay under the skin in every lid state the targets reach (closed, raised,
    # squeezed): the skin of each, stacked
    lid_states = (eyes_mod.OPEN, eyes_mod.LidState(close=1.0), eyes_mod.LidState(close=0.5),
                  eyes_mod.LidState(raise_up=0.35), eyes_mod.LidState(raise_lo=0.5),
                  eyes_mod.LidState(raise_up=-0.15, raise_lo=0.5),
                  eyes_mod.LidState(close=1.0, raise_lo=0.5))
    skin_states = []
    for state in lid_states:
        q = pts.copy()
        for rig in lid_rigs.values():
            q[rig.region] = eyes_mod.lid_positions(rig, state)
        skin_states.append(q)
    for eye in eyes_mod.EYES:
        p, nrm, tri = eyes_mod.socket_mesh(eye, skin_states, skin.triangles)
        add(f"socket_{eye.side}", p, nrm, tri, {"socket": np.arange(tri.shape[0])})
    for side, (p, nrm, tri) in ears_mod.ear_meshes().items():
        add(f"ear_{side}", p, nrm, tri, {"ears": np.arange(tri.shape[0])})
    for upper_row, name in ((True, "teeth_upper"), (False, "teeth_lower")):
        p, nrm, tri = mouth_mod.teeth_mesh(frame, upper_row)
        add(name, p, nrm, tri, {"teeth": np.arange(tri.shape[0])})
    for upper_row, name in ((True, "gums_upper"), (False, "gums_lower")):
        p, nrm, tri = mouth_mod.gums_mesh(frame, upper_row)
        add(name, p, nrm, tri, {"gums": np.arange(tri.shape[0])})
    p, nrm, tri = mouth_mod.tongue_mesh(frame)
    add("tongue", p, nrm, tri)
    p, nrm, tri = mouth_mod.interior_mesh(frame)
    add("mouth_interior", p, nrm, tri)

    points = np.concatenate(blocks_p)
    weld = np.concatenate([skin.weld, np.arange(n_skin, points.shape[0])])
    triangles = np.concatenate(triangles)
    normals = np.concatenate([skin_n] + blocks_n[1:])
    return FaceGeometry(
        points=points, normals=normals, uv=np.concatenate(blocks_uv), triangles=triangles,
        parts=parts, weld=weld, skin=skin, pre_lid=pre_lid, lid_rigs=lid_rigs, mouth=frame,
        vertex_part={k: np.concatenate(v) for k, v in vertex_part.items()}, decals=decals,
    )


BROW_ROWS = 9
BROW_HEIGHT = 0.3  # cm of tuft height per cm of the brow's width (at its middle row)


def _brow_lift(xy: np.ndarray) -> np.ndarray:
    """(rows * cols,) heights of the brow's tufts over the skin: a rounded ridge across the
    brow (highest along its middle row, 0.03 cm at its edges), taller where it is wider."""
    grid = xy.reshape(BROW_ROWS, -1, 2)
    width = grid[-1, :, 1] - grid[0, :, 1]
    s = np.linspace(-1.0, 1.0, BROW_ROWS)[:, None]
    return (0.03 + BROW_HEIGHT * width[None, :] * np.sqrt(1.0 - s * s)).ravel()


def _decals(points: np.ndarray, normals: np.ndarray, skin: geo.SkinSurface,
            frame: mouth_mod.MouthFrame) -> list[decal_mod.Decal]:
    """Eyebrows and the red of the lips, bound to the rest skin."""
    tri = skin.triangles
    facing = (normals[tri][:, :, 2] > 0.2).all(axis=1)
    centroid = points[tri].mean(axis=1)
    out = []
    xy, local = decal_mod.brow_outline(rows=BROW_ROWS)
    lift = _brow_lift(xy)
    near_brow = facing & (np.abs(centroid[:, 0]) > 0.7) & (np.abs(centroid[:, 0]) < 5.6) & (
        centroid[:, 1] > 1.2) & (centroid[:, 1] < 4.2)
    for sign in (1.0, -1.0):
        cand = tri[near_brow & (np.sign(centroid[:, 0]) == sign)]
        t, b = decal_mod.bind_xy(points, cand, xy * np.array([sign, 1.0]))
        out.append(decal_mod.Decal("brows", t, b, lift,
                                   local if sign > 0 else local[:, [0, 2, 1]], shell=True))
    for eye in eyes_mod.EYES:
        name = f"eye_{eye.side}"
        upper, _ = skin.slit_vertices(name)
        lid_side = skin.side(name)
        near_eye = facing & (np.linalg.norm(centroid - eye.centre, axis=1) < 2.2) & (
            lid_side[tri] < 0).all(axis=1)
        xy, local = decal_mod.lash_outline(points[upper])
        t, b = decal_mod.bind_xy(points, tri[near_eye], xy)
        out.append(decal_mod.Decal("eyelashes", t, b, 0.02, local))
    side = skin.side("mouth")
    near_mouth = ((np.abs(centroid[:, 0]) < frame.corner + 0.4)
                  & (np.abs(centroid[:, 1] - frame.y_mid) < 1.6)
                  & (centroid[:, 2] > frame.z_front - 2.5))
    for upper in (True, False):
        s = -1 if upper else 1
        cand = tri[near_mouth & (side[tri] == s).all(axis=1)]
        xy, local = decal_mod.lip_outline(frame, upper)
        t, b = decal_mod.bind_xy(points, cand, xy)
        out.append(decal_mod.Decal("lips", t, b, 0.03, local))
    upper, lower = skin.slit_vertices("mouth")
    loop = np.concatenate([upper, lower[-2:0:-1]])
    loop_side = np.concatenate([np.r_[0, -np.ones(upper.size - 2), 0], np.ones(lower.size - 2)])
    out.append(decal_mod.lining(loop, points, loop_side, frame.corner))
    return out
