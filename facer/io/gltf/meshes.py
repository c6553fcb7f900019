"""The meshes of a glTF scene merged into one: vertices, triangles, parts and materials, morph
target deltas, per-vertex channels, skin influences and texture colours.

:class:`MeshMerge` takes the scene's mesh nodes one at a time (:meth:`MeshMerge.add_instance`)
and their primitives in file order. A primitive's vertices are read once per node: primitives
that name the same accessors (a mesh split by material, say) share them. Positions and normals
land in facer's bind space (:class:`~facer.io.gltf.scene.Placement`); ``TEXCOORD_0`` gets
facer's bottom-left origin; application attributes ``_NAME`` (SCALAR) are per-vertex channels.
Each material becomes a part: named as the material (facer's own part names when the file is
facer's, else :func:`~facer.io.objset.canonical_part`); materials of another look that map to
the same part name get a part of their own. :meth:`MeshMerge.finish` gives the merged arrays.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from facer.io.gltf.container import FAN, STRIP, TRIANGLES, GltfFile, GltfWarning
from facer.io.gltf.scene import Placement, place_instance
from facer.io.gltf.textures import texture_colors

__all__ = ["MeshMerge"]

#: warnings.warn stacklevel of a warning in :meth:`MeshMerge.add_instance`'s own body that
#: points at the caller of :func:`facer.io.gltf.read.read_gltf`
_CALLER = 3


def _linear(rows: np.ndarray, m: np.ndarray) -> np.ndarray:
    """``rows @ m.T`` for (n, 3) rows; a multiple of the identity (the usual case: a unit
    scale) as one multiplication, several times faster than a 3-wide matmul."""
    if np.array_equal(m, np.diag(np.full(3, m[0, 0]))):
        return rows * m[0, 0]
    return rows @ m.T


def _triangles(indices: np.ndarray, mode: int, where: str, f: GltfFile) -> np.ndarray:
    """(m, 3) triangles of (k,) ``indices`` drawn as TRIANGLES, STRIP (winding kept) or FAN."""
    if mode == TRIANGLES:
        if len(indices) % 3:
            raise f.error(f"{where}: expected a multiple of 3 indices for TRIANGLES, got "
                          f"{len(indices)}")
        return indices.reshape(-1, 3)
    if len(indices) < 3:
        return np.zeros((0, 3), dtype=np.int64)
    k = np.arange(len(indices) - 2)
    if mode == STRIP:
        a, b, c = indices[k], indices[k + 1], indices[k + 2]
        odd = (k % 2) == 1
        a, b = np.where(odd, b, a), np.where(odd, a, b)  # keep the winding
        return np.stack([a, b, c], axis=1)
    return np.stack([np.full(len(k), indices[0]), indices[k + 1], indices[k + 2]], axis=1)


@dataclass
class _Vertices:
    """One primitive's vertices in bind space: points (n, 3); normals (n, 3) unit or None;
    uv (n, 2) or None; normal_scale (n,): the length each file normal had after the normal
    transform (normal deltas are divided by it), or None."""

    points: np.ndarray
    normals: np.ndarray | None
    uv: np.ndarray | None
    normal_scale: np.ndarray | None


class MeshMerge:
    """The scene's mesh primitives gathered into one vertex and triangle list.

    Per vertex chunk (a primitive's vertices, at ``offset`` in the merged list): points,
    normals, uvs; per triangle chunk: triangles (k, 3) and (part, k); ``influences``: per
    chunk (joints (n, k), weights (n, k)) when there is a skeleton; ``target_chunks``:
    {target: [(offset, dp (n, 3), dn (n, 3) or None, {channel: (n,)})]}; ``defaults``:
    {target: default weight} (the first node's).
    """

    def __init__(self, f: GltfFile, scene, rig, skin_ok: dict[int, bool],
                 mesh_names: dict[int, list[str]], extras: dict | None,
                 unused: list[str]) -> None:
        self.f, self.scene, self.rig, self.skin_ok = f, scene, rig, skin_ok
        self.mesh_names, self.extras, self.unused = mesh_names, extras, unused
        self.channel_of_attr: dict[str, str] = {}
        if extras is not None and isinstance(extras.get("channels"), dict):
            self.channel_of_attr = {v: k for k, v in extras["channels"].items()
                                    if isinstance(v, str)}
        self.points: list[np.ndarray] = []
        self.normals: list[np.ndarray | None] = []
        self.uvs: list[np.ndarray | None] = []
        self.chunk_uv: dict[int, np.ndarray | None] = {}
        self.any_uv = False
        self.tris: list[np.ndarray] = []
        self.tri_parts: list[tuple[str, int]] = []
        self.influences: list[tuple[np.ndarray, np.ndarray]] = []
        self.chan_base: dict[str, list[tuple[int, np.ndarray]]] = {}
        self.target_chunks: dict[str, list[tuple[int, np.ndarray, np.ndarray | None,
                                                 dict]]] = {}
        self.defaults: dict[str, float] = {}
        self.part_of_material: dict[int | None, str] = {}
        self.part_colors: dict[str, tuple] = {}
        self.materials: dict[str, dict] = {}
        self.textured: dict[str, np.ndarray] = {}
        self.offset = 0

    def _channel(self, attr: str) -> str:
        """The channel name of application attribute ``attr`` (``_WRINKLE`` -> wrinkle)."""
        return self.channel_of_attr.get(attr, attr[1:].lower())

    # -- one mesh node -----------------------------------------------------------------------
    def add_instance(self, node_index: int) -> None:
        """Add the primitives of mesh node ``node_index`` (its default weights first)."""
        f = self.f
        node = f.doc.nodes[node_index]
        m = node.mesh
        self._default_weights(node_index, m)
        skinned = node.skin is not None and self.rig is not None and self.skin_ok.get(node.skin)
        place = place_instance(f, node_index, self.scene, self.rig, skinned)
        raw_mesh = f.raw["meshes"][m]
        shared: dict[tuple, int] = {}
        for p_index, prim in enumerate(f.doc.meshes[m].primitives):
            where = f"meshes[{m}].primitives[{p_index}]"
            raw_prim = raw_mesh["primitives"][p_index]
            mode = TRIANGLES if prim.mode is None else prim.mode
            if mode not in (TRIANGLES, STRIP, FAN):
                note = f"{where}: mode {mode} (points or lines)"
                warnings.warn(f"{f.path}: {note} skipped", GltfWarning, stacklevel=_CALLER)
                self.unused.append(f"{note}: facer draws triangles only")
                continue
            attrs = raw_prim["attributes"]
            prim_targets = raw_prim.get("targets") or []
            key = (tuple(sorted(attrs.items())),
                   tuple(tuple(sorted(t.items())) for t in prim_targets))
            if key in shared:
                base = shared[key]
                n = len(f.accessor(attrs.get("POSITION"), f"{where}.attributes.POSITION"))
            else:
                base = shared[key] = self.offset
                n = self._add_vertices(where, attrs, prim_targets, node, m, place, skinned)
            tri = _triangles(self._indices(prim, where, n), mode, f"{where}.indices", f) + base
            part = self._part_of(prim.material, where, base)
            self._texture(part, tri, base, prim.material)
            self.tris.append(tri)
            self.tri_parts.append((part, len(tri)))

    def _default_weights(self, node_index: int, m: int) -> None:
        """Note the default weight of mesh ``m``'s targets: the node's ``weights``, else the
        mesh's, else 0 (a target keeps the first node's)."""
        names = self.mesh_names[m]
        node_weights = self.f.raw["nodes"][node_index].get("weights")
        weights = list(node_weights or self.f.raw["meshes"][m].get("weights") or [])
        if weights and len(weights) != len(names):
            raise self.f.error(f"{'nodes' if node_weights else 'meshes'}"
                               f"[{node_index if node_weights else m}].weights: expected "
                               f"{len(names)} weights (one per target), got {len(weights)}")
        for k, name in enumerate(names):
            self.defaults.setdefault(name, float(weights[k]) if weights else 0.0)

    # -- one primitive's vertices ------------------------------------------------------------
    def _add_vertices(self, where: str, attrs: dict, prim_targets: list, node, m: int,
                      place: Placement, skinned: bool) -> int:
        """Read a primitive's vertices, channels, influences and target deltas into the merge
        at the current offset; returns its vertex count n."""
        v = self._vertices(where, attrs, place)
        n = len(v.points)
        self._channels(where, attrs, n)
        if self.rig is not None:
            self.influences.append(self._influences(where, attrs, n, node.skin) if skinned
                                   else (np.full((n, 1), place.rigid_joint), np.ones((n, 1))))
        names = self.mesh_names[m]
        for t_index, target in enumerate(prim_targets):
            deltas = self._target(f"{where}.targets[{t_index}]", target, n, v, place)
            self.target_chunks.setdefault(names[t_index], []).append((self.offset, *deltas))
        self.points.append(v.points)
        self.normals.append(v.normals)
        self.uvs.append(v.uv)
        self.chunk_uv[self.offset] = v.uv
        self.offset += n
        return n

    def _vertices(self, where: str, attrs: dict, place: Placement) -> _Vertices:
        """POSITION (n, 3), NORMAL (n, 3) and TEXCOORD_0 (n, 2) of a primitive, placed."""
        f = self.f
        pos = f.accessor(attrs.get("POSITION"), f"{where}.attributes.POSITION")
        if pos.shape[1] != 3:
            raise f.error(f"{where}.attributes.POSITION: expected VEC3, got "
                          f"{pos.shape[1]} components")
        n = len(pos)
        nrm = uv = None
        if attrs.get("NORMAL") is not None:
            nrm = f.rows(attrs["NORMAL"], f"{where}.attributes.NORMAL", n, 3,
                         "values like POSITION")
        if attrs.get("TEXCOORD_0") is not None:
            uv = f.rows(attrs["TEXCOORD_0"], f"{where}.attributes.TEXCOORD_0", n, 2,
                        "values like POSITION")
            uv = np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])
            self.any_uv = True
        points = _linear(pos, place.lin) + place.xf[:3, 3]
        scale_n = None
        if nrm is not None:
            nw = _linear(nrm, place.normal)
            scale_n = np.linalg.norm(nw, axis=1)
            scale_n[scale_n < 1e-20] = 1.0
            nrm = nw / scale_n[:, None]
        return _Vertices(points, nrm, uv, scale_n)

    def _channels(self, where: str, attrs: dict, n: int) -> None:
        """Per-vertex channels: the primitive's application attributes (n SCALAR floats);
        any other ``_NAME`` attribute is noted as not used."""
        for attr, acc in attrs.items():
            if not attr.startswith("_"):
                continue
            values = self.f.accessor(acc, f"{where}.attributes.{attr}")
            if values.shape[1] != 1 or len(values) != n:
                note = (f"attribute {attr} of {where}: not a per-vertex channel "
                        f"(expected {n} SCALARs)")
                if note not in self.unused:
                    self.unused.append(note)
                continue
            self.chan_base.setdefault(self._channel(attr), []).append((self.offset,
                                                                       values[:, 0]))

    def _influences(self, where: str, attrs: dict, n: int,
                    skin: int) -> tuple[np.ndarray, np.ndarray]:
        """(joints (n, 4 s), weights (n, 4 s)) of a skinned primitive from its JOINTS_i /
        WEIGHTS_i sets: facer joint indices, weights clipped at 0 and summing to one (a vertex
        with no weight: all on its first joint)."""
        f = self.f
        jl, wl = [], []
        s = 0
        while f"JOINTS_{s}" in attrs:
            jj = f.rows(attrs[f"JOINTS_{s}"], f"{where}.attributes.JOINTS_{s}", n, 4,
                        "joint indices like POSITION")
            if f"WEIGHTS_{s}" not in attrs:
                raise f.error(f"{where}.attributes: JOINTS_{s} without WEIGHTS_{s}")
            ww = f.rows(attrs[f"WEIGHTS_{s}"], f"{where}.attributes.WEIGHTS_{s}", n, 4,
                        "weights like POSITION")
            jl.append(jj)
            wl.append(ww)
            s += 1
        if not jl:
            raise f.error(f"{where}: the node has a skin but the primitive has no "
                          "JOINTS_0/WEIGHTS_0")
        jj = np.concatenate(jl, axis=1)
        ww = np.clip(np.concatenate(wl, axis=1), 0.0, None)
        skin_joints = f.raw["skins"][skin]["joints"]
        if jj.max() >= len(skin_joints) or jj.min() < 0:
            raise f.error(f"{where}.attributes.JOINTS_0: joint {int(jj.max())} out of range "
                          f"(skins[{skin}] has {len(skin_joints)} joints)")
        mapping = np.array([self.rig.index[j] for j in skin_joints])
        jj = mapping[jj]
        total = ww.sum(axis=1, keepdims=True)
        zero = total[:, 0] <= 0
        ww = np.where(zero[:, None], 0.0, ww / np.where(zero, 1, total[:, 0])[:, None])
        ww[zero, 0] = 1.0
        return jj, ww

    def _target(self, where: str, target: dict, n: int, v: _Vertices,
                place: Placement) -> tuple[np.ndarray, np.ndarray | None, dict]:
        """One morph target of a primitive: position deltas dp (n, 3) in bind space (zeros
        when it has none), normal deltas dn (n, 3) or None, channel deltas {channel: (n,)}."""
        f = self.f
        dp = np.zeros((n, 3))
        if target.get("POSITION") is not None:
            dp = f.rows(target["POSITION"], f"{where}.POSITION", n, 3,
                        "deltas like the primitive's POSITION")
            dp = _linear(dp, place.lin)
        dn = None
        if target.get("NORMAL") is not None:
            if v.normals is None:
                raise f.error(f"{where}.NORMAL: the primitive has no NORMAL attribute for "
                              "these deltas")
            dn = f.rows(target["NORMAL"], f"{where}.NORMAL", n, 3,
                        "deltas like the primitive's NORMAL")
            dn = _linear(dn, place.normal) / v.normal_scale[:, None]
        dc = {}
        for attr, acc in target.items():
            if attr.startswith("_"):
                vals = f.accessor(acc, f"{where}.{attr}")
                if vals.shape == (n, 1):
                    dc[self._channel(attr)] = vals[:, 0]
        return dp, dn, dc

    def _indices(self, prim, where: str, n: int) -> np.ndarray:
        """(k,) vertex indices of a primitive (0..n-1 when it has none), checked < n."""
        if prim.indices is None:
            return np.arange(n, dtype=np.int64)
        idx = self.f.accessor(prim.indices, f"{where}.indices")
        if idx.shape[1] != 1 or not np.issubdtype(idx.dtype, np.integer):
            raise self.f.error(f"{where}.indices: expected unsigned integer SCALARs")
        idx = idx[:, 0]
        if len(idx) and (idx.min() < 0 or idx.max() >= n):
            raise self.f.error(f"{where}.indices: vertex index {int(idx.max())} out of range "
                               f"(the primitive has {n} vertices)")
        return idx

    # -- materials and parts -----------------------------------------------------------------
    def _part_of(self, material: int | None, where: str, base: int) -> str:
        """The part of ``material`` (the first primitive using it names it and makes its
        materials entry; ``base``: that primitive's vertex offset, for its uv)."""
        if material in self.part_of_material:
            return self.part_of_material[material]
        from facer.io.objset import canonical_part

        f = self.f
        mat = None
        if material is not None:
            if not 0 <= material < len(f.doc.materials):
                raise f.error(f"{where}.material: {material} out of range "
                              f"({len(f.doc.materials)} materials)")
            mat = f.raw["materials"][material]
        name = (mat or {}).get("name") or ""
        if self.extras is not None and name:
            part = name  # facer wrote the part names as material names
        else:
            part = canonical_part(name) if name else (
                "skin" if material is None else f"material{material}")
        pbr = (mat or {}).get("pbrMetallicRoughness") or {}
        color = pbr.get("baseColorFactor")
        look = (tuple(color or (1, 1, 1, 1)), pbr.get("baseColorTexture", {}).get("index"))
        if part in self.part_colors and self.part_colors[part] != look:
            # another material with another look maps to this part: a part of its own
            part = "".join(ch if ch.isalnum() else "_" for ch in name.lower()) or \
                f"material{material}"
            while part in self.part_colors and self.part_colors[part] != look:
                part += "_2"
        self.part_colors[part] = look
        self.part_of_material[material] = part
        entry = self._material_entry(name, pbr, material, base)
        if part not in self.materials:
            self.materials[part] = entry
        return part

    def _material_entry(self, name: str, pbr: dict, material: int | None, base: int) -> dict:
        """A part's materials entry: ``name``; ``color`` (r, g, b), ``opacity`` and
        ``roughness`` from the file's factors (not for facer's own files, whose rig carries
        the look); a texture's index and factor while reading (removed by :meth:`finish`)."""
        color = pbr.get("baseColorFactor")
        entry: dict = {"name": name}
        if (color is not None and list(color) != [1, 1, 1, 1] and self.extras is None
                and "baseColorTexture" not in pbr):
            entry["color"] = tuple(float(c) for c in color[:3])
            if color[3] < 1.0:
                entry["opacity"] = float(color[3])
        if "roughnessFactor" in pbr and self.extras is None:
            entry["roughness"] = float(min(max(pbr["roughnessFactor"], 0.0), 1.0))
        if "baseColorTexture" in pbr:
            if self.chunk_uv[base] is None:
                self.unused.append(f"materials[{material}].baseColorTexture: the primitive "
                                   "has no TEXCOORD_0")
            else:
                entry["texture_index"] = int(pbr["baseColorTexture"]["index"])
                entry["texture_factor"] = tuple(float(c) for c in (color or (1,) * 4)[:3])
        return entry

    def _texture(self, part: str, tri: np.ndarray, base: int, material: int | None) -> None:
        """Colours of ``part``'s base-colour texture at the vertices of ``tri`` (k, 3), times
        the material's factor, kept as rows (vertex, r, g, b) for :meth:`finish`."""
        tex = self.materials.get(part, {}).get("texture_index")
        if tex is None:
            return
        vid = np.unique(tri)
        uv_all = self.chunk_uv[base]
        if uv_all is None:
            return
        rgb = texture_colors(self.f, tex, uv_all[vid - base], f"materials[{material}]",
                             stacklevel=_CALLER + 2)
        if rgb is not None:
            rgb = rgb * np.asarray(self.materials[part]["texture_factor"])
            self.textured[part] = self.textured.get(part, np.zeros((0, 4)))
            self.textured[part] = np.concatenate([self.textured[part],
                                                  np.column_stack([vid, rgb])])

    # -- the merged mesh ---------------------------------------------------------------------
    def finish(self, tol: float) -> dict:
        """The merged mesh as the :class:`~facer.io.gltf.read.GltfFace` fields it gives:
        points, normals (n, 3) (normals the file does not give computed from the faces), uv
        (n, 2) or None, triangles (m, 3), parts, materials, targets (target deltas at or below
        ``tol`` left out), default_weights (M,), channels {name: (n,)}, vertex_colors (n, 3)
        or None."""
        from facer.io.obj import vertex_normals

        if not self.points:
            raise self.f.error("expected a mesh primitive with triangles in the scene, got none")
        points = np.concatenate(self.points)
        total = len(points)
        tris = np.concatenate(self.tris) if self.tris else np.zeros((0, 3), np.int64)
        computed = vertex_normals(points, tris)
        starts = np.cumsum([0] + [len(p) for p in self.points[:-1]])
        normals = np.concatenate([computed[o:o + len(p)] if nrm is None else nrm
                                  for o, p, nrm in zip(starts, self.points, self.normals)])
        uv = None
        if self.any_uv:
            uv = np.concatenate([np.zeros((len(p), 2)) if u is None else u
                                 for p, u in zip(self.points, self.uvs)])
        part_names = list(dict.fromkeys(p for p, _ in self.tri_parts))
        labels = np.repeat([part_names.index(p) for p, _ in self.tri_parts],
                           [k for _, k in self.tri_parts]).astype(np.int64)
        parts = {name: np.flatnonzero(labels == k) for k, name in enumerate(part_names)}
        vertex_colors = None
        for rows in self.textured.values():
            if vertex_colors is None:
                vertex_colors = np.full((total, 3), np.nan)
            vertex_colors[rows[:, 0].astype(np.int64)] = rows[:, 1:]
        for entry in self.materials.values():
            entry.pop("texture_index", None)
            entry.pop("texture_factor", None)
        channels = {}
        for cname, chunks in self.chan_base.items():
            v = np.zeros(total)
            for off, vals in chunks:
                v[off:off + len(vals)] = vals
            channels[cname] = v
        targets = self._sparse_targets(total, tol, channels)
        weights = np.array([self.defaults.get(t.name, 0.0) for t in targets])
        return {"points": points, "normals": normals, "uv": uv, "triangles": tris,
                "parts": parts, "materials": self.materials, "targets": tuple(targets),
                "default_weights": weights, "channels": channels,
                "vertex_colors": vertex_colors}

    def _sparse_targets(self, total: int, tol: float, channels: dict) -> list:
        """The targets as sparse :class:`~facer.morph.MorphTarget` objects over the merged
        vertices (a vertex is kept where any delta component exceeds ``tol``), in the order
        the meshes name them; a channel only targets change gets a zero base in
        ``channels`` (total,)."""
        from facer.morph import MorphTarget

        targets = []
        for name, chunks in self.target_chunks.items():
            has_normals = any(dn is not None for _, _, dn, _ in chunks)
            cnames = sorted({c for _, _, _, dc in chunks for c in dc})
            idx_list, dp_list, dn_list = [], [], []
            dc_list: dict[str, list] = {c: [] for c in cnames}
            for off, dp, dn, dc in chunks:
                if dn is None and has_normals:
                    dn = np.zeros_like(dp)
                mag = np.abs(dp).max(axis=1)
                if dn is not None:
                    mag = np.maximum(mag, np.abs(dn).max(axis=1))
                for c in cnames:
                    if c in dc:
                        mag = np.maximum(mag, np.abs(dc[c]))
                keep = np.flatnonzero(mag > tol)
                idx_list.append(keep + off)
                dp_list.append(dp[keep])
                if has_normals:
                    dn_list.append(dn[keep])
                for c in cnames:
                    dc_list[c].append(dc[c][keep] if c in dc else np.zeros(len(keep)))
            for c in cnames:
                channels.setdefault(c, np.zeros(total))
            targets.append(MorphTarget(name, np.concatenate(idx_list), np.concatenate(dp_list),
                                       np.concatenate(dn_list) if has_normals else None,
                                       {c: np.concatenate(v) for c, v in dc_list.items()}))
        order = list(dict.fromkeys(n for names in self.mesh_names.values() for n in names))
        by_name = {t.name: t for t in targets}
        return [by_name[n] for n in order if n in by_name]

