"""The ``extras.facer`` block facer writes into a glTF document (version 1): what it holds,
as a schema the reader checks before using it (errors name the JSON path), and
:func:`rig_extras`, which makes it from a character.

``version`` 1; ``rig`` (:meth:`Rig.to_dict <facer.rig.Rig.to_dict>`); ``targets`` (facer's
morph targets, in order); ``inbetweens`` ``[{target, weight, shape}]`` and ``combinations``
``[{name, drivers, mode}]`` (their shapes are glTF targets of those names); ``channels``
``{channel: attribute}`` (``wrinkle: _WRINKLE``); ``parts``; ``landmarks`` ``{name: vertex}``;
``materials`` (``Mesh.materials`` JSON can carry); ``au_map`` ``{name, description, entries}``;
``joints`` ``[{name, limits: [[min|null, max|null] x 3], translation_limits: (the same, in
centimetres), offset: [x, y, z] centimetres (the node's translation less the translation DOFs'
defaults)}]``; ``identity`` ``{name, values}`` (who the built-in face is); ``name``, ``unit``,
``generator``.
"""

from __future__ import annotations

import math
from os import PathLike

__all__ = ["EXTRAS", "EXTRAS_VERSION", "rig_extras"]

#: Version of the ``extras.facer`` block.
EXTRAS_VERSION = 1

# in the container's schema terms (facer.io.gltf.container._check_schema)
EXTRAS = {
    "version!": "int", "name": "string", "unit": "string", "generator": "string",
    "rig!": {"dofs!": {"*": {"default": "number", "min": "number", "max": "number",
                             "kind": "string"}}, "groups": {"*": {"*": "number"}},
             "expressions": ["string"], "morphs": {"*": "string"}, "joints": {"*": "string"}},
    "targets!": ["string"],
    "inbetweens": [{"target!": "string", "weight!": "number", "shape!": "string"}],
    "combinations": [{"name!": "string", "drivers!": ["string"], "mode!": "string"}],
    "channels": {"*": "string"}, "parts": ["string"], "landmarks": {"*": "index"},
    "materials": {"*": {"*": "any"}},
    "au_map": {"name": "string", "description": "string", "entries!": {"*": {"*": "number"}}},
    "joints": [{"name!": "string", "limits!": [["any"]], "translation_limits": [["any"]],
                "offset": ["number"]}],
}


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


_DROP = object()


def _json_safe(value):
    """Material settings that JSON can carry (paths as strings, arrays dropped)."""
    if isinstance(value, (str, bool, int, float)) or value is None:
        return value if not isinstance(value, float) or math.isfinite(value) else None
    if isinstance(value, (list, tuple)):
        items = [_json_safe(v) for v in value]
        return items if all(i is not _DROP for i in items) else _DROP
    if isinstance(value, PathLike):
        return str(value)
    return _DROP


def rig_extras(character, channel_attrs: dict[str, str]) -> dict:
    """The ``extras.facer`` block of ``character`` (see the module docstring);
    ``channel_attrs``: {channel: the glTF attribute it is written as}."""
    from facer import __version__

    mesh = character.mesh
    morphs = character.morphs
    extras: dict = {
        "version": EXTRAS_VERSION,
        "generator": f"facer {__version__}",
        "unit": "metre",
        "name": character.name,
        "rig": character.rig.to_dict(),
        "targets": list(morphs.names),
        "inbetweens": [{"target": ib.target, "weight": float(ib.weight), "shape": ib.shape.name}
                       for ib in morphs.inbetweens],
        "combinations": [{"name": c.name, "drivers": list(c.drivers), "mode": c.mode}
                         for c in morphs.combinations],
        "channels": channel_attrs,
        "parts": list(mesh.parts),
        "landmarks": {k: int(v) for k, v in character.landmarks.items()},
    }
    materials = {}
    for part, given in mesh.materials.items():
        clean = {k: _json_safe(v) for k, v in given.items()}
        clean = {k: v for k, v in clean.items() if v is not _DROP}
        if clean:
            materials[part] = clean
    if materials:
        extras["materials"] = materials
    if character.au_map is not None:
        au = character.au_map
        extras["au_map"] = {"name": au.name, "description": au.description,
                            "entries": {k: dict(v) for k, v in au.entries.items()}}
    identity = getattr(character, "identity", None)
    if identity is not None:  # who the built-in face is (facer.identity)
        extras["identity"] = {"name": identity.name, "values": dict(identity.values)}
    if character.skeleton is not None:
        sk = character.skeleton
        def ranges(limits):
            return [[_finite_or_none(a), _finite_or_none(b)] for a, b in limits]

        extras["joints"] = [{"name": n, "limits": ranges(sk.limits[j]),
                             "translation_limits": ranges(sk.translation_limits[j]),
                             "offset": [float(x) for x in sk.offsets[j]]}
                            for j, n in enumerate(sk.names)]
    return extras
