"""The items of a sweep: one picture (or clip) each, named by a stable id.

    items = expand(sweep)                 # list[Item], in sweep order
    items[0].id, items[0].expression, items[0].identity, items[0].camera

Axes: the product of the ``[axes]`` lists in the order expression, identity, camera (camera
varies fastest). Sample: ``count`` items drawn as :mod:`facer.batch.sweep` describes. The id
of item ``i`` is ``i`` zero-padded to at least 6 digits, so ids sort as the items do and stay
the same while the sweep does.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass

import numpy as np

from facer.batch.sweep import Sweep

__all__ = ["Item", "expand", "id_width"]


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
    return [_draw(sweep, i, w) for i in range(n)]


def _fmt(x: float, digits: int) -> str:
    s = f"{round(x, digits) + 0.0:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _draw(sweep: Sweep, i: int, w: int) -> Item:
    s = sweep.sample
    rng = np.random.default_rng([s.seed, i])
    if s.aus is not None:
        terms = [f"{key}:{_fmt(rng.uniform(lo, hi) if hi > lo else lo, 4)}"
                 for key, (lo, hi) in s.aus.items()]
        expression = "aus:" + "+".join(terms)
    elif s.plane is not None:
        shape, (v0, v1), (a0, a1) = s.plane
        if shape == "disc":
            r, t = math.sqrt(rng.uniform()), rng.uniform(0.0, 2.0 * math.pi)
            v, a = r * math.cos(t), r * math.sin(t)
        else:
            v, a = rng.uniform(v0, v1), rng.uniform(a0, a1)
        expression = f"at:{_fmt(v, 4)},{_fmt(a, 4)}"
    else:
        options = sweep.axes["expression"]
        expression = options[int(rng.integers(len(options)))]
    ids = s.identity if s.identity is not None else sweep.axes["identity"]
    identity = ids[int(rng.integers(len(ids)))]
    if s.camera is not None:
        (z0, z1), (e0, e1) = s.camera
        camera = f"{_fmt(rng.uniform(z0, z1), 2)},{_fmt(rng.uniform(e0, e1), 2)}"
    else:
        options = sweep.axes["camera"]
        camera = options[int(rng.integers(len(options)))]
    return Item(i, f"{i:0{w}d}", expression, identity, camera)
