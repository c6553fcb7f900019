"""Degrees of freedom: one DOF type for joints, morphs and anything else.

A :class:`DOF` is a name with a default and a range. A :class:`DOFSet` orders DOFs; every
``(T, K)`` array of DOF values in facer travels with the DOFSet (or the names) that order its
columns. Reordering by name happens here and nowhere else.

The rule for values (stated once, applied by :meth:`DOFSet.clamp`):

* a finite value outside ``[min, max]`` is clamped to the range;
* NaN or +-inf is rejected with :class:`~facer.errors.NonFiniteError` naming the DOF and frame.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from facer.errors import (
    DuplicateNameError,
    NonFiniteError,
    ShapeError,
    UnknownNameError,
    shape_error,
)

__all__ = ["DOF", "DOFSet", "Pose", "DOF_KINDS"]

DOF_KINDS = ("morph", "joint", "channel", "control", "identity", "other")


@dataclass(frozen=True)
class DOF:
    """One degree of freedom.

    Parameters
    ----------
    name : unique within its DOFSet.
    default : the rest value (morph weights 0, joint angles the bind pose).
    min, max : the range; values outside are clamped.
    kind : ``"morph" | "joint" | "channel" | "control" | "identity" | "other"``
        (informational, except that AU maps may not drive ``"identity"`` DOFs: they change
        who a face is, not what it does).
    """

    name: str
    default: float = 0.0
    min: float = -math.inf
    max: float = math.inf
    kind: str = "other"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"DOF name: expected a non-empty string, got {self.name!r}")
        for field in ("default", "min", "max"):
            value = getattr(self, field)
            if not isinstance(value, (int, float, np.floating, np.integer)):
                raise TypeError(f"DOF {self.name!r}: {field} must be a number, got {value!r}")
            object.__setattr__(self, field, float(value))
        if math.isnan(self.min) or math.isnan(self.max) or self.min > self.max:
            raise ValueError(
                f"DOF {self.name!r}: expected min <= max, got min={self.min}, max={self.max}"
            )
        if not math.isfinite(self.default):
            raise NonFiniteError(f"DOF {self.name!r}: default must be finite, got {self.default}")
        if not self.min <= self.default <= self.max:
            raise ValueError(
                f"DOF {self.name!r}: default {self.default} outside its range "
                f"[{self.min}, {self.max}]"
            )
        if self.kind not in DOF_KINDS:
            raise ValueError(f"DOF {self.name!r}: kind must be one of {DOF_KINDS}, got {self.kind!r}")

    @classmethod
    def morph(cls, name: str, min: float = 0.0, max: float = 1.0) -> DOF:
        """A morph-weight DOF, default 0, range ``[min, max]``."""
        return cls(name, 0.0, min, max, "morph")

    @classmethod
    def joint(cls, name: str, min: float = -math.pi, max: float = math.pi,
              default: float = 0.0) -> DOF:
        """A joint-angle DOF in radians."""
        return cls(name, default, min, max, "joint")


class DOFSet(Sequence[DOF]):
    """An ordered set of uniquely named DOFs.

    Attributes
    ----------
    names : tuple of K names, the column order of every (T, K) value array.
    defaults, mins, maxs : (K,) float64.
    """

    def __init__(self, dofs: Iterable[DOF]) -> None:
        self._dofs = tuple(dofs)
        for d in self._dofs:
            if not isinstance(d, DOF):
                raise TypeError(f"DOFSet: expected DOF items, got {type(d).__name__}")
        self.names = tuple(d.name for d in self._dofs)
        self._index = {}
        for i, name in enumerate(self.names):
            if name in self._index:
                raise DuplicateNameError(f"DOFSet: DOF name {name!r} appears twice")
            self._index[name] = i
        self.defaults = np.array([d.default for d in self._dofs], dtype=np.float64)
        self.mins = np.array([d.min for d in self._dofs], dtype=np.float64)
        self.maxs = np.array([d.max for d in self._dofs], dtype=np.float64)
        for a in (self.defaults, self.mins, self.maxs):
            a.flags.writeable = False

    # -- sequence protocol --------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._dofs)

    def __iter__(self) -> Iterator[DOF]:
        return iter(self._dofs)

    def __getitem__(self, key):  # type: ignore[override]
        if isinstance(key, str):
            return self._dofs[self.index(key)]
        return self._dofs[key]

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __eq__(self, other: object) -> bool:
        return isinstance(other, DOFSet) and self._dofs == other._dofs

    def __hash__(self) -> int:
        return hash(self._dofs)

    def __repr__(self) -> str:
        shown = ", ".join(self.names[:6]) + (", ..." if len(self) > 6 else "")
        return f"DOFSet({len(self)} DOFs: {shown})"

    def __add__(self, other: DOFSet) -> DOFSet:
        return DOFSet((*self._dofs, *other._dofs))

    # -- names ---------------------------------------------------------------------------
    def index(self, name: str, where: str | None = None) -> int:  # type: ignore[override]
        """Column of DOF ``name``; :class:`UnknownNameError` lists the known names."""
        try:
            return self._index[name]
        except KeyError:
            raise UnknownNameError("DOF", [name], self.names, where) from None

    def indices(self, names: Iterable[str], where: str | None = None) -> np.ndarray:
        """(k,) int columns of ``names``; all unknown names are reported at once."""
        names = list(names)
        unknown = [n for n in names if n not in self._index]
        if unknown:
            raise UnknownNameError("DOF", unknown, self.names, where)
        return np.fromiter((self._index[n] for n in names), dtype=np.intp, count=len(names))

    def subset(self, names: Iterable[str]) -> DOFSet:
        """The DOFs named, in the order given."""
        return DOFSet(self._dofs[i] for i in self.indices(names))

    def of_kind(self, kind: str) -> tuple[str, ...]:
        """Names of the DOFs of one kind, in set order."""
        return tuple(d.name for d in self._dofs if d.kind == kind)

    # -- values --------------------------------------------------------------------------
    def values(self, pose: Mapping[str, object] | np.ndarray | Pose | None = None,
               frames: int | None = None, where: str | None = None) -> np.ndarray:
        """Build a (T, K) float64 value array.

        ``pose`` may be ``None`` (all defaults), a mapping ``{name: scalar or (T,) array}``
        (missing DOFs take their defaults; unknown names raise), a :class:`Pose` (remapped by
        name), or an array of shape (K,) or (T, K) in this set's order. ``frames`` sets T when
        every value is a scalar (default 1). Values are not clamped here: see :meth:`clamp`.
        """
        if isinstance(pose, Pose):
            return self.remap(pose.values, pose.names, where=where)
        if pose is None or isinstance(pose, Mapping):
            mapping = pose or {}
            cols = self.indices(mapping.keys(), where=where)
            arrays = [np.asarray(v, dtype=np.float64) for v in mapping.values()]
            lengths = {a.shape[0] for a in arrays if a.ndim == 1}
            for name, a in zip(mapping, arrays):
                if a.ndim > 1:
                    raise shape_error(f"value of DOF {name!r}", "a scalar or (T,) array", a.shape)
            if len(lengths) > 1:
                raise ShapeError(f"pose: DOF value arrays have different lengths {sorted(lengths)}")
            t = lengths.pop() if lengths else (frames or 1)
            if frames is not None and t != frames:
                raise shape_error("pose", f"{frames} frames", f"{t}")
            out = np.broadcast_to(self.defaults, (t, len(self))).copy()
            for c, a in zip(cols, arrays):
                out[:, c] = a
            return out
        arr = np.asarray(pose, dtype=np.float64)
        if arr.ndim == 1:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != len(self):
            raise shape_error("DOF values", f"shape (T, {len(self)}) or ({len(self)},)", arr.shape)
        return arr

    def clamp(self, values: np.ndarray, where: str | None = None) -> np.ndarray:
        """Clamp (T, K) values to each DOF's range; NaN/inf raises naming the DOF and frame."""
        values = np.asarray(values, dtype=np.float64)
        if values.shape[-1:] != (len(self),):
            raise shape_error("DOF values", f"shape (..., {len(self)})", values.shape)
        bad = ~np.isfinite(values)
        if bad.any():
            flat = np.argwhere(bad.reshape(-1, len(self)))[0]
            frame, col = int(flat[0]), int(flat[1])
            got = values.reshape(-1, len(self))[frame, col]
            prefix = f"{where}: " if where else ""
            raise NonFiniteError(
                f"{prefix}DOF {self.names[col]!r}: expected a finite value, got {got} "
                f"at frame {frame} ({int(bad.sum())} non-finite value(s) in all)"
            )
        return np.clip(values, self.mins, self.maxs)

    def remap(self, values: np.ndarray, from_names: Sequence[str],
              where: str | None = None) -> np.ndarray:
        """Reorder (T, k) values whose columns are ``from_names`` into this set's (T, K) order.

        DOFs of this set that ``from_names`` does not mention take their defaults. Names that
        are not in this set raise :class:`UnknownNameError` listing the known ones.
        """
        values = np.asarray(values, dtype=np.float64)
        if values.ndim == 1:
            values = values[None, :]
        if values.ndim != 2 or values.shape[1] != len(from_names):
            raise shape_error("DOF values", f"shape (T, {len(from_names)})", values.shape)
        cols = self.indices(from_names, where=where)
        out = np.broadcast_to(self.defaults, (values.shape[0], len(self))).copy()
        out[:, cols] = values
        return out


@dataclass(frozen=True)
class Pose:
    """DOF names with (T, K) values: what clips produce and rigs consume.

    ``Pose(names, values)``; a (K,) ``values`` is one frame and is stored as (1, K).
    """

    names: tuple[str, ...]
    values: np.ndarray

    def __post_init__(self) -> None:
        names = tuple(self.names)
        values = np.asarray(self.values, dtype=np.float64)
        if values.ndim == 1:
            values = values[None, :]
        if values.ndim != 2 or values.shape[1] != len(names):
            raise shape_error("Pose values", f"shape (T, {len(names)})", values.shape)
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise DuplicateNameError(f"Pose: DOF names appear twice: {', '.join(dup)}")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "values", values)

    def __len__(self) -> int:
        return self.values.shape[0]

    def __getitem__(self, name: str) -> np.ndarray:
        """(T,) values of DOF ``name``."""
        try:
            return self.values[:, self.names.index(name)]
        except ValueError:
            raise UnknownNameError("DOF", [name], self.names, "Pose") from None

    @classmethod
    def from_mapping(cls, dofs: DOFSet, mapping: Mapping[str, object],
                     frames: int | None = None) -> Pose:
        """A full pose over ``dofs`` from a partial ``{name: value or (T,)}`` mapping."""
        return cls(dofs.names, dofs.values(mapping, frames))

    def as_dict(self, frame: int = 0) -> dict[str, float]:
        """``{name: value}`` of one frame."""
        return dict(zip(self.names, map(float, self.values[frame])))
