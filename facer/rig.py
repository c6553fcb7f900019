"""The rig: the DOF mapping from animated values to morph weights and joint angles.

A rig owns an ordered :class:`~facer.dof.DOFSet`. Some DOFs are *driven*: the target of an
expression, a slave of one or more groups, or both. For input values ``x`` (T, K) the resolved
values ``r`` (T, K) are, frame by frame::

    r_j = clamp_j( b_j + sum_g gain_gj * r_master(g) )
    b_j = e_j(r)         if j is the target of an expression e_j
    b_j = clamp_j(x_j)   otherwise (its input value)

where ``clamp_j`` clips to ``[min_j, max_j]`` and the sum runs over the groups in which ``j`` is a
slave (none for an undriven DOF, so ``r_j = clamp_j(x_j)``). Groups use the master's *resolved value* as is (``slave += gain * master``, as the
CSE169 rig does), not its offset from the default. Inputs are first checked (NaN/inf raises
:class:`~facer.errors.NonFiniteError` naming the DOF) and clamped, so an expression always
reads in-range values, and every driven DOF is clamped as soon as it is resolved, so what
reads it sees what the face shows.

Order: the driven DOFs form a dependency graph (a DOF reads the DOFs in its expression and the
masters of its groups). It is sorted once, in the constructor, into levels; level 0 holds the
undriven DOFs and level ``L`` the DOFs whose inputs lie in levels below ``L``. A cycle raises
:class:`~facer.errors.CycleError` naming its DOFs (a DOF that reads itself is a cycle of one).
Each level is evaluated for all frames at once: the level's expressions (one numpy pass each),
then its group sums as one matrix product ``r[S] += G @ r[M]``.

Bindings split the resolved values: ``morph_bindings = {dof: morph target}`` (the target's
weight is the DOF's value; targets bound to no DOF weigh 0) and
``joint_bindings = {dof: (joint, axis)}`` (that joint angle, radians, axis 0/1/2 = x/y/z, is
the DOF's value; unbound axes take ``base``; axis 3/4/5 = tx/ty/tz is the joint's translation
along x/y/z, added to its offset, in the skeleton's units; unbound translations are 0).

Rigs are DOF mappings by name: :meth:`Rig.bind` moves a rig written for a subset of a
character's DOFs (or for another character) onto a character's DOFSet; ``DOF[i]`` in its
expressions keeps meaning the rig's own i-th DOF. :meth:`Rig.merge` adds such a rig to a
character's own rig (its groups, expressions and bindings together).

Rig files (TOML, with located errors) are :mod:`facer.rigfile`'s: :meth:`Rig.from_toml`,
:meth:`Rig.from_dict` and :meth:`Rig.to_dict` call it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from typing import Any

import numpy as np

from facer.dof import DOFSet, Pose
from facer.errors import (
    CycleError,
    DuplicateNameError,
    ExpressionError,
    FormatError,
    NonFiniteError,
    UnknownNameError,
    shape_error,
    excerpt,
)
from facer.expr import CompiledExpression, Expression, Statement, parse_many

__all__ = ["Group", "Rig", "parse_axis", "AXIS_NAMES"]

_AXES = {"x": 0, "y": 1, "z": 2, "rx": 0, "ry": 1, "rz": 2, "0": 0, "1": 1, "2": 2,
         "tx": 3, "ty": 4, "tz": 5, "3": 3, "4": 4, "5": 5}
#: axis numbers as written in rig files: rotations x, y, z, translations tx, ty, tz
AXIS_NAMES = ("x", "y", "z", "tx", "ty", "tz")


def parse_axis(axis: int | str, where: str = "joint binding") -> int:
    """``0 | 1 | 2 | "x" | "y" | "z" | "rx" | "ry" | "rz"`` -> 0, 1 or 2 (rotations);
    ``3 | 4 | 5 | "tx" | "ty" | "tz"`` -> 3, 4 or 5 (translations)."""
    ok = isinstance(axis, (int, str, np.integer)) and not isinstance(axis, bool)
    key = str(axis).strip().lower() if ok else None
    if key not in _AXES:
        raise FormatError(f"{where}: expected an axis 0, 1, 2 or x, y, z (rotation) or 3, 4, 5 "
                          f"or tx, ty, tz (translation), got {excerpt(axis)}")
    return _AXES[key]


@dataclass(frozen=True, eq=False)
class Group:
    """A master DOF that drives slave DOFs: ``slave += gain * master`` (resolved values).

    Parameters
    ----------
    master : the driving DOF's name.
    slaves : ``{slave name: gain}``; gains are finite numbers.
    """

    master: str
    slaves: Mapping[str, float]

    def __post_init__(self) -> None:
        if not isinstance(self.master, str) or not self.master:
            raise TypeError(f"Group master: expected a DOF name, got {excerpt(self.master)}")
        if not isinstance(self.slaves, Mapping):
            raise TypeError(f"group {excerpt(self.master)}: expected slaves as {{name: gain}}, "
                            f"got {type(self.slaves).__name__}")
        slaves: dict[str, float] = {}
        for name, gain in self.slaves.items():
            number = isinstance(gain, (int, float, np.integer, np.floating))
            if not number or isinstance(gain, bool):
                raise TypeError(f"group {excerpt(self.master)}: gain of slave {excerpt(name)} must be a number, "
                                f"got {excerpt(gain)}")
            if not math.isfinite(gain):
                raise NonFiniteError(f"group {excerpt(self.master)}: gain of slave {excerpt(name)} must be "
                                     f"finite, got {gain}")
            slaves[str(name)] = float(gain)
        object.__setattr__(self, "slaves", slaves)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Group) and self.master == other.master
                and dict(self.slaves) == dict(other.slaves))

    def __hash__(self) -> int:
        return hash((self.master, tuple(self.slaves.items())))

    def __repr__(self) -> str:
        return f"Group({excerpt(self.master)}, {dict(self.slaves)!r})"


@dataclass(frozen=True)
class _Level:
    """One dependency level, evaluated for all frames at once."""

    expressions: tuple[tuple[int, CompiledExpression, Statement], ...]
    slaves: np.ndarray  # (s,) int rows receiving group sums
    masters: np.ndarray  # (m,) int rows read by the group sums
    gains: np.ndarray  # (s, m) float64
    rows: np.ndarray  # (q,) int every row resolved in this level
    lo: np.ndarray  # (q, 1) mins of those rows
    hi: np.ndarray  # (q, 1) maxs


Where = str | Callable[[str, object], str | None] | None


class Rig:
    """DOFs -> groups -> expressions -> clamp -> morph weights + joint angles.

    Parameters
    ----------
    dofs : the rig's DOFSet; its order is the column order of every (T, K) value array and
        the meaning of ``DOF[i]``.
    groups : :class:`Group` objects.
    expressions : ``{target: "expression"}`` or a sequence of statements ``"target = expr"``
        (targets are names or ``DOF[i]``); see :mod:`facer.expr` for the language.
    morph_bindings : ``{dof: morph target name}``, at most one DOF per target.
    joint_bindings : ``{dof: (joint name, axis)}`` with axis 0/1/2 or x/y/z (rotation),
        3/4/5 or tx/ty/tz (translation), at most one DOF
        per joint axis.
    where : a label for error messages (a file name), prefixed to them.
    """

    def __init__(
        self,
        dofs: DOFSet,
        groups: Iterable[Group] = (),
        expressions: Mapping[str, str] | Sequence[str] = (),
        morph_bindings: Mapping[str, str] | None = None,
        joint_bindings: Mapping[str, tuple[str, int | str]] | None = None,
        where: Where = None,
    ) -> None:
        if not isinstance(dofs, DOFSet):
            dofs = DOFSet(dofs)
        self.dofs = dofs
        self._where_fn = where if callable(where) else None
        self._label = where if isinstance(where, str) else None
        names = dofs.names

        # -- expressions -------------------------------------------------------------------
        if isinstance(expressions, str):
            expressions = [expressions]
        mapping = isinstance(expressions, Mapping)
        items = list(expressions.items() if mapping else expressions)
        statements = []
        self._compiled: dict[int, tuple[CompiledExpression, Statement]] = {}
        self._shown: dict[int, str] = {}  # "target = text" of each expression, for messages
        for i, item in enumerate(items):
            at = self._at("expressions", i)
            stmt = parse_many(dict([item]) if mapping else [item], where=at)[0]
            statements.append(stmt)
            target = self._target(stmt, at)
            if target not in dofs and not mapping:
                raise ExpressionError(str(UnknownNameError("target DOF", [target], names)),
                                      stmt.text, stmt.target_col, at)
            j = dofs.index(target, where=at)
            shown = f"{item[0]} = {stmt.text}" if mapping else stmt.text
            if j in self._compiled:
                raise DuplicateNameError(
                    f"{at + ': ' if at else ''}DOF {excerpt(target)} is the target of two expressions: "
                    f"{excerpt(self._shown[j])} and {excerpt(shown)}")
            expr = stmt.expression
            if at != expr.where:
                expr = Expression(expr.text, expr.tree, at)
            self._compiled[j] = (expr.compile(names), stmt)
            self._shown[j] = shown
        self.expressions: tuple[Statement, ...] = tuple(statements)

        # -- groups ------------------------------------------------------------------------
        self.groups: tuple[Group, ...] = tuple(groups)
        masters_of: dict[int, dict[int, float]] = {}
        for g in self.groups:
            if not isinstance(g, Group):
                raise TypeError(f"groups: expected Group objects, got {type(g).__name__}")
            at = self._at("groups", g.master) or "group"
            m = dofs.index(g.master, where=f"{at} (master)")
            slave_idx = dofs.indices(g.slaves, where=f"{at} {excerpt(g.master)} (slaves)")
            for s, gain in zip(slave_idx, g.slaves.values()):
                row = masters_of.setdefault(int(s), {})
                row[m] = row.get(m, 0.0) + gain

        # -- order -------------------------------------------------------------------------
        deps: dict[int, list[int]] = {}
        for j in set(self._compiled) | set(masters_of):
            d = list(self._compiled[j][0].dependencies) if j in self._compiled else []
            d += [m for m in masters_of.get(j, {}) if m not in d]
            deps[j] = d
        order = _topological(deps, names, self._at("expressions", None))
        level = np.zeros(len(names), dtype=np.intp)
        for j in order:
            level[j] = 1 + max((level[d] for d in deps[j]), default=0)
        self.order: tuple[str, ...] = tuple(names[j] for j in order)
        """Driven DOFs in evaluation order."""
        self._levels = []
        for lv in range(1, int(level.max(initial=0)) + 1):
            rows = [j for j in order if level[j] == lv]
            exprs = tuple((j, *self._compiled[j]) for j in rows if j in self._compiled)
            slaves = [j for j in rows if j in masters_of]
            masters = sorted({m for j in slaves for m in masters_of[j]})
            gains = np.zeros((len(slaves), len(masters)))
            mcol = {m: c for c, m in enumerate(masters)}
            for r, j in enumerate(slaves):
                for m, gain in masters_of[j].items():
                    gains[r, mcol[m]] = gain
            idx = np.asarray(rows, dtype=np.intp)
            self._levels.append(_Level(
                exprs, np.asarray(slaves, dtype=np.intp), np.asarray(masters, dtype=np.intp),
                gains, idx, dofs.mins[idx, None], dofs.maxs[idx, None]))

        # -- bindings ----------------------------------------------------------------------
        self.morph_bindings: dict[str, str] = dict(morph_bindings or {})
        at = self._at("morphs", None) or "morph bindings"
        dofs.indices(self.morph_bindings, where=at)
        by_target: dict[str, str] = {}
        for dof, target in self.morph_bindings.items():
            if not isinstance(target, str):
                raise TypeError(f"{at}: DOF {excerpt(dof)} must bind a morph target name, got {excerpt(target)}")
            if target in by_target:
                raise DuplicateNameError(f"{at}: morph target {excerpt(target)} is bound to both "
                                         f"{excerpt(by_target[target])} and {excerpt(dof)}")
            by_target[target] = dof

        self.joint_bindings: dict[str, tuple[str, int]] = {}
        at = self._at("joints", None) or "joint bindings"
        dofs.indices(joint_bindings or {}, where=at)
        by_axis: dict[tuple[str, int], str] = {}
        for dof, binding in (joint_bindings or {}).items():
            if (not isinstance(binding, (tuple, list)) or len(binding) != 2
                    or not isinstance(binding[0], str)):
                raise TypeError(f"{at}: DOF {excerpt(dof)} must bind (joint name, axis), got {excerpt(binding)}")
            key = (binding[0], parse_axis(binding[1], where=f"{at}: DOF {excerpt(dof)}"))
            if key in by_axis:
                raise DuplicateNameError(f"{at}: joint {excerpt(key[0])} axis {AXIS_NAMES[key[1]]} is "
                                         f"bound to both {excerpt(by_axis[key])} and {excerpt(dof)}")
            by_axis[key] = dof
            self.joint_bindings[dof] = key
        self._morph_cache: dict[tuple[str, ...], tuple[np.ndarray, np.ndarray]] = {}
        self._joint_cache: dict[tuple[str, ...], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    # -- small helpers ----------------------------------------------------------------------
    def _at(self, section: str, key: object) -> str | None:
        if self._where_fn is not None:
            return self._where_fn(section, key)
        return self._label

    def _target(self, stmt: Statement, at: str | None) -> str:
        try:
            return stmt.target_name(self.dofs)
        except ExpressionError as err:
            raise ExpressionError(err.message, err.expression, err.column, at) from None

    @property
    def names(self) -> tuple[str, ...]:
        """The DOF names: the column order of the (T, K) arrays."""
        return self.dofs.names

    def __len__(self) -> int:
        return len(self.dofs)

    def __repr__(self) -> str:
        return (f"Rig({len(self.dofs)} DOFs, {len(self.groups)} groups, "
                f"{len(self.expressions)} expressions, {len(self.morph_bindings)} morph and "
                f"{len(self.joint_bindings)} joint bindings)")

    # -- evaluation -------------------------------------------------------------------------
    def resolve(self, values: np.ndarray | Pose | Mapping[str, object],
                where: str | None = None) -> np.ndarray:
        """Resolved DOF values: groups, expressions and clamping for every frame at once.

        Parameters
        ----------
        values : (T, K) or (K,) float in ``self.names`` order, a :class:`~facer.dof.Pose`
            (remapped by name; DOFs it lacks take defaults) or ``{name: value or (T,)}``.

        Returns
        -------
        (T, K) float64, a new array, every value finite and within its DOF's range.
        """
        x = self.dofs.values(values, where=where)
        x = self.dofs.clamp(x, where=where)
        if not self._levels:
            return np.array(x, dtype=np.float64, order="C")
        R = np.ascontiguousarray(x.T)  # (K, T): a DOF's frames are one contiguous row
        with np.errstate(all="ignore"):  # IEEE results; non-finite ones are rejected below
            self._resolve_rows(R, where)
        return np.ascontiguousarray(R.T)

    def _resolve_rows(self, R: np.ndarray, where: str | None) -> None:
        for lv in self._levels:
            for j, compiled, stmt in lv.expressions:
                value = compiled.rows_unguarded(R)
                if not np.isfinite(value).all():
                    self._non_finite(j, value, R, compiled, stmt, where)
                R[j] = value
            if lv.slaves.size:
                R[lv.slaves] += lv.gains @ R[lv.masters]
                bad = ~np.isfinite(R[lv.slaves])
                if bad.any():
                    r, frame = map(int, np.argwhere(bad)[0])
                    raise NonFiniteError(
                        f"{where + ': ' if where else ''}DOF {self.names[lv.slaves[r]]!r}: its "
                        f"group sum is {R[lv.slaves[r], frame]} at frame {frame}")
            R[lv.rows] = np.clip(R[lv.rows], lv.lo, lv.hi)

    def _non_finite(self, j: int, value: np.ndarray, R: np.ndarray,
                    compiled: CompiledExpression, stmt: Statement, where: str | None):
        frame = int(np.flatnonzero(~np.isfinite(value))[0])
        inputs = ", ".join(f"{self.names[d]}={R[d, frame]:.6g}" for d in compiled.dependencies)
        prefix = f"{where}: " if where else ""
        raise NonFiniteError(
            f"{prefix}DOF {excerpt(self.names[j])}: expression {excerpt(self._shown[j])} gave {value[frame]} "
            f"at frame {frame} (inputs {inputs}); expected a finite value")

    def __call__(self, values) -> np.ndarray:
        """Same as :meth:`resolve`."""
        return self.resolve(values)

    def _frames(self, resolved: np.ndarray) -> np.ndarray:
        resolved = np.asarray(resolved, dtype=np.float64)
        if resolved.ndim == 1:
            resolved = resolved[None, :]
        if resolved.ndim != 2 or resolved.shape[1] != len(self.dofs):
            raise shape_error("resolved DOF values", f"shape (T, {len(self.dofs)})",
                              resolved.shape)
        return resolved

    def morph_weights(self, resolved: np.ndarray, target_names: Sequence[str]) -> np.ndarray:
        """Morph weights in ``target_names`` order.

        Parameters
        ----------
        resolved : (T, K) float, output of :meth:`resolve`.
        target_names : the M target names of the morph set (its weight order).

        Returns
        -------
        (T, M) float64; a target bound to no DOF weighs 0. A bound target missing from
        ``target_names`` raises :class:`~facer.errors.UnknownNameError`.
        """
        resolved = self._frames(resolved)
        key = tuple(target_names)
        cached = self._morph_cache.get(key)
        if cached is None:
            col = {n: i for i, n in enumerate(key)}
            missing = [t for t in self.morph_bindings.values() if t not in col]
            if missing:
                raise UnknownNameError("morph target", missing, key, "rig morph bindings")
            dof_idx = self.dofs.indices(self.morph_bindings)
            tgt_idx = np.array([col[t] for t in self.morph_bindings.values()], dtype=np.intp)
            cached = self._morph_cache[key] = (dof_idx, tgt_idx)
        dof_idx, tgt_idx = cached
        out = np.zeros((resolved.shape[0], len(key)))
        out[:, tgt_idx] = resolved[:, dof_idx]
        return out

    def joint_angles(self, resolved: np.ndarray, joint_names: Sequence[str],
                     base: np.ndarray | None = None) -> np.ndarray:
        """Joint angles in ``joint_names`` order.

        Parameters
        ----------
        resolved : (T, K) float, output of :meth:`resolve`.
        joint_names : the J joint names of the skeleton (its order).
        base : (J, 3) radians for the axes no DOF drives (e.g. the skeleton's pose); zeros if
            None.

        Returns
        -------
        (T, J, 3) float64: a bound axis takes its DOF's value, the others ``base``.
        """
        return self._joint_values(resolved, joint_names, base, rotation=True)

    def joint_translations(self, resolved: np.ndarray,
                           joint_names: Sequence[str]) -> np.ndarray | None:
        """Joint translations (added to the joint offsets) in ``joint_names`` order.

        Returns (T, J, 3) float64 (unbound axes 0), or None when no DOF binds a translation.
        """
        if not any(a >= 3 for _, a in self.joint_bindings.values()):
            return None
        return self._joint_values(resolved, joint_names, None, rotation=False)

    def _joint_values(self, resolved: np.ndarray, joint_names: Sequence[str],
                      base: np.ndarray | None, rotation: bool) -> np.ndarray:
        resolved = self._frames(resolved)
        key = tuple(joint_names)
        cached = self._joint_cache.get(key)
        if cached is None:
            col = {n: i for i, n in enumerate(key)}
            missing = list(dict.fromkeys(j for j, _ in self.joint_bindings.values()
                                         if j not in col))
            if missing:
                raise UnknownNameError("joint", missing, key, "rig joint bindings")
            dof_idx = self.dofs.indices(self.joint_bindings)
            j_idx = np.array([col[j] for j, _ in self.joint_bindings.values()], dtype=np.intp)
            ax = np.array([a for _, a in self.joint_bindings.values()], dtype=np.intp)
            cached = self._joint_cache[key] = (dof_idx, j_idx, ax)
        dof_idx, j_idx, ax = cached
        keep = ax < 3 if rotation else ax >= 3
        dof_idx, j_idx, ax = dof_idx[keep], j_idx[keep], ax[keep] % 3
        t, n = resolved.shape[0], len(key)
        if base is None:
            out = np.zeros((t, n, 3))
        else:
            base = np.asarray(base, dtype=np.float64)
            if base.shape != (n, 3):
                raise shape_error("joint angles base", f"shape ({n}, 3)", base.shape)
            out = np.broadcast_to(base, (t, n, 3)).copy()
        out[:, j_idx, ax] = resolved[:, dof_idx]
        return out

    # -- DOF mapping ------------------------------------------------------------------------
    def named_expressions(self) -> dict[str, Expression]:
        """``{target name: expression}`` with every ``DOF[i]`` replaced by its name."""
        return {stmt.target_name(self.dofs): stmt.expression.named(self.dofs)
                for stmt in self.expressions}

    def bind(self, dofs: DOFSet, where: str | None = None) -> Rig:
        """This rig on another DOFSet (a character's), matched by name.

        Every DOF of this rig must be in ``dofs`` (else :class:`UnknownNameError` listing the
        known ones); ``dofs`` may hold more. The bound rig uses ``dofs``' defaults and ranges;
        ``DOF[i]`` in the expressions keeps meaning this rig's i-th DOF, now found by name.
        """
        if not isinstance(dofs, DOFSet):
            raise TypeError(f"Rig.bind: expected a DOFSet, got {type(dofs).__name__}")
        missing = [n for n in self.dofs.names if n not in dofs]
        if missing:
            raise UnknownNameError("DOF", missing, dofs.names, where or "Rig.bind")
        return Rig(dofs, self.groups, self.named_expressions(), self.morph_bindings,
                   self.joint_bindings, where=where)

    def merge(self, other: Rig, where: str | None = None) -> Rig:
        """This rig plus ``other`` (bound by name onto this rig's DOFs).

        E.g. a character's rig plus a rig of extra expressions written for a few of its DOFs.
        The groups are added; an expression target or binding claimed by both rigs raises
        :class:`DuplicateNameError`, and the merged dependencies must still be acyclic.
        """
        bound = other.bind(self.dofs, where=where)
        expressions = {**self.named_expressions()}
        for target, expr in bound.named_expressions().items():
            if target in expressions:
                raise DuplicateNameError(
                    f"{where + ': ' if where else ''}DOF {excerpt(target)} has an expression in both "
                    f"rigs: {expressions[target].text!r} and {excerpt(expr.text)}")
            expressions[target] = expr
        for mine, theirs, what in ((self.morph_bindings, bound.morph_bindings, "morph"),
                                   (self.joint_bindings, bound.joint_bindings, "joint")):
            both = sorted(set(mine) & set(theirs))
            if both:
                raise DuplicateNameError(f"{where + ': ' if where else ''}DOF(s) {', '.join(both)} "
                                         f"have a {what} binding in both rigs")
        return Rig(self.dofs, self.groups + bound.groups, expressions,
                   {**self.morph_bindings, **bound.morph_bindings},
                   {**self.joint_bindings, **bound.joint_bindings}, where=where)

    # -- files (facer.rigfile) --------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The rig in the TOML schema of :mod:`facer.rigfile` (DOF[i] written as names)."""
        from facer.rigfile import rig_to_dict

        return rig_to_dict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str | None = None) -> Rig:
        """A rig from the TOML schema of :mod:`facer.rigfile`; errors name ``where``."""
        from facer.rigfile import rig_from_dict

        return rig_from_dict(data, where)

    @classmethod
    def from_toml(cls, path: str | PathLike[str]) -> Rig:
        """Read a rig file (:mod:`facer.rigfile`); errors say file:line:col."""
        from facer.rigfile import read_rig

        return read_rig(path)


def _topological(deps: Mapping[int, Sequence[int]], names: Sequence[str],
                 label: str | None) -> list[int]:
    """Driven rows in dependency order (inputs first); a cycle raises CycleError."""
    WHITE, GREY, BLACK = 0, 1, 2
    color = dict.fromkeys(deps, WHITE)
    order: list[int] = []
    for root in sorted(deps):
        if color[root] != WHITE:
            continue
        stack = [(root, iter(deps[root]))]
        path = [root]
        color[root] = GREY
        while stack:
            node, it = stack[-1]
            for d in it:
                if d not in deps:  # an undriven input
                    continue
                if color[d] == GREY:
                    cycle = path[path.index(d):]
                    kind = "DOF dependencies (each reads the next)"
                    raise CycleError(f"{label}: {kind}" if label else kind,
                                     [names[c] for c in cycle])
                if color[d] == WHITE:
                    color[d] = GREY
                    stack.append((d, iter(deps[d])))
                    path.append(d)
                    break
            else:
                stack.pop()
                path.pop()
                color[node] = BLACK
                order.append(node)
    return order
