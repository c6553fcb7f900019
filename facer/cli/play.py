"""``facer play``: play a clip on a face, offscreen, into a video or a folder of PNG frames."""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

from facer.cli.render import add_view_options

__all__ = ["register", "run"]

# frames per character.evaluate. The rig runs in its own thread ahead of the renderer
# (render_clip), so its cost overlaps the drawing; on the built-in face batches of 4-32 frames
# cost the same CPU per frame as one (3.5-4.5 ms, bench/render.py), and one frame a chunk keeps
# what is evaluated ahead (PREFETCH_CHUNKS) small.
CHUNK_FRAMES = 1


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "play",
        help="play a clip on a face into a video (.mp4, .webm, .gif) or PNG frames",
        description=textwrap.dedent("""\
            Play CLIP (a clip .toml, or any clip format facer reads) on a face and write the
            frames, offscreen, to a video: .mp4 (H.264), .webm (VP9), .gif, or a folder of
            PNG frames (a path ending in '/'). Prints the path written.

            Frames stream to the encoder as they are rendered, so memory stays flat however
            long the clip. The video is written to a temporary file and renamed at the end:
            a failed or interrupted render leaves any previous file untouched. The same
            input gives the same bytes. mp4 and webm sizes are rounded to multiples of 16
            (the codecs' macro blocks); a note says so when that changes the size.

            CLIP may also be a .glb/.gltf: its stored animation (--animation NAME or INDEX,
            default the first; `facer info FILE` lists them) plays on the file's own face at
            the rate of its keys (--fps overrides), morph weights and joint rotations together.

            Examples:
              facer play clips/emotion_tour.toml -o out/emotion_tour.mp4
              facer play facecap.glb --animation 0 -o facecap.mp4
              facer play clips/blink.toml -o blink.gif --size 320x240 --fps 15
              facer play clip.toml -o frames/ --camera three-quarter"""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("clip", metavar="CLIP", help="the clip to play (or a .glb/.gltf with "
                   "stored animations)")
    p.add_argument("--animation", metavar="NAME|INDEX",
                   help="which stored animation of a .glb/.gltf CLIP (default: the first)")
    p.add_argument("-o", "--output", metavar="OUT",
                   help="video file or folder/ (default: CLIP's name with .mp4, here)")
    p.add_argument("--face", metavar="FILE",
                   help="a face file (.glb/.gltf, .skin, OBJ set); default: the built-in face")
    p.add_argument("--fps", type=float, metavar="N", help="frame rate (default: the clip's)")
    p.add_argument("--quality", type=float, default=7.0, metavar="1..10",
                   help="encoder quality, 10 best (default: 7; ignored for PNG frames)")
    p.add_argument("--no-pose", action="store_true",
                   help="captures: leave the head pose out (OpenFace pose_R*, Py-Feat "
                   "Pitch/Yaw/Roll)")
    p.add_argument("--no-gaze", action="store_true",
                   help="captures: leave the gaze out (OpenFace gaze_angle_x/y)")
    p.add_argument("--head-translation", action="store_true",
                   help="captures: move the root joint by the head position (OpenFace pose_T*)")
    p.add_argument("--neutral", metavar="OBJ", help="the neutral of an OBJ set --face folder")
    add_view_options(p, default_aa="none")
    p.set_defaults(func=run)


def _capture_options(args: argparse.Namespace) -> dict:
    """The capture options the command line asks for (none: the readers' defaults)."""
    from facer.errors import FormatError
    from facer.io.clips import clip_kind

    options = {k: v for k, v, given in (("pose", False, args.no_pose),
                                        ("gaze", False, args.no_gaze),
                                        ("translation", True, args.head_translation)) if given}
    if options and clip_kind(args.clip) != "capture":
        raise FormatError("--no-pose, --no-gaze and --head-translation apply to captures "
                          "(OpenFace, Py-Feat CSV); got another kind of clip", args.clip)
    return options


def run(args: argparse.Namespace) -> int:
    from facer.io.clips import load_clip
    from facer.io.faces import load_face, with_au_map
    from facer.io.text import read_bytes
    from facer.player import Player
    from facer.progress import Progress
    from facer.errors import FormatError
    from facer.io.atomic import check_target
    from facer.render.options import check_render_memory, parse_camera, parse_size
    from facer.render.scene import Scene
    from facer.render.video import check_quality, render_clip, video_format, video_size
    from facer.renderdofs import with_render_dofs

    out = Path(args.output) if args.output else Path(Path(args.clip).stem + ".mp4")
    if args.output and args.output.endswith(("/", "\\")):
        out_text = args.output
    else:
        out_text = str(out)
    if (args.output and not out_text.endswith(("/", "\\")) and not out.suffix
            and not out.is_dir()):
        raise FormatError("expected a video file ending in .mp4, .webm or .gif, or a folder "
                          "of PNG frames ending in '/', got no suffix", out_text)
    fmt = video_format(out_text)
    if fmt == "png":
        check_target(out / "frame_000000.png", "frames")
    else:
        check_target(out, "video")
    requested = parse_size(args.size)
    check_render_memory(requested, args.aa)
    size = video_size(requested, fmt)
    parse_camera(args.camera)
    check_quality(args.quality)
    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=sys.stderr))
    if size != requested:
        say(f"facer play: size {requested[0]}x{requested[1]} rounded to {size[0]}x{size[1]} "
            f"({fmt} needs multiples of 16)")
    if not Path(args.clip).is_file():  # say so before the face takes seconds to build
        read_bytes(args.clip, "clip")
    if Path(args.clip).suffix.lower() in (".glb", ".gltf"):
        face, clip, fps = stored_clip(args, say)
    else:
        if args.animation is not None:
            from facer.errors import FacerError

            raise FacerError(f"--animation picks a stored animation of a .glb/.gltf; "
                             f"{args.clip} is a clip file")
        say(f"facer play: loading {args.face or 'the built-in face'} ...")
        face = with_au_map(load_face(args.face, neutral=args.neutral, identity=args.identity),
                           args.au_map)
        face = with_render_dofs(face)  # clips may key the lights, skin tint and camera
        clip = load_clip(args.clip, face, **_capture_options(args))
        fps = args.fps
    player = Player(face, clip, fps=fps)
    with Scene(face, camera=args.camera, size=size, aa=args.aa) as scene:
        with Progress(len(player), "facer play", quiet=args.quiet) as bar:
            written = render_clip(scene, player.chunks(CHUNK_FRAMES), out_text, player.fps,
                                  quality=args.quality, progress=bar)
    say(f"facer play: {len(player)} frames at {player.fps:g} fps, {size[0]}x{size[1]}")
    print(written)
    return 0


def stored_clip(args, say):
    """(face, clip, fps) for ``facer play FILE.glb``: the file's animation chosen by
    ``--animation`` on the file's face (or ``--face``), at its key rate unless ``--fps``."""
    import numpy as np

    from facer.errors import FacerError, UnknownNameError
    from facer.io.faces import key_rate, load_face, load_face_file, with_au_map

    say(f"facer play: loading {args.clip} ...")
    face, animations, _ = load_face_file(args.clip, args.au_map)
    if args.face:
        face = with_au_map(load_face(args.face), args.au_map)
    if not animations:
        raise FacerError(f"{args.clip}: the file stores no animation facer plays (facer info "
                         "says what it holds)")
    names = [a.name for a in animations]
    pick = args.animation
    if pick is None:
        anim = animations[0]
    elif pick in names:
        anim = animations[names.index(pick)]
    elif pick.isascii() and pick.isdigit() and int(pick) < len(animations):
        anim = animations[int(pick)]
    else:
        raise UnknownNameError("animation", [pick], [f"{i}: {n}" for i, n in enumerate(names)],
                               str(args.clip))
    if not anim.channels:
        raise FacerError(f"{args.clip}: animation {anim.name!r} has no channel facer plays: "
                         + "; ".join(anim.unused))
    fps = args.fps or key_rate(anim)
    for note in anim.unused:
        say(f"facer play: not played: {note}")
    # joint axes the face has no DOF for (a hinge's other axes) hold 0 in a file facer wrote
    keep = {}
    for name, channel in anim.channels.items():
        if name in face.dofs:
            keep[name] = channel
        elif np.abs(channel.values).max(initial=0.0) > 1e-6:
            say(f"facer play: not played: channel {name!r}: the face has no DOF of that name")
    from facer.io.gltf import WeightsAnimation

    anim = WeightsAnimation(anim.name, keep, anim.interpolation, anim.unused)
    return face, anim.to_clip(fps), fps
