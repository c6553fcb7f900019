"""One entry point for every face facer reads: ``load_face(path)``.

What ``path`` may be (the rule ``--face FILE`` follows on ``render``, ``play`` and ``plane``):

==========================  ================================================================
``None``                    the built-in procedural face (:func:`facer.face.builtin_face`)
``face.glb``, ``face.gltf``  glTF 2.0 (:func:`facer.io.gltf.load_gltf`)
``head.skin``               CSE169 skin with its skeleton and morphs: the ``.skel`` with the
                            same stem beside it (else the only ``.skel`` in the folder) and
                            the ``.morph`` files named ``head_<target>.morph`` (else every
                            ``.morph`` in the folder) (:func:`facer.io.cse169.load_character`)
``shapes/`` (a folder)      an OBJ blendshape set (:func:`facer.io.obj.load_obj_set`); a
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

__all__ = ["load_face", "face_animations", "describe_face", "FACE_KINDS", "face_kind"]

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


def load_face(path: PathArg | None = None, identity=None):
    """The :class:`~facer.character.Character` at ``path`` (see the module docstring);
    ``identity`` (a spec, :mod:`facer.identity`) picks who the built-in face is."""
    if path is None:
        from facer.face import builtin_face

        return builtin_face(identity=identity)
    if identity is not None:
        raise FormatError("--identity applies to the built-in face, not to a face file", path)
    kind, p = face_kind(path)
    if kind == "gltf":
        from facer.io.gltf import load_gltf

        return load_gltf(p)
    if kind == "cse169":
        from facer.io.cse169 import load_character

        return load_character(p)
    from facer.io.obj import load_obj_set

    if kind == "obj-set":
        return load_obj_set(p)
    return load_obj_set(p.parent, neutral=p)


def face_animations(path: PathArg | None):
    """The animations stored with a face file: glTF weights animations (empty otherwise)."""
    if path is None:
        return ()
    kind, p = face_kind(path)
    if kind != "gltf":
        return ()
    from facer.io.gltf import read_gltf_animations

    return read_gltf_animations(p)


def describe_face(character, animations=()) -> dict:
    """What a face has, as plain data (what ``facer info`` prints).

    Keys: ``name``, ``vertices``, ``triangles``, ``parts`` {part: triangles}, ``targets``
    (names), ``dofs``, ``joints`` (names or []), ``aus`` (AU keys the face's AU map serves,
    bilateral keys first), ``aus_missing`` (catalogue AUs it cannot play), ``animations``
    [{name, channels, span}], and for a face with an identity ``identity`` {name, values,
    changed}.
    """
    from facer.facs import AU_CATALOGUE

    au_map = character.au_map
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
        "targets": list(character.morphs.names),
        "dofs": len(character.dofs),
        "joints": [] if character.skeleton is None else list(character.skeleton.names),
        "aus": served,
        "aus_missing": missing,
        "animations": [{"name": a.name, "channels": len(a.channels),
                        "span": tuple(float(x) for x in a.span)} for a in animations],
    }
    identity = getattr(character, "identity", None)
    if identity is not None:
        info["identity"] = {"name": identity.name, "values": dict(identity.values),
                            "changed": identity.changed()}
    return info
