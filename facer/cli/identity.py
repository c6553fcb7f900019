"""``facer identity new|show|list`` (who the built-in face is) and ``facer identities`` (a
labelled contact sheet of identities); ``add_identity_option`` gives a command ``--identity``."""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

__all__ = ["register", "add_identity_option", "IDENTITY_HELP", "summary"]

IDENTITY_HELP = ("who the built-in face is: a NAME (presets/identities), FILE.toml, "
                 "random:SEED or key=value,... over the default (facer identity list)")


def add_identity_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--identity", metavar="SPEC", help=IDENTITY_HELP)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "identity",
        help="identities of the built-in face: new, show, list",
        description=textwrap.dedent("""\
            An identity says who the built-in face is: sex, age, adiposity, head size,
            regional shape (brow ridge ... ears, a mild asymmetry) and appearance (skin
            melanin and haemoglobin, iris, hair). Every parameter is continuous, with a
            range and a default; the default identity is the built-in face. Use one with
            --identity on render, play, plane, gallery and identities:

              --identity NAME           presets/identities/NAME.toml (see: facer identity list)
              --identity FILE.toml      an identity file
              --identity random:SEED    a plausible person (same seed, same person)
              --identity key=value,...  parameters over the default, e.g. sex=0.8,age=60"""),
        epilog=textwrap.dedent("""\
            examples:
              facer identity list
              facer identity show random:7
              facer identity new aunt --set sex=0.9,age=58,melanin=0.45 --description "..."
              facer identity new twin --from random:7 --set age=70 -o twin.toml"""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="identity_command", metavar="ACTION")
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])

    new = sub.add_parser("new", help="write a new identity file",
                         description="Write NAME.toml (validated, atomically) into the "
                         "identity folder (--dir, default: $FACER_IDENTITIES, else "
                         "presets/identities of the checkout) or to -o FILE.")
    new.add_argument("name", metavar="NAME", help="letters, digits, '_' or '-'")
    new.add_argument("--from", dest="base", metavar="SPEC",
                     help="start from this identity (default: the default identity)")
    new.add_argument("--set", action="append", default=[], metavar="KEY=VALUE,...",
                     help="parameters to set (repeatable)")
    new.add_argument("--description", default="", metavar="TEXT")
    new.add_argument("--dir", metavar="DIR", help="identity folder to write into")
    new.add_argument("-o", "--output", metavar="FILE", help="the file to write instead")
    new.add_argument("--force", action="store_true", help="replace an existing file")
    new.set_defaults(func=run_new)

    show = sub.add_parser("show", help="show an identity in full",
                          description="Every parameter of an identity (a NAME, FILE.toml, "
                          "random:SEED or key=value,...): value, range, default, meaning; and "
                          "the colours it gives.")
    show.add_argument("spec", metavar="SPEC")
    show.set_defaults(func=run_show)

    ls = sub.add_parser("list", help="list the named identities (and the parameters)",
                        description="The named identities with their descriptions; "
                        "--params lists every parameter with its range and meaning.")
    ls.add_argument("--params", action="store_true", help="list the parameters instead")
    ls.set_defaults(func=run_list)

    sheet = subparsers.add_parser(
        "identities",
        help="a labelled contact sheet of identities of the built-in face",
        description=textwrap.dedent("""\
            Render identities of the built-in face side by side, each labelled with its
            name and its sex, age and skin: random ones (--count, --seed: random:SEED,
            random:SEED+1, ...), the shipped ones (--shipped) or the ones given by
            --identity SPEC (repeatable), neutral or with an emotion
            preset (--preset NAME), front view above a three-quarter view."""),
        epilog=textwrap.dedent("""\
            examples:
              facer identities -o people.png
              facer identities --count 12 --seed 100 --preset happiness -o happy.png
              facer identities --shipped -o shipped.png"""),
        formatter_class=argparse.RawDescriptionHelpFormatter)
    sheet.add_argument("-o", "--output", default="identities.png", metavar="PNG")
    sheet.add_argument("--count", type=int, default=8, metavar="N",
                       help="random identities to show (default: 8)")
    sheet.add_argument("--seed", type=int, default=0, metavar="S",
                       help="the first seed (default: 0)")
    sheet.add_argument("--shipped", action="store_true", help="show the named identities")
    sheet.add_argument("--identity", action="append", default=[], metavar="SPEC",
                       help="show this identity (repeatable; instead of random ones)")
    sheet.add_argument("--preset", metavar="NAME[:VARIANT]",
                       help="an emotion preset every face shows")
    sheet.add_argument("--resolution", type=int, metavar="N",
                       help="skin vertices of the built-in face (default: its default)")
    sheet.add_argument("--size", default="240x300", metavar="WxH",
                       help="size of one tile (default: 240x300)")
    sheet.add_argument("--columns", type=int, default=0, metavar="C",
                       help="faces per row (default: all in one row up to 8)")
    sheet.add_argument("-q", "--quiet", action="store_true")
    sheet.set_defaults(func=run_sheet)


def _pairs(items: list[str]) -> dict[str, float]:
    from facer.identity.params import _parse_pairs

    out: dict[str, float] = {}
    for item in items:
        out.update(_parse_pairs(item))
    return out


def _toml(identity, description: str) -> str:
    from facer.identity.params import PARAMS

    lines = []
    if description:
        lines.append(f"description = {_quote(description)}")
    lines.append("")
    lines.append("[identity]")
    changed = identity.changed()
    for p in PARAMS:
        if p.name in changed:
            lines.append(f"{p.name} = {changed[p.name]:.6g}")
    return "\n".join(lines).lstrip("\n") + "\n"


def _quote(text: str) -> str:
    import json

    return json.dumps(text, ensure_ascii=False)


def run_new(args: argparse.Namespace) -> int:
    import re

    from facer.errors import FacerError
    from facer.identity.params import Identity, identity_dirs, load_identity_file, parse_spec
    from facer.io.atomic import atomic_write_text

    if not re.fullmatch(r"[A-Za-z0-9_-]+", args.name):
        raise FacerError(f"identity name: expected letters, digits, '_' or '-', got "
                         f"{args.name!r}")
    base = parse_spec(args.base)
    values = {**base.values, **_pairs(args.set)}
    identity = Identity(values, args.name)
    if args.output:
        path = Path(args.output)
    else:
        folder = Path(args.dir) if args.dir else identity_dirs()[0]  # $FACER_IDENTITIES first
        path = folder / f"{args.name}.toml"
    if path.exists() and not args.force:
        raise FacerError(f"{path}: exists already (--force replaces it)")
    text = _toml(identity, args.description)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, text)
    load_identity_file(path)  # what was written reads back
    print(path)
    return 0


def summary(identity) -> str:
    """``"feminine, 62, skin 0.45"``: the label of a contact sheet tile."""
    v = identity.values
    sex = v["sex"]
    who = "feminine" if sex > 0.25 else "masculine" if sex < -0.25 else "androgynous"
    return f"{who}, {v['age']:.0f} y, melanin {v['melanin']:.2f}"


def run_show(args: argparse.Namespace) -> int:
    from facer.identity.appearance import colours_for
    from facer.identity.params import PARAMS, parse_spec

    identity = parse_spec(args.spec)
    print(f"identity {identity.name}: {summary(identity)}")
    width = max(len(p.name) for p in PARAMS)
    for p in PARAMS:
        v = identity.values[p.name]
        mark = "*" if v != p.default else " "
        print(f" {mark}{p.name:<{width}}  {v:8.4g}   {p.lo:g}..{p.hi:g} (default {p.default:g})"
              f"  {p.meaning}")
    colours = colours_for(identity)
    print("colours (sRGB): " + ", ".join(
        f"{k} #{''.join(f'{round(c * 255):02x}' for c in rgb)}" for k, rgb in colours.items()))
    print(f"spec: {identity.spec() or 'default'}")
    return 0


def run_list(args: argparse.Namespace) -> int:
    from facer.identity.params import PARAMS, load_identity_file, shipped_identities

    if args.params:
        width = max(len(p.name) for p in PARAMS)
        for p in PARAMS:
            print(f"{p.name:<{width}}  {p.lo:g}..{p.hi:g}  default {p.default:g}  [{p.group}]  "
                  f"{p.meaning}")
        return 0
    shipped = shipped_identities()
    width = max((len(n) for n in shipped), default=4)
    for name, path in shipped.items():
        identity, desc = load_identity_file(path)
        print(f"{name:<{width}}  {summary(identity):<34}  {desc}")
    return 0


def run_sheet(args: argparse.Namespace) -> int:
    from facer.cli.gallery import _label, _save, _sheet, _Tiler
    from facer.errors import FacerError, UnknownNameError
    from facer.face import builtin_face
    from facer.identity.params import load_identity_file, parse_spec, shipped_identities
    from facer.progress import Progress
    from facer.render import parse_size

    size = parse_size(args.size)
    if args.shipped or args.identity:
        specs = [(name, load_identity_file(path)[0]) for name, path in
                 shipped_identities().items()] if args.shipped else []
        specs += [(spec, parse_spec(spec)) for spec in args.identity]
    else:
        if not 1 <= args.count <= 64:
            raise FacerError(f"--count: expected 1..64, got {args.count}")
        if args.seed < 0:
            raise FacerError(f"--seed: expected a non-negative integer, got {args.seed}")
        specs = [(f"random:{s}", parse_spec(f"random:{s}"))
                 for s in range(args.seed, args.seed + args.count)]
    preset = None
    if args.preset:
        from facer.emotion import load_presets

        name, _, variant = args.preset.partition(":")
        presets = load_presets()
        if name not in presets:
            raise UnknownNameError("preset", [name], sorted(presets), "--preset")
        preset = (presets[name], variant or None)
    fronts, sides = [], []
    with Progress(len(specs), "identities", quiet=args.quiet, unit="faces") as bar:
        for label, identity in specs:
            face = builtin_face(args.resolution, identity=identity)
            pose = None
            if preset is not None:
                from facer.emotion import preset_values

                pose = preset_values(preset[0], face, preset[1])[None]
            tiler = _Tiler(face, size, ("front", "three-quarter"), head=True)
            try:
                front, tq = tiler.tiles(face.evaluate(pose))
            finally:
                tiler.close()
            fronts.append(_label(front, label, summary(identity)))
            sides.append(tq)
            bar.update(1)
    cols = args.columns or min(len(fronts), 8)
    rows = []
    for i in range(0, len(fronts), cols):
        rows += [fronts[i:i + cols], sides[i:i + cols]]
    out = Path(args.output)
    _save(_sheet(rows), out)
    if not args.quiet:
        print(f"facer identities: {len(fronts)} faces", file=sys.stderr)
    print(out)
    return 0
