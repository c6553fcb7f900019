"""The player: frame times t0 + i/fps, frame counts, chunking == one batch, streaming."""

from __future__ import annotations

import numpy as np
import pytest

from facer.channel import Channel
from facer.clip import Clip
from facer.errors import ShapeError
from facer.player import Player, frame_count
from facer.testrig import test_rig


@pytest.fixture(scope="module")
def rig():
    return test_rig(12)


def clip(range_=(0.0, 1.0), fps=10.0, loop=False):
    smile = Channel([(0.0, 0.0, "smooth", "smooth"), (0.5, 1.0, "flat", "flat"),
                     (1.0, 0.0, "smooth", "smooth")])
    turn = Channel([(0.0, -0.5, "linear", "linear"), (1.0, 0.5, "linear", "linear")])
    return Clip({"AU12L": smile, "AU51": turn, "AU26": Channel([(0.2, 0.0), (0.7, 0.8)])},
                fps=fps, range=range_, loop=loop)


def test_frame_count_rule():
    assert frame_count(0.0, 1.0, 10.0, loop=False) == 11
    assert frame_count(0.0, 1.0, 10.0, loop=True) == 10
    assert frame_count(0.0, 1.05, 10.0, loop=False) == 11
    assert frame_count(0.0, 1.05, 10.0, loop=True) == 11
    assert frame_count(0.0, 0.3, 10.0, loop=False) == 4       # 0.3 * 10 rounds to 3
    assert frame_count(2.0, 2.0, 30.0, loop=False) == 1
    assert frame_count(2.0, 2.0, 30.0, loop=True) == 1


def test_frame_times(rig):
    p = Player(rig, clip(range_=(0.5, 2.0), fps=24.0))
    assert len(p) == 37
    i = np.arange(37)
    np.testing.assert_array_equal(p.times(), 0.5 + i / 24.0)
    fast = Player(rig, clip(), fps=20.0)
    assert len(fast) == 21 and fast.fps == 20.0
    got = np.concatenate([t for t, _ in fast.chunks(6)])
    np.testing.assert_array_equal(got, np.arange(21) / 20.0)


@pytest.mark.parametrize("chunk", [1, 4, 7, 64])
def test_chunks_equal_one_batch(rig, chunk):
    p = Player(rig, clip(), pose_block=5)
    batch = rig.evaluate(p.pose_at(p.times()))
    parts = list(p.chunks(chunk))
    assert [len(t) for t, _ in parts] == [len(f) for _, f in parts]
    assert all(len(t) <= chunk for t, _ in parts)
    points = np.concatenate([f.points for _, f in parts])
    normals = np.concatenate([f.normals for _, f in parts])
    channels = np.concatenate([f.channels for _, f in parts])
    assert points.shape[0] == len(p) == 11
    np.testing.assert_array_equal(points, batch.points)
    np.testing.assert_array_equal(normals, batch.normals)
    np.testing.assert_array_equal(channels, batch.channels)


def test_iteration_yields_single_frames(rig):
    p = Player(rig, clip(loop=True))
    frames = list(p)
    assert len(frames) == len(p) == 10
    t, f = frames[3]
    assert t == pytest.approx(0.3) and len(f) == 1
    # the loop's frame 10 would be t1 = t0 again: the pose there equals frame 0's
    np.testing.assert_allclose(p.pose_at([1.0]).values, p.pose_at([0.0]).values)


def test_pose_values_follow_the_clip(rig):
    p = Player(rig, clip())
    pose = p.pose_at(p.times())
    np.testing.assert_allclose(pose["head.ry"], 0.6 * np.linspace(-0.5, 0.5, 11), atol=1e-12)
    assert pose["smile_L"][5] == pytest.approx(1.0)


def test_streaming_does_not_evaluate_the_whole_clip(rig):
    long = clip(range_=(0.0, 36000.0), fps=30.0)           # ten hours, 1 080 001 frames
    p = Player(rig, long, pose_block=64)
    assert len(p) == 1_080_001
    posed, built = [], []            # frames whose DOFs were evaluated, frames built
    evaluate_pose, evaluate_frame = p.bound.evaluate, p.character.evaluate
    p.bound.evaluate = lambda t: posed.append(len(t)) or evaluate_pose(t)
    p.character.evaluate = lambda pose: built.append(len(pose.values)) or evaluate_frame(pose)
    try:
        chunks = p.chunks(8)
        first = [next(chunks) for _ in range(3)]
    finally:
        del p.character.evaluate      # the module's rig is shared by the other tests
    assert posed == [64] and built == [8, 8, 8]
    np.testing.assert_array_equal(np.concatenate([t for t, _ in first]), np.arange(24) / 30.0)


def test_bad_arguments(rig):
    with pytest.raises(ShapeError):
        Player(rig, clip(), fps=0)
    with pytest.raises(ShapeError):
        next(Player(rig, clip()).chunks(0))
