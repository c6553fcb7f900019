"""CSE169 ``.skin`` meshes: positions, normals, triangles, skin weights, materials and bind
matrices (written as world matrices, kept as their inverses) -> :class:`SkinData`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from facer.errors import excerpt
from facer.io.cse169.tokens import MAX_INFLUENCES, PathArg, _Tokens, _end_block, _integers, _rows
from facer.io.text import read_text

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
