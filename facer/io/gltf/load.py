"""glTF files as facer characters: :func:`load_gltf`.

A file facer wrote carries its rig in ``extras.facer`` (version 1, schema
:data:`facer.io.gltf.extras.EXTRAS`, checked on read): the character comes back as it was. Any other file gets the rig its
contents imply (see :func:`load_gltf`).
"""

from __future__ import annotations

from os import PathLike

import numpy as np

from facer.errors import FormatError
from facer.io.gltf.read import GltfFace, read_gltf

__all__ = ["load_gltf"]

PathArg = str | PathLike[str]



def load_gltf(path: PathArg, name: str | None = None, tol: float = 0.0, face=None):
    """A :class:`~facer.character.Character` from a glTF file.

    A file facer wrote (``extras.facer``) comes back as the character it was: its rig (DOFs,
    groups, expressions), in-betweens and correctives, per-vertex channels, AU map, landmarks,
    skeleton limits and materials. Any other file: one morph DOF per target (named as the
    target; default the file's default weight; range ``[min(0, default), max(1, default)]``),
    the skeleton's joint DOFs ``<joint>.rx|ry|rz`` (unlimited, default the rest pose) and
    ``<joint>.tx|ty|tz`` (centimetres added to the rest offset, unlimited, default 0) for the root
    joint and every joint whose node translation is animated, and an AU map when the targets carry ARKit names (:func:`facer.io.arkit.arkit_au_entries`).
    ``face``: an already read :class:`GltfFace` of ``path``.
    """
    from facer.character import Character, Mesh
    from facer.dof import DOF, DOFSet
    from facer.io.arkit import arkit_au_entries
    from facer.morph import MorphSet
    from facer.rig import Rig

    face = read_gltf(path, tol) if face is None else face
    materials = {k: v for k, v in face.materials.items() if k in face.parts}
    extras = face.extras
    skeleton, skin = face.skeleton, face.skin
    if extras is not None:
        return _load_facer(path, face, name)
    if face.vertex_colors is not None:  # base-colour textures, sampled at the vertices
        for part, tri in face.parts.items():
            vid = np.unique(face.triangles[tri])
            rgb = face.vertex_colors[vid]
            known = ~np.isnan(rgb).any(axis=1)
            if known.any():
                rgb = np.where(known[:, None], rgb, rgb[known].mean(axis=0))
                materials[part] = {**materials.get(part, {}), "vertex_colors": rgb}
    mesh = Mesh(face.points, face.normals, face.triangles, face.uv, face.parts, materials)
    base_channels = {c: np.clip(v, 0.0, 1.0) for c, v in face.channels.items()}
    morphs = MorphSet(face.points, face.normals, face.targets, base_channels)
    dofs = [DOF(t.name, float(w), min(0.0, float(w)), max(1.0, float(w)), "morph")
            for t, w in zip(face.targets, face.default_weights)]
    joints = {}
    if skeleton is not None:
        from facer.skeleton import AXES, TRANSLATION_AXES

        axes = {axis: a for a, axis in enumerate(AXES + TRANSLATION_AXES)}
        for dof in skeleton.dofs():
            joint, _, axis = dof.name.rpartition(".")
            dofs.append(dof)
            joints[dof.name] = (joint, axes[axis])
    rig = Rig(DOFSet(dofs), morph_bindings={t.name: t.name for t in face.targets},
              joint_bindings=joints)
    entries = arkit_au_entries(face.target_names)
    au_map = None
    if entries:
        from facer.facs import AUMap

        au_map = AUMap(entries, name="arkit52")
    return Character(name or face.name, mesh, morphs, skeleton, skin, rig=rig, au_map=au_map)


def _load_facer(path, face: GltfFace, name: str | None):
    """The character of a file facer wrote, from its ``extras.facer``."""
    from facer.character import Character, Mesh
    from facer.facs import AUMap
    from facer.morph import Combination, InBetween, MorphSet, MorphTarget
    from facer.rig import Rig
    from facer.skeleton import Joint, Skeleton

    x = face.extras
    where = f"{path}: extras.facer"

    def fail(message: str):
        return FormatError(message, path)

    try:
        by_name = {t.name: t for t in face.targets}

        def shape(shape_name: str) -> MorphTarget:
            if shape_name in by_name:
                return by_name[shape_name]
            return MorphTarget(shape_name, np.zeros(0, np.int64), np.zeros((0, 3)))

        targets = [shape(t) for t in x["targets"]]
        inbetweens = [InBetween(ib["target"], float(ib["weight"]), shape(ib["shape"]))
                      for ib in x.get("inbetweens", [])]
        combos = [Combination(c["name"], tuple(c["drivers"]), shape(c["name"]), c["mode"])
                  for c in x.get("combinations", [])]
        materials = {k: dict(v) for k, v in x.get("materials", {}).items() if k in face.parts}
        for part, entry in face.materials.items():
            if part in face.parts and part not in materials and "color" in entry:
                materials[part] = {"color": entry["color"]}
        mesh = Mesh(face.points, face.normals, face.triangles, face.uv, face.parts, materials)
        channel_names = list(x.get("channels", {}))
        base_channels = {c: face.channels.get(c, np.zeros(len(face.points)))
                         for c in channel_names}
        morphs = MorphSet(face.points, face.normals, targets, base_channels, inbetweens, combos)
        skeleton, skin = face.skeleton, face.skin
        if skeleton is not None and "joints" in x:
            def ranges(pairs):
                return np.array([[-np.inf if a is None else a, np.inf if b is None else b]
                                 for a, b in pairs], dtype=np.float64)

            limits = {j["name"]: ranges(j["limits"]) for j in x["joints"]}
            moves = {j["name"]: ranges(j["translation_limits"]) for j in x["joints"]
                     if "translation_limits" in j}
            offsets = {j["name"]: j["offset"] for j in x["joints"] if "offset" in j}
            skeleton = Skeleton([Joint(j.name, j.parent, offsets.get(j.name, j.offset),
                                       limits.get(j.name, j.limits), j.pose,
                                       moves.get(j.name, j.translation_limits))
                                 for j in skeleton.joints])
        # Rig.to_dict leaves out an empty expression list, which from_dict wants as a list
        rig = Rig.from_dict({"expressions": [], **x["rig"]}, where)
        au_map = None
        if x.get("au_map"):
            au = x["au_map"]
            au_map = AUMap(au["entries"], name=au.get("name", ""),
                           description=au.get("description", ""))
        landmarks = {k: int(v) for k, v in x.get("landmarks", {}).items()}
        out = Character(name or x.get("name") or face.name, mesh, morphs, skeleton, skin,
                        rig=rig, au_map=au_map, landmarks=landmarks)
        if x.get("identity") is not None:
            out.identity = _identity(x["identity"], fail)
        return out
    except FormatError as err:
        if err.path is None:
            raise fail(f"extras.facer: {err.message}") from None
        raise
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        detail = f"missing {err}" if isinstance(err, KeyError) else str(err)
        raise fail(f"extras.facer: expected facer's rig data (version 1), got a broken "
                   f"block ({detail})") from None
    except Exception as err:  # facer's own constructors: ShapeError, UnknownNameError, ...
        from facer.errors import FacerError

        if isinstance(err, FacerError):
            raise fail(f"extras.facer: {err}") from None
        raise


def _identity(block, fail):
    """The :class:`~facer.identity.params.Identity` of an ``extras.facer.identity`` block
    (``{"name": ..., "values": {parameter: number}}``), checked as an identity file is."""
    from facer.errors import FacerError
    from facer.identity.params import Identity

    if not isinstance(block, dict) or not isinstance(block.get("values"), dict):
        got = type(block.get("values") if isinstance(block, dict) else block).__name__
        raise fail(f"extras.facer.identity: expected {{\"name\": ..., \"values\": {{parameter: "
                   f"number}}}}, got {got} values")
    try:
        return Identity(dict(block["values"]), name=str(block.get("name", "")))
    except FacerError as err:
        raise fail(f"extras.facer.identity: {err}") from None
