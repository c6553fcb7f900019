"""Running a batch: what is missing, on which engine, with progress; and the dry run.

    report = run_batch(sweep, "dataset/", engine="local", workers=2)
    estimate = dry_run(sweep, "dataset/", workers=2)
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

from facer.batch.engines import ENGINES, chunk_size, chunked, run_dask, run_local
from facer.batch.items import expand
from facer.batch.output import Dataset
from facer.batch.sweep import Sweep
from facer.errors import FacerError, UnknownNameError

__all__ = ["run_batch", "dry_run", "RunReport", "Estimate", "default_workers"]


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


@dataclass
class RunReport:
    total: int          # items of the sweep
    skipped: int        # already done before this run
    rendered: int       # done by this run
    done: int           # done now
    seconds: float
    cleaned: int        # temporary files of an earlier, killed run removed


@dataclass
class Estimate:
    total: int
    done: int
    to_render: int
    seconds_per_item: float      # measured: one item rendered in this process, after a first
    setup_seconds: float         # measured: face build, scene, the first item
    seconds: float               # to_render items and their identities on `workers` workers,
                                 # plus one setup each
    bytes_per_item: int          # of the item rendered
    bytes: int
    identities: int = 1          # distinct identities among the items to render
    identity_seconds: float = 0.0  # measured: what an item of another identity costs more


def _check(engine: str, workers: int | None) -> int:
    if engine not in ENGINES:
        raise UnknownNameError("engine", [engine], ENGINES)
    workers = default_workers() if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise FacerError(f"--workers: expected a whole number >= 1, got {workers!r}")
    return workers


def run_batch(sweep: Sweep, out: str | os.PathLike[str], engine: str = "local",
              workers: int | None = None, scheduler: str | None = None, gather: bool = False,
              limit: int | None = None, progress=None) -> RunReport:
    """Render what is missing of ``sweep`` into ``out``; see the package docstring."""
    workers = _check(engine, workers)
    if scheduler and engine != "dask":
        raise FacerError("--scheduler is for --engine dask")
    if limit is not None and limit < 0:
        raise FacerError(f"--limit: expected a whole number >= 0, got {limit}")
    start = time.perf_counter()
    items = expand(sweep)
    ds = Dataset(out, sweep, items)
    ds.check()
    ds.out.mkdir(parents=True, exist_ok=True)
    cleaned = ds.clean_partials()
    todo = ds.missing()
    skipped = len(items) - len(todo)
    if limit is not None:
        todo = todo[:limit]
    out_abs = str(ds.out.resolve())
    rendered = 0
    if todo and not scheduler:
        # probe the GL window once here: worker processes inherit the answer (FACER_GL_WINDOW)
        from facer.render.offscreen import ensure_offscreen

        ensure_offscreen()

    def on_result(item_id: str, files) -> None:
        nonlocal rendered
        if files is not None:
            from facer.batch.worker import write_files

            write_files(out_abs, files)
        rendered += 1
        if progress is not None:
            progress.update(1)

    try:
        if todo:
            chunks = chunked(todo, chunk_size(len(todo), workers))
            if engine == "local":
                run_local(sweep, chunks, out_abs, workers, gather, on_result)
            else:
                run_dask(sweep, chunks, out_abs, workers, scheduler, gather, on_result)
    except BaseException:
        # the pool or the local cluster has stopped by now: the files its workers were writing
        # stay under their temporary names, and go now (a remote cluster's workers may still be
        # writing theirs: the next run removes those)
        if not scheduler:
            ds.clean_partials()
        raise
    finally:
        done = ds.finish()
    return RunReport(total=len(items), skipped=skipped, rendered=rendered, done=done,
                     seconds=time.perf_counter() - start, cleaned=cleaned)


def dry_run(sweep: Sweep, out: str | os.PathLike[str], workers: int | None = None,
            limit: int | None = None, measure: bool = True) -> Estimate:
    """Count what a run would render and estimate its time and disk by rendering one item
    here (nothing is written to ``out``), twice, and, when the items have more than one
    identity, one item of another (what a new face and scene cost: a worker pays it per
    identity it meets)."""
    from facer.batch import worker

    workers = _check("local", workers)
    items = expand(sweep)
    ds = Dataset(out, sweep, items)
    ds.check()
    todo = ds.missing()
    if limit is not None:
        todo = todo[:limit]
    per = setup = per_identity = 0.0
    nbytes = 0
    identities = len({it.identity for it in todo})
    if measure and todo:
        sample = todo[0]
        t0 = time.perf_counter()
        files = worker.render_item(sweep, sample)
        t1 = time.perf_counter()
        files = worker.render_item(sweep, sample)
        t2 = time.perf_counter()
        per, setup = t2 - t1, max(0.0, (t1 - t0) - (t2 - t1))
        nbytes = sum(len(b) for b in files.values())
        other = next((it for it in todo if it.identity != sample.identity), None)
        if other is not None:  # a new face and scene (its warp too, unless cached on disk)
            t3 = time.perf_counter()
            worker.render_item(sweep, other)
            per_identity = max(0.0, time.perf_counter() - t3 - per)
    n = len(todo)
    parallel = min(workers, max(n, 1))
    work = per * n + per_identity * max(0, identities - 1)   # each worker: one setup, then
    seconds = (work / parallel + setup) if n else 0.0         # its share of items and faces
    return Estimate(total=len(items), done=len(items) - len(ds.missing()), to_render=n,
                    seconds_per_item=per, setup_seconds=setup, seconds=seconds,
                    bytes_per_item=nbytes, bytes=nbytes * n, identities=identities,
                    identity_seconds=per_identity)


def human_bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1000 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000.0
    return f"{n:.1f} TB"


def say(*args) -> None:
    print(*args, file=sys.stderr)
