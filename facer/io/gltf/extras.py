"""The ``extras.facer`` block facer writes into a glTF document (version 1): what it holds,
as a schema the reader checks before using it (errors name the JSON path).

``version`` 1; ``rig`` (:meth:`Rig.to_dict <facer.rig.Rig.to_dict>`); ``targets`` (facer's
morph targets, in order); ``inbetweens`` ``[{target, weight, shape}]`` and ``combinations``
``[{name, drivers, mode}]`` (their shapes are glTF targets of those names); ``channels``
``{channel: attribute}`` (``wrinkle: _WRINKLE``); ``parts``; ``landmarks`` ``{name: vertex}``;
``materials`` (``Mesh.materials`` JSON can carry); ``au_map`` ``{name, description, entries}``;
``joints`` ``[{name, limits: [[min|null, max|null] x 3], translation_limits: (the same, in
centimetres), offset: [x, y, z] centimetres (the node's translation less the translation DOFs'
defaults)}]``; ``name``, ``unit``, ``generator``.
"""

from __future__ import annotations

__all__ = ["EXTRAS", "EXTRAS_VERSION"]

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
