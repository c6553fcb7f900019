"""An OBJ blendshape set as a :class:`~facer.character.Character`, with its materials and a
parsed-set cache.

* Shapes: one morph DOF (0..1) per expression shape, named by
  :func:`facer.io.objset.shape_names` (ARKit spellings normalised); identity shapes
  (:data:`facer.io.objset.IDENTITY_RULE`) get DOFs of kind ``"identity"`` (range -3..3, 1 is the
  shape as published) that the AU map never names, so no FACS code, preset or emotion moves
  them.
* AU map: when expression shapes carry ARKit names, ``presets/au/arkit52.toml``
  (:func:`facer.io.arkit.arkit_au_entries`).
* Parts and materials: ``usemtl`` names -> parts (:func:`facer.io.objset.canonical_part`); each
  part's opacity comes from its materials in the ``mtllib`` file (``d``, else ``1 - Tr``; the
  lowest of a part's materials), else from :data:`facer.io.objset.TRANSPARENT_PARTS` for the
  see-through layers known by name; ``Mesh.materials[part]["opacity"]`` carries it to the
  renderer.
* Cache: the parsed set (positions, normals, triangles, UVs, parts, materials, sparse
  deltas, and the targets as :class:`~facer.morph.MorphSet` packs them) is stored by
  :mod:`facer.io.facecache`, keyed by every file's path, size and modification time and by
  ``tol``; a second load reads one ``.npz`` and packs nothing.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from os import PathLike
from pathlib import Path

import numpy as np

from facer.errors import FormatError, ShapeError
from facer.io.objset import (
    TRANSPARENT_PARTS,
    canonical_part,
    read_obj_set,
    shape_names,
)
from facer.io.text import read_text

__all__ = ["load_obj_set", "read_mtl", "IDENTITY_RANGE"]

PathArg = str | PathLike[str]
IDENTITY_RANGE = (-3.0, 3.0)
_VERSION = 2


def read_mtl(path: PathArg) -> dict[str, dict[str, float]]:
    """``{material: {"opacity": 0..1}}`` from a ``.mtl`` file: ``d`` (dissolve), else
    ``1 - Tr``; materials that give neither are listed with no keys. Bad numbers are
    :class:`FormatError` at file:line:col."""
    out: dict[str, dict[str, float]] = {}
    current: dict[str, float] | None = None
    for lineno, raw in enumerate(read_text(path, "MTL file").splitlines(), 1):
        parts = raw.split("#", 1)[0].split()
        if not parts:
            continue
        kw = parts[0].lower()
        if kw == "newmtl":
            current = out.setdefault(" ".join(parts[1:]) or "default", {})
        elif kw in ("d", "tr") and current is not None:
            token = parts[-1]
            try:
                value = float(token)
            except ValueError:
                value = math.nan
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise FormatError(f"expected a number 0..1 after {parts[0]!r}, got {token!r}",
                                  path, lineno, raw.find(token) + 1)
            if kw == "d":
                current["opacity"] = value
            else:
                current.setdefault("opacity", 1.0 - value)
    return out


def _materials(base, folder: Path) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
    """Parts (canonical name -> sorted triangle indices) and their materials."""
    mtl: dict[str, dict[str, float]] = {}
    for name in base.mtllibs:
        p = folder / name
        if p.is_file():                         # a missing one: opacities by part name
            mtl.update(read_mtl(p))
    grouped: dict[str, list[np.ndarray]] = {}
    opacity: dict[str, float] = {}
    for material, tris in base.parts.items():
        part = canonical_part(material)
        grouped.setdefault(part, []).append(tris)
        given = mtl.get(material, {}).get("opacity")
        if given is not None:
            opacity[part] = min(opacity.get(part, 1.0), given)
    parts = {k: np.sort(np.concatenate(v)) for k, v in grouped.items()}
    materials: dict[str, dict] = {}
    for part in parts:
        if part in opacity:
            if opacity[part] < 1.0:
                materials[part] = {"opacity": opacity[part]}
        elif part in TRANSPARENT_PARTS:
            alpha, colour = TRANSPARENT_PARTS[part]
            materials[part] = {"opacity": alpha, "color": colour}
    return parts, materials


def _source_files(source) -> tuple[list[Path], Path | None]:
    """The files a set's parse depends on (its OBJs and the .mtl files beside them) and
    its folder (None for a list of files)."""
    if isinstance(source, (str, PathLike)):
        folder = Path(source)
        if not folder.is_dir():
            raise FormatError("expected a folder of OBJ files, got no such folder", folder)
        files = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".obj", ".mtl")
                       and not p.name.startswith("."))
        return files, folder
    files = [Path(p) for p in source]
    mtls = {m for p in files for m in p.parent.glob("*.mtl")}
    return files + sorted(mtls - set(files)), None


def _build(source, neutral, tol: float) -> dict[str, np.ndarray]:
    objs = read_obj_set(source, neutral)
    base = objs.neutral
    renamed = shape_names(objs.names)
    identity = set(objs.identity)
    targets = objs.targets(tol, release=True)
    del objs
    parts, materials = _materials(base, Path(base.path).parent)
    arrays: dict[str, np.ndarray] = {
        "points": base.points, "normals": base.normals, "triangles": base.triangles,
        "source": np.str_(str(base.path)),
        "materials": np.str_(json.dumps(materials)),
        "part_names": np.array(list(parts), dtype=np.str_),
        "target_names": np.array([renamed[t.name] for t in targets], dtype=np.str_),
        "target_identity": np.array([t.name in identity for t in targets], dtype=bool),
        "target_sizes": np.array([len(t.indices) for t in targets], dtype=np.int64),
        "target_has_normals": np.array([t.normals is not None for t in targets], dtype=bool),
    }
    if base.uv is not None:
        arrays["uv"] = base.uv
    for k, (part, tris) in enumerate(parts.items()):
        arrays[f"part{k}"] = tris
    cat = (lambda xs, shape: np.concatenate(xs) if xs else np.zeros(shape))
    arrays["target_indices"] = cat([t.indices for t in targets], (0,)).astype(np.int32)
    arrays["target_positions"] = cat([t.positions for t in targets], (0, 3))
    arrays["target_normals"] = cat([t.normals for t in targets if t.normals is not None], (0, 3))
    return arrays


def _mesh_targets(a: dict[str, np.ndarray]):
    """The neutral :class:`~facer.character.Mesh` and the MorphTargets of a parsed set's
    arrays (:func:`_build`)."""
    from facer.character import Mesh
    from facer.morph import MorphTarget

    parts = {str(p): a[f"part{k}"] for k, p in enumerate(a["part_names"])}
    mesh = Mesh(a["points"], a["normals"], a["triangles"], a.get("uv"), parts,
                json.loads(str(a["materials"])))
    sizes, has_n = a["target_sizes"], a["target_has_normals"]
    ends = np.cumsum(sizes)
    starts = ends - sizes
    n_ends = np.cumsum(np.where(has_n, sizes, 0))
    n_starts = n_ends - np.where(has_n, sizes, 0)
    targets = []
    for i, tname in enumerate(a["target_names"]):
        sl = slice(starts[i], ends[i])
        nrm = a["target_normals"][n_starts[i]:n_ends[i]] if has_n[i] else None
        targets.append(MorphTarget(str(tname), a["target_indices"][sl],
                                   a["target_positions"][sl], nrm))
    return mesh, targets


def load_obj_set(source: PathArg | Iterable[PathArg], neutral: PathArg | None = None,
                 tol: float = 1e-6, name: str | None = None, cache: bool = True):
    """A :class:`~facer.character.Character` from an OBJ blendshape set (a folder of OBJs or a
    list of OBJ files; ``neutral`` names the neutral file outright, see
    :func:`facer.io.objset.read_obj_set`). Rules in the module docstring; the character is named
    after the folder. ``cache=False`` reads the files even when a cached parse exists.
    """
    from facer.character import Character
    from facer.dof import DOF, DOFSet
    from facer.facs import AUMap
    from facer.io.arkit import arkit_au_entries
    from facer.io.facecache import cached_arrays, file_key
    from facer.morph import MorphSet
    from facer.rig import Rig

    files, folder = _source_files(source)
    key_files = list(files)
    if neutral is not None:
        n = Path(neutral)
        if folder is not None and not n.is_absolute() and not n.exists():
            n = folder / n
        if n.is_file() and n.resolve() not in {f.resolve() for f in key_files}:
            key_files.append(n)
    made: dict = {}

    def build() -> dict[str, np.ndarray]:
        arrays = _build(source, neutral, tol)
        mesh, targets = _mesh_targets(arrays)
        morphs = MorphSet(mesh.points, mesh.normals, targets)
        made.update(mesh=mesh, targets=targets, morphs=morphs)
        arrays.update({f"packed_{k}": v for k, v in morphs.packed_arrays().items()})
        return arrays

    if cache and key_files and all(p.is_file() for p in key_files):
        key = file_key(key_files, reader="obj-set", version=_VERSION, tol=tol,
                       neutral=str(neutral) if neutral is not None else None)
        a = cached_arrays("objset", key, build)
    else:
        a = build()
    if made:
        mesh, targets, morphs = made["mesh"], made["targets"], made["morphs"]
    else:                                       # from the cache: packed already
        mesh, targets = _mesh_targets(a)
        packed = {k[7:]: v for k, v in a.items() if k.startswith("packed_")}
        try:
            morphs = MorphSet(mesh.points, mesh.normals, targets, packed=packed)
        except ShapeError:                      # an entry of another layout: pack again
            morphs = MorphSet(mesh.points, mesh.normals, targets)
    names = [t.name for t in targets]
    del a["target_indices"], a["target_positions"], a["target_normals"]
    identity = [n for n, ident in zip(names, a["target_identity"]) if ident]
    expressions = [n for n in names if n not in set(identity)]
    dofs = [DOF.morph(n) for n in expressions]
    dofs += [DOF(n, 0.0, *IDENTITY_RANGE, "identity") for n in identity]
    rig = Rig(DOFSet(dofs), morph_bindings={n: n for n in names})
    entries = arkit_au_entries(expressions)
    au_map = AUMap(entries, name="arkit52") if entries else None
    if name is None:
        src = folder if folder is not None else Path(str(a["source"])).parent
        name = src.name
    return Character(name, mesh, morphs, rig=rig, au_map=au_map)

