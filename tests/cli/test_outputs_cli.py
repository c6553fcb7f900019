"""Outputs on the command line: the format the suffix names or a refusal listing them; bad
places as one line and exit 2; SIGTERM cleans up like Ctrl-C; stale parts removed; --at off
the plane and --size beyond memory refused."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from facer.cli import main
from facer.io.atomic import atomic_write_bytes, remove_stale_parts


def one_line_error(capsys, *fragments):
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err and err.count("error:") == 1, err
    for f in fragments:
        assert f in err, err
    return err


@pytest.mark.render
@pytest.mark.parametrize("name, magic", [("x.png", b"\x89PNG"), ("x.jpg", b"\xff\xd8\xff"),
                                         ("x.JPEG", b"\xff\xd8\xff"), ("x.webp", b"RIFF"),
                                         ("x.tif", b"II*\x00")])
def test_render_writes_the_format_its_suffix_names(tmp_path, rig_face, name, magic):
    out = tmp_path / name
    assert main(["render", "-q", "--size", "48x32", "--aa", "none", "-o", str(out)]) == 0
    assert out.read_bytes()[:len(magic)] == magic
    from PIL import Image

    with Image.open(out) as im:
        assert im.size == (48, 32)
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


def test_bad_outputs_are_one_line_errors(tmp_path, rig_face, capsys):
    args = ["render", "-q", "--size", "48x32", "--aa", "none", "-o"]
    assert main([*args, str(tmp_path / "noext")]) == 2
    one_line_error(capsys, "expected an image file ending in .png, .jpg", "got no suffix")
    assert main([*args, str(tmp_path / "x.bmp")]) == 2
    one_line_error(capsys, ".webp", "got '.bmp'")
    (tmp_path / "folder").mkdir()
    assert main([*args, str(tmp_path / "folder")]) == 2
    one_line_error(capsys, "got a folder")
    (tmp_path / "file").write_text("x")
    assert main([*args, str(tmp_path / "file" / "x.png")]) == 2
    one_line_error(capsys, "is a file, not a folder")
    assert main([*args, "/proc/x.png"]) == 2
    one_line_error(capsys, "/proc/x.png", "cannot write")
    clip = tmp_path / "c.toml"
    clip.write_text('fps = 10\n[[channel]]\ntarget = "smile"\nkeys = [[0, 0.0], [0.2, 1.0]]\n')
    assert main(["play", str(clip), "-q", "-o", str(tmp_path / "noext")]) == 2
    one_line_error(capsys, "expected a video file ending in .mp4", "got no suffix")
    assert main(["play", str(clip), "-q", "-o", "/proc/x.mp4"]) == 2
    one_line_error(capsys, "/proc/x.mp4")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.toml", "file", "folder"]


def test_points_off_the_plane_and_odd_codes_are_refused(tmp_path, rig_face, capsys):
    out = str(tmp_path / "x.png")
    for at in ("5,5", "0.5,1.01", "nan,0", "1\u00b2,0", "0.5"):
        assert main(["render", "-q", f"--at={at}", "-o", out]) == 2
        one_line_error(capsys, "--at")
    for code in ("1\u00b2", "9" * 5000, "AU12:" + "1" * 10_000):
        assert main(["render", "-q", "--aus", code, "-o", out]) == 2
        err = capsys.readouterr().err        # the code with a caret under the column
        assert "FACS code" in err and "Traceback" not in err and len(err) < 400
    assert main(["render", "-q", "--pose", "x" * 1_000_000, "-o", out]) == 2
    assert len(one_line_error(capsys, "--pose")) < 400
    assert not (tmp_path / "x.png").exists()


def test_size_beyond_the_memory_available_is_refused_with_the_numbers(tmp_path, rig_face,
                                                                      capsys, monkeypatch):
    from facer.render import options

    monkeypatch.setattr(options, "available_memory", lambda: 2 * 2**30)
    assert main(["render", "-q", "--size", "8192x8192", "-o", str(tmp_path / "x.png")]) == 2
    one_line_error(capsys, "needs about 12.8 GiB", "2.0 GiB available", "--aa fxaa")
    monkeypatch.setattr(options, "available_memory", lambda: 2**29)
    assert main(["play", "clip.toml", "-q", "--size", "4096x4096", "--aa", "none",
                 "-o", str(tmp_path / "x.mp4")]) == 2
    one_line_error(capsys, "needs about 1.1 GiB", "0.5 GiB available")
    assert list(tmp_path.iterdir()) == []


def test_stale_parts_of_the_same_output_are_removed_by_the_next_write(tmp_path):
    dead = 2**22 + 12345                    # above the usual pid_max: no such process
    stale = tmp_path / f".take.{dead}.abc123.part.mp4"
    stale.write_bytes(b"half")
    live = tmp_path / f".take.{os.getpid()}.def456.part.mp4"    # a write in progress
    live.write_bytes(b"busy")
    other = tmp_path / f".other.{dead}.abc123.part.mp4"         # another output's part
    other.write_bytes(b"x")
    folder = tmp_path / f".take.mp4.{dead}.q1w2e3.part"          # a frames folder's part
    folder.mkdir()
    (folder / "frame_000000.png").write_bytes(b"x")
    atomic_write_bytes(tmp_path / "take.mp4", b"video")
    names = sorted(p.name for p in tmp_path.iterdir())
    assert stale.name not in names and folder.name not in names
    assert live.name in names and other.name in names
    stale.write_bytes(b"again")
    assert remove_stale_parts(tmp_path / "take.mp4") == [stale]


PLAYER = textwrap.dedent("""
    import sys
    from facer import testrig
    import facer.io.faces
    rig = testrig.test_rig(16)
    facer.io.faces.load_face = lambda path=None, neutral=None, identity=None: rig
    from facer.cli import main
    sys.exit(main(sys.argv[1:]))
""")


def _play_until_a_part_appears(tmp_path, clip, out):
    proc = subprocess.Popen([sys.executable, "-c", PLAYER, "play", str(clip), "-q", "-o",
                             str(out), "--size", "64x48", "--aa", "none"],
                            stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)))
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".long.*.part.mp4")):
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(0.3)
    return proc


@pytest.mark.render
def test_sigterm_cleans_up_like_ctrl_c_and_sigkill_parts_go_on_the_next_write(tmp_path):
    clip = tmp_path / "long.toml"
    clip.write_text('fps = 30\n[[channel]]\ntarget = "smile"\nkeys = [[0, 0.0], [600, 1.0]]\n')
    out = tmp_path / "long.mp4"
    proc = _play_until_a_part_appears(tmp_path, clip, out)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM and "terminated" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.toml"]
    proc = _play_until_a_part_appears(tmp_path, clip, out)
    proc.kill()
    proc.communicate(timeout=60)
    parts = list(tmp_path.glob(".long.*.part.mp4"))
    assert len(parts) == 1                     # SIGKILL: nothing can clean up
    atomic_write_bytes(out, b"next")           # the next write of that output removes it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.mp4", "long.toml"]
