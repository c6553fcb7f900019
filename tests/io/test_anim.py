"""CSE169 .anim as clips: channel order, both channel spellings, targets, warnings, errors."""

from __future__ import annotations

import numpy as np
import pytest

from facer.errors import FormatError
from facer.io.anim import find_skel, read_anim_clip
from facer.io.clips import load_clip
from facer.io.cse169 import CSE169Warning
from facer.character import Character
from facer.skeleton import Joint, Skeleton
from facer.testrig import test_rig

SKEL = """balljoint hips {
  offset 0 1 0
  balljoint knee {
    offset 0 -0.5 0
  }
}
"""


def channel(keys, extrap="constant constant", number=None):
    head = "channel {" if number is None else f"channel {number} {{"
    body = "\n".join(f"      {k}" for k in keys)
    return f"  {head}\n    extrapolate {extrap}\n    keys {len(keys)} {{\n{body}\n    }}\n  }}\n"


def anim_text(channels, rng="0 2"):
    return f"animation {{\n  range {rng}\n  numchannels {len(channels)}\n" + "".join(
        channels) + "}\n"


def nine_channels():
    chans = [channel(["0 0 flat flat"]) for _ in range(3)]            # root translation
    chans.append(channel(["0 0 linear linear", "1 1 linear linear"], "constant cycle", 3))
    chans += [channel(["0 0.5 flat flat"], number=i) for i in (4, 5)]
    chans.append(channel(["0 0 smooth smooth", "1 2 smooth smooth", "2 0 flat 0.5"]))
    chans += [channel(["0 -0.25 flat flat"]) for _ in range(2)]
    return chans


def test_channel_order_and_targets(tmp_path):
    (tmp_path / "walk.skel").write_text(SKEL)
    anim = tmp_path / "walk.anim"
    # bare CR line endings and a glued brace, as real files have
    anim.write_text(anim_text(nine_channels()).replace("\n", "\r").replace("channel {",
                                                                           "channel{"))
    assert find_skel(anim) == tmp_path / "walk.skel"
    clip = read_anim_clip(anim)
    assert clip.targets == ("hips.tx", "hips.ty", "hips.tz", "hips.rx", "hips.ry", "hips.rz",
                            "knee.rx", "knee.ry", "knee.rz")
    # root translation keys the root's position: played as an offset from the .skel offset
    assert clip["hips.ty"].evaluate(0.0) == pytest.approx(-1.0)
    assert clip.range == (0.0, 2.0) and clip.fps == 30.0 and not clip.loop
    hx = clip["hips.rx"]
    np.testing.assert_allclose(hx.evaluate([0.5, 1.0, 1.5]), [0.5, 1.0, 0.5])  # cycle after
    assert clip["knee.rx"].keys[2].tangent_out == 0.5
    assert clip["knee.rx"].evaluate(1.0) == pytest.approx(2.0)
    # channel 3 (the first rotation) starts on this line of the file
    lines = anim_text(nine_channels()).splitlines()
    first_rotation = [i for i, ln in enumerate(lines, 1) if ln.strip().startswith("channel")][3]
    assert clip.channels[3].where.endswith(f"walk.anim:{first_rotation}")


def test_joints_without_a_skel(tmp_path):
    anim = tmp_path / "lonely.anim"
    anim.write_text(anim_text(nine_channels()))
    clip = read_anim_clip(anim)
    assert clip.targets[:4] == ("joint0.tx", "joint0.ty", "joint0.tz", "joint0.rx")
    assert clip.targets[-1] == "joint1.rz"


def test_on_a_character_by_joint_position(tmp_path):
    rig = test_rig(12)                       # joints head, jaw, eye_L, eye_R
    chans = [channel(["0 0 flat flat"]) for _ in range(3)]
    for j in range(4):
        for a in range(3):
            chans.append(channel([f"0 {0.01 * (3 * j + a)} flat flat"]))
    anim = tmp_path / "face.anim"
    anim.write_text(anim_text(chans, "0 1"))
    clip = load_clip(anim, rig)
    assert clip.targets[:6] == ("head.tx", "head.ty", "head.tz", "head.rx", "head.ry", "head.rz")
    assert clip.targets[-1] == "eye_R.rz"
    pose = clip.evaluate([0.0], rig)
    assert pose["jaw.rx"][0] == pytest.approx(0.03)
    assert pose["eye_L.ry"][0] == pytest.approx(0.07)


def test_moving_root_translation_drives_the_root_or_is_reported(tmp_path):
    chans = nine_channels()
    chans[1] = channel(["0 0 flat flat", "1 3 flat flat"])
    anim = tmp_path / "hop.anim"
    anim.write_text(anim_text(chans))
    clip = read_anim_clip(anim)
    assert len(clip.channels) == 9 and clip["joint0.ty"].evaluate(1.0) == pytest.approx(3.0)
    # a character whose root may not translate: the moving channel is left out, named
    rig = test_rig(12)
    fixed = Character("fixed", rig.mesh, rig.morphs, Skeleton(
        [Joint(j.name, j.parent, j.offset, j.limits, j.pose, np.zeros((3, 2)))
         for j in rig.skeleton.joints]), rig.skin)
    chans = [channel(["0 0 flat flat"]) for _ in range(3 + 12)]
    chans[1] = channel(["0 0 flat flat", "1 3 flat flat"])
    anim.write_text(anim_text(chans))
    with pytest.warns(CSE169Warning, match=r"root translation \(y\) moves, but 'fixed' has no"):
        clip = read_anim_clip(anim, character=fixed)
    assert len(clip.channels) == 12


def test_errors(tmp_path):
    anim = tmp_path / "short.anim"
    anim.write_text(anim_text(nine_channels()[:8]))
    with pytest.raises(FormatError, match="3 \\+ 3·joints"):
        read_anim_clip(anim)
    (tmp_path / "two.skel").write_text(SKEL.replace("knee", "knee {\n } balljoint ankle"))
    anim = tmp_path / "two.anim"
    anim.write_text(anim_text(nine_channels()))
    with pytest.raises(FormatError, match="3 joints of the skeleton"):
        read_anim_clip(anim)
    rig = test_rig(12)
    with pytest.raises(FormatError, match="4 joints of 'testrig'"):
        read_anim_clip(anim, character=rig)
    bad = tmp_path / "bad.anim"
    bad.write_text(anim_text([channel(["0 0 wobbly flat"])] * 3))
    with pytest.raises(FormatError, match=r"bad\.anim:\d+:\d+: .*tangent"):
        read_anim_clip(bad)


# -- a walking .anim against a straightforward evaluation ---------------------------------------
WALK_SKEL = """balljoint hips {
  offset 0 0.9 0
  balljoint thigh_l {
    offset 0.1 -0.05 0
    rotxlimit -1.5 1.5
    balljoint shin_l { offset 0 -0.42 0 }
  }
  balljoint thigh_r {
    offset -0.1 -0.05 0
    balljoint shin_r { offset 0 -0.42 0 }
  }
}
"""
#: world position of each joint at rest (the bindings below are these translations)
WALK_REST = {0: (0, 0.9, 0), 1: (0.1, 0.85, 0), 2: (0.1, 0.43, 0), 3: (-0.1, 0.85, 0),
             4: (-0.1, 0.43, 0)}
WALK_VERTS = [  # position, [(joint, weight), ...]
    ((0.0, 0.95, 0.05), [(0, 1.0)]),
    ((0.1, 0.7, 0.02), [(1, 0.7), (0, 0.3)]),
    ((0.12, 0.3, -0.03), [(2, 1.0)]),
    ((-0.1, 0.6, 0.0), [(3, 0.5), (4, 0.5)]),
    ((-0.09, 0.1, 0.04), [(4, 0.8), (3, 0.2)]),
    ((0.0, 0.85, -0.1), [(0, 0.4), (1, 0.3), (3, 0.3)]),
]
#: key (time, value) lists per channel: root translation x, y, z, then x, y, z per joint
WALK_KEYS = {
    2: [(0, 0.0), (0.5, 0.45), (1, 0.95)],             # walks 0.95 forward
    1: [(0, 0.0), (0.25, 0.03), (0.5, 0.0), (0.75, 0.03), (1, 0.0)],   # bobs
    4: [(0, 0.05), (0.5, -0.05), (1, 0.05)],           # hips sway about y
    6: [(0, -0.4), (0.5, 0.4), (1, -0.4)],             # left thigh swings about x
    8: [(0, 0.1), (1, -0.1)],                          # left thigh about z
    9: [(0, 0.0), (0.25, 0.6), (0.5, 0.0), (1, 0.0)],  # left knee
    12: [(0, 0.4), (0.5, -0.4), (1, 0.4)],             # right thigh
    15: [(0, 0.0), (0.5, 0.0), (0.75, 0.6), (1, 0.0)],  # right knee
}


def _walk_files(folder):
    skin = ["positions %d {" % len(WALK_VERTS)]
    skin += [" ".join(map(str, p)) for p, _ in WALK_VERTS] + ["}"]
    skin += ["normals %d {" % len(WALK_VERTS)] + ["0 0 1"] * len(WALK_VERTS) + ["}"]
    skin += ["skinweights %d {" % len(WALK_VERTS)]
    skin += [f"{len(w)} " + " ".join(f"{j} {x}" for j, x in w) for _, w in WALK_VERTS] + ["}"]
    skin += ["triangles 2 {", "0 1 2", "3 4 5", "}", "bindings 5 {"]
    skin += [f"matrix {{ 1 0 0 0 1 0 0 0 1 {x} {y} {z} }}" for x, y, z in WALK_REST.values()]
    skin += ["}"]
    (folder / "walker.skin").write_text("\n".join(skin) + "\n")
    (folder / "walker.skel").write_text(WALK_SKEL)
    root_offset = {0: 0.0, 1: 0.9, 2: 0.0}
    chans = []
    for c in range(3 + 3 * 5):
        keys = WALK_KEYS.get(c, [(0, root_offset.get(c, 0.0))])
        if c in (1,):
            keys = [(t, 0.9 + v) for t, v in keys]         # the file keys the root's position
        chans.append(channel([f"{t} {v} linear linear" for t, v in keys]))
    (folder / "walk.anim").write_text(anim_text(chans, "0 1"))


def _straightforward_walk(times):
    """The posed walker by hand: per frame, per joint, per vertex (no facer code)."""
    parents = [-1, 0, 1, 0, 3]
    offsets = [np.array(WALK_REST[0], float)] + [
        np.array(WALK_REST[j], float) - np.array(WALK_REST[parents[j]], float)
        for j in range(1, 5)]

    def value(c, t):
        keys = WALK_KEYS.get(c)
        if keys is None:
            return 0.0
        ts, vs = zip(*keys)
        return float(np.interp(t, ts, vs))           # linear tangents: spans are straight

    def rot(axis, a):
        c, s = np.cos(a), np.sin(a)
        m = np.eye(4)
        i, k = [(1, 2), (2, 0), (0, 1)][axis]
        m[i, i], m[i, k], m[k, i], m[k, k] = c, -s, s, c
        return m

    out = []
    for t in times:
        world = []
        for j in range(5):
            move = np.eye(4)
            move[:3, 3] = offsets[j]
            if j == 0:                                  # the root sits at the channels' position
                move[:3, 3] = [value(0, t), 0.9 + value(1, t), value(2, t)]
            ang = [value(3 + 3 * j + a, t) for a in range(3)]
            local = move @ rot(2, ang[2]) @ rot(1, ang[1]) @ rot(0, ang[0])
            world.append(local if j == 0 else world[parents[j]] @ local)
        frame = []
        for p, weights in WALK_VERTS:
            v = np.array([*p, 1.0])
            acc = np.zeros(4)
            for j, w in weights:
                bind = np.eye(4)
                bind[:3, 3] = WALK_REST[j]
                acc += w * (world[j] @ np.linalg.inv(bind) @ v)
            frame.append(acc[:3])
        out.append(frame)
    return np.array(out)


def test_walking_anim_moves_the_root_like_a_straightforward_evaluation(tmp_path):
    from facer.io.cse169 import load_character

    _walk_files(tmp_path)
    walker = load_character(tmp_path / "walker.skin")
    assert {"hips.tx", "hips.ty", "hips.tz"} <= set(walker.dofs.names)
    clip = read_anim_clip(tmp_path / "walk.anim", character=walker)
    times = np.linspace(0.0, 1.0, 41)
    posed = walker.evaluate(clip.evaluate(times, walker)).points
    expected = _straightforward_walk(times)
    err = np.abs(posed - expected).max()
    assert err < 1e-5, err
    # it walks: the hips vertex ends 0.95 forward of where it started
    assert posed[-1, 0, 2] - posed[0, 0, 2] == pytest.approx(0.95, abs=1e-5)
    # the same clip without a character (joints from the .skel beside it) names the same DOFs
    assert read_anim_clip(tmp_path / "walk.anim").targets == clip.targets


def test_anim_in_a_folder_of_several_models_finds_its_skeleton_by_joint_count(tmp_path):
    _walk_files(tmp_path)                                   # walker.skel: 5 joints
    (tmp_path / "tube.skel").write_text(SKEL)               # 2 joints
    (tmp_path / "walk.anim").rename(tmp_path / "stroll.anim")
    clip = read_anim_clip(tmp_path / "stroll.anim")
    assert clip.targets[:4] == ("hips.tx", "hips.ty", "hips.tz", "hips.rx")
