"""One entry point for every face facer reads: ``load_face(path)``.

What ``path`` may be (the rule ``--face FILE`` follows on ``render``, ``play`` and ``plane``):

==========================  ================================================================
``None``                    the built-in procedural face (:func:`facer.face.builtin_face`)
``face.glb``, ``face.gltf``  glTF 2.0 (:func:`facer.io.gltf.load_gltf`)
``head.skin``               CSE169 skin with its skeleton and morphs: the ``.skel`` beside
                            it that fits (same stem first, then one joint per binding) and
                            the ``.morph`` files named ``head_<target>.morph`` (else every
                            ``.morph`` in the folder) whose vertices fit
                            (:func:`facer.io.cse169.load_character`)
``shapes/`` (a folder)      an OBJ blendshape set (:func:`facer.io.objload.load_obj_set`); a
                            folder without OBJs that holds exactly one ``.glb``/``.gltf`` or
                            ``.skin`` loads that file
``shapes/neutral.obj``      an OBJ blendshape set with this file as the neutral and the other
                            OBJs of its folder as the shapes
==========================  ================================================================

:func:`face_animations` gives the animations stored with a face (glTF ``weights``
animations), and :func:`describe_face` what ``facer info`` prints.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

from facer.errors import FormatError

__all__ = ["load_face", "load_face_file", "face_animations", "describe_face", "with_au_map",
           "FACE_KINDS", "face_kind", "key_rate"]

PathArg = str | PathLike[str]

FACE_KINDS = {
    ".glb": "gltf", ".gltf": "gltf", ".skin": "cse169", ".obj": "obj",
}


def face_kind(path: PathArg) -> tuple[str, Path]:
    """``(kind, file)``: kind is ``"gltf" | "cse169" | "obj-set" | "obj"``; the file is the
    one to load (a folder resolves to its set or its single face file)."""
    p = Path(path)
    if p.is_dir():
        objs = [q for q in p.iterdir() if q.suffix.lower() == ".obj" and not q.name.startswith(".")]
        if objs:
            return "obj-set", p
        singles = sorted(q for q in p.iterdir()
                         if q.suffix.lower() in (".glb", ".gltf", ".skin") and q.is_file())
        if len(singles) == 1:
            return FACE_KINDS[singles[0].suffix.lower()], singles[0]
        found = ", ".join(q.name for q in singles) or "none"
        raise FormatError("expected a folder of OBJ shapes, or one .glb/.gltf/.skin file in it; "
                          f"got no OBJ files and these face files: {found}", p)
    if not p.exists():
        raise FormatError("file not found", p)
    kind = FACE_KINDS.get(p.suffix.lower())
    if kind is None:
        raise FormatError(f"expected a face file (.glb, .gltf, .skin, a neutral .obj) or an OBJ "
                          f"set folder, got a {p.suffix or 'suffix-less'} file", p)
    return kind, p


def with_au_map(character, au_map: PathArg | None):
    """``character`` with the AU map read from ``au_map`` (a copy; None: unchanged). The map's
    DOFs must be the character's (unknown names are listed with the known ones)."""
    if au_map is None:
        return character
    import copy

    from facer.facs import AUMap

    amap = AUMap.from_toml(au_map)
    amap.validate(character.dofs)
    out = copy.copy(character)
    out.au_map = amap
    return out


def load_face(path: PathArg | None = None, au_map: PathArg | None = None,
              neutral: PathArg | None = None, identity=None):
    """The :class:`~facer.character.Character` at ``path`` (see the module docstring), with
    the AU map of file ``au_map`` when given (:func:`with_au_map`); ``identity`` (a spec,
    :mod:`facer.identity`) picks who the built-in face is.

    neutral : for an OBJ set folder, the neutral file (a name in the folder or a path),
        when the set's naming rule (:func:`facer.io.objset.find_neutral`) does not find it.
    """
    return load_face_file(path, au_map, neutral, identity)[0]


def load_face_file(path: PathArg | None = None, au_map: PathArg | None = None,
                   neutral: PathArg | None = None, identity=None):
    """``(character, animations, unused)``: the face at ``path`` (with ``au_map``; ``neutral``
    and ``identity`` as in :func:`load_face`), the animations stored with it (glTF) and what
    of the file was not used, with reasons."""
    if identity is not None and path is not None:
        raise FormatError("--identity applies to the built-in face, not to a face file", path)
    if neutral is not None:
        from facer.io.objload import load_obj_set

        if path is None or not Path(path).is_dir():
            raise FormatError(f"--neutral names the neutral of an OBJ set folder; expected "
                              f"--face FOLDER, got {path or 'the built-in face'}", neutral)
        return with_au_map(load_obj_set(path, neutral=neutral), au_map), (), ()
    if path is None:
        from facer.face import builtin_face

        return with_au_map(builtin_face(identity=identity), au_map), (), ()
    kind, p = face_kind(path)
    if kind == "gltf":
        from facer.io.gltf import load_gltf, read_gltf

        data = read_gltf(p)
        return with_au_map(load_gltf(p, face=data), au_map), data.animations, data.skipped
    return with_au_map(_load_other(kind, p), au_map), (), ()


def _load_other(kind: str, p: Path):
    if kind == "cse169":
        from facer.io.cse169 import load_character

        return load_character(p)
    from facer.io.objload import load_obj_set

    if kind == "obj-set":
        return load_obj_set(p)
    return load_obj_set(p.parent, neutral=p)


def key_rate(animation, default: float = 30.0) -> float:
    """The frame rate an animation's keys were sampled at: 1 / the median spacing of its key
    times (rounded to 1/1000 fps), ``default`` with fewer than two keys."""
    import numpy as np

    times = [c.times for c in animation.channels.values() if len(c) > 1]
    if not times:
        return default
    steps = np.diff(np.unique(np.concatenate(times)))
    steps = steps[steps > 1e-9]
    if not len(steps):
        return default
    return float(round(1.0 / float(np.median(steps)), 3))


def face_animations(path: PathArg | None):
    """The animations stored with a face file: glTF animations (empty otherwise)."""
    if path is None:
        return ()
    kind, p = face_kind(path)
    if kind != "gltf":
        return ()
    from facer.io.gltf import read_gltf_animations

    return read_gltf_animations(p)


def describe_face(character, animations=(), unused=()) -> dict:
    """What a face has, as plain data (what ``facer info`` prints).

    Keys: ``name``, ``vertices``, ``triangles``, ``parts`` {part: triangles}, ``targets``
    (expression target names), ``identity_shapes`` (a file's identity shapes' DOF names,
    apart), ``dofs``, ``joints`` (names or []), ``aus`` (AU keys the face's AU map serves,
    bilateral keys first), ``aus_missing`` (catalogue AUs it cannot play), ``animations``
    [{name, channels, span, duration, key_rate, unused}], ``bounds_cm`` (the rest pose at
    the default DOF values, ``[[x0, y0, z0], [x1, y1, z1]]`` centimetres), ``unused`` (what
    of the file was not used, each with the reason).
    """
    import numpy as np

    from facer.facs import AU_CATALOGUE

    rest = character.evaluate().points[0].astype(np.float64)
    lo, hi = rest.min(axis=0), rest.max(axis=0)
    au_map = character.au_map
    shapes = [d.name for d in character.dofs if d.kind == "identity"]
    served, missing = [], []
    for number in sorted(AU_CATALOGUE):
        key = f"AU{number}"
        if au_map is not None and key in au_map:
            served.append(key)
        elif au_map is not None and (f"{key}L" in au_map or f"{key}R" in au_map):
            served.extend(k for k in (f"{key}L", f"{key}R") if k in au_map)
        else:
            missing.append(key)
    info = {
        "name": character.name,
        "vertices": int(character.mesh.n_vertices),
        "triangles": int(len(character.mesh.triangles)),
        "parts": {k: int(len(v)) for k, v in character.mesh.parts.items()},
        "targets": [t for t in character.morphs.names if t not in shapes],
        "identity_shapes": shapes,
        "dofs": len(character.dofs),
        "joints": [] if character.skeleton is None else list(character.skeleton.names),
        "aus": served,
        "aus_missing": missing,
        "animations": [{"name": a.name, "channels": len(a.channels),
                        "span": tuple(float(x) for x in a.span),
                        "duration": float(a.span[1] - a.span[0]), "key_rate": key_rate(a),
                        "unused": list(getattr(a, "unused", ()))} for a in animations],
        "bounds_cm": [[float(x) for x in lo], [float(x) for x in hi]],
        "unused": list(unused),
    }
    identity = getattr(character, "identity", None)
    if identity is not None:
        info["identity"] = {"name": identity.name, "values": dict(identity.values),
                            "changed": identity.changed()}
    return info
