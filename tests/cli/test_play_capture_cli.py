"""``facer play`` with a capture: pose and gaze in or out, head position on request."""

from __future__ import annotations

import numpy as np
import pytest

from facer import testrig
from facer.cli import main

HEADER = ("frame, face_id, timestamp, confidence, success, gaze_angle_x, gaze_angle_y, "
          "pose_Tx, pose_Ty, pose_Tz, pose_Rx, pose_Ry, pose_Rz, AU01_r, AU12_r")
ROWS = ["1, 0, 0.000, 0.98, 1, 0.3, 0.0, 0, 0, 500, 0.0, -0.4, 0.0, 0.0, 0.0",
        "2, 0, 0.100, 0.98, 1, 0.3, 0.0, 40, 0, 500, 0.0, -0.4, 0.0, 0.0, 0.0"]


@pytest.fixture
def rig_face(monkeypatch):
    rig = testrig.test_rig(16)
    monkeypatch.setattr("facer.io.faces.load_face", lambda path=None, **options: rig)
    return rig


@pytest.fixture
def capture(tmp_path):
    path = tmp_path / "take.csv"
    path.write_text("\n".join([HEADER, *ROWS]) + "\n")
    return path


def test_pose_options_are_refused_for_other_clips(tmp_path, rig_face, capsys):
    clip = tmp_path / "c.toml"
    clip.write_text('[[channel]]\ntarget = "smile"\nkeys = [[0, 0], [1, 1]]\n')
    assert main(["play", str(clip), "-o", str(tmp_path / "x.gif"), "--no-pose"]) == 2
    assert "apply to captures" in capsys.readouterr().err


@pytest.mark.render
@pytest.mark.filterwarnings("ignore:.*has no AU map entry")
def test_play_capture_with_and_without_pose_and_gaze(tmp_path, rig_face, capture):
    import imageio.v3 as iio

    def frame(*flags):
        out = tmp_path / "_".join(["f", *[f.strip("-") for f in flags]])
        assert main(["play", str(capture), "-o", f"{out}/", "--size", "64x48", "--aa", "none",
                     "-q", *flags]) == 0
        return iio.imread(sorted(out.glob("frame_*.png"))[0]).astype(int)

    full, no_pose, no_gaze, neither = (frame(), frame("--no-pose"), frame("--no-gaze"),
                                       frame("--no-pose", "--no-gaze"))
    moved = tmp_path / "f_moved"
    assert main(["play", str(capture), "-o", f"{moved}/", "--size", "64x48", "--aa", "none",
                 "-q", "--head-translation"]) == 0
    # the head turn and the eyes each change the picture; leaving both out leaves neither
    assert np.abs(full - no_pose).mean() > np.abs(no_gaze - neither).mean() > 0
    assert np.abs(no_pose - neither).mean() > 0
    last = [iio.imread(p).astype(int) for p in sorted(moved.glob("frame_*.png"))]
    assert np.abs(last[-1] - last[0]).mean() > 0          # 4 cm to the left by the last frame
