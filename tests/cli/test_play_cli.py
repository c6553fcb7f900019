"""``facer play``: a clip to a video of the asked frame count and size, atomically."""

from __future__ import annotations

import pytest

from facer.cli import main

def count_frames(path):
    import imageio

    with imageio.get_reader(path) as reader:
        frames = [f for f in reader]
    return len(frames), frames[0].shape


@pytest.mark.render
def test_play_writes_the_video_and_prints_its_path(tmp_path, rig_face, clip, capsys):
    out = tmp_path / "nod.mp4"
    code = main(["play", str(clip), "-o", str(out), "--size", "100x70", "--aa", "none"])
    assert code == 0
    captured = capsys.readouterr()
    assert captured.out.strip() == str(out)
    assert "rounded to 96x64" in captured.err  # mp4 sizes are multiples of 16
    n, shape = count_frames(out)
    assert n == 10 and shape[:2] == (64, 96)  # 0.9 s at 10 fps, both ends: 10 frames


@pytest.mark.render
def test_play_fps_and_png_frames(tmp_path, rig_face, clip, capsys):
    out = tmp_path / "frames"
    assert main(["play", str(clip), "-o", f"{out}/", "--fps", "5", "--size", "50x30",
                 "--aa", "none", "-q"]) == 0
    files = sorted(out.glob("frame_*.png"))
    assert len(files) == 5  # 0.9 s at 5 fps: frames at 0, 0.2, ..., 0.8
    import imageio.v3 as iio

    assert iio.imread(files[0]).shape == (30, 50, 3)  # PNG frames keep the exact size


@pytest.mark.render
def test_failed_play_leaves_the_previous_video(tmp_path, rig_face, clip, capsys):
    out = tmp_path / "nod.gif"
    assert main(["play", str(clip), "-o", str(out), "--size", "48x32", "--aa", "none",
                 "-q"]) == 0
    before = out.read_bytes()
    bad = tmp_path / "bad.toml"
    bad.write_text(clip.read_text().replace('"smile"', '"smiel"'))
    assert main(["play", str(bad), "-o", str(out), "--size", "48x32", "-q"]) == 2
    assert "smiel" in capsys.readouterr().err
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "nod.gif", "nod.toml"]


def test_bad_quality_and_format_are_refused(tmp_path, rig_face, clip, capsys):
    assert main(["play", str(clip), "-o", str(tmp_path / "a.mp4"), "--quality", "0"]) == 2
    assert "quality" in capsys.readouterr().err
    assert main(["play", str(clip), "-o", str(tmp_path / "a.avi")]) == 2
    assert ".mp4" in capsys.readouterr().err


@pytest.mark.render
def test_the_same_clip_gives_the_same_bytes(tmp_path, rig_face, clip):
    a, b = tmp_path / "a.mp4", tmp_path / "b.mp4"
    for out in (a, b):
        assert main(["play", str(clip), "-o", str(out), "--size", "64x48", "--camera",
                     "three-quarter", "--quality", "5", "-q"]) == 0
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.render
def test_play_keys_render_dofs(tmp_path, rig_face, capsys):
    """A clip keys the lights and the camera of any face facer play renders."""
    import imageio.v3 as iio

    path = tmp_path / "dim.toml"
    path.write_text('name = "dim"\nfps = 4\n[[channel]]\ntarget = "light.key"\n'
                    'keys = [[0.0, 1.0], [1.0, 0.0]]\n[[channel]]\ntarget = "camera.azimuth"\n'
                    'keys = [[0.0, 0.0], [1.0, 0.0]]\n')
    out = tmp_path / "frames"
    assert main(["play", str(path), "-o", f"{out}/", "--size", "64x48", "--aa", "none",
                 "-q"]) == 0
    means = [iio.imread(f).astype(float).mean() for f in sorted(out.glob("frame_*.png"))]
    assert len(means) == 5
    assert all(b < a for a, b in zip(means, means[1:])), means
    path.write_text(path.read_text().replace('"light.key"', '"light.kee"'))
    assert main(["play", str(path), "-o", f"{out}/", "--size", "64x48", "-q"]) == 2
    err = capsys.readouterr().err
    assert "light.kee" in err and "light.key" in err
