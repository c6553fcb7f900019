"""CSE169 ``.anim`` keyframe animation as a clip of joint-DOF channels.

The file is parsed by :func:`facer.io.cse169.parse_anim` (tokens, ``channel {`` and
``channel N {``, ``\\r`` line endings, glued braces, file:line errors); this module binds its
channels to DOFs. Channel order, as in the course: channels 0, 1, 2 are the root translation
x, y, z; channel ``3 + 3j + a`` is joint ``j``'s rotation about axis ``a`` (x, y, z), joints in
the skeleton's depth-first order, so a file for ``J`` joints has ``3 + 3J`` channels.

Targets:

* with a ``character``: joint ``j`` is ``character.skeleton`` joint ``j`` (by position, never
  by name) and each rotation channel drives the DOF the rig binds to that joint axis
  (``rig.joint_bindings``); a joint axis no DOF drives is refused;
* otherwise the joints come from the ``.skel`` (``skel=``, else the ``.skel`` with the same
  stem beside the ``.anim``, else the only ``.skel`` in its folder, else the only one there
  with ``(channels - 3) / 3`` joints) and the targets are
  ``<joint>.rx|ry|rz`` with joint names made unique by
  :func:`facer.io.cse169.joint_dof_names` (the names :class:`~facer.character.Character`'s
  default rig gives a skeleton's DOFs);
* with neither, joints are ``joint0``, ``joint1``, ... .

Root translation (channels 0, 1, 2) drives the DOFs ``<root>.tx|ty|tz``: the translation
added to the root joint's offset (``L_root = T(offset + t) . Rz . Ry . Rx``, CONVENTIONS.md),
which a skeleton's root has by default (:meth:`facer.skeleton.Skeleton.dofs`). The course's
files key the root's position itself, so each translation channel is played as an offset
from the root's ``.skel`` offset (the channel minus the offset) when the joints come from a
``.skel`` or a character, and as is otherwise. A character whose rig has no such DOF (its root
is fixed) leaves a moving root translation out with a
:class:`~facer.io.cse169.CSE169Warning`; a constant one is dropped quietly.

Keys, tangents (flat, linear, smooth, a slope) and extrapolation are the course's and map
one to one onto :class:`~facer.channel.Channel`. The clip's range is the file's ``range``;
``.anim`` has no frame rate, so the clip plays at ``fps`` (default 30).
"""

from __future__ import annotations

import warnings
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

from facer.channel import Channel, ChannelKeyError
from facer.clip import Clip, ClipChannel, ClipError
from facer.errors import FormatError, excerpt
from facer.io.cse169 import AnimData, CSE169Warning, joint_dof_names, parse_anim, read_skel
from facer.io.text import read_text
from facer.skeleton import AXES

if TYPE_CHECKING:  # pragma: no cover
    from facer.character import Character

__all__ = ["read_anim_clip", "anim_to_clip", "find_skel"]

PathArg = str | PathLike[str]
_TRANSLATION = ("tx", "ty", "tz")


def find_skel(anim_path: PathArg) -> Path | None:
    """The ``.skel`` for an ``.anim``: same stem beside it, else the only one in its folder."""
    anim_path = Path(anim_path)
    same = anim_path.with_suffix(".skel")
    if same.is_file():
        return same
    others = sorted(anim_path.parent.glob("*.skel"))
    return others[0] if len(others) == 1 else None


def _skel_by_count(anim_path: Path, joints: int) -> Path | None:
    """The one ``.skel`` beside an ``.anim`` with ``joints`` joints (a course folder holds
    several models), else None."""
    from facer.io.cse169 import parse_skel

    fits = []
    for p in sorted(anim_path.parent.glob("*.skel")):
        try:
            if len(parse_skel(read_text(p, ".skel file"), p)) == joints:
                fits.append(p)
        except FormatError:
            continue
    return fits[0] if len(fits) == 1 else None


def read_anim_clip(path: PathArg, skel: PathArg | None = None,
                   character: Character | None = None, fps: float = 30.0) -> Clip:
    """Read an ``.anim`` into a :class:`~facer.clip.Clip` (targets: module docstring)."""
    path = Path(path)
    data = parse_anim(read_text(path, ".anim file"), path)
    joint_names = root_offset = None
    if character is None:
        skel_path = Path(skel) if skel is not None else find_skel(path)
        if skel_path is None and skel is None:
            skel_path = _skel_by_count(path, (len(data.channels) - 3) // 3)
        if skel_path is not None:
            skeleton = read_skel(skel_path)
            joint_names, root_offset = list(skeleton.names), skeleton.offsets[0]
    return anim_to_clip(data, character=character, joint_names=joint_names, fps=fps,
                        root_offset=root_offset)


def _joint_targets(data: AnimData, character: Character | None,
                   joint_names: list[str] | None) -> list[str]:
    n_joints = (len(data.channels) - 3) // 3
    where = data.path
    if (len(data.channels) - 3) % 3 or len(data.channels) < 3:
        raise FormatError(f"expected 3 + 3·joints channels (root translation, then x, y, z per "
                          f"joint), got {len(data.channels)}", where,
                          data.channels[-1].line if data.channels else data.line)
    if character is not None:
        skeleton = character.skeleton
        if skeleton is None:
            raise FormatError(f"an .anim drives joints; character {excerpt(character.name)} has no "
                              f"skeleton", where)
        if len(skeleton) != n_joints:
            raise FormatError(f"expected {3 + 3 * len(skeleton)} channels for the "
                              f"{len(skeleton)} joints of {excerpt(character.name)}, got "
                              f"{len(data.channels)} ({n_joints} joints)", where, data.line)
        by_axis = {binding: dof for dof, binding in character.rig.joint_bindings.items()}
        targets = []
        for j, joint in enumerate(skeleton.names):
            for a, axis in enumerate(AXES):
                dof = by_axis.get((joint, a))
                if dof is None:
                    ch = data.channels[3 + 3 * j + a]
                    raise FormatError(f"channel {3 + 3 * j + a} animates joint {j} "
                                      f"({excerpt(joint)}) about {'xyz'[a]}, but no DOF of "
                                      f"{excerpt(character.name)} drives that axis", where, ch.line)
                targets.append(dof)
        return targets
    if joint_names is not None:
        if len(joint_names) != n_joints:
            raise FormatError(f"expected {3 + 3 * len(joint_names)} channels for the "
                              f"{len(joint_names)} joints of the skeleton, got "
                              f"{len(data.channels)} ({n_joints} joints)", where, data.line)
        bases = joint_dof_names(joint_names)
    else:
        bases = [f"joint{j}" for j in range(n_joints)]
    return [f"{b}.{axis}" for b in bases for axis in AXES]


def anim_to_clip(data: AnimData, character: Character | None = None,
                 joint_names: list[str] | None = None, fps: float = 30.0,
                 name: str | None = None, root_offset=None) -> Clip:
    """Bind parsed ``.anim`` channels to DOFs (see the module docstring).

    root_offset : (3,) the root joint's ``.skel`` offset, subtracted from the root translation
        channels (default: the character's root offset, else zeros).
    """
    rotation_targets = _joint_targets(data, character, joint_names)
    root = (character.skeleton.names[0] if character is not None
            else (joint_dof_names(joint_names)[0] if joint_names else "joint0"))
    dof_names = set(character.dofs.names) if character is not None else None
    if root_offset is None:
        root_offset = (character.skeleton.offsets[0] if character is not None
                       else (0.0, 0.0, 0.0))
    clip_channels = []
    moving_root = []
    for c, raw in enumerate(data.channels):
        keys = raw.keys
        if c < 3:
            target = f"{root}.{_TRANSLATION[c]}"
            if dof_names is not None and target not in dof_names:
                if len({k[1] for k in raw.keys}) > 1:
                    moving_root.append((c, raw))
                continue
            shift = float(root_offset[c])
            keys = tuple((t, v - shift, a, b) for t, v, a, b in keys)
        else:
            target = rotation_targets[c - 3]
        try:
            ch = Channel(keys, raw.extrapolate, name=target)
        except ChannelKeyError as err:
            raise FormatError(f"channel {c}: {err.message}", data.path, raw.line) from None
        where = f"{data.path}:{raw.line}" if data.path and raw.line else data.path
        clip_channels.append(ClipChannel(target, ch, where))
    if moving_root:
        axes = ", ".join(_TRANSLATION[c][1] for c, _ in moving_root)
        line = moving_root[0][1].line
        warnings.warn(f"{data.path}:{line}: the root translation ({axes}) moves, but "
                      f"{character.name!r} has no DOFs {root}.tx/ty/tz to drive (its root is "
                      f"fixed); it is left out", CSE169Warning,
                      stacklevel=3)
    label = name if name is not None else (Path(data.path).stem if data.path else "anim")
    try:
        return Clip(clip_channels, fps=fps, range=data.range, loop=False, name=label,
                    source=data.path)
    except ClipError as err:            # the clip as a whole: its range, fps, frame count
        if err.where is not None:
            raise
        raise FormatError(err.message, data.path, data.line) from None
