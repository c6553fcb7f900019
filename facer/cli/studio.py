"""``facer studio``: the browser studio (AU sliders, FACS code, emotion plane, presets, clips)."""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "studio",
        help="author presets and scrub clips in the browser, the face rendered live",
        description=textwrap.dedent("""\
            Serve the studio, a local web page with the face rendered live by facer's own
            scene: AU sliders grouped by region (with left/right splits), the FACS code of the
            face (editable), the emotion plane (click or drag a point), presets (load, save
            into the preset folder, validated like `facer preset new`), clips (open, scrub,
            play, render to video). Prints the page's URL and opens it in the browser unless
            --no-browser. Ctrl-C stops the server.

            Needs the studio extra: pip install 'facer[studio]'.

            Examples:
              facer studio
              facer studio --face face.glb --presets ~/my-presets --port 8765 --no-browser"""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--face", metavar="FILE",
                   help="a face file (.glb/.gltf, .skin, OBJ set); default: the built-in face")
    p.add_argument("--presets", metavar="DIR",
                   help="preset folder to read and save (default: $FACER_PRESETS, else "
                        "presets/emotions of the source checkout)")
    p.add_argument("--port", type=int, default=8080, metavar="N",
                   help="port to serve on (default: 8080)")
    p.add_argument("--host", default="127.0.0.1", metavar="ADDR",
                   help="address to serve on (default: 127.0.0.1, this machine only)")
    p.add_argument("--size", default="640x480", metavar="WxH",
                   help="size of the face's picture (default: 640x480)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    from facer.cli.identity import add_identity_option

    add_identity_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from facer.errors import FacerError
    from facer.studio import require

    require()
    if not 0 <= args.port <= 65535:
        raise FacerError(f"--port: expected 0..65535, got {args.port}")
    from facer.io.faces import face_animations, load_face
    from facer.io.presets import check_folder
    from facer.render.options import parse_size
    from facer.studio.app import Studio, busy_port, port_free

    size = parse_size(args.size)
    if args.port and not port_free(args.host, args.port):  # before the face takes seconds
        raise busy_port(args.host, args.port)
    folder = Path(args.presets).expanduser() if args.presets else None
    presets, problems = check_folder(folder)
    for err in problems:
        print(f"facer studio: warning: {err}", file=sys.stderr)
    print(f"facer studio: loading {args.face or 'the built-in face'} ...", file=sys.stderr)
    face = load_face(args.face, identity=args.identity)
    studio = Studio(face, folder, presets, face_animations(args.face), size=size,
                    warnings=problems)

    def ready(url: str) -> None:
        print(f"facer studio: serving {url} (Ctrl-C to stop)", flush=True)

    studio.serve(args.host, args.port, open_browser=not args.no_browser, on_ready=ready)
    print("facer studio: stopped", file=sys.stderr)
    return 0
