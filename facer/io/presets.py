"""Emotion presets on disk: one TOML file per preset, a folder of them is a preset library.

Schema (``presets/emotions/surprise.toml``)::

    name = "surprise"               # required: letters, digits, '_' or '-'; unique in the folder
    at = [0.15, 0.85]               # required: (valence, arousal), each in [-1, 1]; no other
                                    #   preset of the folder may sit at the same point
    aus = "1C+2C+5B+26"             # required: a FACS code (see facer.facs), or a table of
                                    #   AU key = intensity 0..1 or letter: {AU1 = 0.55, AU26 = "E"}
    source = "Ekman & Friesen ..."  # optional (default ""): where the AUs and the point come from
    description = "..."             # optional: free text
    letters = {C = 0.6}             # optional: this file's intensity letter values (A-E)

    [variants]                      # optional: other AU combinations of the same emotion,
    open_mouth = "1+2+5+25+26"      #   name = FACS code or table, as for aus

Unknown keys are refused. Every problem is reported as ``file:line:col: what``: tomllib gives
values without positions, so :class:`facer.tomlpos.TomlPositions` scans the text for the key
that holds the offending value (for a FACS code, the column of the offending term inside it).
Problems across files: two files with one ``name``, two presets at one point.

Where presets are found (:func:`default_folder`), first match wins:

1. ``$FACER_PRESETS`` (a folder);
2. ``presets/emotions`` of the source checkout, when the package runs from one (the folder
   beside the ``facer`` package directory);
3. ``facer/data/presets/emotions`` inside an installed package (read-only: write with
   ``--dir`` or ``$FACER_PRESETS``).

Saving (:func:`save_preset`) validates the text it is about to write, including against the
folder's other presets, and writes atomically: a preset that fails validation is not saved and
a failed write leaves the old file intact.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

import tomli_w

from facer.emotion import POINT_TOLERANCE, Preset
from facer.errors import FormatError, UnknownNameError, excerpt
from facer.facs import (
    AU_CATALOGUE,
    CodeError,
    LetterTable,
    format_code,
    parse_code,
    split_key,
)
from facer.io.atomic import atomic_write_text
from facer.numbers import to_float
from facer.tomlpos import TomlPositions, loads, read_toml

__all__ = [
    "ENV_VAR",
    "FIELDS",
    "PresetError",
    "default_folder",
    "packaged_folder",
    "checkout_folder",
    "writable_folder",
    "check_text",
    "check_file",
    "check_folder",
    "load_preset",
    "load_folder",
    "find_preset",
    "preset_files",
    "check_against",
    "dumps",
    "save_preset",
]

ENV_VAR = "FACER_PRESETS"
FIELDS = ("name", "at", "aus", "source", "description", "letters", "variants")
NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")


class PresetError(FormatError):
    """One or more preset problems. ``errors`` holds each as a :class:`FormatError`;
    ``str()`` lists them all, one per line."""

    def __init__(self, errors: Iterable[FormatError]) -> None:
        self.errors = list(errors)
        first = self.errors[0]
        super().__init__(first.message, first.path, first.line, first.col)

    def __str__(self) -> str:
        return "\n".join(FormatError._format(e) for e in self.errors)


# ------------------------------------------------------------------------------------------
# Folders
# ------------------------------------------------------------------------------------------

def checkout_folder() -> Path:
    """``presets/emotions`` beside the package directory (exists in a source checkout)."""
    return Path(__file__).resolve().parents[2] / "presets" / "emotions"


def packaged_folder() -> Path:
    """``facer/data/presets/emotions`` inside the package (exists in an installed package)."""
    return Path(__file__).resolve().parents[1] / "data" / "presets" / "emotions"


def default_folder() -> Path:
    """The preset library: ``$FACER_PRESETS``, else the checkout's, else the packaged one."""
    env = os.environ.get(ENV_VAR)
    if env:
        return Path(env).expanduser()
    for folder in (checkout_folder(), packaged_folder()):
        if folder.is_dir():
            return folder
    raise FormatError(f"no emotion presets found: set ${ENV_VAR} to a folder, or pass one; "
                      f"looked in {checkout_folder()} and {packaged_folder()}")


def writable_folder(folder: str | os.PathLike[str] | None = None) -> Path:
    """The folder new and edited presets go to: ``folder``, else :func:`default_folder`,
    refusing the copy inside an installed package."""
    path = Path(folder).expanduser() if folder is not None else default_folder()
    if folder is None and path.resolve() == packaged_folder().resolve():
        raise FormatError(f"the preset library {path} is the copy inside the installed "
                          f"package; write elsewhere with --dir DIR or ${ENV_VAR}")
    return path


# ------------------------------------------------------------------------------------------
# Checking one file
# ------------------------------------------------------------------------------------------

def _number(v: object) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float))


def _float(v: object) -> float:
    """A TOML number as a float by :mod:`facer.numbers` (NaN when it refuses it: out of
    range, not finite, an integer too large for a float), so range checks refuse it."""
    try:
        return to_float(v, "")
    except FormatError:
        return math.nan


class _Checker:
    """Collects located problems while reading one preset text."""

    def __init__(self, pos: TomlPositions) -> None:
        self.path = pos.path
        self.pos = pos
        self.errors: list[FormatError] = []

    def error(self, message: str, keypath: tuple, value: bool = False) -> None:
        self.errors.append(self.pos.error(message, keypath, value))

    def code(self, code: str, keypath: tuple, letters: LetterTable) -> dict[str, float] | None:
        start = self.pos.string_column(keypath, 0)
        line, col = start if start else (None, None)
        try:
            return parse_code(code, letters, path=self.path, line=line, col=col)
        except CodeError as err:
            self.errors.append(err)
            return None

    def aus(self, value: object, keypath: tuple, letters: LetterTable) -> dict[str, float] | None:
        label = ".".join(str(p) for p in keypath)
        if isinstance(value, str):
            return self.code(value, keypath, letters)
        if not isinstance(value, dict):
            self.error(f"{label}: expected a FACS code string like \"6C+12D\" or a table "
                       f"{{AU6 = 0.55}}, got {excerpt(value)}", keypath, value=True)
            return None
        out: dict[str, float] = {}
        ok = True
        for key, v in value.items():
            kp = (*keypath, key)
            try:
                number, side = split_key(key)
            except (FormatError, UnknownNameError) as err:
                msg = err.message if isinstance(err, FormatError) else str(err)
                self.error(f"{label}: {msg}", kp)
                ok = False
                continue
            if side and not AU_CATALOGUE[number].sided:
                self.error(f"{label}: AU{number} ({AU_CATALOGUE[number].name}) has no sides "
                           f"in FACS; write AU{number}", kp)
                ok = False
                continue
            if isinstance(v, str):
                if v.upper() not in LetterTable.LETTERS or len(v) != 1:
                    self.error(f"{label}.{key}: unknown intensity letter {excerpt(v)}; letters: "
                               f"{letters.describe()}", kp, value=True)
                    ok = False
                    continue
                out[key] = letters[v]
            elif _number(v) and 0.0 <= _float(v) <= 1.0:
                out[key] = _float(v)
            else:
                self.error(f"{label}.{key}: expected an intensity 0..1 or a letter A-E, got "
                           f"{excerpt(v)}", kp, value=True)
                ok = False
        for number in {split_key(k)[0] for k in out}:
            forms = [k for k in out if split_key(k)[0] == number]
            if f"AU{number}" in forms and len(forms) > 1:
                self.error(f"{label}: AU{number} is given both bilaterally and on one side",
                           (*keypath, forms[1]))
                ok = False
        return out if ok else None


def check_text(text: str, path: str | os.PathLike[str] | None = None
               ) -> tuple[Preset | None, list[FormatError]]:
    """Validate one preset's TOML text: ``(preset or None, [problems])``; all problems at once."""
    try:
        data, pos = loads(text, path)
    except FormatError as err:
        return None, [err]
    return _check(data, pos)


def _check(data: dict, pos: TomlPositions) -> tuple[Preset | None, list[FormatError]]:
    """:func:`check_text` of parsed ``data``; ``pos`` locates its keys and values."""
    where = pos.path
    c = _Checker(pos)
    for key in data:
        if key not in FIELDS:
            c.error(f"unknown key {excerpt(key)}; known: {', '.join(FIELDS)}", (key,))
    missing = [k for k in ("name", "at", "aus") if k not in data]
    if missing:
        c.errors.append(FormatError(f"missing required key(s) {', '.join(missing)} "
                                    f"(a preset needs name, at, aus)", where, 1, 1))
    name = data.get("name")
    if "name" in data and not (isinstance(name, str) and NAME_RE.fullmatch(name)):
        c.error(f"name: expected letters, digits, '_' or '-' (starting with a letter or digit), "
                f"got {excerpt(name)}", ("name",), value=True)
        name = None
    at = data.get("at")
    point = None
    if "at" in data:
        if not (isinstance(at, list) and len(at) == 2 and all(_number(v) for v in at)):
            c.error(f"at: expected [valence, arousal], two numbers, got {excerpt(at)}", ("at",),
                    value=True)
        else:
            bad = False
            for i, (axis, v) in enumerate(zip(("valence", "arousal"), at)):
                if not -1.0 <= _float(v) <= 1.0:
                    c.error(f"at: coordinate outside the plane: {axis} {v} is not in [-1, 1]",
                            ("at", i), value=True)
                    bad = True
            point = None if bad else (float(at[0]), float(at[1]))
    letters = LetterTable()
    if "letters" in data:
        table = data["letters"]
        if not isinstance(table, dict):
            c.error(f"letters: expected a table like {{C = 0.6}}, got {excerpt(table)}", ("letters",),
                    value=True)
        else:
            for letter, value in table.items():
                try:
                    letters[letter] = value
                except (KeyError, ValueError, TypeError) as err:
                    msg = err.args[0] if err.args else str(err)
                    c.error(f"letters.{letter}: {msg}", ("letters", letter))
    aus = c.aus(data["aus"], ("aus",), letters) if "aus" in data else None
    variants: dict[str, dict[str, float]] = {}
    if "variants" in data:
        table = data["variants"]
        if not isinstance(table, dict):
            c.error(f"variants: expected a table [variants] of name = FACS code, got {excerpt(table)}",
                    ("variants",), value=True)
        else:
            for vname, value in table.items():
                if not NAME_RE.fullmatch(vname):
                    c.error(f"variants: name {excerpt(vname)}: expected letters, digits, '_' or '-'",
                            ("variants", vname))
                    continue
                got = c.aus(value, ("variants", vname), letters)
                if got is not None:
                    variants[vname] = got
    for field in ("source", "description"):
        if field in data and not isinstance(data[field], str):
            c.error(f"{field}: expected a string, got {excerpt(data[field])}", (field,), value=True)
    if c.errors or name is None or point is None or aus is None:
        return None, c.errors
    preset = Preset(name, point, aus, source=data.get("source", ""), variants=variants,
                    description=data.get("description", ""), path=where)
    return preset, []


def check_file(path: str | os.PathLike[str]) -> tuple[Preset | None, list[FormatError]]:
    """:func:`check_text` of a file."""
    try:
        data, pos = read_toml(path, "preset")
    except FormatError as err:
        return None, [err]
    return _check(data, pos)


def _line_of(preset: Preset, key: str) -> tuple[int | None, int | None]:
    if preset.path is None:
        return None, None
    try:
        _, pos = read_toml(preset.path, "preset")
    except FormatError:
        return None, None
    return pos.key((key,)) or (None, None)


def _where(preset: Preset, key: str) -> str:
    line, _ = _line_of(preset, key)
    if preset.path is None:
        return "(unsaved)"
    return f"{preset.path}:{line}" if line else preset.path


def check_against(preset: Preset, others: Iterable[Preset]) -> list[FormatError]:
    """Problems between ``preset`` and the presets ``others`` of its folder: one name used
    twice, two presets at one point. Located at ``preset``'s file and line."""
    errors = []
    for other in others:
        if other.name == preset.name:
            line, col = _line_of(preset, "name")
            errors.append(FormatError(
                f"duplicate preset name {excerpt(preset.name)}: also defined in {_where(other, 'name')}",
                preset.path, line, col))
        elif math.dist(other.at, preset.at) < POINT_TOLERANCE:
            line, col = _line_of(preset, "at")
            errors.append(FormatError(
                f"presets {excerpt(preset.name)} and {excerpt(other.name)} are at one point {preset.at} "
                f"({excerpt(other.name)} in {_where(other, 'at')}); move one of them",
                preset.path, line, col))
    return errors


def preset_files(folder: str | os.PathLike[str]) -> list[Path]:
    """The preset files of a folder, sorted by name."""
    folder = Path(folder)
    # dot files are left out: atomic writes stage their temporary files as .NAME.*.part.toml
    return sorted(p for p in folder.glob("*.toml") if not p.name.startswith("."))


def check_folder(folder: str | os.PathLike[str] | None = None
                 ) -> tuple[dict[str, Preset], list[FormatError]]:
    """Validate every preset file of a folder: ``({name: preset}, [problems])``."""
    folder = Path(folder) if folder is not None else default_folder()
    if not folder.is_dir():
        return {}, [FormatError("expected a folder of preset files (*.toml)", folder)]
    presets: dict[str, Preset] = {}
    errors: list[FormatError] = []
    for path in preset_files(folder):
        preset, errs = check_file(path)
        errors.extend(errs)
        if preset is None:
            continue
        clash = check_against(preset, presets.values())
        errors.extend(clash)
        if not clash:
            presets[preset.name] = preset
    return presets, errors


# ------------------------------------------------------------------------------------------
# Loading
# ------------------------------------------------------------------------------------------

def load_preset(path: str | os.PathLike[str]) -> Preset:
    """Read and validate one preset file; :class:`PresetError` lists every problem."""
    preset, errors = check_file(path)
    if errors or preset is None:
        raise PresetError(errors)
    return preset


def load_folder(folder: str | os.PathLike[str] | None = None) -> dict[str, Preset]:
    """Read and validate a preset folder (default :func:`default_folder`): ``{name: preset}``
    in file-name order. Any problem raises :class:`PresetError` listing all of them."""
    presets, errors = check_folder(folder)
    if errors:
        raise PresetError(errors)
    return presets


def find_preset(name: str, folder: str | os.PathLike[str] | None = None) -> Preset:
    """The preset called ``name`` in a folder (problems in other files do not matter)."""
    presets, _ = check_folder(folder)
    if name not in presets:
        folder = Path(folder) if folder is not None else default_folder()
        candidate = folder / f"{name}.toml"
        if candidate.is_file():
            load_preset(candidate)  # raises with the file's own problems
        raise UnknownNameError("preset", [name], sorted(presets), str(folder))
    return presets[name]


# ------------------------------------------------------------------------------------------
# Saving
# ------------------------------------------------------------------------------------------

def dumps(preset: Preset, letters: LetterTable | Mapping[str, float] | None = None) -> str:
    """The TOML text of a preset (AUs as FACS codes; exact: reading it back gives the same
    values). ``letters``: a non-default letter table is written into the file."""
    table = LetterTable(letters) if letters is not None and not isinstance(
        letters, LetterTable) else (letters or LetterTable())
    def value(v: object) -> str:
        return tomli_w.dumps({"v": v})[4:].rstrip("\n")

    lines = [
        f"name = {value(preset.name)}",
        f"at = [{float(preset.at[0])!r}, {float(preset.at[1])!r}]",
        f"aus = {value(format_code(preset.aus, table))}",
        f"source = {value(preset.source)}",
    ]
    if preset.description:
        lines.append(f"description = {value(preset.description)}")
    if not table.is_default:
        lines.append("letters = { " + ", ".join(f"{k} = {excerpt(v)}" for k, v in table.items()) + " }")
    if preset.variants:
        lines += ["", "[variants]"]
        # variant names are bare keys (NAME_RE); anything else fails the check before saving
        lines += [f"{k} = {value(format_code(v, table))}" for k, v in preset.variants.items()]
    return "\n".join(lines) + "\n"


def save_preset(preset: Preset, folder: str | os.PathLike[str] | None = None, *,
                replace: bool = False,
                letters: LetterTable | Mapping[str, float] | None = None,
                path: str | os.PathLike[str] | None = None) -> Path:
    """Validate ``preset`` against its folder and write it atomically as ``NAME.toml``.

    ``folder`` defaults to :func:`writable_folder`; ``path`` names the file instead (an edited
    preset keeps its file). ``replace`` allows overwriting that file (editing); without it an
    existing file or name is an error. Nothing is written if anything is wrong;
    :class:`PresetError` says what.
    """
    if path is not None:
        target = Path(path)
        folder = target.parent
    else:
        folder = writable_folder(folder)
        target = folder / f"{preset.name}.toml"
    text = dumps(preset, letters)
    checked, errors = check_text(text, target)
    if errors or checked is None:
        raise PresetError(errors)
    if target.exists() and not replace:
        raise PresetError([FormatError(
            f"preset file exists; edit it (facer preset edit {preset.name}) or choose "
            f"another name", target)])
    others = []
    if folder.is_dir():
        for path in preset_files(folder):
            if path.resolve() == target.resolve():
                continue
            other, _ = check_file(path)
            if other is not None:
                others.append(other)
    clash = []
    for other in others:
        if other.name == checked.name:
            clash.append(FormatError(f"duplicate preset name {excerpt(checked.name)}: already defined "
                                     f"in {_where(other, 'name')}", target))
        elif math.dist(other.at, checked.at) < POINT_TOLERANCE:
            clash.append(FormatError(f"presets {excerpt(checked.name)} and {excerpt(other.name)} would be at "
                                     f"one point {checked.at} ({excerpt(other.name)} in "
                                     f"{_where(other, 'at')}); choose another --at", target))
    if clash:
        raise PresetError(clash)
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(target, text)
    return target
