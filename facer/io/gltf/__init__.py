"""glTF 2.0 in and out: meshes with parts and materials, morph targets, skeletons and skins,
animations, and facer's rig in ``extras``.

- :mod:`~facer.io.gltf.container`: the JSON guard, the schema, GLB chunks, buffers, accessors;
- :mod:`~facer.io.gltf.read`: :func:`read_gltf`: meshes, parts, materials, textures, targets,
  channels -> a :class:`GltfFace`, in steps over
- :mod:`~facer.io.gltf.scene`: the node tree, world matrices, where each mesh node's vertices
  land;
- :mod:`~facer.io.gltf.meshes`: the primitives merged into one mesh (vertices, triangles, parts
  and materials, target deltas, channels, skin influences);
- :mod:`~facer.io.gltf.joints`: node hierarchies and skins -> a facer skeleton and skin;
- :mod:`~facer.io.gltf.textures`: base-colour textures sampled at the vertices;
- :mod:`~facer.io.gltf.read_anim`: glTF animations -> facer channels;
- :mod:`~facer.io.gltf.load`: :func:`load_gltf` -> a :class:`~facer.character.Character`
  (a file facer wrote: the same character, from ``extras.facer``, :mod:`~.extras`);
- :mod:`~facer.io.gltf.animation`: :class:`WeightsAnimation`, clip sampling, curves as glTF
  samplers;
- :mod:`~facer.io.gltf.write`: :func:`write_glb`, the one writer (``.glb`` and ``.gltf``);
  :mod:`~facer.io.gltf.write_anim` its animations, :mod:`~facer.io.gltf.extras` (the
  ``extras.facer`` schema) its rig block.

Units: glTF is in metres, facer in centimetres; both directions convert (x 100 in, x 0.01 out).
"""

from facer.io.gltf.animation import (WeightsAnimation, clip_weights,
                                     weights_animation_from_samples)
from facer.io.gltf.container import COMPONENT_TYPES, GltfWarning
from facer.io.gltf.load import load_gltf
from facer.io.gltf.read import GltfFace, read_gltf, read_gltf_animations
from facer.io.gltf.write import METRES_PER_UNIT, write_glb, write_gltf

__all__ = [
    "GltfWarning",
    "WeightsAnimation",
    "GltfFace",
    "read_gltf",
    "load_gltf",
    "read_gltf_animations",
    "write_glb",
    "write_gltf",
    "weights_animation_from_samples",
    "clip_weights",
    "COMPONENT_TYPES",
    "METRES_PER_UNIT",
]
