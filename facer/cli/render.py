"""``facer render``: one picture of a face, for a pose, a preset, a FACS code or a plane point."""

from __future__ import annotations

import argparse
import sys
import textwrap
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

__all__ = ["register", "run", "parse_pose", "pose_values", "add_view_options",
           "add_au_map_option"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "render",
        help="render one pose of a face to a PNG (offscreen)",
        description=textwrap.dedent("""\
            Render one expression of a face to a PNG, offscreen (no display needed).

            The expression is the face at rest, or one of
              --preset NAME[:VARIANT]   an emotion preset (presets/emotions/*.toml)
              --aus CODE                a FACS code, e.g. "1C+2C+5B+26" or "R12A+AU45:0.5"
              --at VALENCE,AROUSAL      a point of the emotion plane, each in -1..1
            and then --pose sets DOFs by name on top ("jaw.rx=0.3,blush=0.8").
            Values outside a DOF's range are clamped; unknown names are listed with the
            known ones. Blush and wrinkle channels are shaded: cheeks redden, creases appear
            where the action units act.

            Examples:
              facer render --preset happiness -o happy.png
              facer render --aus 1C+2C+5B+26 --camera three-quarter
              facer render --at 0.7,0.3 --size 800x800 -o plane.png"""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("-o", "--output", default="face.png", metavar="IMAGE",
                   help="the image to write, in the format its suffix names: .png, .jpg, "
                   ".webp, .tif (default: face.png)")
    p.add_argument("--face", metavar="FILE",
                   help="a face file (.glb/.gltf, .skin, OBJ set); default: the built-in face")
    source = p.add_mutually_exclusive_group()
    source.add_argument("--preset", metavar="NAME[:VARIANT]", help="an emotion preset")
    source.add_argument("--aus", metavar="CODE", help='a FACS code, e.g. "1C+2C+5B+26"')
    source.add_argument("--at", metavar="V,A", help="a (valence, arousal) point of the plane")
    p.add_argument("--method", metavar="METHOD",
                   help="how --at blends presets: polar (default), barycentric, gradient_band")
    p.add_argument("--pose", metavar="DOF=VALUE,...", default="",
                   help='DOF values by name, applied last, e.g. "jaw.rx=0.3,smile=1"')
    add_view_options(p, default_aa="ssaa")
    p.set_defaults(func=run)


def add_view_options(p: argparse.ArgumentParser, default_aa: str) -> None:
    """--camera, --size, --aa, --quiet: shared by ``facer render`` and ``facer play``."""
    p.add_argument("--camera", default="front", metavar="VIEW",
                   help="front, three-quarter, profile, or AZIMUTH,ELEVATION in degrees "
                   "(+azimuth toward the subject's left; default: front)")
    p.add_argument("--size", default="640x480", metavar="WxH",
                   help="image size in pixels (default: 640x480)")
    p.add_argument("--aa", default=default_aa, choices=("none", "fxaa", "ssaa"),
                   help=f"anti-aliasing: none, fxaa (a post pass, cheap) or ssaa (2x2 "
                   f"supersampling, best) (default: {default_aa})")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages on stderr")
    add_au_map_option(p)
    from facer.cli.identity import add_identity_option

    add_identity_option(p)


def add_au_map_option(p: argparse.ArgumentParser) -> None:
    """--au-map FILE: an AU map for a face that has none (or to replace its own)."""
    p.add_argument("--au-map", metavar="FILE", dest="au_map",
                   help="an AU map (TOML, like presets/au/builtin.toml) for the face, in place "
                   "of its own; a face with neither ARKit names nor a map needs one for AUs, "
                   "presets and the plane")


def parse_pose(text: str) -> dict[str, float]:
    """``"jaw.rx=0.3, smile=1"`` -> ``{"jaw.rx": 0.3, "smile": 1.0}`` (errors name the column)."""
    from facer.errors import FormatError, excerpt
    from facer.numbers import is_float_text

    out: dict[str, float] = {}
    pos = 0
    for item in text.split(","):
        col = pos + len(item) - len(item.lstrip()) + 1
        pos += len(item) + 1
        if not item.strip():
            if text.strip():
                raise FormatError(f"--pose: expected NAME=VALUE at column {col}, got nothing "
                                  f"in {excerpt(text)}")
            continue
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq or not name:
            raise FormatError(f"--pose: expected NAME=VALUE at column {col}, got "
                              f"{excerpt(item.strip())}")
        if not is_float_text(value):
            raise FormatError(f"--pose: expected a number after '{name[:60]}=' at column "
                              f"{col + len(item.strip().partition('=')[0]) + 1}, got "
                              f"{excerpt(value.strip())}")
        number = float(value)
        if name in out:
            raise FormatError(f"--pose: {excerpt(name)} is given twice")
        out[name] = number
    return out


def _parse_point(text: str):
    """``--at``: a point of the plane, each coordinate in [-1, 1] (others are refused)."""
    from facer.cli.preset import parse_point

    return parse_point(text, "--at")


def pose_values(face, args) -> np.ndarray:
    """(1, K) DOF values for the expression the arguments describe."""
    import numpy as np

    from facer.errors import UnknownNameError

    dofs = face.dofs
    if args.preset:
        from facer.emotion import load_presets, preset_values

        name, _, variant = args.preset.partition(":")
        presets = load_presets()
        if name not in presets:
            raise UnknownNameError("preset", [name], sorted(presets))
        values = preset_values(presets[name], face, variant or None)[None]
    elif args.aus:
        from facer.facs import parse_code

        if face.au_map is None:
            from facer.facs import no_au_map_error

            raise no_au_map_error(face, "--aus needs to move it")
        values = face.au_map.to_values(parse_code(args.aus), dofs)
    elif args.at:
        from facer.emotion import EmotionPlane

        plane = EmotionPlane.for_character(face, method=args.method)
        values = plane.blend(np.array([_parse_point(args.at)]))
        values = dofs.remap(values, plane.dof_names) if plane.dof_names != dofs.names \
            else values
    else:
        values = dofs.defaults[None].copy()
    values = np.array(values, dtype=np.float64).reshape(1, len(dofs))
    given = parse_pose(args.pose)
    if given:
        idx = dofs.indices(list(given), where="--pose")
        values[0, idx] = list(given.values())
    return values


def run(args: argparse.Namespace) -> int:
    from facer.io.atomic import check_target
    from facer.io.faces import load_face, with_au_map
    from facer.render.options import check_render_memory, parse_camera, parse_size
    from facer.render.scene import Scene
    from facer.render.video import image_format, write_image
    from facer.renderdofs import with_render_dofs

    size = parse_size(args.size)
    check_render_memory(size, args.aa)
    parse_camera(args.camera)  # fail before the (slower) face build
    check_target(args.output, "image")
    image_format(args.output)
    if args.at:
        _parse_point(args.at)
    if not args.quiet:
        print(f"facer render: loading {args.face or 'the built-in face'} ...", file=sys.stderr)
    face = with_au_map(load_face(args.face, identity=args.identity), args.au_map)
    face = with_render_dofs(face)  # --pose may set the lights, skin tint and camera
    frame = face.evaluate(pose_values(face, args))
    with Scene(face, camera=args.camera, size=size, aa=args.aa) as scene:
        image = scene.render(frame)
    out = write_image(args.output, image)
    print(out)
    return 0
