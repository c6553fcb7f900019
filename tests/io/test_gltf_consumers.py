"""glTF as real consumers see it: every export here is checked by the Khronos glTF-Validator
(0 errors, 0 warnings) and played in three.js, whose vertices must be facer's.

Tolerances: three.js vs ``Character.evaluate`` at the exported sample times, 1e-4 cm (the file
holds float32 metres: ~2e-6 cm of rounding on a 30 cm head); a facer re-import vs the original,
1e-4 cm as well. Between samples a consumer interpolates (weights linearly, rotations by slerp)
and facer evaluates the clip itself, so only sample times are compared.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from gltf_consumers import assert_valid, three_frames
from test_gltf import Doc, write

from facer.io.gltf import GltfWarning, load_gltf, read_gltf, write_glb

CM = 100.0
TOL_CM = 1e-4
RESOLUTION = 4000  # the face tests' resolution: built once per session


@pytest.fixture(scope="module")
def face():
    from facer.face import builtin_face

    return builtin_face(RESOLUTION)


@pytest.fixture(scope="module")
def exported(face, tmp_path_factory):
    from facer.io.clips import load_clip

    clips = [load_clip(f"clips/{n}.toml", face)
             for n in ("speech", "head_turn", "surprise_to_fear", "sway")]
    path = tmp_path_factory.mktemp("export") / "face.glb"
    write_glb(path, face, clips)
    return path, clips


def test_builtin_face_export_is_valid_and_plays_in_threejs_as_facer_evaluates(face, exported):
    path, clips = exported
    assert_valid(path)
    rest = face.evaluate().points[0]
    m = face.morphs
    k, ni = len(m.targets), len(m.inbetweens)
    active = np.zeros(2)  # the most an in-between and a corrective is on at the times compared
    for clip in clips:
        fps = clip.fps
        frames = int(round((clip.range[1] - clip.range[0]) * fps))
        times = clip.range[0] + np.array([0, frames // 5, frames // 2, 3 * frames // 4, frames]) / fps
        pose = clip.evaluate(times, face)
        a = m.activations(face.rig.morph_weights(face.pose_values(pose), m.names))
        active = np.maximum(active, [a[:, k:k + ni].max(), a[:, k + ni:].max()])
        ours = face.evaluate(pose).points
        moved = np.linalg.norm(ours - rest, axis=2).max()
        assert moved > 0.5, (clip.name, moved)     # the clip moves the face (speech: 0.99 cm)
        theirs = three_frames(path, clip.name, times)
        for i, t in enumerate(times):
            (mesh,) = theirs[i]                     # primitives share one vertex set
            assert mesh["skinned"]
            err = np.linalg.norm(mesh["positions"] * CM - ours[i], axis=1).max()
            assert err < TOL_CM, (clip.name, t, err)
    assert (active > 0.3).all(), active    # in-betweens and correctives are exercised


def test_root_motion_exports_as_the_root_nodes_translation(face, exported):
    """sway keys root.tx|ty|tz: the root node's translation channel holds (offset + t) in
    metres on the clip's time base, and a re-import reads the same translations back."""
    import json
    import struct

    path, clips = exported
    (clip,) = [c for c in clips if c.name == "sway"]
    data = path.read_bytes()
    (length,) = struct.unpack_from("<I", data, 12)
    doc = json.loads(data[20:20 + length])
    (anim,) = [a for a in doc["animations"] if a["name"] == "sway"]
    root = [i for i, n in enumerate(doc["nodes"]) if n.get("name") == "root"][0]
    moving = [(doc["nodes"][c["target"]["node"]]["name"], c["target"]["path"])
              for c in anim["channels"] if c["target"]["path"] == "translation"]
    assert moving == [("root", "translation")]
    (ch,) = [c for c in anim["channels"] if c["target"] == {"node": root, "path": "translation"}]
    sampler = anim["samplers"][ch["sampler"]]
    assert sampler["interpolation"] == "LINEAR"
    assert sampler["input"] == anim["samplers"][0]["input"]       # one time base
    # read back: the same translations, in centimetres from the rest offset
    back = {a.name: a for a in read_gltf(path).animations}["sway"]
    times = np.arange(121) / 30.0
    pose = clip.evaluate(times, face)
    want = face.rig.joint_translations(face.pose_values(pose), face.skeleton.names)[:, 0]
    got = np.column_stack([back.channels[f"root.t{a}"].evaluate(times) for a in "xyz"])
    assert np.abs(want).max(axis=0).min() >= 0.5                   # every axis moves
    np.testing.assert_allclose(got, want, atol=1e-5)               # float32 metres
    np.testing.assert_array_equal(back.channels["root.tz"].times, times.astype(np.float32))


def test_builtin_face_round_trips_to_the_same_character(face, exported):
    from facer.io.clips import load_clip

    path, _ = exported
    back = load_gltf(path)
    assert back.dofs.names == face.dofs.names
    np.testing.assert_array_equal(back.dofs.defaults, face.dofs.defaults)
    assert back.morphs.names == face.morphs.names
    assert len(back.morphs.inbetweens) == len(face.morphs.inbetweens)
    assert len(back.morphs.combinations) == len(face.morphs.combinations)
    assert back.morphs.channel_names == face.morphs.channel_names
    assert back.landmarks == face.landmarks and back.au_map.keys == face.au_map.keys
    assert list(back.mesh.parts) == list(face.mesh.parts)
    assert back.skeleton.names == face.skeleton.names
    assert back.skeleton.translation_limits.tolist() == face.skeleton.translation_limits.tolist()
    assert back.rig.joint_bindings == face.rig.joint_bindings
    for name in ("surprise_to_fear", "speech", "head_turn", "sway"):
        clip = load_clip(f"clips/{name}.toml", face)
        again = load_clip(f"clips/{name}.toml", back)
        t = np.linspace(*clip.range, 6)
        a = face.evaluate(clip.evaluate(t, face))
        b = back.evaluate(again.evaluate(t, back))
        assert np.abs(a.points - b.points).max() < TOL_CM, name
        assert np.abs(a.channels - b.channels).max() < 1e-6, name
    # the stored animation plays on the re-imported face as the clip does on the original
    stored = {x.name: x for x in read_gltf(path).animations}["sway"].to_clip(30)
    clip = load_clip("clips/sway.toml", face)
    t = np.arange(0, 121, 20) / 30.0
    a = face.evaluate(clip.evaluate(t, face)).points
    b = back.evaluate(stored.evaluate(t, back)).points
    assert np.abs(a - b).max() < TOL_CM


def test_gltf_with_bin_and_small_rig_export_are_valid(tmp_path):
    from facer.clip import Clip, ClipChannel
    from facer.channel import Channel
    from facer.testrig import test_rig

    rig = test_rig(8)
    jaw = [d for d in rig.dofs.names if d.startswith("jaw.")][0]
    clip = Clip([ClipChannel(jaw, Channel([(0, 0), (1, 0.3)]), "test"),
                 ClipChannel(rig.morphs.names[0], Channel([(0, 0), (0.5, 1), (1, 0)]), "test")],
                fps=10, range=(0, 1), name="open")
    out = tmp_path / "rig.gltf"
    write_glb(out, rig, [clip])
    assert (tmp_path / "rig.bin").is_file()
    assert_valid(out)
    times = np.linspace(0, 1, 11)
    ours = rig.evaluate(clip.evaluate(times, rig)).points
    theirs = three_frames(out, "open", times)
    for i in range(len(times)):
        assert np.abs(theirs[i][0]["positions"] * CM - ours[i]).max() < TOL_CM


# -- import: a skinned file as three.js plays it ------------------------------------------
def _quat(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return [*(axis * math.sin(angle / 2)), math.cos(angle / 2)]


def _trs(t=(0, 0, 0), q=(0, 0, 0, 1), s=1.0):
    from scipy.spatial.transform import Rotation

    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(q).as_matrix() * s
    m[:3, 3] = t
    return m


def skinned_doc(translation_channel=False, scale_channel=False):
    """A Mixamo-like file: a scaled, rotated armature node above two joints; a skinned strip
    bound in a pose other than the rest pose; an unskinned hand under the second joint; a
    morph target; rotation and weights animations. ``translation_channel``: the elbow's
    translation keyed in "wave" (LINEAR), and a second animation "slide" translating the
    shoulder (CUBICSPLINE, below the scaled, rotated armature) and the elbow (LINEAR).
    ``scale_channel``: the elbow's scale keyed in "wave" (facer does not play it)."""
    doc = Doc()
    xs = np.linspace(0, 2, 9)
    pts = np.array([[x, y, 0] for x in xs for y in (0.0, 0.2)], np.float32)
    n = len(pts)
    tri = []
    for i in range(len(xs) - 1):
        a, b, c, d = 2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3
        tri += [a, c, b, b, c, d]
    w1 = np.clip((pts[:, 0] - 0.75) / 0.5, 0, 1)
    joints = np.tile(np.array([0, 1, 0, 0], np.uint8), (n, 1))
    joints[w1 == 0, 1] = 0              # no joint named with zero weight (the validator warns)
    weights = np.column_stack([1 - w1, w1, np.zeros(n), np.zeros(n)]).astype(np.float32)
    delta = np.zeros((n, 3), np.float32)
    delta[pts[:, 0] > 1.5, 2] = 0.3
    arm_mesh = {"name": "arm", "primitives": [{
        "attributes": {"POSITION": doc.acc(pts, "VEC3", bounds=True),
                       "JOINTS_0": doc.acc(joints, "VEC4", ctype=5121),
                       "WEIGHTS_0": doc.acc(weights, "VEC4")},
        "indices": doc.acc(np.array(tri, np.uint16), "SCALAR", 5123),
        "targets": [{"POSITION": doc.acc(delta, "VEC3", bounds=True)}]}],
        "extras": {"targetNames": ["bulge"]}}
    quad = np.array([[0, 0, 0], [0.2, 0, 0], [0.2, 0.2, 0], [0, 0.2, 0]], np.float32)
    hand_mesh = {"name": "hand", "primitives": [{
        "attributes": {"POSITION": doc.acc(quad, "VEC3", bounds=True)},
        "indices": doc.acc(np.array([0, 1, 2, 0, 2, 3], np.uint16), "SCALAR", 5123)}]}
    doc.json["meshes"] = [arm_mesh, hand_mesh]
    q_arm = _quat([0, 1, 0], 0.3)
    doc.json["nodes"] = [
        {"name": "Armature", "children": [1], "scale": [0.5, 0.5, 0.5], "rotation": q_arm,
         "translation": [0.1, 0.2, 0]},
        {"name": "shoulder", "children": [2], "translation": [0, 1, 0],
         "rotation": _quat([0, 0, 1], 0.2)},
        {"name": "elbow", "children": [3], "translation": [1, 0, 0]},
        {"name": "handNode", "mesh": 1, "translation": [1, 0, 0], "scale": [0.5, 0.5, 0.5]},
        {"name": "armNode", "mesh": 0, "skin": 0},
    ]
    # bound at shoulder rotation 0 (not the rest pose's 0.2): the rest pose deforms the strip
    armature = _trs((0.1, 0.2, 0), q_arm, 0.5)
    bind0 = armature @ _trs((0, 1, 0))
    bind1 = bind0 @ _trs((1, 0, 0))
    ibm = np.stack([np.linalg.inv(bind0), np.linalg.inv(bind1)])
    doc.json["skins"] = [{"joints": [1, 2], "inverseBindMatrices": doc.acc(
        ibm.transpose(0, 2, 1).reshape(2, 16).astype(np.float32), "MAT4")}]
    doc.json["scenes"][0]["nodes"] = [0, 4]
    times = np.array([0, 0.5, 1.0, 1.5], np.float32)
    rot = np.array([_quat([0, 0, 1], a) for a in (0.0, 0.8, 1.6, 2.6)], np.float32)
    rot[2] *= -1                      # the same rotation, the other sign: no flip on import
    spin = np.array([_quat([1, 0.5, 0], a) for a in (0.0, -0.5, 0.4, 0.9)], np.float32)
    wts = np.array([0, 1, 0.5, 0.25], np.float32)
    inp = doc.acc(times.reshape(-1, 1), "SCALAR", bounds=True)
    doc.json["animations"] = [{"name": "wave", "samplers": [
        {"input": inp, "output": doc.acc(rot, "VEC4")},
        {"input": inp, "output": doc.acc(spin, "VEC4")},
        {"input": inp, "output": doc.acc(wts.reshape(-1, 1), "SCALAR")}],
        "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}},
                     {"sampler": 1, "target": {"node": 1, "path": "rotation"}},
                     {"sampler": 2, "target": {"node": 4, "path": "weights"}}]}]
    wave = doc.json["animations"][0]
    if translation_channel:
        elbow = np.array([[1, 0, 0], [1.2, 0.1, 0], [0.9, -0.2, 0.1], [1, 0, 0.3]], np.float32)
        wave["samplers"].append({"input": inp, "output": doc.acc(elbow, "VEC3")})
        wave["channels"].append({"sampler": len(wave["samplers"]) - 1,
                                 "target": {"node": 2, "path": "translation"}})
        # per key: in-tangent, value, out-tangent (metres per second)
        shoulder = np.array([[[0, 0, 0], [0, 1, 0], [0.4, 0, 0]],
                             [[0.2, 0.3, 0], [0.3, 1.2, -0.1], [0.1, -0.2, 0.5]],
                             [[0, 0, 0], [-0.2, 0.8, 0.2], [0, 0, 0]]], np.float32)
        t3 = doc.acc(np.array([0, 0.6, 1.4], np.float32).reshape(-1, 1), "SCALAR", bounds=True)
        doc.json["animations"].append({"name": "slide", "samplers": [
            {"input": t3, "output": doc.acc(shoulder.reshape(-1, 3), "VEC3"),
             "interpolation": "CUBICSPLINE"},
            {"input": t3, "output": doc.acc(elbow[:3] * [1, -1, 1], "VEC3")}],
            "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}},
                         {"sampler": 1, "target": {"node": 2, "path": "translation"}}]})
    if scale_channel:
        grow = np.array([[1, 1, 1], [1.1, 1.1, 1.1], [1, 1, 1], [1, 1, 1]], np.float32)
        wave["samplers"].append({"input": inp, "output": doc.acc(grow, "VEC3")})
        wave["channels"].append({"sampler": len(wave["samplers"]) - 1,
                                 "target": {"node": 2, "path": "scale"}})
    return doc


def test_skinned_file_sits_and_moves_where_threejs_puts_it(tmp_path):
    path = write(tmp_path, skinned_doc(), "arm.glb")
    assert_valid(path)
    face = load_gltf(path)
    assert face.skeleton is not None and face.skin is not None
    anim = read_gltf(path).animations[0]
    assert set(anim.channels) >= {"elbow.rx", "elbow.ry", "elbow.rz", "shoulder.rz", "bulge"}
    clip = anim.to_clip(fps=2)
    times = np.array([0, 0.5, 1.0, 1.5])
    ours = face.evaluate(clip.evaluate(times, face)).points
    theirs = three_frames(path, "wave", times)
    for i in range(len(times)):
        three = np.concatenate([m["positions"] for m in theirs[i]]) * CM
        assert np.abs(three - ours[i]).max() < TOL_CM, (times[i], np.abs(three - ours[i]).max())
    # at rest (no animation): the pose of the nodes, not the bind pose
    (rest,) = three_frames(path, None, [0])
    three = np.concatenate([m["positions"] for m in rest]) * CM
    np.testing.assert_allclose(face.evaluate().points[0], three, atol=TOL_CM)
    # the rotation keys became continuous Euler curves: no jump at the sign-flipped key
    rz = anim.channels["elbow.rz"].values
    np.testing.assert_allclose(rz, [0, 0.8, 1.6, 2.6], atol=1e-5)


def test_node_translations_play_as_joint_translation_dofs_as_threejs_plays_them(tmp_path):
    path = write(tmp_path, skinned_doc(translation_channel=True), "arm.glb")
    assert_valid(path)
    face = load_gltf(path)
    g = read_gltf(path)
    assert not [s for s in g.skipped if "translation" in s], g.skipped
    wave, slide = g.animations
    assert {"elbow.tx", "elbow.ty", "elbow.tz", "elbow.rz"} <= set(wave.channels)
    assert set(slide.channels) == {f"{j}.t{a}" for j in ("shoulder", "elbow") for a in "xyz"}
    assert not wave.unused and not slide.unused
    # the joints' translation DOFs: unbounded, bound to the joints' translation axes
    for dof in ("shoulder.tx", "elbow.ty"):
        d = face.dofs[dof]
        assert (d.min, d.max, d.default, d.kind) == (-math.inf, math.inf, 0.0, "joint")
    assert face.rig.joint_bindings["elbow.tz"] == ("elbow", 5)
    # the elbow's keys are offsets from its rest translation, scaled by the armature's 0.5
    np.testing.assert_allclose(wave.channels["elbow.tx"].values,
                               np.array([0, 0.2, -0.1, 0]) * 0.5 * CM, atol=1e-5)
    # wave: compared at its keys (between them rotations slerp in three.js); slide has only
    # translations and weights, so three.js and facer agree between keys too (CUBICSPLINE)
    for anim, times in ((wave, [0, 0.5, 1.0, 1.5]), (slide, [0, 0.2, 0.6, 0.95, 1.2, 1.4])):
        clip = anim.to_clip(fps=10)
        ours = face.evaluate(clip.evaluate(np.array(times), face)).points
        theirs = three_frames(path, anim.name, times)
        for i, t in enumerate(times):
            three = np.concatenate([m["positions"] for m in theirs[i]]) * CM
            err = np.abs(three - ours[i]).max()
            assert err < TOL_CM, (anim.name, t, err)
        moved = np.abs(ours - face.evaluate().points[0]).max()
        assert moved > 5.0, (anim.name, moved)       # the translations move it by centimetres


def test_scale_channels_are_reported_not_used(tmp_path):
    path = write(tmp_path, skinned_doc(scale_channel=True), "arm.glb")
    face = read_gltf(path)
    notes = [s for s in face.skipped if "scale" in s]
    assert notes and "elbow" in notes[0] and "no scale" in notes[0], face.skipped
    assert face.animations[0].unused


def test_exports_with_exact_curves_are_valid(tmp_path):
    from facer.channel import Channel
    from facer.io.gltf import WeightsAnimation
    from facer.testrig import test_rig

    rig = test_rig(8)
    a, b = rig.morphs.names[:2]
    curves = {a: Channel([(0, 0, "flat", "flat"), (0.5, 1, "smooth", "smooth"),
                          (1.25, 0.2, "flat", "flat")]),
              b: Channel([(0, 0, "step", "step"), (1, 1, "step", "step")])}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GltfWarning)
        write_glb(tmp_path / "c.glb", rig, [WeightsAnimation("talk", curves)])
    assert_valid(tmp_path / "c.glb")


def facecap_doc(keys=335, fps=30.0):
    """A facecap-like file: a head with ARKit-named targets and two eyes, each a mesh under a
    node the animation rotates (head turns, gaze), 30 fps keys; positions quantized
    (KHR_mesh_quantization: normalized shorts)."""
    doc = Doc()
    doc.json["extensionsUsed"] = doc.json["extensionsRequired"] = ["KHR_mesh_quantization"]
    g = np.linspace(-0.08, 0.08, 5)
    head = np.array([[x, y, 0.1 - 4 * (x * x + y * y)] for y in g for x in g])
    q = np.round(head / 0.1 * 32767).astype(np.int16)
    tri = []
    for r in range(4):
        for c in range(4):
            a = 5 * r + c
            tri += [a, a + 1, a + 6, a, a + 6, a + 5]
    jaw = np.zeros((25, 3), np.float32)
    jaw[:10, 1] = -0.02
    blink = np.zeros((25, 3), np.float32)
    blink[17:20, 1] = -0.005
    padded = np.zeros((25, 4), np.int16)       # 6-byte elements padded to 8 (alignment)
    padded[:, :3] = q
    view = doc.view(padded.tobytes(), stride=8)
    pos = doc.acc(q, "VEC3", ctype=5122, normalized=True, view=view, count=25)
    doc.json["accessors"][pos].update(min=q.min(0).tolist(), max=q.max(0).tolist())
    doc.json["meshes"].append({"name": "head", "primitives": [{
        "attributes": {"POSITION": pos},
        "indices": doc.acc(np.array(tri, np.uint16), "SCALAR", 5123),
        "targets": [{"POSITION": doc.acc(jaw, "VEC3", bounds=True)},
                    {"POSITION": doc.acc(blink, "VEC3", bounds=True)}]}],
        "extras": {"targetNames": ["jawOpen", "eyeBlinkLeft"]}})
    eye = np.array([[-0.01, -0.01, 0], [0.01, -0.01, 0], [0.01, 0.01, 0], [-0.01, 0.01, 0]],
                   np.float32)
    doc.json["meshes"].append({"name": "eye", "primitives": [{
        "attributes": {"POSITION": doc.acc(eye, "VEC3", bounds=True)},
        "indices": doc.acc(np.array([0, 1, 2, 0, 2, 3], np.uint16), "SCALAR", 5123)}]})
    doc.json["nodes"] = [
        {"name": "grp_transform", "children": [1, 2, 3]},
        {"name": "mesh_head", "mesh": 0, "scale": [0.1, 0.1, 0.1]},
        {"name": "grp_eyeLeft", "children": [4], "translation": [0.03, 0.03, 0.1]},
        {"name": "grp_eyeRight", "children": [5], "translation": [-0.03, 0.03, 0.1]},
        {"name": "mesh_eyeLeft", "mesh": 1, "translation": [0, 0, 0.01]},
        {"name": "mesh_eyeRight", "mesh": 1, "translation": [0, 0, 0.01]},
    ]
    doc.json["scenes"][0]["nodes"] = [0]
    t = np.arange(keys) / fps
    turn = np.array([_quat([0, 1, 0], 0.5 * math.sin(x)) for x in t], np.float32)
    gaze = np.array([_quat([1, 0.3, 0], 0.3 * math.sin(3 * x)) for x in t], np.float32)
    w = np.column_stack([0.5 + 0.5 * np.sin(2 * t), (np.sin(5 * t) > 0.9)]).astype(np.float32)
    inp = doc.acc(t.astype(np.float32).reshape(-1, 1), "SCALAR", bounds=True)
    doc.json["animations"] = [{"name": "Key|Take 001|BaseAction", "samplers": [
        {"input": inp, "output": doc.acc(turn, "VEC4")},
        {"input": inp, "output": doc.acc(gaze, "VEC4")},
        {"input": inp, "output": doc.acc(w.reshape(-1, 1), "SCALAR")}],
        "channels": [{"sampler": 0, "target": {"node": 0, "path": "rotation"}},
                     {"sampler": 1, "target": {"node": 2, "path": "rotation"}},
                     {"sampler": 1, "target": {"node": 3, "path": "rotation"}},
                     {"sampler": 2, "target": {"node": 1, "path": "weights"}}]}]
    return doc


def test_facecap_like_file_plays_its_head_turns_and_gaze(tmp_path):
    from facer.io.faces import key_rate
    from facer.player import Player

    path = write(tmp_path, facecap_doc(), "facecap.glb")
    assert_valid(path)
    face = load_gltf(path)
    assert face.skeleton.names == ("grp_transform", "grp_eyeLeft", "grp_eyeRight")
    assert "AU26" in face.au_map.keys
    (anim,) = read_gltf(path).animations
    assert key_rate(anim) == 30.0
    clip = anim.to_clip(key_rate(anim))
    assert len(Player(face, clip)) == 335
    times = np.array([0, 40, 101, 250, 334]) / 30.0
    ours = face.evaluate(clip.evaluate(times, face)).points
    theirs = three_frames(path, anim.name, times)
    for i in range(len(times)):
        three = np.concatenate([m["positions"] for m in theirs[i]]) * CM
        assert np.abs(three - ours[i]).max() < TOL_CM, (times[i], np.abs(three - ours[i]).max())
    rest = face.evaluate().points[0]
    assert np.abs(ours - rest).max() > 1.0          # the head turns by centimetres


def test_compressed_files_are_refused_by_name(tmp_path):
    doc = facecap_doc(keys=3)
    doc.json["extensionsUsed"] = doc.json["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    with pytest.raises(Exception) as err:
        read_gltf(write(tmp_path, doc, "draco.glb"))
    assert "KHR_draco_mesh_compression: facer does not decode it" in str(err.value)
    assert "draco.glb" in str(err.value)


def test_translation_defaults_are_the_rest_pose_and_round_trip(tmp_path):
    """A rig whose translation DOF rests away from 0: three.js shows facer's rest pose (the node
    translation is offset + default), and a re-import keeps offset and default apart."""
    from facer.channel import Channel
    from facer.character import Character
    from facer.clip import Clip, ClipChannel
    from facer.rig import Rig
    from facer.testrig import test_rig

    base = test_rig(8)
    spec = base.rig.to_dict()
    spec["dofs"]["head.ty"]["default"] = 1.5
    rig = Character(base.name, base.mesh, base.morphs, base.skeleton, base.skin,
                    rig=Rig.from_dict({"expressions": [], **spec}, "test"), au_map=base.au_map,
                    landmarks=base.landmarks)
    clip = Clip([ClipChannel("head.tx", Channel([(0, 0), (0.5, 2.0), (1, -1.0)]), "test"),
                 ClipChannel("head.ty", Channel([(0, 1.5), (1, 0.5)]), "test")],
                fps=10, range=(0, 1), name="slide")
    out = tmp_path / "moved.glb"
    write_glb(out, rig, [clip])
    assert_valid(out)
    (rest,) = three_frames(out, None, [0])
    np.testing.assert_allclose(rest[0]["positions"] * CM, rig.evaluate().points[0], atol=TOL_CM)
    times = np.linspace(0, 1, 11)
    ours = rig.evaluate(clip.evaluate(times, rig)).points
    theirs = three_frames(out, "slide", times)
    for i in range(len(times)):
        assert np.abs(theirs[i][0]["positions"] * CM - ours[i]).max() < TOL_CM
    back = load_gltf(out)
    np.testing.assert_allclose(back.skeleton.offsets, rig.skeleton.offsets, atol=1e-12)
    assert back.dofs["head.ty"].default == 1.5
    np.testing.assert_allclose(back.evaluate().points, rig.evaluate().points, atol=TOL_CM)
    stored = read_gltf(out).animations[0]
    np.testing.assert_allclose(stored.channels["head.ty"].evaluate(times),
                               np.linspace(1.5, 0.5, 11), atol=1e-5)
    b = back.evaluate(stored.to_clip(10).evaluate(times, back)).points
    assert np.abs(b - ours).max() < TOL_CM
