"""A CSE169 folder: the ``.skel`` and ``.morph`` files that fit a ``.skin`` (by stem, then by
vertex and joint counts) assembled into a :class:`~facer.character.Character`."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from facer.errors import FormatError
from facer.io.cse169.morph import MorphData, morph_target, read_morph
from facer.io.cse169.skel import joint_dof_names, parse_skel
from facer.io.cse169.skin import SkinData, read_skin
from facer.io.cse169.tokens import CSE169Warning, PathArg
from facer.io.text import read_text

def find_skel(skin: PathArg) -> Path | None:
    """The ``.skel`` of a ``.skin``: same stem beside it, else the only ``.skel`` in its folder."""
    skin = Path(skin)
    same = skin.with_suffix(".skel")
    if same.is_file():
        return same
    found = sorted(p for p in skin.parent.glob("*.skel") if p.is_file())
    if len(found) == 1:
        return found[0]
    return None


def find_morphs(skin: PathArg) -> dict[str, Path]:
    """``{target name: .morph path}`` beside a ``.skin``.

    Files whose stem starts with the skin's stem and ``_``, ``-`` or ``.`` are the skin's
    (``head_smile.morph`` -> ``smile``); when there are none, every ``.morph`` in the folder is
    (named by its stem). Sorted by name.
    """
    skin = Path(skin)
    files = sorted(p for p in skin.parent.glob("*.morph") if p.is_file())
    own = {}
    for p in files:
        for sep in "_-.":
            prefix = skin.stem + sep
            if p.stem.startswith(prefix) and len(p.stem) > len(prefix):
                own[p.stem[len(prefix):]] = p
                break
    if own:
        return dict(sorted(own.items()))
    return {p.stem: p for p in files}


def _fitting_skel(skin_path: Path, data: SkinData):
    """``(path, joints)`` of the ``.skel`` that fits a skin found beside it, or ``(None,
    None)`` when the folder has none.

    Candidates: the ``.skel`` with the skin's stem first, then the others by name. A skeleton
    fits when it has one joint per binding of the skin (and the skin's weights name no joint
    beyond it). The first that fits is used; those passed over are named in one
    :class:`CSE169Warning`. When there are candidates and none fits, a :class:`FormatError`
    names each with its joint count.
    """
    same = skin_path.with_suffix(".skel")
    found = sorted(p for p in skin_path.parent.glob("*.skel") if p.is_file())
    found = ([same] if same in found else []) + [p for p in found if p != same]
    if not found:
        return None, None
    used = data.joint_indices[data.weights != 0]
    top = int(used.max()) if used.size else -1
    counts = []
    for p in found:
        joints = parse_skel(read_text(p, ".skel file"), p)
        if len(joints) == len(data.inverse_binds) and top < len(joints):
            others = [f"{q.name} ({n} joints)" for q, n in counts]
            if others:
                warnings.warn(f"{skin_path}: {len(data.inverse_binds)} bindings; skipped "
                              f"{', '.join(others)} for {p.name}", CSE169Warning, stacklevel=3)
            return p, joints
        counts.append((p, len(joints)))
    listed = ", ".join(f"{q.name} ({n} joints)" for q, n in counts)
    raise FormatError(f"expected a .skel with {len(data.inverse_binds)} joints (one per binding "
                      f"of the skin) beside it, got {listed}; pass skel= to choose", skin_path)


def _fitting_morphs(skin_path: Path, files: dict[str, Path], n: int) -> dict[str, MorphData]:
    """The ``.morph`` files (found beside a skin) whose vertex indices fit its ``n``
    vertices; the others are skipped with one :class:`CSE169Warning` naming them."""
    out, skipped = {}, []
    for name, p in files.items():
        m = read_morph(p)
        top = max((int(a.max()) for a in (m.position_indices, m.normal_indices)
                   if a is not None and a.size), default=-1)
        if top < n:
            out[name] = m
        else:
            skipped.append(f"{p.name} (vertex {top})")
    if skipped:
        from facer.errors import name_list

        warnings.warn(f"{skin_path}: {n} vertices; skipped morphs for another mesh: "
                      f"{name_list(skipped)}", CSE169Warning, stacklevel=3)
    return out


def load_character(skin: PathArg, skel: PathArg | None = None,
                   morphs: Sequence[PathArg] | dict[str, PathArg] | None = None,
                   name: str | None = None, tol: float = 0.0):
    """Assemble a :class:`~facer.character.Character` from CSE169 files.

    skin : the ``.skin`` file.
    skel : its skeleton; default: the ``.skel`` beside it that fits (the skin's stem first,
        then the others by name; fitting = one joint per binding), the others named in one
        warning; a folder whose skeletons all have other joint counts is refused; none in
        the folder: a mesh without skeleton (the skin's bindings are not used).
    morphs : ``.morph`` files (target names from their stems) or ``{name: path}``; default
        :func:`find_morphs`, keeping those whose vertex indices fit the skin (the others,
        morphs of another model in the folder, are named in one warning). Names in ARKit spellings become ARKit names
        (:func:`facer.io.objset.shape_names`) and give the face an AU map.
    tol : morph deltas at or below it are dropped (0 keeps every vertex a file lists).

    Joints with empty or repeated names are renamed by :func:`joint_dof_names` (with a
    warning), so the rig's joint DOFs ``<joint>.rx|ry|rz`` are unique. The texture of the skin's
    material, if any, is resolved against the skin's folder into ``mesh.materials["skin"]``.
    """
    from facer.character import Character, Mesh
    from facer.io.arkit import arkit_au_entries
    from facer.io.obj import vertex_normals
    from facer.io.objset import shape_names
    from facer.morph import MorphSet
    from facer.skeleton import Joint, Skeleton
    from facer.skinning import Skin

    skin_path = Path(skin)
    data = read_skin(skin_path)
    normals = data.normals
    if normals is None:
        normals = vertex_normals(data.positions, data.triangles)
    else:
        length = np.linalg.norm(normals, axis=1)
        bad = np.flatnonzero(length < 1e-12)
        if bad.size:
            raise FormatError(f"vertex {int(bad[0])} has a zero normal ({bad.size} in all); "
                              "expected unit normals", skin_path)
        normals = normals / length[:, None]

    skeleton = skinning = None
    if skel is None:
        skel_path, joints = _fitting_skel(skin_path, data)
    else:
        skel_path = Path(skel)
        joints = parse_skel(read_text(skel_path, ".skel file"), skel_path)
    if skel_path is not None:
        unique = joint_dof_names([j.name for j in joints])
        renamed = [(i, j.name, u) for i, (j, u) in enumerate(zip(joints, unique)) if j.name != u]
        if renamed:
            shown = ", ".join(f"{i}: {old!r} -> {new!r}" for i, old, new in renamed[:6])
            more = f", ... ({len(renamed) - 6} more)" if len(renamed) > 6 else ""
            warnings.warn(f"{skel_path}: {len(renamed)} joint name(s) empty, repeated or not "
                          f"usable in DOF names; renamed by position ({shown}{more})",
                          CSE169Warning, stacklevel=2)
        skeleton = Skeleton([Joint(u, j.parent, j.offset, j.limits, j.pose)
                             for j, u in zip(joints, unique)])
        J = len(joints)
        if len(data.inverse_binds) != J:
            raise FormatError(f"expected {J} bindings (one per joint of {skel_path.name}), got "
                              f"{len(data.inverse_binds)}", skin_path)
        used = data.joint_indices[data.weights != 0]
        if used.size and used.max() >= J:
            raise FormatError(f"skin weights name joint {int(used.max())}; {skel_path.name} has "
                              f"{J} joints (0..{J - 1})", skin_path)
        sums = data.weights.sum(axis=1)
        off = np.flatnonzero(np.abs(sums - 1.0) > 1e-3)
        if off.size:
            v = int(off[0])
            raise FormatError(f"expected skin weights summing to 1, got {sums[v]:.6g} at vertex "
                              f"{v} ({off.size} vertices off)", skin_path)
        skinning = Skin(data.joint_indices, data.weights, data.inverse_binds)

    if morphs is None:
        morph_files = find_morphs(skin_path)
        read = _fitting_morphs(skin_path, morph_files, len(data.positions))
    else:
        if isinstance(morphs, dict):
            morph_files = {k: Path(v) for k, v in morphs.items()}
        else:
            morph_files = {Path(p).stem: Path(p) for p in morphs}
        read = {k: read_morph(p) for k, p in morph_files.items()}
    names = shape_names(list(read))
    targets = [morph_target(names[k], m, data.positions, normals, tol) for k, m in read.items()]

    materials = {}
    if data.materials:
        mat_name, props = next(iter(data.materials.items()))
        props = dict(props)
        if "texture" in props:
            props["texture"] = str((skin_path.parent / props["texture"]).resolve())
        materials = {"skin": {"name": mat_name, **props}}
    mesh = Mesh(data.positions, normals, data.triangles, data.texcoords,
                {"skin": np.arange(len(data.triangles))}, materials)
    morph_set = MorphSet(data.positions, normals, targets)
    entries = arkit_au_entries([t.name for t in targets])
    au_map = None
    if entries:
        from facer.facs import AUMap

        au_map = AUMap(entries, name="arkit52")
    return Character(name or skin_path.stem, mesh, morph_set, skeleton, skinning, au_map=au_map)
