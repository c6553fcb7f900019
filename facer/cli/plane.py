"""``facer plane -o plane.png``: a contact sheet of faces blended on a grid over the emotion plane.

Row 0 is arousal +1 (excited), the last row arousal -1 (relaxed); column 0 is valence -1 (sad),
the last column valence +1 (happy). Cell centres sit at the grid coordinates, so a preset at
(v, a) is marked where the face at (v, a) would be drawn. Labels are drawn with Pillow onto
the composed sheet.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["register", "run", "grid_points", "compose_sheet", "render_plane"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "plane",
        help="contact sheet of faces over the emotion plane (valence x arousal)",
        description=textwrap.dedent("""\
            Render faces on a GRID x GRID grid over the emotion plane, blended from the
            emotion presets by coordinate, and compose them into one labelled PNG:
            x = valence (sad -1 .. happy +1), y = arousal (relaxed -1 .. excited +1).
            The presets are marked at their coordinates."""),
        epilog=textwrap.dedent("""\
            examples:
              facer plane -o plane.png
              facer plane -o plane.png --grid 7 --size 128 --method barycentric
              facer plane -o plane.png --face head.glb --dir my-presets"""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("-o", "--output", default="plane.png", metavar="IMAGE",
                   help="the sheet to write, in the format its suffix names: .png, .jpg, "
                   ".webp, .tif (default: plane.png)")
    p.add_argument("--grid", type=int, default=5, metavar="N",
                   help="faces per row and column, at least 2 (default: 5)")
    p.add_argument("--method", metavar="METHOD",
                   help="blending: polar (default), barycentric, gradient_band")
    p.add_argument("--size", type=int, default=160, metavar="PX",
                   help="pixels per face (default: 160)")
    p.add_argument("--face", metavar="FILE",
                   help="a face file (.glb/.gltf, .skin, OBJ set); default: the built-in face")
    p.add_argument("--dir", metavar="DIR",
                   help="preset folder (default: $FACER_PRESETS, else presets/emotions)")
    from facer.cli.identity import add_identity_option

    add_identity_option(p)
    p.add_argument("--camera", default="front", metavar="VIEW",
                   help="front, three-quarter, profile or AZ,EL degrees (default: front)")
    p.add_argument("--aa", default="fxaa", choices=("none", "fxaa", "ssaa"),
                   help="anti-aliasing (default: fxaa)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages on stderr")
    from facer.cli.render import add_au_map_option

    add_au_map_option(p)
    p.set_defaults(func=run)


def grid_points(n: int) -> np.ndarray:
    """``(n * n, 2)`` (valence, arousal) of the grid, row-major, top row arousal +1."""
    from facer.errors import FormatError

    if not isinstance(n, (int, np.integer)) or n < 2:
        raise FormatError(f"--grid: expected an integer >= 2, got {n!r}")
    t = np.linspace(-1.0, 1.0, int(n))
    v, a = np.meshgrid(t, t[::-1])
    return np.column_stack([v.ravel(), a.ravel()])


# ------------------------------------------------------------------------------------------
# composing the sheet
# ------------------------------------------------------------------------------------------

def _font(size: int):
    from PIL import ImageFont

    for name in ("DejaVuSans.ttf", "DejaVuSans-Bold.ttf"):
        try:
            return ImageFont.truetype(name, size)
        except OSError:
            continue
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        return ImageFont.load_default()


def _bold(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.truetype("DejaVuSans-Bold.ttf", size)
    except OSError:
        return _font(size)


def _tick(v: float) -> str:
    """A coordinate for a label: ``-0.67``, ``0``, ``+0.5``, ``+1``."""
    text = f"{v:+.2f}".rstrip("0").rstrip(".")
    return "0" if text in ("+0", "-0") else text


BG = (24, 26, 30)
INK = (225, 228, 235)
DIM = (140, 146, 158)
MARK = (255, 210, 90)


def compose_sheet(tiles: np.ndarray, grid: int, markers: Mapping[str, Sequence[float]],
                  title: str = "") -> np.ndarray:
    """Tile ``grid * grid`` face images into a labelled sheet: ``(H, W, 3) uint8``.

    tiles : (grid * grid, S, S, 3) uint8, row-major as :func:`grid_points`.
    markers : {name: (valence, arousal)}: drawn as rings with their names.
    """
    from PIL import Image, ImageDraw

    from facer.errors import ShapeError

    tiles = np.asarray(tiles)
    if tiles.ndim != 4 or tiles.shape[0] != grid * grid or tiles.shape[3] != 3 \
            or tiles.dtype != np.uint8 or tiles.shape[1] != tiles.shape[2]:
        raise ShapeError(f"tiles: expected ({grid * grid}, S, S, 3) uint8, got "
                         f"{tiles.dtype} {tiles.shape}")
    s = tiles.shape[1]
    gap = max(2, s // 48)
    pitch = s + gap
    fs = max(11, min(22, s // 8))
    font, small, big = _font(fs), _font(max(9, fs * 3 // 4)), _bold(fs + 4)
    left, right = 3 * fs + 10, fs + 10
    top, bottom = (2 * fs + 22) if title else fs + 10, 3 * fs + 18
    width = left + grid * pitch - gap + right
    height = top + grid * pitch - gap + bottom
    sheet = Image.new("RGB", (width, height), BG)
    for k in range(grid * grid):
        r, c = divmod(k, grid)
        sheet.paste(Image.fromarray(tiles[k]), (left + c * pitch, top + r * pitch))
    draw = ImageDraw.Draw(sheet, "RGBA")
    x0, y0 = left + s / 2, top + s / 2  # centre of cell (0, 0): valence -1, arousal +1
    span = (grid - 1) * pitch

    def px(v: float, a: float) -> tuple[float, float]:
        return x0 + (v + 1) / 2 * span, y0 + (1 - a) / 2 * span

    if title:  # shrink to fit the sheet's width
        room = width - left - 6
        size = fs + 4
        while size > 8 and draw.textlength(title, font=big) > room:
            size -= 1
            big = _bold(size)
        while len(title) > 1 and draw.textlength(title, font=big) > room:
            title = title[:-2] + "\u2026"
        draw.text((left, fs // 2 + 2), title, font=big, fill=INK)
    # cell coordinates, small, in each cell's corner
    t = np.linspace(-1, 1, grid)
    for r in range(grid):
        for c in range(grid):
            draw.text((left + c * pitch + 3, top + r * pitch + s - 3),
                      f"{_tick(t[c])},{_tick(t[::-1][r])}", font=small, fill=(*DIM, 200),
                      anchor="ld")
    # valence axis (bottom): ticks at the grid columns, sad / happy at the ends
    gy = top + grid * pitch - gap
    for c in range(grid):
        x = x0 + c * pitch
        draw.line([(x, gy + 2), (x, gy + 7)], fill=DIM, width=1)
        draw.text((x, gy + 9), _tick(t[c]), font=small, fill=DIM,
                  anchor="ma")
    ly = gy + 11 + fs
    draw.text((left, ly), "\u2190 sad", font=font, fill=INK, anchor="la")
    draw.text((left + span + s, ly), "happy \u2192", font=font, fill=INK, anchor="ra")
    draw.text((left + (span + s) / 2, ly), "valence", font=font, fill=DIM, anchor="ma")
    # arousal axis (left): rotated labels
    label = Image.new("RGBA", (span + s, fs + 8), (0, 0, 0, 0))
    ld = ImageDraw.Draw(label)
    ld.text((0, 2), "\u2190 relaxed", font=font, fill=INK)
    ld.text((span + s, 2), "excited \u2192", font=font, fill=INK, anchor="ra")
    ld.text(((span + s) / 2, 2), "arousal", font=font, fill=DIM, anchor="ma")
    rotated = label.rotate(90, expand=True)
    sheet.paste(rotated, (4, top), rotated)
    for r in range(grid):
        y = y0 + r * pitch
        draw.line([(left - 7, y), (left - 2, y)], fill=DIM, width=1)
        draw.text((left - 9, y), _tick(t[::-1][r]), font=small,
                  fill=DIM, anchor="rm")
    # preset markers: a ring at the coordinate, the name beside it, away from other labels
    placed: list[tuple[float, float, float, float]] = []
    ring = max(4, s // 28)
    for name, (v, a) in sorted(markers.items(), key=lambda kv: -kv[1][1]):
        x, y = px(float(v), float(a))
        draw.ellipse([x - ring - 1.5, y - ring - 1.5, x + ring + 1.5, y + ring + 1.5],
                     outline=(0, 0, 0, 200), width=2)
        draw.ellipse([x - ring, y - ring, x + ring, y + ring], outline=MARK, width=2)
        w = draw.textlength(name, font=small)
        h = small.size + 2
        for dx, dy in ((ring + 3, -h / 2), (-ring - 3 - w, -h / 2), (-w / 2, ring + 2),
                       (-w / 2, -ring - 2 - h)):
            box = (x + dx - 2, y + dy, x + dx + w + 2, y + dy + h)
            if not any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3]
                       for b in placed):
                break
        placed.append(box)
        draw.rounded_rectangle(box, radius=3, fill=(0, 0, 0, 150))
        draw.text((box[0] + 2, box[1] + 1), name, font=small, fill=MARK)
    return np.asarray(sheet)


# ------------------------------------------------------------------------------------------
# rendering
# ------------------------------------------------------------------------------------------

def render_plane(face, presets=None, grid: int = 5, size: int = 160, method: str | None = None,
                 camera: str = "front", aa: str = "fxaa", progress=None):
    """Render the sheet of ``face`` over the plane.

    Returns ``(sheet (H, W, 3) uint8, tiles (grid * grid, size, size, 3) uint8, plane)``.

    ``progress(i, n)`` is called after each face.
    """
    from facer.emotion import EmotionPlane
    from facer.errors import FormatError
    from facer.render.scene import Scene

    if not isinstance(size, (int, np.integer)) or size < 16:
        raise FormatError(f"--size: expected pixels per face >= 16, got {size!r}")
    points = grid_points(grid)
    plane = EmotionPlane.for_character(face, presets, method=method)
    values = plane.blend(points)
    frames = face.evaluate(values)
    tiles = np.empty((len(points), size, size, 3), dtype=np.uint8)
    with Scene(face, camera=camera, size=(size, size), aa=aa) as scene:
        for i in range(len(points)):
            tiles[i] = scene.render(frames, i)
            if progress is not None:
                progress(i + 1, len(points))
    markers = {name: p.at for name, p in plane.presets.items()}
    title = f"{face_title(face)}: emotion plane, {plane.method} blending, {grid}x{grid}"
    return compose_sheet(tiles, grid, markers, title), tiles, plane


def face_title(face) -> str:
    """Who a sheet shows: the identity's name (its spec when it has none) on an identity of
    the built-in face, else the face's own name."""
    identity = getattr(face, "identity", None)
    if identity is not None and not identity.is_default:
        return identity.name if identity.name != "custom" else identity.spec()
    return getattr(face, "name", "face")


def run(args: argparse.Namespace) -> int:
    import warnings

    from facer.emotion import load_presets
    from facer.io import faces
    from facer.render.options import parse_camera
    from facer.io.atomic import check_target
    from facer.render.video import image_format, write_image

    from facer.emotion import METHODS
    from facer.errors import UnknownNameError

    grid_points(args.grid)  # fail on bad arguments before the (slower) face build
    parse_camera(args.camera)
    check_target(args.output, "image")
    image_format(args.output)
    if args.method is not None and args.method not in METHODS:
        raise UnknownNameError("blend method", [args.method], METHODS, "--method")
    presets = load_presets(args.dir)
    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=sys.stderr))
    say(f"facer plane: loading {args.face or 'the built-in face'} ...")
    face = faces.with_au_map(faces.load_face(args.face, identity=args.identity), args.au_map)
    n = args.grid * args.grid

    def progress(i: int, total: int) -> None:
        if not args.quiet:
            print(f"\rfacer plane: rendering {i}/{total} faces", end="" if i < total else "\n",
                  file=sys.stderr, flush=True)

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sheet, _, _ = render_plane(face, presets, args.grid, args.size, args.method, args.camera,
                                args.aa, progress)
    for w in caught:
        say(f"facer plane: warning: {w.message}")
    out = write_image(args.output, sheet)
    say(f"facer plane: {n} faces, {sheet.shape[1]}x{sheet.shape[0]} pixels")
    print(out)
    return 0
