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

from facer.io.gltf.container import GltfFile
from facer.io.gltf.animation import WeightsAnimation
from facer.io.gltf.container import GltfWarning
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
    """The file's animations as :class:`WeightsAnimation` objects (weights and joint DOFs)."""
    from facer.channel import Channel

    doc = f.doc
    placed = set(instances)
    derived = set()
    if extras is not None:
        derived = {ib.get("shape") for ib in extras.get("inbetweens", [])} | \
            {c.get("name") for c in extras.get("combinations", [])}
    out = []
    for a_index, anim in enumerate(doc.animations):
        channels: dict[str, Channel] = {}
        kinds = set()
        notes: list[str] = []
        label = anim.name or f"animation{a_index}"
        for c_index, ch in enumerate(anim.channels):
            where = f"animations[{a_index}].channels[{c_index}]"
            target = ch.target
            path = target.path
            node = target.node
            if node is None:
                notes.append(f"{where}: no target node ({path})")
                continue
            if not isinstance(node, int) or not 0 <= node < len(doc.nodes):
                raise f.error(f"{where}.target.node: {node!r} out of range")
            node_name = doc.nodes[node].name or f"node{node}"
            if path == "weights":
                if node not in placed or doc.nodes[node].mesh is None:
                    notes.append(f"{where}: weights of node {node_name!r}, which has no mesh "
                                 "in the scene")
                    continue
                names = mesh_names[doc.nodes[node].mesh]
                if not names:
                    continue
                interp, times, vals, t_in, t_out = _sampler(f, anim, a_index, ch, where,
                                                            len(names), "SCALAR weights")
                kinds.add(interp)
                for j, name in enumerate(names):
                    if name in derived:
                        continue
                    if interp == "CUBICSPLINE":
                        curve = (vals[:, j], t_in[:, j], t_out[:, j])
                    else:
                        rule = "step" if interp == "STEP" else "linear"
                        curve = (vals[:, j], rule, rule)
                    channel = Channel.from_arrays(times, curve[0], curve[1], curve[2],
                                                  "constant", name=name)
                    if name in channels:
                        old = channels[name]
                        if not (len(old) == len(channel) and np.allclose(old.times, channel.times)
                                and np.allclose(old.values, channel.values)):
                            warnings.warn(f"{f.path}: {where}: target {name!r} is animated by "
                                          "more than one node with different curves; the first "
                                          "is kept", GltfWarning, stacklevel=3)
                        continue
                    channels[name] = channel
                if derived & set(names):
                    note = ("weights of in-between and corrective targets: facer's rig "
                            "recomputes them from their drivers")
                    if note not in notes:
                        notes.append(note)
            elif path == "rotation":
                if rig is None or node not in rig.index:
                    notes.append(f"{where}: rotation of node {node_name!r}, which facer did "
                                 "not make a joint (no skeleton could be built)")
                    continue
                j = rig.index[node]
                interp, times, vals, _, _ = _sampler(f, anim, a_index, ch, where, 4,
                                                "VEC4 rotations")
                kinds.add(interp)
                norms = np.linalg.norm(vals, axis=1)
                if not (norms > 0).all():
                    raise f.error(f"{where}: a rotation key is not a quaternion (zero length)")
                from scipy.spatial.transform import Rotation

                rot = rig.prefix[j] @ Rotation.from_quat(vals / norms[:, None]).as_matrix()
                angles = euler_continuous(rot)
                rule = "step" if interp == "STEP" else "linear"
                if interp == "CUBICSPLINE":
                    note = (f"{where}: CUBICSPLINE rotation tangents (keys kept, linear "
                            "between them)")
                    notes.append(note)
                for a, axis in enumerate(("rx", "ry", "rz")):
                    dof = f"{rig.names[j]}.{axis}"
                    channels[dof] = Channel.from_arrays(times, angles[:, a], rule, rule,
                                                        "constant", name=dof)
            elif path == "translation":
                if rig is None or node not in rig.index:
                    notes.append(f"{where}: translation of node {node_name!r}, which facer "
                                 "did not make a joint (no skeleton could be built)")
                    continue
                j = rig.index[node]
                interp, times, vals, t_in, t_out = _sampler(f, anim, a_index, ch, where, 3,
                                                            "VEC3 translations")
                kinds.add(interp)
                a_map = rig.tmap[j]
                moved = (vals - rig.rest_v[j]) @ a_map.T          # (K, 3) centimetres
                if interp == "CUBICSPLINE":                       # tangents: per second
                    t_in, t_out = t_in @ a_map.T, t_out @ a_map.T
                rule = "step" if interp == "STEP" else "linear"
                for a, axis in enumerate(("tx", "ty", "tz")):
                    dof = f"{rig.names[j]}.{axis}"
                    s_in = s_out = rule
                    if interp == "CUBICSPLINE":
                        s_in, s_out = t_in[:, a], t_out[:, a]
                    channels[dof] = Channel.from_arrays(times, moved[:, a], s_in, s_out,
                                                        "constant", name=dof)
            elif path == "scale":
                notes.append(f"{where}: scale of node {node_name!r}: facer joints have no "
                             "scale")
            else:
                notes.append(f"{where}: path {path!r} is not one facer plays")
        for note in notes:
            unused.append(f"animation {label!r}: {note}")
        if channels or notes:
            kind = kinds.pop() if len(kinds) == 1 else ("mixed" if kinds else "none")
            out.append(WeightsAnimation(label, channels, kind, tuple(notes)))
    return out

