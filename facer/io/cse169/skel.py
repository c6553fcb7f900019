"""CSE169 ``.skel`` skeletons: nested ``balljoint`` blocks -> :class:`SkelJoint` rows ->
:class:`~facer.skeleton.Skeleton`; unique DOF names for joints whose names are empty or repeated."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from facer.errors import excerpt
from facer.io.cse169.tokens import MAX_JOINT_DEPTH, PathArg, _Tokens, _end_block
from facer.io.text import read_text

@dataclass(frozen=True)
class SkelJoint:
    """One ``balljoint`` as written, before it becomes a :class:`~facer.skeleton.Joint`.

    ``parent`` is the index of the parent (-1 for the root); ``limits`` (3, 2) radians, rows x,
    y, z, ``-inf``/``inf`` where unlimited; ``pose`` (3,) already clamped to the limits;
    ``line`` is where the joint starts in the file.
    """

    name: str
    parent: int
    offset: np.ndarray
    boxmin: np.ndarray
    boxmax: np.ndarray
    limits: np.ndarray
    pose: np.ndarray
    line: int


_SKEL_VEC3 = ("offset", "boxmin", "boxmax", "pose")
_SKEL_LIMITS = {"rotxlimit": 0, "rotylimit": 1, "rotzlimit": 2}


def parse_skel(text: str, path: PathArg | None = None) -> list[SkelJoint]:
    """The joints of ``.skel`` text in depth-first pre-order (root first)."""
    toks = _Tokens(text, path)
    joints: list[SkelJoint] = []
    root_seen = False
    while not toks.at_end():
        word = toks.peek()
        if word == "balljoint":
            if root_seen:
                raise toks.error("expected one root joint per file, got a second 'balljoint' "
                                 "at the top level")
            _parse_joint(toks, joints, -1)
            root_seen = True
        elif word in ("{", "}"):
            raise toks.error(f"expected 'balljoint' at the top level, got {excerpt(word)}")
        else:
            toks.skip_unknown("the top level")
    if not joints:
        raise toks.error("expected a 'balljoint', got none (empty skeleton file)",
                         len(toks.texts))
    return joints


def _parse_joint(toks: _Tokens, joints: list[SkelJoint], parent: int, depth: int = 1) -> None:
    start = toks.pos
    if depth > MAX_JOINT_DEPTH:
        raise toks.error(f"expected joints nested at most {MAX_JOINT_DEPTH} deep, got deeper")
    toks.pos += 1  # 'balljoint'
    name = ""
    if toks.peek() != "{":
        name = toks.next("a joint name or '{' after 'balljoint'")
        if name == "}":
            raise toks.error("expected a joint name or '{' after 'balljoint', got '}'",
                             toks.pos - 1)
    toks.expect("{", f"'balljoint {name}'" if name else "'balljoint'")
    open_at = toks.pos - 1
    index = len(joints)
    values = {
        "offset": np.zeros(3),
        "boxmin": np.full(3, -0.1),
        "boxmax": np.full(3, 0.1),
        "pose": np.zeros(3),
    }
    limits = np.array([[-math.inf, math.inf]] * 3)
    limit_at = [None, None, None]
    pose_at = start  # a default pose outside the limits is reported at the joint
    joints.append(None)  # type: ignore[arg-type]  # keep pre-order: children come after us
    line = toks.where(start)[0]
    while True:
        _end_block(toks, f"joint {excerpt(name)}", open_at)
        word = toks.peek()
        if word == "}":
            toks.pos += 1
            break
        if word in _SKEL_VEC3:
            if word == "pose":
                pose_at = toks.pos
            toks.pos += 1
            values[word] = toks.numbers(3, f"'{word}' of joint {excerpt(name)}")
        elif word in _SKEL_LIMITS:
            axis = _SKEL_LIMITS[word]
            limit_at[axis] = toks.pos
            toks.pos += 1
            lo, hi = toks.numbers(2, f"'{word}' of joint {excerpt(name)}")
            if lo > hi:
                raise toks.error(f"expected min <= max in '{word}' of joint {excerpt(name)}, got "
                                 f"{lo:g} {hi:g}", limit_at[axis])
            limits[axis] = (lo, hi)
        elif word == "balljoint":
            _parse_joint(toks, joints, index, depth + 1)
        elif word == "{":
            raise toks.error(f"expected a keyword in joint {excerpt(name)}, got '{{'")
        else:
            toks.skip_unknown(f"joint {excerpt(name)}")
    pose = values["pose"]
    clamped = np.clip(pose, limits[:, 0], limits[:, 1])
    if not np.array_equal(clamped, pose):
        axes = [a for a, p, c in zip("xyz", pose, clamped) if p != c]
        toks.warn(f"pose {' '.join(f'{p:g}' for p in pose)} of joint {excerpt(name)} is outside its "
                  f"limits on {', '.join(axes)}; clamped to "
                  f"{' '.join(f'{c:g}' for c in clamped)}", pose_at)
    joints[index] = SkelJoint(name, parent, values["offset"], values["boxmin"],
                              values["boxmax"], limits, clamped, line)


def read_skel(path: PathArg):
    """Read a ``.skel`` file into a :class:`~facer.skeleton.Skeleton`.

    Joints keep their file order (depth-first pre-order, root 0) and their names as written
    (possibly empty or repeated: use indices). Poses outside the limits are clamped with a
    warning. The box (``boxmin``/``boxmax``, drawing only) is read and checked but not kept;
    use :func:`parse_skel` for the raw joints.
    """
    return skeleton_from_joints(parse_skel(read_text(path, ".skel file"), path))


def skeleton_from_joints(joints: Sequence[SkelJoint]):
    """:class:`~facer.skeleton.Skeleton` of parsed joints."""
    from facer.skeleton import Joint, Skeleton

    return Skeleton([Joint(j.name, j.parent, j.offset, j.limits, j.pose) for j in joints])


def joint_dof_names(joint_names: Sequence[str]) -> list[str]:
    """Unique, deterministic names for joints whose file names may be empty or repeated.

    A joint keeps its name (characters other than letters, digits and ``_`` become ``_``, and a
    leading digit gets a ``j`` before it) when it is the first joint with that name; an empty
    name becomes ``joint<i>``; a later duplicate becomes ``<name>_<i>``, ``i`` being the joint
    index (depth-first pre-order). If that too is taken, ``_`` is appended until it is free.
    The joint's DOFs are then ``<joint>.rx``, ``<joint>.ry``, ``<joint>.rz``
    (:attr:`facer.skeleton.Skeleton.dofs`).
    """
    used: set[str] = set()
    out = []
    for i, raw in enumerate(joint_names):
        base = re.sub(r"\W", "_", raw) if raw else f"joint{i}"
        if base and base[0].isdigit():
            base = "j" + base
        if base in used:
            base = f"{base}_{i}"
        while base in used:
            base += "_"
        used.add(base)
        out.append(base)
    return out
