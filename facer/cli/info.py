"""``facer info [FILE]``: what a face file holds (vertices, targets, AUs covered, joints,
animations), or the channels of a CSE169 ``.anim``."""

from __future__ import annotations

import argparse
import json
import sys
import textwrap

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "info",
        help="describe a face file (glTF, OBJ set, CSE169 skin) or a CSE169 .anim",
        description=textwrap.dedent("""\
            Describe what facer finds in FILE: vertices, triangles and mesh parts, morph
            targets, the FACS action units the face can play (through its AU map; ARKit-named
            targets get one from presets/au/arkit52.toml), joints, and stored animations.

            FILE may be a .glb/.gltf, a .skin (its .skel and .morph files are found beside
            it), an OBJ blendshape set folder (or its neutral .obj), or a CSE169 .anim.
            Without FILE, the built-in face is described."""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", nargs="?", metavar="FILE", help="face file or folder (default: the "
                   "built-in face)")
    p.add_argument("--json", action="store_true", help="print the description as JSON")
    p.add_argument("--neutral", metavar="OBJ", help="the neutral of an OBJ set folder, when "
                   "its name does not say so")
    from facer.cli.identity import add_identity_option

    add_identity_option(p)
    p.add_argument("--all", action="store_true",
                   help="list every target and joint (default: the first 24 of each)")
    p.set_defaults(func=run)


def _names(names, limit: int | None) -> str:
    if not names:
        return "none"
    shown = list(names) if limit is None else list(names)[:limit]
    text = ", ".join(shown)
    if len(shown) < len(names):
        text += f", ... ({len(names) - len(shown)} more; --all lists them)"
    return text


def _wrap(label: str, text: str) -> str:
    return textwrap.fill(text, width=100, initial_indent=f"{label:<12}",
                         subsequent_indent=" " * 12, break_on_hyphens=False)


def run(args: argparse.Namespace) -> int:
    if args.file is not None and str(args.file).lower().endswith(".anim"):
        return _anim(args)
    from facer.io.faces import describe_face, load_face_file

    if args.file is None:
        print("facer info: building the built-in face ...", file=sys.stderr)
    face, animations, unused = load_face_file(args.file, neutral=args.neutral,
                                              identity=args.identity)
    info = describe_face(face, animations, unused)
    info["file"] = args.file or "(built-in face)"
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    limit = None if args.all else 24
    parts = ", ".join(f"{k} {v}" for k, v in info["parts"].items())
    lines = [
        _wrap("file", str(info["file"])),
        _wrap("name", info["name"]),
        _wrap("vertices", f"{info['vertices']}"),
        _wrap("triangles", f"{info['triangles']} ({parts})"),
        _wrap("targets", f"{len(info['targets'])}: {_names(info['targets'], limit)}"),
        *([_wrap("identities", f"{len(info['identity_shapes'])}: "
                 f"{_names(info['identity_shapes'], limit)}")]
          if info.get("identity_shapes") else []),
        _wrap("DOFs", f"{info['dofs']}"),
        _wrap("joints", f"{len(info['joints'])}: {_names(info['joints'], limit)}"),
    ]
    if "identity" in info:
        lines.append(_wrap("identity", f"{info['identity']['name']}: " + (", ".join(
            f"{k}={v:.3g}" for k, v in info["identity"]["changed"].items()) or "default")))
    n_aus = len({k.rstrip('LR') for k in info["aus"]})
    if face.au_map is None:
        lines.append(_wrap("AUs", "none (no AU map: targets are not ARKit-named and the face "
                                  "carries no map; --au-map FILE gives one)"))
    else:
        lines.append(_wrap("AUs", f"{n_aus} covered: {' '.join(info['aus'])}"))
        lines.append(_wrap("AUs missing", " ".join(info["aus_missing"]) or "none"))
    anims = info["animations"]
    if anims:
        lines.append(_wrap("animations", "; ".join(
            f"{k}: {a['name']} ({a['duration']:g} s, {a['channels']} channels, keys at "
            f"{a['key_rate']:g} fps)" for k, a in enumerate(anims))))
    else:
        lines.append(_wrap("animations", "none"))
    (x0, y0, z0), (x1, y1, z1) = info["bounds_cm"]
    lines.append(_wrap("bounds", f"{x1 - x0:.3g} x {y1 - y0:.3g} x {z1 - z0:.3g} cm (x {x0:.3g}"
                                 f"..{x1:.3g}, y {y0:.3g}..{y1:.3g}, z {z0:.3g}..{z1:.3g})"))
    if info["unused"]:
        lines.append(_wrap("not used", f"{len(info['unused'])}:"))
        lines.extend(textwrap.fill(u, width=100, initial_indent=" " * 12 + "- ",
                                   subsequent_indent=" " * 14) for u in info["unused"])
    print("\n".join(lines))
    return 0


def _anim(args: argparse.Namespace) -> int:
    from facer.io.cse169 import read_anim

    data = read_anim(args.file)
    keys = [len(c.keys) for c in data.channels]
    joints = (len(data.channels) - 3) / 3
    info = {
        "file": args.file,
        "range": data.range,
        "channels": len(data.channels),
        "joints": joints if joints == int(joints) else None,
        "keys": sum(keys),
        "extrapolation": sorted({m for c in data.channels for m in c.extrapolate}),
    }
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    j = info["joints"]
    print("\n".join([
        _wrap("file", str(args.file)),
        _wrap("range", f"{data.range[0]:g} .. {data.range[1]:g} s"),
        _wrap("channels", f"{len(data.channels)}"
              + (f" (root translation + {int(j)} joints x 3 rotations)" if j is not None
                 else " (not 3 + 3 x joints)")),
        _wrap("keys", f"{sum(keys)} (per channel {min(keys, default=0)}..{max(keys, default=0)})"),
        _wrap("extrapolate", ", ".join(info["extrapolation"]) or "none"),
    ]))
    return 0
