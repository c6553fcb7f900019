"""OBJ blendshape sets: a neutral OBJ plus one OBJ per expression, read into an :class:`ObjSet`
(dense, in the file vertex order), with the rules that name the neutral, the identity shapes,
the parts and the see-through layers.

Blendshape sets (:func:`read_obj_set`)::

    face/neutral.obj          the neutral (its stem names the rule below)
    face/jawOpen.obj          one OBJ per expression, same vertex order
    face/mouthSmile_L.obj

The neutral is the OBJ whose stem holds one of the words ``neutral``, ``base``, ``basis``,
``rest`` or ``default`` (without case; words are separated by ``_``, ``-``, ``.``, blanks and
lower-to-upper case changes): ``neutral.obj``, ``head_neutral.obj``,
``generic_neutral_mesh.obj``, ``headNeutral.obj``. When several stems match, the one with the
word earliest in that list wins (``neutral`` before ``base``); a tie is refused, and
``neutral=`` names the file outright. When the word ends the stem, the part before it
(``head_``) is a prefix removed from the shape names (``head_jawOpen.obj`` -> ``jawOpen``).
Every shape must have the neutral's vertex count; when it has faces they must be the
neutral's. Deltas ``shape - neutral`` are kept where they exceed ``tol``.

Identity shapes (:data:`IDENTITY_RULE`): a shape whose name starts with ``identity`` (without
case: ``identity000.obj``, ``Identity_12.obj``) changes who the face is, not what it does. It
is kept apart from the expressions (``ObjSet.identity``), loaded as a DOF of kind
``"identity"`` (range -3..3, 1 is the shape as published) that no AU map, preset or emotion
drives, and listed on its own by ``facer info``.

Parts and transparency: ``usemtl`` names become parts by :func:`canonical_part`. A
``mtllib`` file beside the OBJ gives each material's opacity (``d``, else ``1 - Tr``) and
diffuse colour (``Kd``); without them, the transparent layers of published eye rigs are known
by name (:data:`TRANSPARENT_PARTS`: cornea, tear film / lacrimal fluid, eye blend, eye
occlusion, eyelash cards) and drawn see-through, so none of them hides an iris.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np

from facer.errors import FormatError
from facer.io.obj import ObjMesh, ObjWarning, PathArg, read_obj, read_obj_points, vertex_normals

__all__ = [
    "ObjSet",
    "read_obj_set",
    "find_neutral",
    "canonical_part",
    "shape_names",
    "NEUTRAL_WORDS",
    "IDENTITY_RULE",
    "TRANSPARENT_PARTS",
]

NEUTRAL_WORDS = ("neutral", "base", "basis", "rest", "default")
#: a shape is an identity shape when its name matches this (case ignored)
IDENTITY_RULE = re.compile(r"identity", re.I)
#: see-through layers known by name: part -> (opacity, sRGB colour 0..1)
TRANSPARENT_PARTS = {
    "cornea": (0.15, (1.0, 1.0, 1.0)),
    "tear_film": (0.1, (0.9, 0.9, 0.95)),
    "eye_blend": (0.2, (0.8, 0.7, 0.68)),
    "eye_occlusion": (0.25, (0.35, 0.25, 0.22)),
    "eyelashes": (0.55, (0.08, 0.06, 0.05)),
}
_WORD_RE = re.compile(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|[0-9]+")


@dataclass(frozen=True)
class ObjSet:
    """A neutral mesh and its expression shapes (dense, file vertex order).

    neutral : the neutral :class:`ObjMesh`
    names : shape names in order (file stems with the set's prefix removed)
    points : {name: (n, 3) float64}; normals : {name: (n, 3) or None}
    paths : {name: file}
    identity : the names (among ``names``) of identity shapes (:data:`IDENTITY_RULE`)
    """

    neutral: ObjMesh
    names: tuple[str, ...]
    points: dict[str, np.ndarray]
    normals: dict[str, np.ndarray | None]
    paths: dict[str, str]
    identity: tuple[str, ...] = ()

    def targets(self, tol: float = 1e-6, release: bool = False):
        """Sparse :class:`~facer.morph.MorphTarget` per shape (deltas above ``tol``);
        ``release=True`` drops each dense shape from ``points`` once its target is made (a
        set's dense shapes and its targets need not be held at once).

        Normal deltas: when the neutral's normals come from its file and the shape has one
        ``vn`` per vertex, ``shape vn - neutral normal``; otherwise the difference of the
        area-weighted normals of the shape and of the neutral over the neutral's triangles
        (so shading follows the shape).
        """
        from facer.morph import MorphTarget

        base = self.neutral
        tris = base.triangles
        geometric_base = None
        out = []
        for name in self.names:
            pts = self.points[name]
            nrm = self.normals[name]
            if nrm is not None and base.normals_from == "file":
                length = np.linalg.norm(nrm, axis=1, keepdims=True)
                nrm = nrm / np.where(length < 1e-12, 1.0, length)
                base_n = base.normals
            else:
                if geometric_base is None:
                    geometric_base = vertex_normals(base.points, tris)
                nrm = vertex_normals(pts, tris)
                base_n = geometric_base
            out.append(MorphTarget.from_dense(name, base.points, pts, base_n, nrm, tol=tol))
            if release:
                del self.points[name], pts
                self.normals[name] = None
        return out


def _stem_words(stem: str) -> list[str]:
    """Lower-case words of a file stem: split at ``_ - .`` and blanks, and at case changes."""
    return [w.lower() for part in re.split(r"[_\-.\s]+", stem) for w in _WORD_RE.findall(part)]


def find_neutral(paths: Sequence[PathArg]) -> tuple[Path, str]:
    """The neutral among OBJ ``paths`` and the prefix to strip from shape names.

    See the module docstring for the rule; raises :class:`FormatError` naming the first few
    files and their count when none or several match.
    """
    from facer.errors import name_list

    folders = {Path(p).parent for p in paths}
    where = folders.pop() if len(folders) == 1 else None
    best: dict[int, list[Path]] = {}
    for p in map(Path, paths):
        words = _stem_words(p.stem)
        ranks = [NEUTRAL_WORDS.index(w) for w in words if w in NEUTRAL_WORDS]
        if ranks:
            best.setdefault(min(ranks), []).append(p)
    if not best:
        names = name_list(sorted(Path(p).name for p in paths))
        raise FormatError(f"expected a neutral OBJ (a stem with the word "
                          f"{', '.join(NEUTRAL_WORDS)}: neutral.obj, head_neutral.obj, "
                          f"generic_neutral_mesh.obj), got none among {names}; pass --neutral "
                          f"FILE to name it", where)
    hits = best[min(best)]
    if len(hits) > 1:
        raise FormatError(f"expected one neutral OBJ, got several: "
                          f"{name_list(sorted(h.name for h in hits))}; pass --neutral FILE to "
                          f"choose", where)
    return hits[0], _prefix(hits[0])


def _prefix(neutral: Path) -> str:
    """The shape-name prefix a neutral's stem gives: what comes before a final neutral word
    (``head_`` of ``head_neutral``), else none."""
    stem = neutral.stem
    low = stem.lower()
    for word in NEUTRAL_WORDS:
        if low.endswith(word) and len(stem) > len(word):
            before = stem[:-len(word)]
            if before[-1] in "_-." or (before[-1].islower() and stem[-len(word)].isupper()):
                return before
    return ""


def read_obj_set(source: PathArg | Iterable[PathArg], neutral: PathArg | None = None,
                 ) -> ObjSet:
    """Read a blendshape set: a folder of OBJs, or a list of OBJ files.

    ``neutral`` names the neutral file explicitly (then every other OBJ is a shape);
    otherwise it is found by :func:`find_neutral`. Shapes are read in name order.
    """
    if isinstance(source, (str, PathLike)):
        folder = Path(source)
        if not folder.is_dir():
            raise FormatError("expected a folder of OBJ files, got no such folder", folder)
        files = sorted(p for p in folder.iterdir() if p.suffix.lower() == ".obj"
                       and not p.name.startswith("."))
    else:
        files = [Path(p) for p in source]
        folder = None
    if neutral is not None:
        neutral_path = Path(neutral)
        if folder is not None and not neutral_path.is_absolute() and not neutral_path.exists():
            neutral_path = folder / neutral_path
        prefix = _prefix(neutral_path)
    else:
        if not files:
            raise FormatError("expected OBJ files in the folder, got none", folder)
        neutral_path, prefix = find_neutral(files)
    shapes = [p for p in files if p.resolve() != neutral_path.resolve()]
    base = read_obj(neutral_path)
    names: list[str] = []
    points: dict[str, np.ndarray] = {}
    normals: dict[str, np.ndarray | None] = {}
    paths: dict[str, str] = {}
    base_faces = None
    for p in shapes:
        name = p.stem[len(prefix):] if prefix and p.stem.startswith(prefix) else p.stem
        if not name:
            raise FormatError("expected a shape name after the prefix, got an empty one", p)
        if name in points:
            raise FormatError(f"two shapes are named {name!r}: {paths[name]} and {p}")
        pts, nrm, faces, face_count = read_obj_points(p)
        if len(pts) != len(base.points):
            raise FormatError(f"shape {name!r}: mismatched topology: expected "
                              f"{len(base.points)} vertices like the neutral "
                              f"{neutral_path.name}, got {len(pts)}", p)
        if face_count:
            if base_faces is None:
                base_faces = read_obj_points(neutral_path)[2]
            if faces is None or faces != base_faces:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", ObjWarning)
                    tris = read_obj(p).triangles
                if tris.shape != base.triangles.shape or not np.array_equal(
                        tris, base.triangles):
                    raise FormatError(
                        f"shape {name!r}: mismatched topology: expected the neutral's "
                        f"{base.face_count} faces ({len(base.triangles)} triangles), got "
                        f"{face_count} faces ({len(tris)} triangles) with other vertices",
                        p)
        names.append(name)
        points[name] = pts
        normals[name] = nrm
        paths[name] = str(p)
    identity = tuple(n for n in names if IDENTITY_RULE.match(n))
    return ObjSet(base, tuple(names), points, normals, paths, identity)


_PART_WORDS = (
    ("occlusion", "eye_occlusion"), ("lacrimal", "tear_film"), ("tear", "tear_film"),
    ("eyeblend", "eye_blend"), ("eye_blend", "eye_blend"), ("eye blend", "eye_blend"),
    ("pupil", "pupil"), ("iris", "iris"), ("cornea", "cornea"), ("lash", "eyelashes"),
    ("brow", "brows"), ("sclera", "sclera"), ("eyeball", "sclera"), ("eye", "sclera"),
    ("teeth", "teeth"), ("tooth", "teeth"), ("gum", "gums"), ("tongue", "tongue"),
    ("lip", "lips"), ("mouth", "mouth"), ("oral", "mouth"), ("hair", "hair"),
)


def canonical_part(material: str) -> str:
    """The mesh part of a material name, in the renderer's vocabulary.

    Matched by words in the name, ignoring case, first match wins: occlusion (eye_occlusion),
    lacrimal / tear (tear_film), eye blend (eye_blend), pupil, iris, cornea,
    lash (eyelashes), brow (brows), sclera / eyeball / eye (sclera), teeth / tooth, gum (gums),
    tongue, lip (lips), mouth / oral (mouth), hair; anything else (``Material.001``, ``head``)
    is skin. ``Eye_L_Mat`` -> sclera, ``EyebrowMat`` -> brows, ``teethLower`` -> teeth.
    """
    low = material.lower()
    for word, part in _PART_WORDS:
        if word in low:
            return part
    return "skin"


def shape_names(names: Sequence[str]) -> dict[str, str]:
    """``{file shape name: target name}``: ARKit spellings become ARKit names.

    ``mouthSmile_L`` -> ``mouthSmileLeft``; a half of a whole ARKit shape keeps its side in the
    ARKit style (``browInnerUp_L`` -> ``browInnerUpLeft``); other names are kept. Two names
    that normalise to one target raise :class:`FormatError` naming both.
    """
    from facer.io.arkit import arkit_name

    out: dict[str, str] = {}
    seen: dict[str, str] = {}
    for name in names:
        hit = arkit_name(name)
        if hit is None:
            target = name
        else:
            arkit, side = hit
            target = arkit if side is None else arkit + ("Left" if side == "L" else "Right")
        if target in seen:
            raise FormatError(f"shapes {seen[target]!r} and {name!r} both name the target "
                              f"{target!r}; keep one")
        seen[target] = name
        out[name] = target
    return out
