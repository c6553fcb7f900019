"""AU maps: for each AU key the DOFs it moves and by how much per unit of intensity
(:class:`AUMap`), read from TOML with located errors, applied to (T, A) intensities at once."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from facer.errors import FormatError, NonFiniteError, ShapeError, UnknownNameError, excerpt
from facer.facs.catalogue import AU_CATALOGUE, _KEY_RE, _key_order, split_key
from facer.facs.code import parse_code
from facer.numbers import to_float
from facer.tomlpos import TomlPositions, read_toml

if TYPE_CHECKING:  # pragma: no cover
    from facer.dof import DOFSet, Pose


def _caller_level() -> int:
    """``stacklevel`` for a warning that points at the first caller outside facer."""
    import sys

    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_globals.get("__name__", "").startswith("facer."):
        frame, level = frame.f_back, level + 1
    return level


def _is_number(v: object) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float, np.floating, np.integer))


class AUMap:
    """AU key -> {DOF name: gain}: which DOFs an AU moves, per unit of intensity.

    ``AUMap({"AU12L": {"smile_L": 1.0}, "AU26": {"jaw_open": 0.35, "lips_part": 0.2}})``.
    An AU may move morph and joint DOFs alike (a gain on a joint DOF is radians per unit).
    Missing keys are served by the side rule of the module docstring.

    TOML form (``presets/au/*.toml``)::

        name = "builtin"
        description = "AU map of the built-in face"
        [AU12L]
        smile_L = 1.0
        cheek_L = 0.2
        [AU26]
        jaw_open = 0.35       # radians at full intensity

    Attributes: ``name``, ``description``, ``path`` (file it came from or None), ``keys``
    (AU keys defined, in number order), ``entries`` (the gains, read-only copies).
    """

    def __init__(self, entries: Mapping[str, Mapping[str, float]], name: str = "",
                 description: str = "", *, path: str | PathLike[str] | None = None,
                 positions: TomlPositions | None = None) -> None:
        self.name = name
        self.description = description
        self.path = None if path is None else str(path)
        self._pos = positions
        clean: dict[str, dict[str, float]] = {}
        for key, gains in entries.items():
            where = self._where((key,))
            if not isinstance(key, str) or _KEY_RE.fullmatch(key) is None:
                raise FormatError(f"expected an AU key like 'AU12', 'AU12L' or 'AU12R', got "
                                  f"{excerpt(key)}", *self._loc((key,)))
            split_key(key, where)
            if not isinstance(gains, Mapping):
                raise FormatError(f"AU map {key}: expected a table of DOF = gain, got "
                                  f"{type(gains).__name__}", *self._loc((key,)))
            row: dict[str, float] = {}
            for dof, gain in gains.items():
                if not _is_number(gain):
                    raise FormatError(f"AU map {key}.{dof}: expected a number (gain), got "
                                      f"{excerpt(gain)}", *self._loc((key, dof), value=True))
                if isinstance(gain, float) and not math.isfinite(gain):
                    raise NonFiniteError(f"{self._where((key, dof)) or 'AU map'}: {key}.{dof}: "
                                         f"expected a finite gain, got {gain}")
                row[str(dof)] = to_float(gain, f"AU map {key}.{dof}: gain",
                                         self._loc((key, dof), value=True))
            clean[key] = row
        self._entries = {k: clean[k] for k in sorted(clean, key=_key_order)}
        self.keys: tuple[str, ...] = tuple(self._entries)

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_toml(cls, path: str | PathLike[str]) -> AUMap:
        """Read an AU map from TOML (format in the class docstring); errors say file:line."""
        path = Path(path)
        data, pos = read_toml(path, "AU map")
        name = data.pop("name", path.stem)
        description = data.pop("description", "")
        for field, value in (("name", name), ("description", description)):
            if not isinstance(value, str):
                raise pos.error(f"{field}: expected a string, got {excerpt(value)}", (field,),
                                value=True)
        for key, value in data.items():
            if not isinstance(value, dict):
                raise pos.error(f"{excerpt(key)}: expected a table [AU key] of DOF = gain (or "
                                f"the string keys name, description), got {excerpt(value)}",
                                (key,))
        return cls(data, name=name, description=description, path=path, positions=pos)

    # -- lookups ------------------------------------------------------------------------
    @property
    def entries(self) -> dict[str, dict[str, float]]:
        return {k: dict(v) for k, v in self._entries.items()}

    def __contains__(self, key: object) -> bool:
        if not isinstance(key, str) or _KEY_RE.fullmatch(key) is None:
            return False
        if int(key[2:].rstrip("LR")) not in AU_CATALOGUE:
            return False
        return self.gains(key, missing="ignore") is not None

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"AUMap({excerpt(self.name)}, {len(self)} AUs: {', '.join(self.keys[:8])}" + (
            ", ...)" if len(self) > 8 else ")")

    @property
    def dof_names(self) -> tuple[str, ...]:
        """Every DOF some AU moves, in first-use order."""
        seen: dict[str, None] = {}
        for row in self._entries.values():
            seen.update(dict.fromkeys(row))
        return tuple(seen)

    def gains(self, key: str, missing: str = "error") -> dict[str, float] | None:
        """``{DOF: gain}`` of AU ``key``, by the side rule; None if missing and not "error"."""
        number, side = split_key(key)
        if key in self._entries:
            return dict(self._entries[key])
        if side == "":
            left, right = self._entries.get(f"AU{number}L"), self._entries.get(f"AU{number}R")
            if left is not None and right is not None:
                out = dict(left)
                for dof, g in right.items():
                    out[dof] = out.get(dof, 0.0) + g
                return out
        else:
            both = self._entries.get(f"AU{number}")
            if both is not None:
                return {dof: 0.5 * g for dof, g in both.items()}
        if missing == "error":
            raise UnknownNameError("AU", [key], self.keys,
                                   f"AU map {self.name or self.path or ''}".rstrip())
        return None

    # -- validation and evaluation --------------------------------------------------------
    def validate(self, dofs: DOFSet) -> None:
        """Every DOF the map names must be in ``dofs``; all unknown ones are listed at once,
        with the file:line:col of the first (when the map came from a file)."""
        unknown: list[str] = []
        first: tuple[str, str] | None = None
        for key, row in self._entries.items():
            for dof in row:
                if dof not in dofs:
                    if dof not in unknown:
                        unknown.append(dof)
                    first = first or (key, dof)
        if unknown and first is not None:
            where = self._where(first) or f"AU map {self.name}".rstrip()
            raise UnknownNameError("DOF", unknown, dofs.names,
                                   f"{where}: in [{first[0]}]")
        for key, row in self._entries.items():
            for dof in row:
                if dofs[dof].kind == "identity":
                    where = self._where((key, dof)) or f"AU map {self.name}".rstrip()
                    raise FormatError(f"{where}: in [{key}]: {dof!r} is an identity DOF (it "
                                      f"changes who the face is); expected expression DOFs")

    def matrix(self, au_keys: Sequence[str], dofs: DOFSet, missing: str = "error") -> np.ndarray:
        """Gains ``(A, K)`` float64: row ``a`` holds AU ``au_keys[a]``'s gains over ``dofs``.

        ``missing``: what an AU the map cannot serve does: ``"error"`` (UnknownNameError),
        ``"warn"`` (a zero row and a warning naming the AUs) or ``"ignore"`` (a zero row).
        """
        if missing not in ("error", "warn", "ignore"):
            raise ValueError(f"missing: expected 'error', 'warn' or 'ignore', got {excerpt(missing)}")
        self.validate(dofs)
        out = np.zeros((len(au_keys), len(dofs)), dtype=np.float64)
        absent = []
        for a, key in enumerate(au_keys):
            row = self.gains(key, missing="error" if missing == "error" else "ignore")
            if row is None:
                absent.append(key)
                continue
            if row:
                out[a, dofs.indices(row.keys())] = list(row.values())
        if absent and missing == "warn":
            warnings.warn(f"AU map {self.name or self.path or ''}: no entries for "
                          f"{', '.join(sorted(absent, key=_key_order))}; they move nothing (known: "
                          f"{', '.join(self.keys)})", stacklevel=_caller_level())
        return out

    def to_values(self, au: Mapping[str, float | np.ndarray] | str, dofs: DOFSet,
                  missing: str = "error") -> np.ndarray:
        """Absolute DOF values ``(T, K)``: ``clamp(defaults + Σ gain · intensity)``.

        ``au`` : ``{AU key: intensity or (T,) array}`` or a FACS code string. Scalars
        broadcast; with scalars only, T = 1. NaN/inf intensities raise naming the AU.
        """
        if isinstance(au, str):
            au = parse_code(au)
        keys = list(au)
        for key in keys:
            split_key(key)
        arrays = [np.asarray(au[k], dtype=np.float64) for k in keys]
        lengths = set()
        for key, arr in zip(keys, arrays):
            if arr.ndim > 1:
                raise ShapeError(f"intensity of {key}: expected a scalar or (T,) array, got "
                                 f"shape {arr.shape}")
            if arr.ndim == 1:
                lengths.add(arr.shape[0])
            if not np.all(np.isfinite(arr)):
                raise NonFiniteError(f"intensity of {key}: expected finite values, got "
                                     f"{arr[~np.isfinite(arr)].ravel()[0]}")
        if len(lengths) > 1:
            raise ShapeError(f"AU intensities: arrays have different lengths {sorted(lengths)}")
        t = lengths.pop() if lengths else 1
        intens = np.empty((t, len(keys)), dtype=np.float64)
        for a, arr in enumerate(arrays):
            intens[:, a] = arr
        gains = self.matrix(keys, dofs, missing=missing)
        return dofs.clamp(dofs.defaults + intens @ gains)

    def to_pose(self, au: Mapping[str, float | np.ndarray] | str, dofs: DOFSet,
                missing: str = "error") -> Pose:
        """:meth:`to_values` as a :class:`~facer.dof.Pose` over ``dofs.names``."""
        from facer.dof import Pose

        return Pose(dofs.names, self.to_values(au, dofs, missing))

    # -- helpers ------------------------------------------------------------------------
    def _loc(self, keypath: tuple, value: bool = False) -> tuple:
        """``(file, line, col)`` of an entry (FormatError arguments; positions when read
        from a file)."""
        where = self._pos.find(keypath, value) if self._pos is not None else None
        return (self.path, *(where or (None, None)))

    def _where(self, keypath: tuple) -> str | None:
        """``"file:line:col"`` of an entry, or None for a map not read from a file."""
        if self.path is None:
            return None
        return ":".join(str(p) for p in self._loc(keypath) if p is not None)


def no_au_map_error(character, needed_for: str):
    """The :class:`~facer.errors.FacerError` for a face without an AU map: what it has
    instead (targets, joints) and how to give one (``--au-map FILE``)."""
    from facer.errors import FacerError

    morphs = getattr(character, "morphs", None)
    names = list(getattr(morphs, "names", ()))
    skeleton = getattr(character, "skeleton", None)
    joints = list(getattr(skeleton, "names", ())) if skeleton is not None else []
    shown = ", ".join(names[:12]) + (f", ... ({len(names) - 12} more)" if len(names) > 12 else "")
    has = f"{len(names)} morph targets ({shown or 'none'}) not ARKit-named"
    if joints:
        has += f", {len(joints)} joints ({', '.join(joints[:8])}{', ...' * (len(joints) > 8)})"
    return FacerError(f"face {getattr(character, 'name', '')!r} has no AU map, which "
                      f"{needed_for}; it has {has}. Give one with --au-map FILE (a TOML table "
                      "per AU of dof = gain, like presets/au/builtin.toml)")
