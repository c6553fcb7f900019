"""Head pose, gaze and head position from OpenFace 2.x and Py-Feat rows laid out as the real
files are (OpenFace 2.2 FeatureExtraction, Py-Feat Fex CSV), replayed on a character."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from facer.errors import FormatError
from facer.io.capture import load_capture, read_openface, read_pyfeat
from facer.io.headpose import NOMINAL_FULL_SCALE, camera_rotation_to_face, full_scale_of
from facer.testrig import test_rig

OF_AUS_R = ["01", "02", "04", "05", "06", "07", "09", "10", "12", "14", "15", "17", "20", "23",
            "25", "26", "45"]
OF_AUS_C = OF_AUS_R[:-1] + ["28", "45"]


def openface_header():
    """The column order of OpenFace 2.2 FeatureExtraction output."""
    cols = ["frame", "face_id", "timestamp", "confidence", "success"]
    cols += [f"gaze_{e}_{a}" for e in (0, 1) for a in "xyz"] + ["gaze_angle_x", "gaze_angle_y"]
    cols += [f"eye_lmk_{a}_{i}" for a in ("x", "y", "X", "Y", "Z") for i in range(56)]
    cols += ["pose_Tx", "pose_Ty", "pose_Tz", "pose_Rx", "pose_Ry", "pose_Rz"]
    cols += [f"{a}_{i}" for a in ("x", "y", "X", "Y", "Z") for i in range(68)]
    cols += ["p_scale", "p_rx", "p_ry", "p_rz", "p_tx", "p_ty"] + [f"p_{i}" for i in range(34)]
    cols += [f"AU{a}_r" for a in OF_AUS_R] + [f"AU{a}_c" for a in OF_AUS_C]
    return cols


def openface_csv(path, rows):
    """rows: dicts of the columns that matter; the rest filled as a tracker writes them."""
    cols = openface_header()
    lines = [", ".join(cols)]                       # OpenFace puts a blank after each comma
    for k, r in enumerate(rows):
        values = {"frame": k + 1, "face_id": r.get("face_id", 0),
                  "timestamp": f"{r.get('t', k / 30):.3f}", "confidence": 0.98,
                  "success": r.get("success", 1), "pose_Tz": 520.0}
        values.update({c: v for c, v in r.items() if c in cols})
        lines.append(", ".join(str(values.get(c, "0.0")) for c in cols))
    path.write_text("\n".join(lines) + "\n")
    return path


pytestmark = pytest.mark.filterwarnings("ignore:.*has no AU map entry")


@pytest.fixture(scope="module")
def rig():
    return test_rig(10)


def test_full_scale_follows_the_au_map(rig):
    scale = full_scale_of(rig)
    assert scale[51] == pytest.approx(0.6) and scale[52] == pytest.approx(0.6)  # head.ry 0.6
    assert scale[61] == pytest.approx(0.5)          # each eye turns by its own gain, not 1.0


def test_camera_rotation_to_face_space():
    # small turns: pitch keeps its sign, yaw and roll flip (camera y down, z away)
    got = camera_rotation_to_face(np.array([[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0, 0, 0.01]]))
    np.testing.assert_allclose(got, np.diag([0.01, -0.01, -0.01]), atol=1e-9)
    # large combined angles: the face-space matrix is S R S exactly
    cam = np.array([[0.3, -0.5, 0.2]])
    face = camera_rotation_to_face(cam)[0]
    r = Rotation.from_euler("XYZ", cam[0]).as_matrix()
    s = np.diag([1.0, -1.0, -1.0])
    np.testing.assert_allclose(Rotation.from_euler("ZYX", face[::-1]).as_matrix(), s @ r @ s,
                               atol=1e-12)


def test_openface_head_turns_by_the_captured_angle(tmp_path, rig):
    rows = [{"pose_Ry": 0.0}, {"pose_Ry": -0.3}, {"pose_Ry": 0.2}, {"pose_Rx": 0.25},
            {"pose_Rx": -0.1}]
    path = openface_csv(tmp_path / "take.csv", rows)
    clip = load_capture(path, rig)
    t = np.round(np.arange(5) / 30, 3)           # the timestamps as written
    pose = clip.evaluate(t, rig)
    # yaw: pose_Ry -0.3 is a turn to the subject's left by 0.3 rad (AU51), +0.2 to the right
    np.testing.assert_allclose(pose["head.ry"], [0, 0.3, -0.2, 0, 0], atol=1e-9)
    # pitch: pose_Rx > 0 is head down (AU54); the testrig maps no AU53/54, so no head.rx
    assert "AU54" not in clip.targets
    without = read_openface(path)
    np.testing.assert_allclose(without["AU51"].evaluate(t), [0, 0.3 / NOMINAL_FULL_SCALE[51],
                                                             0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(without["AU54"].evaluate(t)[3], 0.25 / NOMINAL_FULL_SCALE[54])
    np.testing.assert_allclose(without["AU53"].evaluate(t)[4], 0.1 / NOMINAL_FULL_SCALE[53])


def test_openface_gaze_is_taken_relative_to_the_head(tmp_path, rig):
    rows = [{"gaze_angle_x": 0.2}, {"gaze_angle_x": 0.2, "pose_Ry": -0.1},
            {"gaze_angle_x": -0.15}]
    path = openface_csv(tmp_path / "gaze.csv", rows)
    t = np.round(np.arange(3) / 30, 3)
    pose = load_capture(path, rig).evaluate(t, rig)
    # the eyes turn to the subject's left by 0.2; with the head turned 0.1 that way, by 0.1
    np.testing.assert_allclose(pose["eye_L.ry"], [0.2, 0.1, -0.15], atol=1e-9)
    np.testing.assert_allclose(pose["eye_R.ry"], [0.2, 0.1, -0.15], atol=1e-9)
    # without the pose the gaze plays as it is; without the gaze the eyes stay
    pose = load_capture(path, rig, pose=False).evaluate(t, rig)
    np.testing.assert_allclose(pose["eye_L.ry"], [0.2, 0.2, -0.15], atol=1e-9)
    np.testing.assert_allclose(pose["head.ry"], 0.0)
    clip = load_capture(path, rig, gaze=False)
    assert not any(k in clip.targets for k in ("AU61", "AU62", "AU63", "AU64"))


def test_head_position_is_off_by_default_and_drives_the_root_when_asked(tmp_path, rig):
    rows = [{"pose_Tx": 10.0, "pose_Ty": 5.0, "pose_Tz": 500.0},
            {"pose_Tx": 30.0, "pose_Ty": -5.0, "pose_Tz": 470.0}]
    path = openface_csv(tmp_path / "move.csv", rows)
    t = np.round(np.arange(2) / 30, 3)
    clip = read_openface(path)
    assert not any(k.endswith((".tx", ".ty", ".tz")) for k in clip.targets)
    # the distance alone: 30 mm nearer than the median -> head forward (AU57)
    np.testing.assert_allclose(clip["AU57"].evaluate(t), [0, 15 / 30], atol=1e-9)
    pose = load_capture(path, rig, translation=True).evaluate(t, rig)
    # mm -> cm, camera x right = subject's left, y down -> up, z away -> toward the viewer
    np.testing.assert_allclose(pose["head.tx"], [0, 2.0], atol=1e-9)
    np.testing.assert_allclose(pose["head.ty"], [0, 1.0], atol=1e-9)
    np.testing.assert_allclose(pose["head.tz"], [0, 3.0], atol=1e-9)


def test_several_faces_missing_frames_and_odd_rates_keep_working(tmp_path, rig):
    rows = [{"face_id": 0, "t": 0.0, "pose_Ry": -0.3}, {"face_id": 1, "t": 0.0, "pose_Ry": 0.3},
            {"face_id": 0, "t": 0.07, "pose_Ry": -0.1, "success": 0},
            {"face_id": 1, "t": 0.07, "pose_Ry": 0.3},
            {"face_id": 0, "t": 0.14, "pose_Ry": 0.1}, {"face_id": 1, "t": 0.14, "pose_Ry": 0.3}]
    path = openface_csv(tmp_path / "two.csv", rows)
    clip = load_capture(path, rig)
    assert clip.fps == pytest.approx(14.286, abs=1e-3)
    pose = clip.evaluate(np.array([0.0, 0.07, 0.14]), rig)
    # face 0; the lost frame is bridged from the frames either side
    np.testing.assert_allclose(pose["head.ry"], [0.3, 0.1, -0.1], atol=1e-9)
    other = load_capture(path, rig, face_id=1).evaluate(np.array([0.0, 0.14]), rig)
    np.testing.assert_allclose(other["head.ry"], [-0.3, -0.3], atol=1e-9)


PYFEAT_HEADER = (["frame", "FaceRectX", "FaceRectY", "FaceRectWidth", "FaceRectHeight",
                  "FaceScore"] + [f"x_{i}" for i in range(68)] + [f"y_{i}" for i in range(68)]
                 + ["Pitch", "Roll", "Yaw"]
                 + [f"AU{a}" for a in ("01", "02", "04", "05", "06", "07", "09", "10", "11",
                                       "12", "14", "15", "17", "20", "23", "24", "25", "26",
                                       "28", "43")]
                 + ["anger", "disgust", "fear", "happiness", "sadness", "surprise", "neutral",
                    "input", "approx_time"])


def pyfeat_csv(path, rows):
    lines = [",".join([""] + PYFEAT_HEADER)]       # pandas writes its index first
    for k, r in enumerate(rows):
        values = {"frame": r.get("frame", k), "FaceScore": r.get("FaceScore", 0.99),
                  "Pitch": 0.0, "Roll": 0.0, "Yaw": 0.0,
                  "input": "take.mp4", "approx_time": f"00:0{k // 10}.{k % 10:02d}"}
        values.update(r)
        fields = [str(k)] + ["" if r.get("no_face") and c not in ("frame", "input",
                                                                    "approx_time")
                             else str(values.get(c, "0.1")) for c in PYFEAT_HEADER]
        lines.append(",".join(fields))
    path.write_text("\n".join(lines) + "\n")
    return path


def test_pyfeat_pose_in_degrees(tmp_path, rig):
    rows = [{"Yaw": 0.0, "frame": 0}, {"Yaw": 20.0, "frame": 1}, {"no_face": True, "frame": 2},
            {"Yaw": -10.0, "frame": 3}, {"Pitch": 12.0, "frame": 4}]
    path = pyfeat_csv(tmp_path / "fex.csv", rows)
    clip = read_pyfeat(path)
    t = clip["AU51"].keys
    times = [k.time for k in t]
    # Yaw > 0 turns to the subject's right (AU52), as pose_Ry does
    au52 = clip["AU52"].evaluate(np.array(times))
    assert au52[1] == pytest.approx(math.radians(20) / NOMINAL_FULL_SCALE[52])
    assert clip["AU51"].evaluate(np.array(times))[2] == pytest.approx(
        math.radians(10) / NOMINAL_FULL_SCALE[51])
    assert clip["AU54"].evaluate(np.array(times))[3] == pytest.approx(
        math.radians(12) / NOMINAL_FULL_SCALE[54])
    pose = load_capture(path, rig).evaluate(np.array(times), rig)
    np.testing.assert_allclose(pose["head.ry"], np.radians([0, -20, 10, 0]), atol=1e-9)
    assert "AU51" not in read_pyfeat(path, pose=False).targets


def test_a_long_openface_file_is_read_in_memory_near_its_size(tmp_path):
    """OpenFace writes 714 columns and the reader uses 29: only those fields are kept per row,
    so reading takes about twice the file's size (keeping every field took ten times)."""
    rng = np.random.default_rng(0)
    cols = openface_header()
    values = rng.uniform(-100.0, 600.0, (1500, len(cols)))
    values[:, :5] = np.c_[np.arange(1, 1501), np.zeros(1500), np.arange(1500) / 30.0,
                          np.full(1500, 0.98), np.ones(1500)]
    path = tmp_path / "long.csv"
    path.write_text(", ".join(cols) + "\n"
                    + "\n".join(", ".join(f"{v:.3f}" for v in row) for row in values) + "\n")
    code = textwrap.dedent(f"""
        import resource, warnings
        from facer.io.capture import read_openface
        warnings.simplefilter("ignore")
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        clip = read_openface({str(path)!r})
        after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        print(len(clip.channels), (after - before) * 1024)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    assert out.returncode == 0, out.stderr[-800:]
    channels, grown = map(int, out.stdout.split())
    assert channels >= 17
    assert grown < 4 * path.stat().st_size, (grown, path.stat().st_size)


def test_errors_in_a_full_openface_row_point_at_the_field_as_written(tmp_path):
    """The reader keeps only the columns it uses; errors still name the file's own line and
    column, and a row cut short says how many fields it has."""
    path = openface_csv(tmp_path / "of.csv", [{}, {"AU12_r": "x"}, {}])
    line = path.read_text().splitlines()[2]
    col = line.index(", x") + 3
    with pytest.raises(FormatError, match=rf"of\.csv:3:{col}: expected a number in column "
                                          r"'AU12_r'"):
        read_openface(path)
    text = openface_csv(path, [{}, {}, {}]).read_text().splitlines()
    text[3] = ", ".join(text[3].split(", ")[:400])
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(FormatError, match=rf"of\.csv:4: expected {len(openface_header())} "
                                          r"fields, got 400"):
        read_openface(path)
