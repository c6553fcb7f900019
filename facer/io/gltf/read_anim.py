"""glTF animations read as facer channels: ``weights`` of morph targets, node ``rotation``
keys as the joints' Euler DOFs ``<joint>.rx|ry|rz`` (continuous, no flips), and node
``translation`` keys as the joints' translation DOFs ``<joint>.tx|ty|tz``: centimetres added to
the joint's rest offset, ``t = A (v - v_rest)`` (:mod:`facer.io.gltf.joints`), with the file's
interpolation kept (``STEP``, ``LINEAR``, ``CUBICSPLINE`` with its tangents: the map is linear).

Node ``scale`` channels are not played (facer joints have no scale): each is listed, with the
reason, in the animation's ``unused`` and the file's ``skipped``.
"""

from __future__ import annotations

import warnings

import numpy as np

from facer.io.gltf.animation import WeightsAnimation
from facer.io.gltf.container import GltfFile, GltfWarning
from facer.io.gltf.joints import euler_continuous

__all__ = ["read_animations"]


def _sampler(f: GltfFile, anim, a_index: int, ch, where: str, width: int, what: str):
    """(interpolation, times (K,), values (K, width) at the keys, in-tangents, out-tangents
    (K, width) or None) of channel ``ch``'s sampler."""
    if not isinstance(ch.sampler, int) or not 0 <= ch.sampler < len(anim.samplers):
        raise f.error(f"{where}.sampler: {ch.sampler!r} out of range "
                      f"({len(anim.samplers)} samplers)")
    sampler = anim.samplers[ch.sampler]
    swhere = f"animations[{a_index}].samplers[{ch.sampler}]"
    interp = (sampler.interpolation or "LINEAR").upper()
    if interp not in ("STEP", "LINEAR", "CUBICSPLINE"):
        raise f.error(f"{swhere}.interpolation: expected STEP, LINEAR or CUBICSPLINE, "
                      f"got {sampler.interpolation!r}")
    times = f.accessor(sampler.input, f"{swhere}.input")
    if times.shape[1] != 1:
        raise f.error(f"{swhere}.input: expected SCALAR times")
    times = times[:, 0].astype(np.float64)
    if len(times) > 1 and (np.diff(times) <= 0).any():
        k = int(np.flatnonzero(np.diff(times) <= 0)[0]) + 1
        raise f.error(f"{swhere}.input: expected strictly increasing times, got "
                      f"{times[k]:g} after {times[k - 1]:g} (key {k})")
    values = f.accessor(sampler.output, f"{swhere}.output")
    k = len(times)
    per_key = 3 * width if interp == "CUBICSPLINE" else width
    if values.size != k * per_key:
        three = " x 3 (in-tangent, value, out-tangent)" if interp == "CUBICSPLINE" else ""
        vector = what.startswith("VEC")           # VEC3 / VEC4: one element per key
        count = k * per_key // (width if vector else 1)
        targets = "" if vector else f" x {width} targets"
        raise f.error(f"{swhere}.output: expected {count} {what} ({k} keys{targets}{three}), "
                      f"got {values.shape[0]} x {values.shape[1]}")
    values = values.reshape(-1).astype(np.float64)
    if interp == "CUBICSPLINE":
        v = values.reshape(k, 3, width)
        return interp, times, v[:, 1], v[:, 0], v[:, 2]
    return interp, times, values.reshape(k, width), None, None


def read_animations(f: GltfFile, mesh_names, instances, rig, extras, unused: list[str]):
    """The file's animations as :class:`WeightsAnimation` objects (weights and joint DOFs).

    mesh_names : {mesh: its target names}; instances : the mesh nodes of the scene; rig : the
    skeleton built from the file (or None); extras : facer's ``extras.facer`` block (or None);
    what is not played is noted in ``unused``.
    """
    derived = set()
    if extras is not None:
        derived = {ib.get("shape") for ib in extras.get("inbetweens", [])} | \
            {c.get("name") for c in extras.get("combinations", [])}
    placed = set(instances)
    out = []
    for a_index, anim in enumerate(f.doc.animations):
        reader = _AnimationReader(f, anim, a_index, mesh_names, placed, rig, derived)
        for c_index, ch in enumerate(anim.channels):
            reader.channel(c_index, ch)
        label = anim.name or f"animation{a_index}"
        for note in reader.notes:
            unused.append(f"animation {label!r}: {note}")
        if reader.channels or reader.notes:
            kinds = reader.kinds
            kind = kinds.pop() if len(kinds) == 1 else ("mixed" if kinds else "none")
            out.append(WeightsAnimation(label, reader.channels, kind, tuple(reader.notes)))
    return out


class _AnimationReader:
    """The channels of glTF animation ``a_index`` as facer channels: ``channels`` {DOF or
    target name: Channel}, ``kinds`` the interpolations met, ``notes`` what is not played.
    ``derived``: names of in-between and corrective targets (facer's rig drives them)."""

    def __init__(self, f: GltfFile, anim, a_index: int, mesh_names, placed: set[int], rig,
                 derived: set) -> None:
        self.f, self.anim, self.a_index = f, anim, a_index
        self.mesh_names, self.placed, self.rig, self.derived = mesh_names, placed, rig, derived
        self.channels: dict = {}
        self.kinds: set[str] = set()
        self.notes: list[str] = []

    def channel(self, c_index: int, ch) -> None:
        """Read glTF channel ``c_index`` by its target path."""
        doc = self.f.doc
        where = f"animations[{self.a_index}].channels[{c_index}]"
        path = ch.target.path
        node = ch.target.node
        if node is None:
            self.notes.append(f"{where}: no target node ({path})")
            return
        if not isinstance(node, int) or not 0 <= node < len(doc.nodes):
            raise self.f.error(f"{where}.target.node: {node!r} out of range")
        node_name = doc.nodes[node].name or f"node{node}"
        if path == "weights":
            self._weights(where, ch, node, node_name)
        elif path in ("rotation", "translation"):
            if self.rig is None or node not in self.rig.index:
                self.notes.append(f"{where}: {path} of node {node_name!r}, which facer did "
                                  "not make a joint (no skeleton could be built)")
            elif path == "rotation":
                self._rotation(where, ch, self.rig.index[node])
            else:
                self._translation(where, ch, self.rig.index[node])
        elif path == "scale":
            self.notes.append(f"{where}: scale of node {node_name!r}: facer joints have no "
                              "scale")
        else:
            self.notes.append(f"{where}: path {path!r} is not one facer plays")

    def _sampler(self, ch, where: str, width: int, what: str):
        """:func:`_sampler` of channel ``ch``; its interpolation is noted in ``kinds``."""
        out = _sampler(self.f, self.anim, self.a_index, ch, where, width, what)
        self.kinds.add(out[0])
        return out

    def _weights(self, where: str, ch, node: int, node_name: str) -> None:
        """Morph weights (K, M) of the mesh node ``node``: one channel per target (the first
        node's curve where several animate the same target; derived targets left out)."""
        doc = self.f.doc
        if node not in self.placed or doc.nodes[node].mesh is None:
            self.notes.append(f"{where}: weights of node {node_name!r}, which has no mesh in "
                              "the scene")
            return
        names = self.mesh_names[doc.nodes[node].mesh]
        if not names:
            return
        interp, times, vals, t_in, t_out = self._sampler(ch, where, len(names),
                                                         "SCALAR weights")
        for j, name in enumerate(names):
            if name in self.derived:
                continue
            if interp == "CUBICSPLINE":
                curve = (vals[:, j], t_in[:, j], t_out[:, j])
            else:
                rule = "step" if interp == "STEP" else "linear"
                curve = (vals[:, j], rule, rule)
            channel = self._curve(where, f"target {name!r}", name, times, *curve)
            if name in self.channels:
                old = self.channels[name]
                if not (len(old) == len(channel) and np.allclose(old.times, channel.times)
                        and np.allclose(old.values, channel.values)):
                    # stacklevel: the caller of read_gltf
                    warnings.warn(f"{self.f.path}: {where}: target {name!r} is animated by "
                                  "more than one node with different curves; the first is "
                                  "kept", GltfWarning, stacklevel=5)
                continue
            self.channels[name] = channel
        if self.derived & set(names):
            note = ("weights of in-between and corrective targets: facer's rig recomputes "
                    "them from their drivers")
            if note not in self.notes:
                self.notes.append(note)

    def _rotation(self, where: str, ch, j: int) -> None:
        """Rotation keys (K, 4) of joint ``j``'s node as its Euler DOFs ``.rx|ry|rz``
        (continuous; CUBICSPLINE tangents are not kept)."""
        from scipy.spatial.transform import Rotation

        rig = self.rig
        interp, times, vals, _, _ = self._sampler(ch, where, 4, "VEC4 rotations")
        norms = np.linalg.norm(vals, axis=1)
        if not (norms > 0).all():
            raise self.f.error(f"{where}: a rotation key is not a quaternion (zero length)")
        rot = rig.prefix[j] @ Rotation.from_quat(vals / norms[:, None]).as_matrix()
        angles = euler_continuous(rot)
        if interp == "CUBICSPLINE":
            self.notes.append(f"{where}: CUBICSPLINE rotation tangents (keys kept, linear "
                              "between them)")
        rule = "step" if interp == "STEP" else "linear"
        self._joint_channels(where, j, ("rx", "ry", "rz"), times, angles, rule, rule)

    def _translation(self, where: str, ch, j: int) -> None:
        """Translation keys (K, 3) of joint ``j``'s node as its translation DOFs
        ``.tx|ty|tz``, centimetres from the rest translation (tangents mapped alike)."""
        rig = self.rig
        interp, times, vals, t_in, t_out = self._sampler(ch, where, 3, "VEC3 translations")
        a_map = rig.tmap[j]
        moved = (vals - rig.rest_v[j]) @ a_map.T          # (K, 3) centimetres
        if interp == "CUBICSPLINE":                       # tangents: per second
            self._joint_channels(where, j, ("tx", "ty", "tz"), times, moved, t_in @ a_map.T,
                                 t_out @ a_map.T)
        else:
            rule = "step" if interp == "STEP" else "linear"
            self._joint_channels(where, j, ("tx", "ty", "tz"), times, moved, rule, rule)

    def _joint_channels(self, where: str, j: int, axes, times, values, slopes_in,
                        slopes_out) -> None:
        """Channels ``<joint>.<axis>`` of (K, 3) ``values``; slopes: a rule ("step",
        "linear") or (K, 3) tangents."""
        for a, axis in enumerate(axes):
            dof = f"{self.rig.names[j]}.{axis}"
            s_in = slopes_in if isinstance(slopes_in, str) else slopes_in[:, a]
            s_out = slopes_out if isinstance(slopes_out, str) else slopes_out[:, a]
            self.channels[dof] = self._curve(where, f"joint DOF {dof!r}", dof, times,
                                             values[:, a], s_in, s_out)

    def _curve(self, where: str, what: str, name: str, times, values, slopes_in, slopes_out):
        """A :class:`~facer.channel.Channel` of (K,) keys; keys it refuses (a value or slope
        beyond its limits, say) are a FormatError at ``where``."""
        from facer.channel import Channel, ChannelKeyError

        try:
            return Channel.from_arrays(times, values, slopes_in, slopes_out, "constant",
                                       name=name)
        except ChannelKeyError as err:
            raise self.f.error(f"{where}: {what}: expected keys facer can play, got {err}") \
                from None
