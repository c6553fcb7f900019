"""``facer preset new|list|show|validate|edit``: author emotion presets (FACS-coded faces placed
on the valence/arousal plane), one TOML file each in a preset folder."""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
from pathlib import Path

__all__ = ["register", "parse_point", "parse_settings"]

FOLDER_HELP = ("preset folder (default: $FACER_PRESETS, else presets/emotions of the source "
               "checkout, else the copy inside the installed package, read-only)")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "preset",
        help="author emotion presets: new, list, show, validate, edit",
        description=textwrap.dedent("""\
            Emotion presets are FACS-coded expressions placed at a point of the emotion plane
            (x = valence: sad -1 .. happy +1, y = arousal: relaxed -1 .. excited +1), one TOML
            file per preset in a folder. `facer render --preset NAME` shows one, `facer
            render --at V,A` and `facer plane` blend them by coordinate.

            FACS codes: terms joined by '+': an AU number with an optional side (L12, R12)
            and an intensity letter A-E (A 0.15, B 0.35, C 0.55, D 0.75, E 0.95), ':value'
            (0..1) or nothing (full intensity 1.0), e.g. "1C+2C+5B+26", "R12A+R14A",
            "AU12L:0.4".

            Files are validated before they are written (unknown AU, bad letter, point off
            the plane, a name or a point another preset already has) and written atomically;
            errors say file:line:col and what was wrong."""),
        epilog=textwrap.dedent("""\
            examples:
              facer preset new awe --aus "1C+2C+5B+26" --at 0.15,0.85 --source "my notes"
              facer preset new gloom --aus 1B+4B+15B --at=-0.5,-0.4    (= for a negative x)
              facer preset list
              facer preset show surprise
              facer preset edit awe --set AU26=B --set L12=0.3 --at 0.2,0.8
              facer preset validate
              FACER_PRESETS=~/my-presets facer preset list"""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="preset_command", metavar="ACTION")
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])

    def folder(q):
        q.add_argument("--dir", metavar="DIR", help=FOLDER_HELP)

    new = sub.add_parser("new", help="write a new preset",
                         description="Write a new preset NAME.toml into the preset folder.")
    new.add_argument("name", metavar="NAME", help="letters, digits, '_' or '-'")
    new.add_argument("--aus", required=True, metavar="CODE", help='FACS code, e.g. "6C+12D"')
    new.add_argument("--at", required=True, metavar="V,A",
                     help="(valence, arousal) in [-1, 1]; write --at=-0.4,0.7 when V < 0")
    new.add_argument("--source", default="", metavar="TEXT",
                     help="where the AUs and the point come from")
    new.add_argument("--description", default="", metavar="TEXT", help="free text")
    new.add_argument("--variant", action="append", default=[], metavar="NAME=CODE",
                     help="another AU combination of the same emotion (repeatable)")
    folder(new)
    new.set_defaults(func=run_new)

    ls = sub.add_parser("list", help="list the presets of the folder",
                        description="List the presets: name, point, FACS code, variants.")
    folder(ls)
    ls.set_defaults(func=run_list)

    show = sub.add_parser("show", help="show one preset in full",
                          description="Show a preset: file, point, each AU with its name and "
                          "intensity, variants, source.")
    show.add_argument("name", metavar="NAME")
    folder(show)
    show.set_defaults(func=run_show)

    val = sub.add_parser("validate", help="check preset files",
                         description="Check preset files (default: the whole folder). Every "
                         "problem is printed as file:line:col: what; exit status 2 if any.")
    val.add_argument("files", nargs="*", metavar="FILE",
                     help="files to check, each also against the other presets of its folder")
    folder(val)
    val.set_defaults(func=run_validate)

    edit = sub.add_parser(
        "edit", help="change a preset",
        description=textwrap.dedent("""\
            Change a preset and write it back (validated, atomically). --set AU=LEVEL sets
            one AU (LEVEL: a letter A-E, a value 0..1, or 0 to remove it); AU is written
            like AU12, 12, L12 or AU12R, and replaces every side of that AU already there.
            The file is rewritten in the standard layout."""),
        formatter_class=argparse.RawDescriptionHelpFormatter)
    edit.add_argument("name", metavar="NAME")
    edit.add_argument("--set", action="append", default=[], metavar="AU=LEVEL",
                      help='e.g. AU12=D, L12=0.3, "AU6=C,AU26=0" (repeatable)')
    edit.add_argument("--unset", action="append", default=[], metavar="AU",
                      help="remove an AU (every side of it; repeatable)")
    edit.add_argument("--aus", metavar="CODE", help="replace all AUs by a FACS code")
    edit.add_argument("--at", metavar="V,A", help="move the preset (--at=-0.4,0.7 when V < 0)")
    edit.add_argument("--source", metavar="TEXT")
    edit.add_argument("--description", metavar="TEXT")
    edit.add_argument("--variant", action="append", default=[], metavar="NAME=CODE",
                      help="add or replace a variant (repeatable)")
    edit.add_argument("--drop-variant", action="append", default=[], metavar="NAME",
                      help="remove a variant (repeatable)")
    folder(edit)
    edit.set_defaults(func=run_edit)


# ------------------------------------------------------------------------------------------
# argument parsing
# ------------------------------------------------------------------------------------------

def parse_point(text: str, option: str = "--at") -> tuple[float, float]:
    """``"0.15,0.85" -> (0.15, 0.85)``; each coordinate must be in [-1, 1]."""
    from facer.errors import FormatError

    from facer.errors import excerpt
    from facer.numbers import is_float_text

    parts = [s.strip() for s in text.split(",")]
    if len(parts) != 2 or not all(map(is_float_text, parts)):
        raise FormatError(f"{option}: expected VALENCE,AROUSAL like 0.15,0.85, got "
                          f"{excerpt(text)}")
    v, a = float(parts[0]), float(parts[1])
    for axis, x in (("valence", v), ("arousal", a)):
        if not (math.isfinite(x) and -1.0 <= x <= 1.0):
            raise FormatError(f"{option}: coordinate outside the plane: {axis} {x:g} is not in "
                              f"[-1, 1]")
    return v, a


def _au_of(text: str, option: str) -> str:
    from facer.errors import FormatError
    from facer.facs import parse_code

    code = text.strip()
    try:
        keys = list(parse_code(code))
    except FormatError as err:
        raise FormatError(f"{option}: {err}") from None
    if len(keys) != 1 or any(ch in code for ch in "+:") or code[-1:].upper() in "ABCDE":
        raise FormatError(f"{option}: expected one AU like AU12, 12, L12 or AU12R, got {text!r}")
    return keys[0]


def parse_settings(items: list[str]) -> dict[str, float]:
    """``["AU12=D", "L6=0.3,AU26=0"] -> {"AU12": 0.75, "AU6L": 0.3, "AU26": 0.0}``."""
    from facer.errors import FormatError
    from facer.facs import LetterTable

    letters = LetterTable()
    out: dict[str, float] = {}
    for item in items:
        for part in item.split(","):
            if not part.strip():
                continue
            au, eq, level = part.partition("=")
            if not eq:
                raise FormatError(f"--set: expected AU=LEVEL like AU12=D, got {part.strip()!r}")
            key = _au_of(au, "--set")
            level = level.strip()
            if len(level) == 1 and level.upper() in LetterTable.LETTERS:
                out[key] = letters[level]
                continue
            try:
                value = float(level)
            except ValueError:
                raise FormatError(f"--set {au.strip()}: expected a letter A-E or a value 0..1, "
                                  f"got {level!r} (letters: {letters.describe()})") from None
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise FormatError(f"--set {au.strip()}: expected a value in 0..1, got {level}")
            out[key] = value
    return out


def _variants(items: list[str]) -> dict[str, dict[str, float]]:
    from facer.errors import FormatError
    from facer.facs import parse_code

    out = {}
    for item in items:
        name, eq, code = item.partition("=")
        if not eq or not name.strip():
            raise FormatError(f"--variant: expected NAME=CODE like open=6C+12D+25, got {item!r}")
        try:
            out[name.strip()] = parse_code(code)
        except FormatError as err:
            raise FormatError(f"--variant {name.strip()}: {err}") from None
    return out


def _code(text: str, option: str = "--aus") -> dict[str, float]:
    from facer.errors import FormatError
    from facer.facs import parse_code

    try:
        return parse_code(text)
    except FormatError as err:
        raise FormatError(f"{option}: {err}") from None


def _preset(**fields):
    """A Preset, its own checks turned into FacerErrors (they raise ValueError/TypeError)."""
    from facer.emotion import Preset
    from facer.errors import FacerError, FormatError

    try:
        return Preset(**fields)
    except FacerError:
        raise
    except (ValueError, TypeError) as err:
        raise FormatError(str(err)) from None


def _folder(args, write: bool = False) -> Path:
    from facer.io.presets import default_folder, writable_folder

    if write:
        return writable_folder(args.dir)
    return Path(args.dir).expanduser() if args.dir else default_folder()


# ------------------------------------------------------------------------------------------
# actions
# ------------------------------------------------------------------------------------------

def run_new(args: argparse.Namespace) -> int:
    from facer.io.presets import save_preset

    preset = _preset(name=args.name, at=parse_point(args.at), aus=_code(args.aus),
                     source=args.source, variants=_variants(args.variant),
                     description=args.description)
    path = save_preset(preset, _folder(args, write=True))
    print(f"wrote {path}: {preset.name} at {_fmt_at(preset.at)}: {preset.code}")
    return 0


def _fmt_at(at) -> str:
    return f"({at[0]:+.2f}, {at[1]:+.2f})"


def run_list(args: argparse.Namespace) -> int:
    from facer.io.presets import check_folder

    folder = _folder(args)
    presets, errors = check_folder(folder)
    for err in errors:
        print(f"facer preset list: warning: {err}", file=sys.stderr)
    if not presets:
        print(f"no presets in {folder}")
        return 2 if errors else 0
    width = max(len(n) for n in presets)
    print(f"{len(presets)} presets in {folder}")
    print(f"{'name':<{width}}  {'valence':>7} {'arousal':>7}  code")
    def around(p):  # neutral first, then counter-clockwise from sad
        return math.hypot(*p.at) > 0, math.atan2(p.at[1], p.at[0]), p.name

    for p in sorted(presets.values(), key=around):
        extra = f"   variants: {', '.join(p.variants)}" if p.variants else ""
        print(f"{p.name:<{width}}  {p.at[0]:>+7.2f} {p.at[1]:>+7.2f}  {p.code}{extra}")
    return 2 if errors else 0


def run_show(args: argparse.Namespace) -> int:
    from facer.facs import AU_CATALOGUE, LetterTable, format_code, split_key
    from facer.io.presets import find_preset

    p = find_preset(args.name, _folder(args))
    letters = LetterTable()
    print(f"name         {p.name}")
    print(f"file         {p.path}")
    print(f"at           valence {p.at[0]:+.2f}, arousal {p.at[1]:+.2f}")
    print(f"aus          {p.code}")

    def rows(aus):
        for key, value in sorted(aus.items(), key=lambda kv: split_key(kv[0])):
            number, side = split_key(key)
            au = AU_CATALOGUE[number]
            where = {"": "", "L": " (left)", "R": " (right)"}[side]
            print(f"  {key:<7} {value:5.2f} ~{letters.nearest(value)}  {au.name}{where}"
                  + (f"; {au.muscles}" if au.muscles else ""))

    rows(p.aus)
    for name, aus in p.variants.items():
        print(f"variant      {name}: {format_code(aus)}")
    if p.description:
        print(textwrap.fill(p.description, 96, initial_indent="description  ",
                            subsequent_indent=" " * 13))
    if p.source:
        print(textwrap.fill(p.source, 96, initial_indent="source       ",
                            subsequent_indent=" " * 13))
    return 0


def run_validate(args: argparse.Namespace) -> int:
    from facer.io.presets import check_against, check_file, check_folder, preset_files

    errors = []
    checked = 0
    if args.files:
        for name in args.files:
            path = Path(name)
            preset, errs = check_file(path)
            errors += errs
            if preset is not None:
                checked += 1
                others = []
                for sibling in preset_files(path.parent):
                    if sibling.resolve() != path.resolve():
                        other, _ = check_file(sibling)
                        if other is not None:
                            others.append(other)
                errors += check_against(preset, others)
        where = ", ".join(args.files)
    else:
        folder = _folder(args)
        presets, errors = check_folder(folder)
        checked = len(presets)
        where = str(folder)
    for err in errors:
        print(err, file=sys.stderr)
    if errors:
        print(f"facer preset validate: {len(errors)} problem(s) in {where}", file=sys.stderr)
        return 2
    print(f"ok: {checked} preset(s) in {where}")
    return 0


def run_edit(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from facer.facs import split_key
    from facer.io.presets import find_preset, save_preset

    folder = _folder(args, write=True)
    p = find_preset(args.name, folder)
    aus = dict(p.aus) if args.aus is None else _code(args.aus)
    for key in [_au_of(k, "--unset") for k in args.unset]:
        number = split_key(key)[0]
        aus = {k: v for k, v in aus.items() if split_key(k)[0] != number}
    for key, value in parse_settings(args.set).items():
        number = split_key(key)[0]
        aus = {k: v for k, v in aus.items() if split_key(k)[0] != number}
        if value > 0.0:
            aus[key] = value
    variants = dict(p.variants)
    for name in args.drop_variant:
        if name not in variants:
            from facer.errors import UnknownNameError

            raise UnknownNameError("variant", [name], variants, f"preset {p.name!r}")
        del variants[name]
    variants.update(_variants(args.variant))
    fields = dict(aus=aus, variants=variants)
    if args.at is not None:
        fields["at"] = parse_point(args.at)
    if args.source is not None:
        fields["source"] = args.source
    if args.description is not None:
        fields["description"] = args.description
    try:
        edited = replace(p, **fields)
    except (ValueError, TypeError) as err:
        from facer.errors import FormatError

        raise FormatError(str(err)) from None
    target = save_preset(edited, folder, replace=True, path=p.path)
    print(f"wrote {target}: {edited.name} at {_fmt_at(edited.at)}: {edited.code}")
    return 0
