"""The fuzz targets: seed files of every reader (small, valid) and the reader calls.

Seeds are the project's own clips and presets plus small CSE169, OBJ, capture, rig and glTF
files written here; a reader is a function of one path that reads it through facer's public
API (clips are also played on a small face).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# ------------------------------------------------------------------------------------------
# Seed files written here (small, valid)
# ------------------------------------------------------------------------------------------

SKEL = """balljoint root {
  offset 0 0 0
  boxmin -1 -1 -1
  boxmax 1 1 1
  balljoint neck {
    offset 0 1 0
    rotxlimit -0.5 0.5
    pose 0.1 0 0
    balljoint head { offset 0 1 0 rotylimit -1 1 }
  }
}
"""

SKIN = """positions 4 {
0 0 0
2 0 0
-2 0 0
0 1 0
}
normals 4 { 0 0 1 0 0 1 0 0 1 0 0 1 }
texcoords 4 { 0 0 1 0 1 1 0 1 }
skinweights 4 {
1 0 1
1 1 1
2 2 0.5 0 0.5
1 0 1
}
material skin { texture skin.png }
triangles 2 { 0 1 3 0 3 2 }
bindings 3 {
matrix { 1 0 0 0 1 0 0 0 1 0 0 0 }
matrix { 1 0 0 0 1 0 0 0 1 1 0 0 }
matrix { 1 0 0 0 1 0 0 0 1 -1 0 0 }
}
"""

MORPH = "positions 2 {\n 2 1 1 0.5\n 3 0 1 0 }\nnormals 1 { 3 0 1 0 }\n"

def _anim() -> str:
    """An .anim for :data:`SKEL` (3 joints): root translation, then x, y, z per joint."""
    channels = []
    for k in range(12):
        extrap = ("constant cycle_offset", "bounce linear", "cycle cycle")[k % 3]
        keys = ("0 1 flat smooth\n      0.5 2 -1.5 linear\n      1.5 0 smooth flat"
                if k % 2 == 0 else f"0 {k * 0.1:.1f} flat flat")
        n = 3 if k % 2 == 0 else 1
        channels.append(f"  channel {{\n    extrapolate {extrap}\n    keys {n} {{\n      "
                        f"{keys}\n    }}\n  }}")
    return "animation {\n  range 0 2\n  numchannels 12\n" + "\n".join(channels) + "\n}\n"

OBJ = """# a quad
mtllib none.mtl
o face
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
usemtl skin
f 1/1/1 2/2/1 3/3/1
f 1/1/1 3/3/1 4/4/1
"""

OPENFACE2 = """frame, face_id, timestamp, confidence, success, gaze_0_x, AU01_r, AU12_r, AU45_r, AU01_c
1, 0, 0.500, 0.98, 1, 0.1, 0.00, 1.00, 0.0, 0
2, 0, 0.533, 0.98, 1, 0.1, 1.00, 2.00, 0.0, 1
3, 0, 0.567, 0.10, 0, 0.0, 0.00, 0.00, 0.0, 0
4, 0, 0.600, 0.97, 1, 0.1, 3.00, 4.00, 5.0, 1
"""

PYFEAT = """frame,FaceScore,approx_time,AU01,AU02,AU12,AU45
0,0.99,00:00.00,0.1,0.2,0.5,0.0
1,0.98,00:00.03,0.2,0.2,0.6,0.1
2,0.97,00:00.07,,,,
3,0.97,00:00.10,0.3,0.1,0.7,0.9
"""


RIG = """expressions = [
    "jaw_open = 0.5*smile + clamp(surprise, 0, 1)",
    "DOF[3] = DOF[0]*2",
]

[dofs.smile]
default = 0.0
min = 0.0
max = 1.0
kind = "morph"

[dofs.surprise]
max = 1

[dofs.jaw_open]
min = -0.5
max = 0.5

[dofs.cheek_raise_L]

[dofs."jaw.rx"]
kind = "joint"

[groups.smile]
cheek_raise_L = 0.4

[morphs]
smile = "smile"

[joints]
"jaw.rx" = "jaw.x"
"""


def _livelink() -> str:
    from facer.io.arkit import ARKIT_NAMES

    names = list(ARKIT_NAMES)
    head = ["Timecode", "BlendShapeCount", *names, "HeadYaw", "HeadPitch", "HeadRoll"]
    rows = [",".join(head)]
    for f in range(4):
        vals = [f"{(f * 0.1 + k * 0.01) % 1:.3f}" for k in range(len(names))]
        rows.append(",".join([f"10:20:30:{f:02d}.{f * 7 % 1000:03d}", str(len(names)), *vals,
                              "0.05", "-0.02", "0.01"]))
    return "\n".join(rows) + "\n"


def _gltf(folder: Path) -> tuple[Path, Path]:
    """A .glb and a .gltf (JSON, buffer as a data URI) of a small character."""
    import base64
    import struct

    import numpy as np

    from facer.io.gltf import weights_animation_from_samples, write_glb
    from facer.testrig import test_rig

    face = test_rig(4)
    names = list(face.morphs.names)[:2]
    times = np.array([0.0, 0.5, 1.0])
    anim = weights_animation_from_samples("a", names, times, np.array(
        [[0.0, 0.0], [1.0, 0.5], [0.0, 1.0]]))
    glb = folder / "face.glb"
    write_glb(glb, face, [anim])
    data = glb.read_bytes()
    n = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + n])
    rest = data[20 + n:]
    binary = rest[8:8 + struct.unpack_from("<I", rest, 0)[0]] if rest else b""
    doc["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                + base64.b64encode(binary).decode())
    gltf = folder / "face.gltf"
    gltf.write_text(json.dumps(doc, indent=1))
    return glb, gltf


def write_seeds(folder: Path) -> dict[str, list[Path]]:
    """Write the seed files of every reader into ``folder``: ``{reader: [paths]}``."""
    folder.mkdir(parents=True, exist_ok=True)

    def put(name: str, text: str) -> Path:
        p = folder / name
        p.write_text(text, encoding="utf-8")
        return p

    glb, gltf = _gltf(folder)
    return {
        "clip": sorted((ROOT / "clips").glob("*.toml")),
        "preset": sorted((ROOT / "presets" / "emotions").glob("*.toml")),
        "au_map": [ROOT / "presets" / "au" / "builtin.toml"],
        "arkit_table": [ROOT / "presets" / "au" / "arkit52.toml"],
        "rig": [put("face.rig.toml", RIG)],
        "facs_code": [put("code.txt", "1C+2C+5B+R12A+AU14L:0.4+26\n")],
        "skel": [put("face.skel", SKEL)],
        "skin": [put("face.skin", SKIN)],
        "morph": [put("face.morph", MORPH)],
        "anim": [put("face.anim", _anim())],
        "openface": [put("of2.csv", OPENFACE2)],
        "pyfeat": [put("fex.csv", PYFEAT)],
        "livelink": [put("take.csv", _livelink())],
        "obj": [put("face.obj", OBJ)],
        "gltf": [glb, gltf],
    }


# ------------------------------------------------------------------------------------------
# The readers (run in the child)
# ------------------------------------------------------------------------------------------

def _character():
    from facer.testrig import test_rig

    return test_rig(4)


def _play(clip, character) -> None:
    import numpy as np

    from facer.player import Player

    player = Player(character, clip)
    for k, (_, pose) in enumerate(player.poses(8)):
        character.rig.resolve(pose.values)
        if k >= 1:
            break
    n = len(player)
    if n:
        player.pose_at(np.array([player.times(n - 1, n)[0]]))


def read_clip(path: Path) -> None:
    from facer.io.clips import load_clip

    face = _character()
    _play(load_clip(path, face), face)


def read_preset(path: Path) -> None:
    from facer.io.presets import load_preset

    load_preset(path)


def read_au_map(path: Path) -> None:
    from facer.facs import AUMap

    AUMap.from_toml(path)


def read_arkit_table(path: Path) -> None:
    from facer.io.arkit import load_arkit_table

    load_arkit_table(path, approximations=True)


def read_rig(path: Path) -> None:
    import numpy as np

    from facer.rig import Rig

    rig = Rig.from_toml(path)
    rig.resolve(np.tile(rig.dofs.defaults, (2, 1)))


def read_facs_code(path: Path) -> None:
    from facer.facs import parse_code

    text = path.read_text(encoding="utf-8", errors="replace")
    for k, line in enumerate(text.splitlines() or [""], 1):
        parse_code(line, path=path, line=k)


def read_skel(path: Path) -> None:
    from facer.io.cse169 import read_skel as rs

    rs(path)


def read_skin(path: Path) -> None:
    from facer.io.cse169 import read_skin as rs

    rs(path)


def read_morph(path: Path) -> None:
    from facer.io.cse169 import read_morph as rm

    rm(path)


def read_anim(path: Path) -> None:
    import numpy as np

    from facer.io.clips import load_clip

    clip = load_clip(path)              # with face.skel beside it (the child writes it)
    t = np.linspace(clip.range[0] - 1.0, clip.range[1] + 1.0, 16)
    for c in clip.channels:
        c.channel.evaluate(t)


def _capture(path: Path) -> None:
    from facer.io.clips import load_clip

    face = _character()
    _play(load_clip(path, face), face)


def read_obj(path: Path) -> None:
    from facer.io.obj import read_obj as ro

    ro(path)


def read_gltf(path: Path) -> None:
    from facer.io.gltf import read_gltf as rg

    rg(path)


READERS = {
    "clip": read_clip, "preset": read_preset, "au_map": read_au_map,
    "arkit_table": read_arkit_table, "rig": read_rig, "facs_code": read_facs_code, "skel": read_skel,
    "skin": read_skin, "morph": read_morph, "anim": read_anim, "openface": _capture,
    "pyfeat": _capture, "livelink": _capture, "obj": read_obj, "gltf": read_gltf,
}


def _selftest(kind: str):
    """Readers that misbehave on purpose, to test the harness: raise, hang, die."""
    def run(path: Path) -> None:
        if kind == "raise":
            raise KeyError(str(path))
        if kind == "hang":
            time.sleep(600)
        os._exit(3)
    return run


SELFTEST = {f"selftest_{k}": _selftest(k) for k in ("raise", "hang", "die")}
