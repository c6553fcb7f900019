"""CSE169 ``.morph`` targets: absolute positions and normals at some vertices ->
:class:`MorphData`, and the sparse deltas against the base mesh (:func:`morph_target`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from facer.errors import FormatError, excerpt
from facer.io.cse169.tokens import PathArg, _Tokens, _integers, _rows
from facer.io.text import read_text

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
