"""``facer gallery``: pictures of every action unit and of the emotion prototypes."""

from __future__ import annotations

import argparse
import sys
import textwrap

__all__ = ["register", "run", "PROTOTYPES"]

#: EMFACS-style prototypes (docs/facs.md). Contempt is one-sided; its FACS prototype is scored
#: at trace intensity (R12A+R14A), shown here marked (C) so that it can be seen at all.
PROTOTYPES: tuple[tuple[str, str], ...] = (
    ("neutral", "0"),
    ("happiness", "6+12"),
    ("sadness", "1+4+15"),
    ("surprise", "1+2+5B+26"),
    ("fear", "1+2+4+5+7+20+26"),
    ("anger", "4+5+7+23"),
    ("disgust", "9+15+16"),
    ("contempt", "R12C+R14C"),
)


#: AUs that only make sense on one side (both halves cancel or are another AU): shown left.
ONE_SIDED = frozenset({30, 46})


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "gallery",
        help="render every action unit and the emotion prototypes of a face to PNGs",
        description=textwrap.dedent("""\
            Render the built-in face (or --face FILE) offscreen:

              DIR/aus.png            every AU the face's AU map defines, at full intensity,
                                     each beside the neutral face (front view)
              DIR/au/AU12.png ...    one picture per AU: neutral and the AU, front and
                                     three-quarter views
              DIR/emotions.png       neutral and the seven emotion prototypes (EMFACS AU
                                     combinations), front and three-quarter rows

            Bilateral AUs are shown on both sides (AU12 = AU12L + AU12R), except the wink
            (AU46) and jaw sideways (AU30), shown on the left; --sides adds every one-sided
            half. The prototypes are: happiness 6+12, sadness 1+4+15, surprise
            1+2+5B+26, fear 1+2+4+5+7+20+26, anger 4+5+7+23, disgust 9+15+16, contempt
            R12C+R14C (FACS scores it R12A+R14A, a trace).

            Examples:
              facer gallery -o out/gallery
              facer gallery -o out/gallery --only emotions --size 480x600"""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write to")
    p.add_argument("--face", metavar="FILE",
                   help="a face file (.glb/.gltf, .skin, OBJ set); default: the built-in face")
    p.add_argument("--resolution", type=int, metavar="N",
                   help="skin vertices of the built-in face (default: its default)")
    from facer.cli.identity import add_identity_option

    add_identity_option(p)
    p.add_argument("--only", choices=("aus", "emotions"), help="make one of the two galleries")
    p.add_argument("--aus", metavar="LIST",
                   help="comma-separated AU keys to show (default: every AU the map defines)")
    p.add_argument("--sides", action="store_true", help="also show each one-sided half")
    p.add_argument("--size", default="300x360", metavar="WxH",
                   help="size of one face tile in pixels (default: 300x360)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages on stderr")
    from facer.cli.render import add_au_map_option

    add_au_map_option(p)
    p.set_defaults(func=run)


def _face(args):
    from facer.io.faces import load_face, with_au_map

    if args.face:
        return with_au_map(load_face(args.face, identity=args.identity), args.au_map)
    from facer.face import builtin_face

    return with_au_map(builtin_face(args.resolution, identity=args.identity), args.au_map)


def _au_keys(face, args) -> list[str]:
    from facer.facs import split_key

    keys = list(face.au_map.keys)
    if args.aus:
        wanted = [k.strip() for k in args.aus.split(",") if k.strip()]
        wanted = [k if k.upper().startswith("AU") else f"AU{k}" for k in wanted]
        out = []
        for k in wanted:
            split_key(k, "--aus")
            if face.au_map.gains(k, missing="none") is None:
                from facer.errors import UnknownNameError

                raise UnknownNameError("AU of this face", [k], face.au_map.keys, "--aus")
            out.append(k)
        return out
    numbers: dict[int, set[str]] = {}
    for k in keys:
        n, side = split_key(k)
        numbers.setdefault(n, set()).add(side)
    out = []
    for n in sorted(numbers):
        sides = numbers[n]
        if n in ONE_SIDED and "L" in sides:
            out.append(f"AU{n}L")
        elif "" in sides or {"L", "R"} <= sides:
            out.append(f"AU{n}")
        if args.sides:
            out.extend(f"AU{n}{s}" for s in "LR" if s in sides)
    return out


class _Tiler:
    """Renders tiles (one face per view) and crops them to the face."""

    def __init__(self, face, size, cameras, head: bool = False):
        from facer.render import Scene

        self.face = face
        w, h = size
        self.size = size
        self.head = head     # the whole head (crown to under the chin), not the face alone
        # render the whole character larger and crop the face out of it
        # (rendered at twice the crop's size and filtered down: supersampling)
        self.scenes = [Scene(face, camera=c, size=(4 * w, 4 * h), aa="none") for c in cameras]
        self.boxes = [self._box(s) for s in self.scenes]

    def _box(self, scene):
        import numpy as np

        lm = self.face.landmarks
        names = [n for n in ("brow_outer_L", "brow_outer_R", "chin", "jaw_angle_L",
                             "jaw_angle_R", "nose_tip") if n in lm]
        pts = self.face.mesh.points[[lm[n] for n in names]] if names else self.face.mesh.points
        uv = scene.project(pts)
        w, h = self.size
        W, H = scene.size
        cx = 0.5 * (uv[:, 0].min() + uv[:, 0].max())
        top, bottom = uv[:, 1].min(), uv[:, 1].max()
        span = max((bottom - top) * (2.15 if self.head else 1.75), 1.0)
        scale = span / h
        if self.head:                 # (within the rendered image)
            scale = min(scale, W / w, H / h)
        bw, bh = w * scale, h * scale
        cy = top + (0.12 if self.head else 0.46) * (bottom - top)
        x0 = int(round(np.clip(cx - bw / 2, 0, W - bw)))
        y0 = int(round(np.clip(cy - bh / 2, 0, H - bh)))
        return x0, y0, int(round(bw)), int(round(bh))

    def tiles(self, frame):
        from PIL import Image

        out = []
        for scene, (x0, y0, bw, bh) in zip(self.scenes, self.boxes):
            img = scene.render(frame)[y0:y0 + bh, x0:x0 + bw]
            out.append(Image.fromarray(img).resize(self.size, Image.LANCZOS))
        return out

    def close(self):
        for s in self.scenes:
            s.close()


def _label(img, text: str, sub: str = ""):
    from PIL import ImageDraw, ImageFont

    draw = ImageDraw.Draw(img)
    size = max(12, img.height // 16)
    font = ImageFont.load_default(size=size)
    small = ImageFont.load_default(size=max(10, int(size * 0.7)))
    draw.text((8, 6), text, fill=(240, 240, 240), font=font)
    if sub:
        draw.text((8, 8 + size), sub, fill=(200, 200, 205), font=small)
    return img


def _sheet(rows, pad: int = 4, background=(24, 25, 28)):
    from PIL import Image

    w = max(sum(t.width for t in row) + pad * (len(row) + 1) for row in rows)
    h = sum(max(t.height for t in row) for row in rows) + pad * (len(rows) + 1)
    sheet = Image.new("RGB", (w, h), background)
    y = pad
    for row in rows:
        x = pad
        for t in row:
            sheet.paste(t, (x, y))
            x += t.width + pad
        y += max(t.height for t in row) + pad
    return sheet


def _save(img, path):
    import numpy as np

    from facer.render import write_png

    write_png(path, np.asarray(img))


def _au_name(key: str) -> str:
    from facer.facs import AU_CATALOGUE, split_key

    n, side = split_key(key)
    name = AU_CATALOGUE[n].name
    return f"{name} ({'left' if side == 'L' else 'right'})" if side else name


def run(args) -> int:
    from pathlib import Path

    from facer.facs import parse_code
    from facer.progress import Progress
    from facer.render import parse_size

    out = Path(args.output)
    size = parse_size(args.size)
    face = _face(args)
    if face.au_map is None:
        from facer.facs import no_au_map_error

        raise no_au_map_error(face, "the gallery shows")
    tiler = _Tiler(face, size, ("front", "three-quarter"))
    written = []
    try:
        neutral = tiler.tiles(face.evaluate(None))
        if args.only != "emotions":
            keys = _au_keys(face, args)
            sheet_tiles = [_label(neutral[0].copy(), "neutral")]
            (out / "au").mkdir(parents=True, exist_ok=True)
            with Progress(len(keys), "action units", quiet=args.quiet, unit="AUs") as bar:
                for key in keys:
                    pose = face.au_map.to_pose({key: 1.0}, face.dofs)
                    front, tq = tiler.tiles(face.evaluate(pose))
                    title = key
                    pair = _sheet([[_label(neutral[0].copy(), "neutral"),
                                    _label(front.copy(), title, _au_name(key))],
                                   [neutral[1].copy(), tq.copy()]])
                    path = out / "au" / f"{key}.png"
                    _save(pair, path)
                    written.append(path)
                    sheet_tiles.append(_label(front.copy(), title, _au_name(key)))
                    bar.update(1)
            cols = 8
            rows = [sheet_tiles[i:i + cols] for i in range(0, len(sheet_tiles), cols)]
            _save(_sheet(rows), out / "aus.png")
            written.append(out / "aus.png")
        if args.only != "aus":
            front_row, tq_row = [], []
            with Progress(len(PROTOTYPES), "emotions", quiet=args.quiet, unit="faces") as bar:
                for name, code in PROTOTYPES:
                    au = parse_code(code)
                    pose = face.au_map.to_pose(au, face.dofs) if au else None
                    front, tq = tiler.tiles(face.evaluate(pose))
                    front_row.append(_label(front, name, "" if code == "0" else code))
                    tq_row.append(tq)
                    bar.update(1)
            _save(_sheet([front_row, tq_row]), out / "emotions.png")
            written.append(out / "emotions.png")
    finally:
        tiler.close()
    if not args.quiet:
        print(f"facer gallery: {len(written)} images in {out}", file=sys.stderr)
    print(out / ("emotions.png" if args.only == "emotions" else "aus.png"))
    return 0
