"""Engines: a process pool and a real Dask LocalCluster on 127.0.0.1 give the bytes the
in-process run gives; resume; interrupted runs; dry runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from batch_helpers import SWEEP, copy, tree, write_sweep

pytestmark = pytest.mark.render


def test_process_pool_matches_in_process(tiny_sweep, reference, tmp_path):
    from facer.batch.run import run_batch

    out = tmp_path / "pool"
    report = run_batch(tiny_sweep, out, engine="local", workers=2)
    assert report.rendered == 4
    assert tree(out) == tree(reference)


def test_dask_local_cluster_gather_matches_local(tiny_sweep, reference, tmp_path):
    from facer.batch.run import run_batch

    out = tmp_path / "dask"
    report = run_batch(tiny_sweep, out, engine="dask", workers=2, gather=True)
    assert report.rendered == 4
    assert tree(out) == tree(reference)


def test_missing_dask_extra_says_what_to_install(tiny_sweep, tmp_path, monkeypatch):
    from facer.batch.run import run_batch
    from facer.errors import FacerError

    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(FacerError, match=r"pip install 'facer\[dask\]'"):
        run_batch(tiny_sweep, tmp_path / "x", engine="dask", workers=1)


def test_resume_renders_only_what_is_missing(tiny_sweep, reference, tmp_path):
    from facer.batch.run import run_batch

    out = copy(reference, tmp_path / "ds")
    (out / "images" / "000001.png").unlink()           # a picture lost
    (out / "labels" / "000002.json").unlink()          # an item whose label was never written
    (out / "labels.jsonl").write_bytes(b"")
    report = run_batch(tiny_sweep, out, engine="local", workers=1)
    assert (report.skipped, report.rendered) == (2, 2)
    assert tree(out) == tree(reference)
    again = run_batch(tiny_sweep, out, engine="local", workers=1)
    assert (again.skipped, again.rendered) == (4, 0)
    assert tree(out) == tree(reference)


def test_limit_then_the_rest(tiny_sweep, reference, tmp_path):
    from facer.batch.run import run_batch

    out = tmp_path / "ds"
    first = run_batch(tiny_sweep, out, engine="local", workers=1, limit=3)
    assert first.done == 3
    manifest = json.loads((out / "manifest.json").read_text())
    assert (manifest["done"], manifest["complete"]) == (3, False)
    assert len((out / "labels.jsonl").read_text().splitlines()) == 3
    run_batch(tiny_sweep, out, engine="local", workers=1)
    assert tree(out) == tree(reference)


def test_interrupt_in_an_item_leaves_whole_files_and_resumes(tiny_sweep, reference, tmp_path,
                                                             monkeypatch):
    from facer.batch import worker
    from facer.batch.run import run_batch

    real = worker.write_files
    calls = {"n": 0}

    def interrupted(out, files):  # Ctrl-C while the third item's files are being written
        calls["n"] += 1
        if calls["n"] == 3:
            from facer.io.atomic import atomic_path

            rel = next(iter(files))
            with atomic_path(Path(out) / rel) as tmp:
                tmp.write_bytes(files[rel][:100])   # half a picture, under its temporary name
                raise KeyboardInterrupt
        real(out, files)

    monkeypatch.setattr(worker, "write_files", interrupted)
    out = tmp_path / "ds"
    with pytest.raises(KeyboardInterrupt):
        run_batch(tiny_sweep, out, engine="local", workers=1)
    names = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}
    assert not [n for n in names if ".part" in n]
    assert "images/000002.png" not in names           # never half there
    lines = (out / "labels.jsonl").read_text().splitlines()
    assert [json.loads(line)["id"] for line in lines] == ["000000", "000001"]
    monkeypatch.setattr(worker, "write_files", real)
    run_batch(tiny_sweep, out, engine="local", workers=1)
    assert tree(out) == tree(reference)


def test_ctrl_c_removes_the_files_a_stopped_worker_was_writing(tiny_sweep, tmp_path,
                                                              monkeypatch):
    """A pool worker terminated mid-write leaves its file under the temporary name (no
    exception runs in it): the interrupted run removes it before it returns."""
    from facer.batch import run

    out = tmp_path / "ds"

    def stopped_mid_write(sweep, chunks, out_abs, workers, gather, on_result):
        (Path(out_abs) / "images").mkdir(exist_ok=True)
        (Path(out_abs) / "images" / ".000001.k3j9.part.png").write_bytes(b"half")
        raise KeyboardInterrupt

    monkeypatch.setattr(run, "run_local", stopped_mid_write)
    with pytest.raises(KeyboardInterrupt):
        run.run_batch(tiny_sweep, out, engine="local", workers=2)
    assert [p.name for p in out.rglob(".*.part*")] == []
    assert (out / "manifest.json").is_file()


def test_sigint_of_the_command_exits_cleanly(tmp_path):
    """The real command on a pool of two workers, Ctrl-C while it renders: exit 130, only
    whole files, every label line whole, no temporary file left; a killed run's go on the next
    run."""
    sweep = write_sweep(tmp_path, """\
name = "many"
size = [48, 48]
aa = "none"
resolution = 2000
masks = false
[sample]
count = 400
seed = 1
aus = { AU12 = [0, 1] }
""")
    out = tmp_path / "ds"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    # Python turns SIGINT into KeyboardInterrupt only if it was not ignored at start-up (a
    # test run from a background job inherits SIGINT ignored): restore the default
    proc = subprocess.Popen([sys.executable, "-m", "facer", "batch", str(sweep), "-o", str(out),
                             "--workers", "2", "-q"], env=env, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # wait for three items however loaded the machine is (the deadline only guards a hang)
    deadline = time.monotonic() + 900
    while len(list((out / "labels").glob("*.json"))) < 3:
        assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
        assert time.monotonic() < deadline, "no item rendered in 15 minutes"
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()
    done = {p.stem for p in (out / "labels").glob("[0-9]*.json")}
    assert 3 <= len(done) < 400
    from PIL import Image

    for p in (out / "images").glob("[0-9]*.png"):
        with Image.open(p) as im:
            im.load()                                    # a whole PNG
    lines = (out / "labels.jsonl").read_text().splitlines()
    assert [json.loads(x)["id"] for x in lines] == sorted(done)
    # the files the workers were writing when the pool stopped went with it
    assert [p.name for p in out.rglob(".*.part*")] == []
    stale = out / "images" / ".000399.abcd.part.png"     # what a kill -9 would leave
    stale.write_bytes(b"half")
    from facer.batch.output import Dataset
    from facer.batch.items import expand
    from facer.batch.sweep import load_sweep

    s = load_sweep(sweep)
    assert Dataset(out, s, expand(s)).clean_partials() == 1
    assert not stale.exists()


def test_another_sweep_in_the_same_folder_is_refused(reference, tmp_path):
    from facer.batch.run import run_batch
    from facer.batch.sweep import load_sweep
    from facer.errors import FacerError

    other = load_sweep(write_sweep(tmp_path, SWEEP.replace('"tiny"', '"other"')))
    with pytest.raises(FacerError, match="another sweep"):
        run_batch(other, reference, engine="local", workers=1)


def test_dry_run_counts_and_estimates_without_writing(tiny_sweep, reference, tmp_path, capsys):
    from facer.cli import main

    out = tmp_path / "never"
    assert main(["batch", str(tiny_sweep.path), "-o", str(out), "--dry-run",
                 "--workers", "2"]) == 0
    said = capsys.readouterr().out
    assert "4 items" in said and "0 done, 4 to render" in said
    assert "ms per item" in said and "on disk" in said
    assert not out.exists()
    from facer.batch.run import dry_run

    est = dry_run(tiny_sweep, out, workers=2)
    # the disk estimate: the measured item's bytes (a real item of the reference) x 4
    ref = sum(len(b) for k, b in tree(reference).items() if "000000" in k)
    assert est.bytes_per_item == ref and est.bytes == 4 * ref
    assert est.seconds >= 2 * est.seconds_per_item > 0
    done = dry_run(tiny_sweep, reference, workers=2)
    assert (done.done, done.to_render, done.bytes) == (4, 0, 0)


def test_local_cluster_workers_start_lean():
    """Dask's nannies set MALLOC_TRIM_THRESHOLD_ for the workers they start, which makes every
    frame's large temporaries fresh mmaps (items 1.3-1.6x slower), and its workers run a
    sampling profiler and a 20 ms event-loop tick (~30 % of an item's CPU): the LocalCluster
    facer starts leaves them out, and the user's configuration is back afterwards."""
    import dask
    import dask.distributed  # noqa: F401  (loads the distributed.* configuration)

    from facer.batch.engines import WORKER_CONFIG, _local_cluster_config

    before = dict(dask.config.get("distributed.nanny.pre-spawn-environ"))
    assert "MALLOC_TRIM_THRESHOLD_" in before  # dask's default, which this guards against
    profile = dask.config.get("distributed.worker.profile.enabled")
    tick = dask.config.get("distributed.admin.tick.interval")
    with _local_cluster_config():
        inside = dask.config.get("distributed.nanny.pre-spawn-environ")
        assert "MALLOC_TRIM_THRESHOLD_" not in inside
        assert {k: v for k, v in before.items() if k != "MALLOC_TRIM_THRESHOLD_"} == inside
        assert dask.config.get("distributed.worker.profile.enabled") is False
        assert dask.config.get("distributed.admin.tick.interval") == "1s"
        for key, value in WORKER_CONFIG.items():
            assert dask.config.get(key) == value
    assert dask.config.get("distributed.nanny.pre-spawn-environ") == before
    assert dask.config.get("distributed.worker.profile.enabled") == profile
    assert dask.config.get("distributed.admin.tick.interval") == tick
