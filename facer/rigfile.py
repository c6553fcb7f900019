"""Rig files: the TOML schema of a rig, read with located errors and written back.

The schema (:func:`read_rig`, :func:`rig_from_dict`, :func:`rig_to_dict`; DOF order is file
order)::

    expressions = [                       # statements; or a table  [expressions] target = "expr"
        "jaw_open = 0.5*smile + clamp(surprise, 0, 1)",
        "DOF[3] = DOF[0]*2",
    ]

    [dofs.smile]                          # every key optional: default 0, min -inf, max inf,
    default = 0.0                         # kind "other"
    min = 0.0
    max = 1.0
    kind = "morph"                        # morph | joint | channel | control | other

    [dofs."jaw.rx"]                       # names with dots are quoted
    kind = "joint"

    [groups.smile]                        # master = smile; slave = gain
    cheek_raise_L = 0.4

    [morphs]                              # dof = morph target name
    smile = "smile"

    [joints]                              # dof = "joint.axis", axis x | y | z (rotation)
    "jaw.rx" = "jaw.x"                    # or tx | ty | tz (translation)
    "root.tx" = "root.tx"
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from os import PathLike
from typing import Any

from facer.dof import DOF, DOF_KINDS, DOFSet
from facer.errors import FormatError, excerpt
from facer.rig import AXIS_NAMES, Group, Rig, parse_axis
from facer.tomlpos import TomlPositions, read_toml

__all__ = ["read_rig", "rig_from_dict", "rig_to_dict"]


def rig_to_dict(rig: Rig) -> dict[str, Any]:
    """``rig`` in the TOML schema of the module docstring (DOF[i] written as names)."""
    dofs = {}
    for d in rig.dofs:
        entry: dict[str, Any] = {"default": d.default}
        if d.min != -math.inf:
            entry["min"] = d.min
        if d.max != math.inf:
            entry["max"] = d.max
        entry["kind"] = d.kind
        dofs[d.name] = entry
    out: dict[str, Any] = {
        "expressions": [f"{t} = {e.source()}" for t, e in rig.named_expressions().items()],
        "dofs": dofs,
    }
    if not out["expressions"]:
        del out["expressions"]
    groups: dict[str, dict[str, float]] = {}
    for g in rig.groups:
        slaves = groups.setdefault(g.master, {})
        for s, gain in g.slaves.items():
            slaves[s] = slaves.get(s, 0.0) + gain
    if groups:
        out["groups"] = groups
    if rig.morph_bindings:
        out["morphs"] = dict(rig.morph_bindings)
    if rig.joint_bindings:
        out["joints"] = {d: f"{j}.{AXIS_NAMES[a]}"
                         for d, (j, a) in rig.joint_bindings.items()}
    return out

def rig_from_dict(data: Mapping[str, Any], where: str | None = None,
                  positions: TomlPositions | None = None) -> Rig:
    """A rig from the TOML schema (see the module docstring); errors name ``where``
    (with ``_positions``, the positions of ``data`` in its TOML text: file:line:col)."""
    locate = _RigPositions(data, positions) if positions is not None else None

    def fail(message: str, section: str, key: object = None):
        raise FormatError(message, *(locate.at(section, key) if locate else (where,)))

    if not isinstance(data, Mapping):
        fail(f"expected a table, got {type(data).__name__}", "")
    known = {"dofs", "groups", "expressions", "morphs", "joints"}
    for k in data:
        if k not in known:
            fail(f"unknown key {excerpt(k)}; expected one of {', '.join(sorted(known))}", "", k)
    raw_dofs = data.get("dofs")
    if not isinstance(raw_dofs, Mapping) or not raw_dofs:
        fail("expected a [dofs.NAME] table for every DOF", "dofs")
    dofs = []
    for name, spec in raw_dofs.items():
        if not isinstance(spec, Mapping):
            fail(f"DOF {excerpt(name)}: expected a table (default, min, max, kind), got {excerpt(spec)}",
                 "dofs", name)
        extra = set(spec) - {"default", "min", "max", "kind"}
        if extra:
            fail(f"DOF {excerpt(name)}: unknown key(s) {', '.join(sorted(map(repr, extra)))}; "
                 f"expected default, min, max, kind", "dofs", name)
        kind = spec.get("kind", "other")
        if kind not in DOF_KINDS:
            fail(f"DOF {excerpt(name)}: expected kind one of {', '.join(DOF_KINDS)}, got {excerpt(kind)}",
                 "dofs", name)
        try:
            dofs.append(DOF(name, spec.get("default", 0.0), spec.get("min", -math.inf),
                            spec.get("max", math.inf), kind))
        except (TypeError, ValueError) as err:
            fail(str(err), "dofs", name)
    groups = []
    raw_groups = data.get("groups", {})
    if not isinstance(raw_groups, Mapping):
        fail("expected [groups.MASTER] tables of slave = gain", "groups")
    for master, slaves in raw_groups.items():
        if not isinstance(slaves, Mapping):
            fail(f"group {excerpt(master)}: expected slave = gain entries, got {excerpt(slaves)}",
                 "groups", master)
        try:
            groups.append(Group(master, slaves))
        except (TypeError, ValueError) as err:
            fail(str(err), "groups", master)
    expressions = data.get("expressions", ())
    if isinstance(expressions, Mapping):
        bad = [k for k, v in expressions.items() if not isinstance(v, str)]
        if bad:
            fail(f"expressions: expected target = \"expression text\", got {bad[0]} = "
                 f"{expressions[bad[0]]!r}", "expressions", bad[0])
    elif isinstance(expressions, (list, tuple)):
        for i, e in enumerate(expressions):
            if not isinstance(e, str):
                fail(f"expressions: expected strings \"target = expr\", got {excerpt(e)}",
                     "expressions", i)
    else:
        fail("expected expressions as a list of \"target = expr\" strings or a table",
             "expressions")
    morphs = data.get("morphs", {})
    if not isinstance(morphs, Mapping) or not all(isinstance(v, str) for v in morphs.values()):
        fail("expected [morphs] entries dof = \"target name\"", "morphs")
    joints = {}
    raw_joints = data.get("joints", {})
    if not isinstance(raw_joints, Mapping):
        fail("expected [joints] entries dof = \"joint.axis\"", "joints")
    for dof, spec in raw_joints.items():
        m = (re.fullmatch(r"(.+)\.(x|y|z|rx|ry|rz|tx|ty|tz|0|1|2)", spec)
             if isinstance(spec, str) else None)
        if m is None:
            fail(f"joint binding of {excerpt(dof)}: expected \"joint.axis\" with axis x, y, z, "
                 f"tx, ty or tz, got {excerpt(spec)}", "joints", dof)
        joints[dof] = (m.group(1), parse_axis(m.group(2)))
    return Rig(DOFSet(dofs), groups, expressions, morphs, joints,
               where=locate.label if locate else where)

def read_rig(path: str | PathLike[str]) -> Rig:
    """Read a rig file (schema in the module docstring); errors say file:line:col."""
    data, positions = read_toml(path, "rig")
    return rig_from_dict(data, str(path), positions)


class _RigPositions:
    """Rig schema places -> file positions: ``(section, key)`` as the rig names them
    (``("dofs", name)``, ``("expressions", i)``, ``("morphs", None)``) to the key path of
    the TOML document (:mod:`facer.tomlpos`).

    An entry is located at its key (an expression at the first character of its text); a
    whole section at the line of its header or key.
    """

    def __init__(self, data: Mapping[str, Any], positions: TomlPositions) -> None:
        self.data = data
        self.pos = positions

    def at(self, section: str, key: object) -> tuple[str | None, int | None, int | None]:
        """``(file, line, col)``: the location arguments of a FormatError."""
        pos = self.pos
        if section == "expressions" and isinstance(key, int):
            exprs = self.data.get("expressions")
            if isinstance(exprs, Mapping):
                key = list(exprs)[key] if key < len(exprs) else None
            if key is not None:
                path = ("expressions", key)
                where = pos.string_column(path, 0) or pos.find(path)
                return (pos.path, *(where or (None, None)))
        if key is None:                     # a whole section: the line of its header or key
            where = pos.find((section,)) or pos.end()     # missing: the end of the file
            where = where and (where[0], None)
        elif not section:                   # a top-level key
            where = pos.find((key,))
        else:
            where = pos.find((section, key))
        return (pos.path, *(where or (None, None)))

    def label(self, section: str, key: object) -> str | None:
        """``"file:line:col"`` of :meth:`at` (as much of it as is known)."""
        return ":".join(str(p) for p in self.at(section, key) if p is not None)
