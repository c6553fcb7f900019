"""CSE169 course formats: ``.skel`` skeletons, ``.skin`` meshes, ``.morph`` targets, ``.anim`` keys.

All four are whitespace-separated tokens with ``{ }`` blocks. Real files carry quirks that this
reader accepts on purpose:

* line endings LF, CRLF, bare CR (classic Mac) and CR CR LF: ``\\r`` is whitespace and every
  ``\\r*\\n`` or lone ``\\r`` ends one line, so errors point at the right line;
* tabs and spaces mixed; braces glued to words or numbers (``channel 14{``, ``}}``);
* keywords this reader does not know (``pos x y z``, ``orient`` + 9 numbers, ``joint end { }``):
  skipped with a :class:`CSE169Warning` naming ``file:line:col``; what is skipped is the
  keyword's numbers, or an optional name and a ``{ }`` block;
* joints with empty or duplicate names: joints are indexed by position (depth-first pre-order,
  the root is 0), never by name;
* a ``pose`` outside the joint's limits: clamped to the limits, with a warning;
* ``skinweights`` with a different number of influences per vertex (1 to 4 in real files).

Errors are :class:`~facer.errors.FormatError` with ``file:line:col`` and what was expected::

    head.skin:4012:7: expected a number after 'positions', got '{'

Conversions done once, here (see CONVENTIONS.md):

* ``.skin`` bindings are the joints' bind-pose *world* matrices written as four columns
  ``a b c d`` (x axis, y axis, z axis, translation) of a 3x4 affine matrix::

      W = [[ax bx cx dx],
           [ay by cy dy],
           [az bz cz dz],
           [ 0  0  0  1]]      inverse_binds[j] = W_j^-1

* ``.morph`` files store the target's absolute positions and normals; :func:`morph_target`
  subtracts the base to get sparse deltas.

Modules: ``tokens`` (the token cursor, limits, warnings), ``skel``, ``skin``, ``morph``,
``anim`` (one per format) and ``folder`` (a ``.skin`` with the files that fit it).

Readers
-------
:func:`tokenize` -> ``list[Token]``; :func:`read_skel` -> :class:`~facer.skeleton.Skeleton`;
:func:`read_skin` -> :class:`SkinData`; :func:`read_morph` -> :class:`MorphData`;
:func:`read_anim` -> :class:`AnimData` (raw keys, see its docstring; ``facer.io.anim`` turns them
into keyframe channels); :func:`load_character` assembles a ``.skin`` with its ``.skel`` and
``.morph`` files into a :class:`~facer.character.Character`.
"""

from __future__ import annotations

from facer.io.cse169.anim import (EXTRAPOLATIONS, TANGENT_WORDS, AnimChannel, AnimData,
                                  parse_anim, read_anim)
from facer.io.cse169.folder import find_morphs, find_skel, load_character
from facer.io.cse169.morph import MorphData, morph_target, parse_morph, read_morph
from facer.io.cse169.skel import (SkelJoint, joint_dof_names, parse_skel, read_skel,
                                  skeleton_from_joints)
from facer.io.cse169.skin import SkinData, parse_skin, read_skin
from facer.io.cse169.tokens import CSE169Warning, Token, tokenize

__all__ = [
    "Token",
    "CSE169Warning",
    "tokenize",
    "read_skel",
    "parse_skel",
    "SkelJoint",
    "read_skin",
    "parse_skin",
    "SkinData",
    "read_morph",
    "parse_morph",
    "MorphData",
    "morph_target",
    "read_anim",
    "parse_anim",
    "AnimData",
    "AnimChannel",
    "EXTRAPOLATIONS",
    "TANGENT_WORDS",
    "joint_dof_names",
    "skeleton_from_joints",
    "find_skel",
    "find_morphs",
    "load_character",
]
