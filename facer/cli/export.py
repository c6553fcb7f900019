"""``facer export``: a face and its clips to glTF 2.0 (.glb, or .gltf with its .bin)."""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "export",
        help="write a face and clips to glTF 2.0 (.glb / .gltf) for Blender, three.js, Unity",
        description=textwrap.dedent("""\
            Write a face (the built-in one, or --face FILE) and CLIPs to a glTF 2.0 file:
            OUT.glb (one binary file) or OUT.gltf (JSON with OUT.bin beside it).

            What a glTF consumer plays is what facer evaluates: the mesh in metres (glTF's
            unit), one material per part in the colours facer renders, the skeleton as nodes
            with a skin, every in-between and corrective shape as a target of its own, and
            one animation per clip (named after it) sampled at the clip's fps (or --fps) with
            the effective weights of every target and the joints' rotations on one time base.
            The rig (DOFs, groups, expressions, AU map, landmarks, per-vertex channels) rides
            in the file's extras, so `facer render --face OUT.glb --preset happiness` works.
            Written atomically; prints the path.

            Examples:
              facer export clips/speech.toml clips/head_turn.toml -o face.glb
              facer export --face head.glb clips/smile.toml -o head_smile.gltf --fps 60"""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("clips", nargs="*", metavar="CLIP", help="clips to export as animations")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="the file to write: .glb or .gltf")
    p.add_argument("--face", metavar="FILE",
                   help="a face file (.glb/.gltf, .skin, OBJ set); default: the built-in face")
    p.add_argument("--fps", type=float, metavar="N",
                   help="sampling rate of the animations (default: each clip's fps)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages on stderr")
    from facer.cli.identity import add_identity_option
    from facer.cli.render import add_au_map_option

    add_au_map_option(p)
    add_identity_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from facer.errors import FacerError
    from facer.io.clips import load_clip
    from facer.io.faces import load_face, with_au_map
    from facer.io.gltf.animation import clip_times
    from facer.io.gltf.write import write_glb
    from facer.io.text import read_bytes
    from facer.progress import Progress

    out = Path(args.output)
    if out.suffix.lower() not in (".glb", ".gltf"):
        raise FacerError(f"-o {args.output}: expected a name ending in .glb or .gltf")
    if args.fps is not None and not 0 < args.fps <= 1000:
        raise FacerError(f"--fps: expected a rate in (0, 1000], got {args.fps:g}")
    for c in args.clips:  # say so before the face takes seconds to build
        if not Path(c).is_file():
            read_bytes(c, "clip")
    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=sys.stderr))
    say(f"facer export: loading {args.face or 'the built-in face'} ...")
    face = with_au_map(load_face(args.face, identity=args.identity), args.au_map)
    clips = [load_clip(c, face) for c in args.clips]
    total = sum(len(clip_times(c, args.fps)) for c in clips)
    with Progress(total, "facer export", quiet=args.quiet) as bar:
        done = [0]

        def progress(n: int) -> None:
            bar.update(n - done[0])
            done[0] = n

        summary = write_glb(out, face, clips, fps=args.fps, progress=progress)
    for a in summary["animations"]:
        say(f"facer export: animation {a['name']!r}: {a['frames']} frames, {a['channels']} "
            "channels")
    if summary["skipped_targets"]:
        say(f"facer export: {len(summary['skipped_targets'])} shapes move nothing and are not "
            f"written: {', '.join(summary['skipped_targets'])}")
    say(f"facer export: {len(summary['targets'])} targets, {summary['bytes'] / 1e6:.2f} MB")
    print(out)
    return 0
