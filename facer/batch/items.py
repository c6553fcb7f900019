"""The items of a sweep: one picture (or clip) each, named by a stable id.

    items = expand(sweep)                 # list[Item], in sweep order
    items[0].id, items[0].expression, items[0].identity, items[0].camera

Axes: the product of the ``[axes]`` lists in the order expression, identity, camera (camera
varies fastest). Sample: ``count`` items drawn as :mod:`facer.batch.sweep` describes; an
identity drawn as ``random`` becomes ``random:N`` with N = :func:`random_seed`, one drawn
from a ``{ random = N }`` pool ``random:`` :func:`pool_seed`. The id
of item ``i`` is ``i`` zero-padded to at least 6 digits, so ids sort as the items do and stay
the same while the sweep does.
"""

from __future__ import annotations

import hashlib
import itertools
import math
from dataclasses import asdict, dataclass

import numpy as np

from facer.batch.sweep import Sweep

__all__ = ["Item", "expand", "id_width", "random_seed", "pool_seed"]


@dataclass(frozen=True)
class Item:
    """One thing to render: specs as the other commands take them."""

    index: int
    id: str
    expression: str
    identity: str
    camera: str

    def to_dict(self) -> dict:
        return asdict(self)


def id_width(count: int) -> int:
    return max(6, len(str(max(count - 1, 0))))


def count(sweep: Sweep) -> int:
    """How many items the sweep makes."""
    if sweep.sample is not None:
        return sweep.sample.count
    return math.prod(len(v) for v in sweep.axes.values())


def expand(sweep: Sweep) -> list[Item]:
    """Every item of ``sweep`` in order."""
    n = count(sweep)
    w = id_width(n)
    if sweep.sample is None:
        combos = itertools.product(sweep.axes["expression"], sweep.axes["identity"],
                                   sweep.axes["camera"])
        return [Item(i, f"{i:0{w}d}", e, d, c) for i, (e, d, c) in enumerate(combos)]
    return _draws(sweep)


def random_seed(seed: int, index: int) -> int:
    """The identity seed of sample item ``index`` whose identity is ``random``: the first 31
    bits of ``sha256("SEED:INDEX")`` (big-endian), so the item's spec is ``random:N``, the
    person any other command draws from that spec."""
    digest = hashlib.sha256(f"{int(seed)}:{int(index)}".encode()).digest()
    return int.from_bytes(digest[:4], "big") >> 1


def pool_seed(seed: int, person: int) -> int:
    """The seed of person ``person`` (0..N-1) of a ``{ random = N }`` pool: the first 31 bits
    of ``sha256("SEED:pool:PERSON")`` (big-endian); an item drawing that person gets the spec
    ``random:<seed>``. A larger pool keeps a smaller one's people."""
    digest = hashlib.sha256(f"{int(seed)}:pool:{int(person)}".encode()).digest()
    return int.from_bytes(digest[:4], "big") >> 1


def _fmt(x: float, digits: int) -> str:
    s = f"{round(x, digits) + 0.0:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _draws(sweep: Sweep) -> list[Item]:
    """The sample's items: ``D`` uniforms per item, row ``i`` of one ``(count, D)`` block
    from ``default_rng(seed)`` (filled row by row, so a larger count keeps a smaller one's
    rows), mapped to values field by field in a fixed order."""
    s = sweep.sample
    n = s.count
    w = id_width(n)
    n_expr = len(s.aus) if s.aus is not None else 2 if s.plane is not None else 1
    D = n_expr + 1 + 2                       # expression, identity, camera (2)
    U = np.random.default_rng(s.seed).random((n, D))
    if s.aus is not None:
        cols = []
        for k, (lo, hi) in enumerate(s.aus.values()):
            cols.append(lo + U[:, k] * (hi - lo))
        keys = list(s.aus)
        expressions = ["aus:" + "+".join(f"{key}:{_fmt(float(col[i]), 4)}"
                                         for key, col in zip(keys, cols)) for i in range(n)]
    elif s.plane is not None:
        shape, (v0, v1), (a0, a1) = s.plane
        if shape == "disc":
            r, t = np.sqrt(U[:, 0]), 2.0 * np.pi * U[:, 1]
            v, a = r * np.cos(t), r * np.sin(t)
        else:
            v, a = v0 + U[:, 0] * (v1 - v0), a0 + U[:, 1] * (a1 - a0)
        expressions = [f"at:{_fmt(float(v[i]), 4)},{_fmt(float(a[i]), 4)}" for i in range(n)]
    else:
        options = sweep.axes["expression"]
        pick = np.minimum((U[:, 0] * len(options)).astype(np.int64), len(options) - 1)
        expressions = [options[k] for k in pick]
    if s.identity_pool is not None:
        m = s.identity_pool
        pick = np.minimum((U[:, n_expr] * m).astype(np.int64), m - 1)
        people = {int(k): f"random:{pool_seed(s.seed, int(k))}" for k in np.unique(pick)}
        identities = [people[int(k)] for k in pick]
    else:
        ids = s.identity if s.identity is not None else sweep.axes["identity"]
        pick = np.minimum((U[:, n_expr] * len(ids)).astype(np.int64), len(ids) - 1)
        identities = [ids[k] if ids[k] != "random" else f"random:{random_seed(s.seed, i)}"
                      for i, k in enumerate(pick)]
    if s.camera is not None:
        (z0, z1), (e0, e1) = s.camera
        az = z0 + U[:, n_expr + 1] * (z1 - z0)
        el = e0 + U[:, n_expr + 2] * (e1 - e0)
        cameras = [f"{_fmt(float(az[i]), 2)},{_fmt(float(el[i]), 2)}" for i in range(n)]
    else:
        options = sweep.axes["camera"]
        pick = np.minimum((U[:, n_expr + 1] * len(options)).astype(np.int64), len(options) - 1)
        cameras = [options[k] for k in pick]
    return [Item(i, f"{i:0{w}d}", expressions[i], identities[i], cameras[i]) for i in range(n)]
