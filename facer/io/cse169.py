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

Readers
-------
:func:`tokenize` -> ``list[Token]``; :func:`read_skel` -> :class:`~facer.skeleton.Skeleton`;
:func:`read_skin` -> :class:`SkinData`; :func:`read_morph` -> :class:`MorphData`;
:func:`read_anim` -> :class:`AnimData` (raw keys, see its docstring; ``facer.io.anim`` turns them
into keyframe channels); :func:`load_character` assembles a ``.skin`` with its ``.skel`` and
``.morph`` files into a :class:`~facer.character.Character`.
"""

from __future__ import annotations

import bisect
import math
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import NamedTuple

import numpy as np

from facer.errors import FormatError, excerpt
from facer.io.text import read_text
from facer.numbers import MAX_MAGNITUDE, is_float_text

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

EXTRAPOLATIONS = ("constant", "linear", "cycle", "cycle_offset", "bounce")
TANGENT_WORDS = ("flat", "linear", "smooth")

PathArg = str | PathLike[str]


class CSE169Warning(UserWarning):
    """Something in a CSE169 file was skipped or adjusted (message starts with file:line:col)."""


class Token(NamedTuple):
    """One token: its text and where it starts (1-based line and column)."""

    text: str
    line: int
    col: int


_TOKEN_RE = re.compile(r"[{}]|[^\s{}]+")

#: Limits of every reader here (stated in docs/reliability.md): numbers are at most
#: MAX_MAGNITUDE in magnitude, joints nest at most MAX_JOINT_DEPTH deep, a vertex has at most
#: MAX_INFLUENCES skin weights, and a declared count never exceeds what the file can hold.
MAX_JOINT_DEPTH = 256
MAX_INFLUENCES = 256
_BREAK_RE = re.compile(r"\r*\n|\r")


class _Tokens:
    """Token texts plus start offsets; line/col are computed only where needed (errors)."""

    __slots__ = ("path", "text", "texts", "_starts", "_line_starts", "pos")

    def __init__(self, text: str, path: PathArg | None) -> None:
        self.path = None if path is None else str(path)
        self.text = text
        # str.split splits on exactly the characters the regex's \s matches (str.isspace)
        self.texts = text.replace("{", " { ").replace("}", " } ").split()
        self._starts: list[int] | None = None
        self._line_starts: list[int] | None = None
        self.pos = 0

    # -- locations ------------------------------------------------------------------------
    def where(self, i: int) -> tuple[int, int]:
        """(line, col) of token ``i``; past the end: the end of the text."""
        if self._starts is None:  # computed on the first error or warning only
            self._starts = [m.start() for m in _TOKEN_RE.finditer(self.text)]
            self._line_starts = [0] + [m.end() for m in _BREAK_RE.finditer(self.text)]
        if i < len(self._starts):
            offset = self._starts[i]
        else:
            offset = self._starts[-1] + len(self.texts[-1]) if self.texts else 0
        line = bisect.bisect_right(self._line_starts, offset)
        return line, offset - self._line_starts[line - 1] + 1

    def token(self, i: int) -> Token:
        line, col = self.where(i)
        return Token(self.texts[i], line, col)

    def error(self, message: str, i: int | None = None) -> FormatError:
        i = self.pos if i is None else i
        line, col = self.where(i)
        return FormatError(message, self.path, line, col)

    def warn(self, message: str, i: int) -> None:
        line, col = self.where(i)
        warnings.warn(f"{self.path or '<text>'}:{line}:{col}: {message}", CSE169Warning,
                      stacklevel=4)

    # -- reading --------------------------------------------------------------------------
    def at_end(self) -> bool:
        return self.pos >= len(self.texts)

    def peek(self, k: int = 0) -> str | None:
        i = self.pos + k
        return self.texts[i] if i < len(self.texts) else None

    def got(self, i: int | None = None) -> str:
        i = self.pos if i is None else i
        return excerpt(self.texts[i]) if i < len(self.texts) else "the end of the file (truncated?)"

    def next(self, what: str) -> str:
        if self.pos >= len(self.texts):
            raise self.error(f"expected {what}, got the end of the file (truncated?)")
        self.pos += 1
        return self.texts[self.pos - 1]

    def expect(self, text: str, after: str) -> None:
        if self.peek() != text:
            raise self.error(f"expected '{text}' after {after}, got {self.got()}")
        self.pos += 1

    def number(self, after: str) -> float:
        i = self.pos
        t = self.next(f"a number after {after}")
        if not is_float_text(t):
            word = t.lower().lstrip("+-")
            if word in ("nan", "inf", "infinity"):
                raise self.error(f"expected a finite number after {after}, got {excerpt(t)}", i)
            raise self.error(f"expected a number after {after}, got {excerpt(t)}", i)
        value = float(t)
        if not abs(value) <= MAX_MAGNITUDE:
            raise self.error(f"expected a finite number of magnitude at most {MAX_MAGNITUDE:g} "
                             f"after {after}, got {excerpt(t)}", i)
        return value

    def count(self, after: str) -> int:
        """A count, checked against the tokens left in the file before anything is allocated
        for it (every counted item takes at least one token), so memory stays proportional
        to the file's size whatever count it declares."""
        i = self.pos
        t = self.next(f"a count after {after}")
        if not t.isascii() or not t.isdigit() or len(t) > 18:
            if t.isascii() and t.startswith("-") and t[1:].isdigit():
                raise self.error(f"expected a count >= 0 after {after}, got {excerpt(t)}", i)
            raise self.error(f"expected a count (a whole number >= 0) after {after}, got "
                             f"{excerpt(t)}", i)
        n = int(t)
        left = len(self.texts) - self.pos
        if n > left:
            raise self.error(f"expected a count the file can hold after {after}, got {n} "
                             f"with {left} tokens left in the file (is the count right? "
                             "truncated?)", i)
        return n

    def numbers(self, n: int, after: str) -> np.ndarray:
        """(n,) float64 from the next n tokens, converted at C speed."""
        i0 = self.pos
        chunk = self.texts[i0:i0 + n]
        try:
            values = np.array(chunk, dtype=np.float64)
        except ValueError:
            values = None
        if values is None or len(chunk) < n:
            for k, t in enumerate(chunk):
                try:
                    float(t)
                except ValueError:
                    raise self.error(f"expected a number in {after} (value {k + 1} of {n}), "
                                     f"got {excerpt(t)}", i0 + k) from None
            self.pos = len(self.texts)
            raise self.error(f"expected {n} numbers in {after}, got {len(chunk)} before the end "
                             "of the file (truncated?)")
        bad = np.flatnonzero(~(np.abs(values) <= MAX_MAGNITUDE))      # NaN and inf fail too
        if bad.size:
            k = int(bad[0])
            raise self.error(f"expected a finite number of magnitude at most "
                             f"{MAX_MAGNITUDE:g} in {after}, got {excerpt(chunk[k])}", i0 + k)
        odd = [k for k, t in enumerate(chunk) if not t.isascii() or "_" in t]
        if odd:   # Python's float() takes Unicode digits and underscores; the format does not
            raise self.error(f"expected a number in {after} (value {odd[0] + 1} of {n}), got "
                             f"{excerpt(chunk[odd[0]])}", i0 + odd[0])
        self.pos += n
        return values

    def is_number(self, k: int = 0) -> bool:
        t = self.peek(k)
        return t is not None and is_float_text(t)

    def skip_block(self) -> None:
        """Skip a balanced ``{ ... }`` starting at the current token."""
        start = self.pos
        depth = 0
        while self.pos < len(self.texts):
            t = self.texts[self.pos]
            self.pos += 1
            if t == "{":
                depth += 1
            elif t == "}":
                depth -= 1
                if depth == 0:
                    return
        raise self.error("expected '}' closing this block, got the end of the file", start)

    def skip_unknown(self, context: str) -> None:
        """Skip an unknown keyword with its numbers, or its optional name and ``{ }`` block."""
        i = self.pos
        word = self.texts[i]
        self.pos += 1
        skipped = 0
        while self.is_number():
            self.pos += 1
            skipped += 1
        what = f"{skipped} number(s)" if skipped else ""
        if self.peek() not in (None, "{", "}") and self.peek(1) == "{":
            self.pos += 1
            what = (what + " and " if what else "") + "a name"
        if self.peek() == "{":
            self.skip_block()
            what = (what + " and " if what else "") + "a block"
        self.warn(f"unknown keyword {excerpt(word)} in {context} skipped"
                  + (f" (with {what})" if what else ""), i)


def tokenize(text: str, path: PathArg | None = None) -> list[Token]:
    """Split CSE169 text into tokens with 1-based line and column.

    ``\\r`` is whitespace; ``\\n``, ``\\r\\n``, ``\\r\\r\\n`` and a lone ``\\r`` each end one line.
    ``{`` and ``}`` are always tokens of their own, glued or not. ``path`` is kept for symmetry
    with the readers (errors name it).
    """
    toks = _Tokens(text, path)
    return [toks.token(i) for i in range(len(toks.texts))]


def _end_block(toks: _Tokens, context: str, start: int) -> None:
    if toks.at_end():
        raise toks.error(f"expected '}}' closing {context} (opened at "
                         f"{':'.join(map(str, toks.where(start)))}), got the end of the file "
                         "(truncated?)")


# ==========================================================================================
# .skel
# ==========================================================================================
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


# ==========================================================================================
# .skin
# ==========================================================================================
@dataclass(frozen=True)
class SkinData:
    """A ``.skin`` file as read (conversions done, nothing else assumed).

    positions : (n, 3) float64
    normals : (n, 3) float64 or None when the file has no ``normals`` block
    texcoords : (n, 2) float64 or None
    joint_indices : (n, k) int, k the largest influence count; unused slots are joint 0 with
        weight 0
    weights : (n, k) float64
    triangles : (m, 3) int, 0-based
    materials : {name: {"texture": file, ...}} in file order
    inverse_binds : (J, 4, 4) float64, inverses of the bind world matrices (J may be 0 when
        the file has no ``bindings``)
    bind_world : (J, 4, 4) float64, the bind world matrices as written (columns)
    """

    positions: np.ndarray
    normals: np.ndarray | None
    texcoords: np.ndarray | None
    joint_indices: np.ndarray
    weights: np.ndarray
    triangles: np.ndarray
    materials: dict[str, dict[str, str]]
    inverse_binds: np.ndarray
    bind_world: np.ndarray
    path: str | None = None


def parse_skin(text: str, path: PathArg | None = None) -> SkinData:
    """Parse ``.skin`` text; see :class:`SkinData`."""
    toks = _Tokens(text, path)
    blocks: dict[str, object] = {}
    block_at: dict[str, int] = {}
    materials: dict[str, dict[str, str]] = {}
    while not toks.at_end():
        i = toks.pos
        word = toks.peek()
        if word in blocks:
            raise toks.error(f"expected one '{word}' block, got a second one (the first is at "
                             f"{':'.join(map(str, toks.where(block_at[word])))})")
        if word in ("positions", "normals", "texcoords"):
            toks.pos += 1
            per = 2 if word == "texcoords" else 3
            blocks[word], _ = _rows(toks, word, per, f"'{word}' ({{n}} x {per} numbers)")
        elif word == "skinweights":
            toks.pos += 1
            blocks[word] = _parse_weights(toks)
        elif word == "triangles":
            toks.pos += 1
            tri, t0 = _rows(toks, word, 3, "'triangles' ({n} x 3 indices)")
            _integers(toks, tri.ravel(), t0, "triangle vertex indices")
            blocks[word] = (tri.astype(np.int64), t0)
        elif word == "bindings":
            toks.pos += 1
            blocks[word] = _parse_bindings(toks)
        elif word == "material":
            toks.pos += 1
            name = toks.next("a material name after 'material'")
            if name in ("{", "}"):
                raise toks.error(f"expected a material name after 'material', got {excerpt(name)}",
                                 toks.pos - 1)
            materials[name] = _parse_material(toks, name)
            continue
        elif word in ("{", "}"):
            raise toks.error(f"expected a block keyword (positions, normals, texcoords, "
                             f"skinweights, material, triangles, bindings), got {excerpt(word)}")
        else:
            toks.skip_unknown("the .skin file")
            continue
        block_at[word] = i

    if "positions" not in blocks:
        raise toks.error("expected a 'positions' block, got none", len(toks.texts))
    positions = blocks["positions"]
    n = len(positions)

    def check_count(word: str, got: int, expected: int) -> None:
        if got != expected:
            raise toks.error(f"expected {expected} {word} (one per position), got {got}",
                             block_at[word] + 1)

    normals = blocks.get("normals")
    if normals is not None:
        check_count("normals", len(normals), n)
    texcoords = blocks.get("texcoords")
    if texcoords is not None:
        check_count("texcoords", len(texcoords), n)
    if "triangles" not in blocks:
        raise toks.error("expected a 'triangles' block, got none", len(toks.texts))
    triangles, t0 = blocks["triangles"]
    bad = np.flatnonzero((triangles.ravel() < 0) | (triangles.ravel() >= n))
    if bad.size:
        k = int(bad[0])
        raise toks.error(f"triangle {k // 3}: vertex index out of range: expected 0..{n - 1}, "
                         f"got {triangles.ravel()[k]} ({bad.size} bad indices in all)", t0 + k)
    if "bindings" in blocks:
        bind_world, inverse_binds = blocks["bindings"]
    else:
        bind_world = inverse_binds = np.zeros((0, 4, 4))
    if "skinweights" in blocks:
        joint_indices, weights, w_at = blocks["skinweights"]
        check_count("skinweights", len(weights), n)
        if "bindings" in blocks:
            J = len(bind_world)
            bad = np.argwhere((joint_indices >= J) & (weights != 0) | (joint_indices < 0))
            if bad.size:
                v, k = map(int, bad[0])
                raise toks.error(f"skin weight of vertex {v}: joint index out of range: expected "
                                 f"0..{J - 1} (the {J} bindings), got {joint_indices[v, k]}",
                                 int(w_at[v, k]))
        sums = weights.sum(axis=1)
        off = np.flatnonzero(np.abs(sums - 1.0) > 1e-3)
        if off.size:
            v = int(off[0])
            toks.warn(f"skin weights of {off.size} vertex(es) do not sum to 1 (vertex {v}: "
                      f"{sums[v]:.6g}); kept as written", block_at["skinweights"])
    else:
        joint_indices = np.zeros((n, 1), dtype=np.int64)
        weights = np.ones((n, 1))
        if len(bind_world):
            raise toks.error("expected a 'skinweights' block with the 'bindings', got none",
                             len(toks.texts))
    return SkinData(positions, normals, texcoords, joint_indices, weights, triangles,
                    materials, inverse_binds, bind_world, toks.path)


def _rows(toks: _Tokens, word: str, per: int, after: str) -> tuple[np.ndarray, int]:
    """The block ``<word> n { ... }`` of n rows of ``per`` numbers, read from just after
    ``word``: ``((n, per) float64, token index of its first number)``. ``after`` names the
    numbers in messages, ``{n}`` standing for the count."""
    n = toks.count(f"'{word}'")
    toks.expect("{", f"'{word} {n}'")
    i0 = toks.pos
    rows = toks.numbers(per * n, after.format(n=n)).reshape(n, per)
    _close(toks, word, n, per)
    return rows, i0


def _close(toks: _Tokens, word: str, n: int, per: int) -> None:
    if toks.peek() != "}":
        extra = ""
        if toks.is_number():
            extra = f" (more values than {word} {n} x {per}: is the count right?)"
        raise toks.error(f"expected '}}' closing '{word} {n}', got {toks.got()}{extra}")
    toks.pos += 1


def _integers(toks: _Tokens, values: np.ndarray, i0: int, what: str, stride: int = 1) -> None:
    """Refuse a value that is not whole; value k was read from token ``i0 + stride * k``."""
    bad = np.flatnonzero(values != np.round(values))
    if bad.size:
        i = i0 + stride * int(bad[0])
        raise toks.error(f"expected whole numbers for {what}, got {excerpt(toks.texts[i])}", i)


def _parse_weights(toks: _Tokens):
    n = toks.count("'skinweights'")
    toks.expect("{", f"'skinweights {n}'")
    open_at = toks.pos - 1
    # Gather the block's tokens, convert them at once, then walk the per-vertex counts.
    texts = toks.texts
    try:
        end = texts.index("}", toks.pos)
    except ValueError:
        end = len(texts)
    if end >= len(texts):
        raise toks.error("expected '}' closing 'skinweights', got the end of the file "
                         "(truncated?)", open_at)
    i0 = toks.pos
    flat = toks.numbers(end - i0, f"'skinweights {n}'")
    values = flat.tolist()
    total = len(values)
    # walk the counts (scalar work only), then gather every pair at once
    starts = np.empty(n, dtype=np.int64)
    counts = np.empty(n, dtype=np.int64)
    p = 0
    for v in range(n):
        if p >= total:
            raise toks.error(f"expected skin weights of {n} vertices, got {v} (is the count "
                             "right?)", end)
        k = values[p]
        if k < 1 or k != int(k):
            hint = f" (is the influence count of vertex {v - 1} right?)" if v else ""
            raise toks.error(f"expected an influence count >= 1 for vertex {v}, got "
                             f"{excerpt(texts[i0 + p])}{hint}", i0 + p)
        k = int(k)
        if k > MAX_INFLUENCES:
            raise toks.error(f"expected at most {MAX_INFLUENCES} influences for vertex {v}, got "
                             f"{k}", i0 + p)
        if p + 1 + 2 * k > total:
            raise toks.error(f"expected {k} (joint, weight) pairs for vertex {v}, got "
                             f"{(total - p - 1) / 2:g} before '}}'", end)
        starts[v] = p + 1
        counts[v] = k
        p += 1 + 2 * k
    if p != total:
        raise toks.error(f"expected '}}' after the skin weights of {n} vertices, got "
                         f"{excerpt(texts[i0 + p])} (is the count right?)", i0 + p)
    toks.pos = end + 1
    kmax = int(counts.max()) if n else 1
    used = np.arange(kmax) < counts[:, None]                      # (n, kmax)
    at = starts[:, None] + 2 * np.arange(kmax)                    # joint token of each pair
    at = np.where(used, at, 0)
    joint_indices = np.where(used, flat[at] if total else 0, 0)
    weights = np.where(used, flat[np.minimum(at + 1, total - 1)] if total else 0, 0.0)
    bad = np.argwhere(used & (joint_indices != np.round(joint_indices)))
    if bad.size:
        v, k = map(int, bad[0])
        i = i0 + int(at[v, k])
        raise toks.error(f"expected a whole joint index for vertex {v}, got {excerpt(texts[i])}", i)
    where = np.where(used, i0 + at, 0)
    return joint_indices.astype(np.int64), weights.astype(np.float64), where


def _parse_material(toks: _Tokens, name: str) -> dict[str, str]:
    toks.expect("{", f"'material {name}'")
    open_at = toks.pos - 1
    props: dict[str, str] = {}
    while True:
        _end_block(toks, f"material {excerpt(name)}", open_at)
        word = toks.peek()
        if word == "}":
            toks.pos += 1
            return props
        if word == "{":
            raise toks.error(f"expected a property in material {excerpt(name)}, got '{{'")
        toks.pos += 1
        value = toks.next(f"a value after {excerpt(word)} in material {excerpt(name)}")
        if value in ("{", "}"):
            raise toks.error(f"expected a value after {excerpt(word)} in material {excerpt(name)}, got "
                             f"{excerpt(value)}", toks.pos - 1)
        props[word] = value


def _parse_bindings(toks: _Tokens):
    n = toks.count("'bindings'")
    toks.expect("{", f"'bindings {n}'")
    world = np.zeros((n, 4, 4))
    world[:, 3, 3] = 1.0
    at = []
    for j in range(n):
        if toks.peek() == "}":
            raise toks.error(f"expected {n} binding matrices, got {j} (is the count right?)")
        if toks.peek() != "matrix":
            raise toks.error(f"expected 'matrix' (binding {j} of {n}), got {toks.got()}")
        at.append(toks.pos)
        toks.pos += 1
        toks.expect("{", "'matrix'")
        cols = toks.numbers(12, f"binding matrix {j} (12 numbers)").reshape(4, 3)
        world[j, :3, :] = cols.T
        if toks.peek() != "}":
            raise toks.error(f"expected '}}' after the 12 numbers of binding matrix {j}, got "
                             f"{toks.got()}")
        toks.pos += 1
    if toks.peek() != "}":
        raise toks.error(f"expected '}}' closing 'bindings {n}', got {toks.got()} (more "
                         "matrices than the count?)")
    toks.pos += 1
    det = np.linalg.det(world[:, :3, :3]) if n else np.zeros(0)
    scale = np.abs(world[:, :3, :3]).max(axis=(1, 2)) if n else np.zeros(0)
    singular = np.flatnonzero(np.abs(det) <= 1e-12 * np.maximum(scale, 1e-300) ** 3)
    if singular.size:
        j = int(singular[0])
        raise toks.error(f"expected an invertible binding matrix (joint {j}), got a singular "
                         f"one (determinant {det[j]:.3g})", at[j])
    inverse = np.linalg.inv(world) if n else np.zeros((0, 4, 4))
    inverse[:, 3] = (0.0, 0.0, 0.0, 1.0)
    return world, inverse


def read_skin(path: PathArg) -> SkinData:
    """Read a ``.skin`` file; see :class:`SkinData`."""
    return parse_skin(read_text(path, ".skin file"), path)


# ==========================================================================================
# .morph
# ==========================================================================================
@dataclass(frozen=True)
class MorphData:
    """A ``.morph`` file as read: absolute target values at some base vertices.

    position_indices : (s,) int; positions : (s, 3) absolute target positions
    normal_indices : (r,) int; normals : (r, 3) absolute target normals (may be empty)
    """

    position_indices: np.ndarray
    positions: np.ndarray
    normal_indices: np.ndarray
    normals: np.ndarray
    path: str | None = None
    # token index -> location for range errors found later (against the base mesh)
    _where: dict[str, tuple[int, int]] = field(default_factory=dict, repr=False, compare=False)


def parse_morph(text: str, path: PathArg | None = None) -> MorphData:
    """Parse ``.morph`` text; see :class:`MorphData`."""
    toks = _Tokens(text, path)
    found: dict[str, tuple[np.ndarray, np.ndarray, list[int]]] = {}
    while not toks.at_end():
        word = toks.peek()
        if word in ("positions", "normals"):
            if word in found:
                raise toks.error(f"expected one '{word}' block, got a second one")
            toks.pos += 1
            rows, i0 = _rows(toks, word, 4, f"'{word} {{n}}' (index x y z per vertex)")
            _integers(toks, rows[:, 0], i0, f"vertex indices of '{word}'", stride=4)
            idx = rows[:, 0].astype(np.int64)
            where = [i0 + 4 * k for k in range(len(rows))]
            dup = _first_duplicate(idx)
            if dup is not None:
                raise toks.error(f"vertex index {idx[dup]} appears twice in '{word}'",
                                 where[dup])
            neg = np.flatnonzero(idx < 0)
            if neg.size:
                raise toks.error(f"expected a vertex index >= 0 in '{word}', got {idx[neg[0]]}",
                                 where[int(neg[0])])
            found[word] = (idx, rows[:, 1:].copy(), where)
        elif word in ("{", "}"):
            raise toks.error(f"expected 'positions' or 'normals', got {excerpt(word)}")
        else:
            toks.skip_unknown("the .morph file")
    if not found:
        raise toks.error("expected a 'positions' or 'normals' block, got none",
                         len(toks.texts))
    empty = (np.zeros(0, np.int64), np.zeros((0, 3)), [])
    pi, pv, pw = found.get("positions", empty)
    ni, nv, nw = found.get("normals", empty)
    locs = {}
    for name, idx, where in (("positions", pi, pw), ("normals", ni, nw)):
        if len(idx):
            k = int(np.argmax(idx))
            locs[name] = toks.where(where[k])
    return MorphData(pi, pv, ni, nv, toks.path, locs)


def _first_duplicate(idx: np.ndarray) -> int | None:
    if len(idx) < 2:
        return None
    order = np.argsort(idx, kind="stable")
    same = np.flatnonzero(idx[order][1:] == idx[order][:-1])
    return int(order[same[0] + 1]) if same.size else None


def read_morph(path: PathArg) -> MorphData:
    """Read a ``.morph`` file; see :class:`MorphData`."""
    return parse_morph(read_text(path, ".morph file"), path)


def morph_target(name: str, morph: MorphData, base_points: np.ndarray,
                 base_normals: np.ndarray | None, tol: float = 0.0):
    """Sparse :class:`~facer.morph.MorphTarget` of a ``.morph`` against its base mesh.

    Deltas are ``target - base`` at the vertices the file lists; a vertex listed only in
    ``positions`` has a zero normal delta and vice versa. ``tol`` drops vertices whose
    position and normal deltas are both within it (0 keeps every listed vertex).
    """
    from facer.morph import MorphTarget

    n = len(base_points)
    for what, idx in (("positions", morph.position_indices), ("normals", morph.normal_indices)):
        if len(idx) and idx.max() >= n:
            line, col = morph._where.get(what, (None, None))
            raise FormatError(f"vertex index out of range in '{what}': expected 0..{n - 1} "
                              f"(the base mesh has {n} vertices), got {int(idx.max())}",
                              morph.path, line, col)
    indices = np.union1d(morph.position_indices, morph.normal_indices).astype(np.int64)
    dp = np.zeros((len(indices), 3))
    dp[np.searchsorted(indices, morph.position_indices)] = (
        morph.positions - base_points[morph.position_indices])
    dn = None
    if base_normals is not None:
        dn = np.zeros((len(indices), 3))
        dn[np.searchsorted(indices, morph.normal_indices)] = (
            morph.normals - base_normals[morph.normal_indices])
    elif len(morph.normal_indices):
        raise FormatError("the morph has normals but the base mesh has none", morph.path)
    if tol > 0:
        keep = np.abs(dp).max(axis=1) > tol
        if dn is not None:
            keep |= np.abs(dn).max(axis=1) > tol
        indices, dp = indices[keep], dp[keep]
        dn = None if dn is None else dn[keep]
    return MorphTarget(name, indices, dp, dn)


# ==========================================================================================
# .anim
# ==========================================================================================
@dataclass(frozen=True)
class AnimChannel:
    """One ``channel`` block as written.

    extrapolate : (in, out), each one of :data:`EXTRAPOLATIONS`
    keys : tuple of ``(time, value, tan_in, tan_out)``; time and value are floats, a tangent
        is one of :data:`TANGENT_WORDS` (lower case) or a float slope (value per second)
    index : the number written after ``channel`` (``channel 3 {``), or None
    line : line of the ``channel`` keyword
    """

    extrapolate: tuple[str, str]
    keys: tuple[tuple[float, float, str | float, str | float], ...]
    index: int | None = None
    line: int | None = None


@dataclass(frozen=True)
class AnimData:
    """An ``.anim`` file as read: raw channels, nothing evaluated.

    range : (t_start, t_end), the intended playback range (need not match the key times)
    channels : tuple of :class:`AnimChannel` in file order; by the course's convention channel
        0..2 are the root translation x, y, z and channel 3 + 3j + a is joint j's rotation about
        axis a (x, y, z), so ``len(channels) == 3 + 3 * joints``
    path : the file read (for messages)
    line : the line of ``range`` (or of ``animation`` without one), for messages

    Keys within a channel have strictly increasing times (checked on read).
    """

    range: tuple[float, float]
    channels: tuple[AnimChannel, ...]
    path: str | None = None
    line: int | None = None


def parse_anim(text: str, path: PathArg | None = None) -> AnimData:
    """Parse ``.anim`` text; see :class:`AnimData`."""
    toks = _Tokens(text, path)
    while not toks.at_end() and toks.peek() != "animation":
        if toks.peek() in ("{", "}"):
            raise toks.error(f"expected 'animation', got {toks.got()}")
        toks.skip_unknown("the top level")
    if toks.at_end():
        raise toks.error("expected an 'animation' block, got none", len(toks.texts))
    toks.pos += 1
    toks.expect("{", "'animation'")
    open_at = toks.pos - 1
    trange = None
    range_at = open_at - 1              # the "animation" keyword until a range is read
    declared = None
    declared_at = 0
    channels: list[AnimChannel] = []
    while True:
        _end_block(toks, "'animation'", open_at)
        word = toks.peek()
        if word == "}":
            toks.pos += 1
            break
        if word == "range":
            range_at = toks.pos
            toks.pos += 1
            t0, t1 = toks.numbers(2, "'range'")
            if t1 < t0:
                raise toks.error(f"expected t_start <= t_end in 'range', got {t0:g} {t1:g}",
                                 range_at)
            trange = (float(t0), float(t1))
        elif word == "numchannels":
            declared_at = toks.pos
            toks.pos += 1
            declared = toks.count("'numchannels'")
        elif word == "channel":
            channels.append(_parse_channel(toks, len(channels)))
        elif word == "{":
            raise toks.error("expected a keyword in 'animation', got '{'")
        else:
            toks.skip_unknown("'animation'")
    while not toks.at_end():
        if toks.peek() in ("{", "}"):
            raise toks.error(f"expected the end of the file after the 'animation' block, got "
                             f"{toks.got()}")
        toks.skip_unknown("the top level")
    if declared is not None and declared != len(channels):
        raise toks.error(f"expected {declared} channels (numchannels), got {len(channels)}",
                         declared_at + 1)
    if trange is None:
        times = [k[0] for c in channels for k in c.keys]
        trange = (min(times), max(times)) if times else (0.0, 0.0)
    return AnimData(trange, tuple(channels), toks.path, toks.where(range_at)[0])


def _parse_channel(toks: _Tokens, number: int) -> AnimChannel:
    line = toks.where(toks.pos)[0]
    toks.pos += 1
    index = None
    if toks.peek() != "{":
        i = toks.pos
        t = toks.next("'{' after 'channel'")
        try:
            index = int(t)
        except ValueError:
            raise toks.error(f"expected '{{' or a channel number after 'channel', got {excerpt(t)}",
                             i) from None
    toks.expect("{", "'channel'")
    open_at = toks.pos - 1
    extrap = ("constant", "constant")
    keys: tuple = ()
    what = f"channel {number}"
    while True:
        _end_block(toks, what, open_at)
        word = toks.peek()
        if word == "}":
            toks.pos += 1
            break
        if word == "extrapolate":
            toks.pos += 1
            pair = []
            for side in ("in", "out"):
                i = toks.pos
                w = toks.next(f"an extrapolation ({side}) after 'extrapolate'")
                if w.lower() not in EXTRAPOLATIONS:
                    raise toks.error(f"expected an extrapolation ({', '.join(EXTRAPOLATIONS)}) "
                                     f"for {side} in {what}, got {excerpt(w)}", i)
                pair.append(w.lower())
            extrap = (pair[0], pair[1])
        elif word == "keys":
            toks.pos += 1
            keys = _parse_keys(toks, what)
        elif word == "{":
            raise toks.error(f"expected a keyword in {what}, got '{{'")
        else:
            toks.skip_unknown(what)
    return AnimChannel(extrap, keys, index, line)


def _tangent(toks: _Tokens, what: str) -> str | float:
    i = toks.pos
    t = toks.next(f"a tangent ({', '.join(TANGENT_WORDS)} or a number) in {what}")
    if t.lower() in TANGENT_WORDS:
        return t.lower()
    try:
        v = float(t)
    except ValueError:
        raise toks.error(f"expected a tangent ({', '.join(TANGENT_WORDS)} or a number) in "
                         f"{what}, got {excerpt(t)}", i) from None
    if not math.isfinite(v):
        raise toks.error(f"expected a finite tangent in {what}, got {excerpt(t)}", i)
    return v


def _parse_keys(toks: _Tokens, what: str):
    n = toks.count("'keys'")
    toks.expect("{", f"'keys {n}'")
    keys = []
    prev = -math.inf
    for k in range(n):
        if toks.peek() == "}":
            raise toks.error(f"expected {n} keys in {what}, got {k} (is the count right?)")
        i = toks.pos
        kw = f"key {k} of {what}"
        t = toks.number(f"the time of {kw}")
        v = toks.number(f"the value of {kw}")
        if not (math.isfinite(t) and math.isfinite(v)):
            raise toks.error(f"expected a finite time and value for {kw}, got {t} {v}", i)
        if t <= prev:
            raise toks.error(f"expected key times to increase in {what}, got {t:g} after "
                             f"{prev:g}", i)
        prev = t
        keys.append((t, v, _tangent(toks, kw), _tangent(toks, kw)))
    if toks.peek() != "}":
        raise toks.error(f"expected '}}' after {n} keys in {what}, got {toks.got()} (more keys "
                         "than the count?)")
    toks.pos += 1
    return tuple(keys)


def read_anim(path: PathArg) -> AnimData:
    """Read an ``.anim`` file into raw channels; see :class:`AnimData`."""
    return parse_anim(read_text(path, ".anim file"), path)


# ==========================================================================================
# a .skin with its .skel and .morph files -> Character
# ==========================================================================================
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
        (:func:`facer.io.obj.shape_names`) and give the face an AU map.
    tol : morph deltas at or below it are dropped (0 keeps every vertex a file lists).

    Joints with empty or repeated names are renamed by :func:`joint_dof_names` (with a
    warning), so the rig's joint DOFs ``<joint>.rx|ry|rz`` are unique. The texture of the skin's
    material, if any, is resolved against the skin's folder into ``mesh.materials["skin"]``.
    """
    from facer.character import Character, Mesh
    from facer.io.arkit import arkit_au_entries
    from facer.io.obj import shape_names, vertex_normals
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
