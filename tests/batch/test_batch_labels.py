"""Labels and masks against independent computation: landmarks projected here with the
label's own camera, visibility from the geometry, masks against the picture, AUs read back."""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest

from batch_helpers import write_sweep

pytestmark = pytest.mark.render

SWEEP = """\
name = "labels"
size = [96, 80]
aa = "none"
resolution = 2000
[axes]
expression = ["aus:12C+26", "neutral", "preset:happiness", "at:0.7,0.3", "aus:AU1:1+AU2:1"]
camera = ["front", "90,0", "30,10"]
"""


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """(sweep, items, {id: (files, label)}) for every item, rendered in this process."""
    from facer.batch.items import expand
    from facer.batch.sweep import load_sweep
    from facer.batch.worker import render_item

    sweep = load_sweep(write_sweep(tmp_path_factory.mktemp("labels"), SWEEP))
    items = expand(sweep)
    out = {}
    for it in items:
        files = render_item(sweep, it)
        out[it.id] = (files, json.loads(files[f"labels/{it.id}.json"]))
    return sweep, items, out


def _item(items, expression, camera):
    return next(it for it in items if it.expression == expression and it.camera == camera)


def _image(data: bytes) -> np.ndarray:
    from PIL import Image

    with Image.open(io.BytesIO(data)) as im:
        return np.asarray(im.convert("RGB")).astype(np.int64)


def test_landmarks_are_the_points_projected_with_the_labelled_camera(rendered):
    from facer.face import builtin_face

    sweep, items, out = rendered
    face = builtin_face(2000)
    for expression, camera in (("aus:12C+26", "front"), ("preset:happiness", "30,10")):
        it = _item(items, expression, camera)
        label = out[it.id][1]
        if expression.startswith("aus:"):
            from facer.facs import parse_code

            values = face.au_map.to_values(parse_code(expression[4:]), face.dofs)
        else:
            from facer.emotion import load_presets, preset_values

            values = preset_values(load_presets()["happiness"], face)[None]
        points = face.evaluate(values).points[0].astype(np.float64)
        K = np.array(label["camera"]["intrinsics"]["K"])
        R = np.array(label["camera"]["extrinsics"]["R"])
        t = np.array(label["camera"]["extrinsics"]["t"])
        assert label["camera"]["intrinsics"]["fy"] == pytest.approx(
            40.0 / math.tan(math.radians(12.0)), abs=1e-3)
        for name, (x, y, _) in label["landmarks_2d"].items():
            cam = R @ points[face.landmarks[name]] + t
            assert cam[2] > 0
            px = K @ (cam / cam[2])
            assert (x, y) == pytest.approx((px[0], px[1]), abs=2e-3), name


def test_visibility_follows_the_view(rendered):
    sweep, items, out = rendered
    front = out[_item(items, "neutral", "front").id][1]["landmarks_2d"]
    side = out[_item(items, "neutral", "90,0").id][1]["landmarks_2d"]
    for name in ("eye_L", "eye_R", "nose_tip", "lip_corner_L", "lip_corner_R", "chin"):
        assert front[name][2] is True, name
    # the camera on the subject's left: the right eye and mouth corner are behind the head
    assert side["eye_L"][2] is True and side["lip_corner_L"][2] is True
    assert side["eye_R"][2] is False and side["lip_corner_R"][2] is False
    assert side["nose_tip"][2] is True


def test_masks_agree_with_the_picture(rendered):
    """Background in the mask is exactly where the picture shows the backdrop gradient (one
    colour per row: taken from the image's left column, outside the head), and the parts
    sit under the landmarks that belong to them."""
    from facer.render.masks import PART_IDS, read_mask_png

    sweep, items, out = rendered
    for it in items:
        files, label = out[it.id]
        ids = read_mask_png(files[f"masks/{it.id}.png"])
        img = _image(files[f"images/{it.id}.png"])
        assert ids.shape == img.shape[:2] == (80, 96)
        assert ids[:, 0].max() == 0                       # the left column is backdrop
        backdrop = img[:, :1, :]                          # per-row colour of the backdrop
        like = (np.abs(img - backdrop).max(axis=2) <= 2)
        bg = ids == 0
        assert (like & bg).sum() >= 0.995 * bg.sum()
        assert (~like & ~bg).sum() >= 0.97 * (~bg).sum()
        lm = label["landmarks_2d"]
        if it.camera == "90,0":  # in profile these points are on the outline itself
            continue
        checks = [("nose_tip", {"skin"}), ("brow_mid_L", {"brows", "skin"})]
        if it.camera == "front":  # seen at an angle, the eyeball's front can be a lid's pixel
            checks += [("eye_L", {"pupil", "iris"}), ("eye_R", {"pupil", "iris"})]
        for name, parts in checks:
            x, y, vis = lm[name]
            if vis:
                got = ids[int(round(y)), int(round(x))]
                assert got in {PART_IDS[p] for p in parts}, (it, name, got)


def test_aus_read_back_as_the_face_shows_them(rendered):
    sweep, items, out = rendered
    aus = out[_item(items, "aus:12C+26", "front").id][1]["aus"]
    assert aus["AU12L"] == aus["AU12R"] == aus["AU12"] == pytest.approx(0.55, abs=2e-3)
    assert aus["AU26"] == pytest.approx(1.0, abs=2e-3)
    assert max(v for k, v in aus.items() if k not in ("AU12L", "AU12R", "AU12", "AU26")) < 0.01
    # AU1 and AU2 at full: AU2 also pulls the inner frontalis (gain 0.12), which clamps at 1,
    # so the face shows AU2 at full and AU1 at about 0.88
    both = out[_item(items, "aus:AU1:1+AU2:1", "front").id][1]["aus"]
    assert both["AU2L"] == pytest.approx(1.0, abs=2e-3)
    assert both["AU1L"] == pytest.approx(0.88, abs=0.01)
    neutral = out[_item(items, "neutral", "front").id][1]
    assert max(neutral["aus"].values()) == 0.0
    assert "valence" not in neutral and "preset_weights" not in neutral
    happy = out[_item(items, "preset:happiness", "front").id][1]
    from facer.emotion import load_presets

    preset = load_presets()["happiness"]
    # AU25 (lips_part 1.0) and AU26B (+0.07) together ask lips_part for 1.07; the DOF stops
    # at 1, so the face shows the lips parted as far as AU25 at 0.93 parts them alone
    shown = dict(preset.aus, AU25=0.93)
    for key, value in shown.items():
        assert happy["aus"][key] == pytest.approx(value, abs=2e-3), key
    assert (happy["valence"], happy["arousal"]) == pytest.approx(preset.at)
    assert happy["preset_weights"] == {"happiness": 1.0}
    plane = out[_item(items, "at:0.7,0.3", "front").id][1]
    assert (plane["valence"], plane["arousal"]) == (0.7, 0.3)
    assert sum(plane["preset_weights"].values()) == pytest.approx(1.0, abs=1e-3)


def test_head_pose_and_camera(rendered):
    sweep, items, out = rendered
    front = out[_item(items, "neutral", "front").id][1]
    assert [front["head_pose"][k] for k in ("yaw", "pitch", "roll")] == [0.0, 0.0, 0.0]
    turned = out[_item(items, "neutral", "30,10").id][1]
    # the camera 30 degrees toward the subject's left: the head turns 30 degrees to its right
    # as the camera sees it, and 10 degrees up
    assert turned["head_pose"]["yaw"] == pytest.approx(-30.0, abs=1e-3)
    assert turned["head_pose"]["pitch"] == pytest.approx(10.0, abs=1e-3)
    assert turned["head_pose"]["roll"] == pytest.approx(0.0, abs=1e-3)
    R = np.array(turned["camera"]["extrinsics"]["R"])
    assert R @ R.T == pytest.approx(np.eye(3), abs=1e-4)
    pos = np.array(turned["camera"]["extrinsics"]["position"])
    az = math.degrees(math.atan2(pos[0] - 0.0, pos[2]))
    assert az == pytest.approx(30.0, abs=0.5)
    assert turned["render"]["size"] == [96, 80] and turned["render"]["face_resolution"] == 2000
    assert turned["identity"]["name"] == "builtin"


def test_part_ids_fixed_and_deterministic():
    from facer.render.masks import PALETTE, PART_IDS, part_id, part_ids

    names = ["skin", "hair", "ears", "neck", "horns", "beard", "mouth"]
    ids = part_ids(names)
    assert ids["hair"] == 10 and ids["ears"] == 11 and ids["neck"] == 12 and ids["mouth"] == 9
    assert 64 <= ids["horns"] < 256 and ids["horns"] == part_id("horns")
    assert part_ids(list(reversed(names))) == ids
    assert len(set(ids.values())) == len(ids)
    assert len({tuple(c) for c in PALETTE}) == 256
    assert set(PART_IDS.values()) == set(range(16))


def test_without_masks_visibility_comes_from_the_picture_depth(rendered, tmp_path):
    """masks = false skips the mask pass; the supersampled picture's depth tells the same
    hidden and visible landmarks."""
    from facer.batch.items import expand
    from facer.batch.sweep import load_sweep
    from facer.batch.worker import render_item

    sweep, items, out = rendered
    text = SWEEP.replace('aa = "none"', 'aa = "ssaa"\nmasks = false')
    plain = load_sweep(write_sweep(tmp_path, text))
    for camera in ("90,0", "front"):
        it = next(i for i in expand(plain) if i.expression == "neutral" and i.camera == camera)
        files = render_item(plain, it)
        assert not [k for k in files if k.startswith("masks/")]
        label = json.loads(files[f"labels/{it.id}.json"])
        assert label["mask"] is None
        lm = label["landmarks_2d"]
        ref = out[it.id][1]["landmarks_2d"]
        same = sum(lm[n][2] == ref[n][2] for n in lm)
        assert same >= len(lm) - 2, camera       # silhouette points may differ
        for name in ("eye_L", "eye_R", "nose_tip", "lip_corner_R"):
            assert lm[name][2] == ref[name][2], (camera, name)


def test_au_reading_is_the_bounded_least_squares_solution(monkeypatch):
    """The reader's answer against scipy's bounded solver on every pose: AUs within 0..1 (the
    reader takes its unbounded solution) and pushed past 1 or given negative (a bound is
    active: the reader falls back to the bounded solver)."""
    import scipy.optimize
    from scipy.optimize import lsq_linear

    from facer import builtin_face
    from facer.batch.labels import LAMBDA, AUReader

    face = builtin_face()
    reader = AUReader(face.au_map, face.dofs)
    rng = np.random.default_rng(3)
    keys = [k for k in reader.keys if not k.endswith(("L", "R"))][:30]
    poses, asked = [], []
    for k in range(24):
        hi = 1.0 if k < 12 else 1.6
        lo = 0.0 if k < 12 else -0.4
        aus = {key: float(rng.uniform(lo, hi)) for key in rng.choice(keys, 4, replace=False)}
        poses.append(face.au_map.to_values(aus, face.dofs)[0])
        asked.append(reader.requested({k: min(max(v, 0.0), 1.0) for k, v in aus.items()}))
    V, R = np.array(poses), np.array(asked)
    calls = []
    real = scipy.optimize.lsq_linear
    monkeypatch.setattr(scipy.optimize, "lsq_linear",
                        lambda *a, **kw: calls.append(1) or real(*a, **kw))
    got = reader.read(V, R)
    D = V[:, reader.columns] - np.asarray(face.dofs.defaults)[reader.columns]
    lhs = np.vstack([reader._G, math.sqrt(LAMBDA) * np.eye(len(reader.keys))])
    for t in range(len(V)):
        want = lsq_linear(lhs, np.concatenate([D[t], math.sqrt(LAMBDA) * R[t]]),
                          bounds=(0.0, 1.0), method="bvls").x
        assert np.abs(got[t] - want).max() < 1e-6, t
    assert 0 < len(calls) < len(V), len(calls)      # both ways were taken
