"""A cluster of one's own: a real Dask scheduler and worker on 127.0.0.1 (a LocalCluster of this
test process, started as a user would start theirs), reached with ``--scheduler ADDRESS``
through the command; the error when nothing answers there; clip sweeps on both engines, and
clips that key the render DOFs (lights, camera) rendered as ``facer play`` renders them."""

from __future__ import annotations

import json
import socket
import textwrap

import numpy as np
import pytest

from batch_helpers import tree, write_sweep

pytestmark = pytest.mark.render

TURN_CLIP = textwrap.dedent("""\
    name = "turn"
    fps = 8
    range = [0.0, 0.375]
    [[channel]]
    target = "camera.azimuth"
    keys = [[0.0, 0.0], [0.25, 35.0], [0.375, 35.0]]
    [[channel]]
    target = "light.key"
    keys = [[0.0, 1.0], [0.25, 0.2], [0.375, 0.2]]
    """)

CLIP_SWEEP = textwrap.dedent("""\
    name = "clips"
    kind = "clip"
    size = [32, 32]
    fps = 8
    duration = 0.25
    resolution = 2000
    [axes]
    expression = ["aus:12C+26", "clip:turn.toml"]
    camera = ["front"]
    """)


@pytest.fixture(scope="module")
def scheduler():
    """The address of a running Dask scheduler with one single-threaded worker process."""
    import logging

    from dask.distributed import LocalCluster

    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, silence_logs=logging.ERROR)
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()


@pytest.fixture(scope="module")
def clip_sweep(tmp_path_factory):
    from facer.batch.sweep import load_sweep

    folder = tmp_path_factory.mktemp("clips")
    (folder / "turn.toml").write_text(TURN_CLIP, encoding="utf-8")
    return load_sweep(write_sweep(folder, CLIP_SWEEP))


@pytest.fixture(scope="module")
def clip_reference(clip_sweep, tmp_path_factory):
    """The clip sweep rendered by the local engine in this process."""
    from facer.batch.run import run_batch

    out = tmp_path_factory.mktemp("clipref") / "ds"
    report = run_batch(clip_sweep, out, engine="local", workers=1)
    assert report.rendered == report.total == 2
    return out


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_scheduler_address_through_the_command_matches_local(tiny_sweep, reference, scheduler,
                                                             tmp_path):
    from facer.cli import main

    assert scheduler.startswith("tcp://127.0.0.1:")
    out = tmp_path / "ds"
    assert main(["batch", str(tiny_sweep.path), "-o", str(out), "--engine", "dask",
                 "--scheduler", scheduler, "-q"]) == 0
    assert tree(out) == tree(reference)       # the worker wrote into the shared folder


def test_unreachable_scheduler_is_a_clear_error(tiny_sweep, tmp_path, capsys):
    """Nothing listens at the address: the command says so within Dask's connect timeout
    (set short here), naming the option and the address; a malformed address at once."""
    import dask

    from facer.cli import main

    address = f"tcp://127.0.0.1:{_free_port()}"
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        code = main(["batch", str(tiny_sweep.path), "-o", str(tmp_path / "a"), "--engine",
                     "dask", "--scheduler", address, "-q"])
    err = capsys.readouterr().err
    assert code == 2
    assert f"facer batch: error: --scheduler {address}: no Dask scheduler answered within 1s" \
        in err
    assert not list((tmp_path / "a").glob("labels/*.json"))
    code = main(["batch", str(tiny_sweep.path), "-o", str(tmp_path / "b"), "--engine", "dask",
                 "--scheduler", "head-node", "-q"])
    err = capsys.readouterr().err
    assert code == 2
    assert "--scheduler: expected a Dask scheduler address such as tcp://HOST:8786, got " \
           "'head-node'" in err


def test_clip_sweep_same_bytes_on_local_and_dask(clip_sweep, clip_reference, scheduler,
                                                 tmp_path):
    """Videos, per-frame masks and labels of a clip sweep: the bytes the local engine wrote,
    here returned by the cluster's worker to the client (--gather)."""
    from facer.batch.run import run_batch

    out = tmp_path / "ds"
    report = run_batch(clip_sweep, out, engine="dask", scheduler=scheduler, gather=True)
    assert report.rendered == 2
    got, want = tree(out), tree(clip_reference)
    assert sorted(got) == sorted(want)
    assert [k for k in want if k.startswith("masks/000001/")]
    assert got == want


def _labels(folder):
    return [json.loads(line) for line in (folder / "labels.jsonl").read_text().splitlines()]


def test_clip_keying_render_dofs_renders_as_facer_play(clip_sweep, clip_reference, tmp_path):
    """A clip that keys camera.azimuth and light.key: each frame's labels carry the camera it
    was drawn from and the render DOFs; the frame at azimuth 35 has the mask, landmarks and
    camera of a still at camera "35,0"; the video's frames are the ones facer play's
    pipeline (render DOFs on the face, Player, Scene) draws, the darker key light included
    (the key light at 0.2 darkens the picture by ~28 levels of 255 on average)."""
    import imageio

    from facer.batch.run import run_batch
    from facer.batch.sweep import load_sweep
    from facer.face import builtin_face
    from facer.io.clips import load_clip
    from facer.player import Player
    from facer.render.scene import Scene
    from facer.renderdofs import with_render_dofs

    label = _labels(clip_reference)[1]
    assert label["spec"]["expression"] == "clip:turn.toml"
    frames = label["frames"]
    turned = next(f for f in frames if f["t"] == 0.25)
    assert turned["render_dofs"]["camera.azimuth"] == 35.0
    assert turned["render_dofs"]["light.key"] == 0.2
    assert frames[0]["camera"]["azimuth"] == 0.0 and turned["camera"]["azimuth"] == 35.0
    assert turned["camera"]["extrinsics"] != frames[0]["camera"]["extrinsics"]
    assert label["camera"]["azimuth"] == 0.0                   # the item's own camera
    plain = _labels(clip_reference)[0]                         # a pose: no render DOF moved
    assert all("render_dofs" not in f for f in plain["frames"])
    assert all(f["camera"] == plain["camera"] for f in plain["frames"])

    still_text = CLIP_SWEEP.replace('kind = "clip"', 'kind = "still"\naa = "none"').replace(
        '["aus:12C+26", "clip:turn.toml"]', '["neutral"]').replace('["front"]', '["35,0"]')
    still_sweep = load_sweep(write_sweep(tmp_path, still_text, "still.toml"))
    out = tmp_path / "still"
    run_batch(still_sweep, out, engine="local", workers=1)
    still = _labels(out)[0]
    k = frames.index(turned)
    assert (clip_reference / f"masks/000001/{k:04d}.png").read_bytes() == \
        (out / "masks/000000.png").read_bytes()
    assert turned["camera"] == still["camera"]
    assert turned["landmarks_2d"] == still["landmarks_2d"]

    # facer play's pipeline, frame by frame, against the batch's video (lossy: compared on
    # average); the darker key light shows in both
    face = with_render_dofs(builtin_face(2000))
    clip = load_clip(clip_sweep.resolve("turn.toml"), face)
    drawn = []
    with Scene(face, camera="front", size=(32, 32), aa="none") as scene:
        for _, chunk in Player(face, clip, fps=8).chunks():
            drawn.extend(scene.render(chunk, i) for i in range(len(chunk.points)))
    with imageio.get_reader(clip_reference / "clips/000001.mp4") as reader:
        video = [np.asarray(f) for f in reader]
    assert len(video) == len(drawn) == len(frames)
    for got, want in zip(video, drawn):   # 32x32 H.264: ~4-5 levels off per pixel
        assert np.abs(got.astype(int) - want.astype(int)).mean() < 8.0
        assert abs(got.mean() - want.mean()) < 2.0
    assert drawn[k].mean() < drawn[0].mean() - 20 and video[k].mean() < video[0].mean() - 20
