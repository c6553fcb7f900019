"""Where items render: ``local`` (a process pool) or ``dask`` (dask.distributed).

Both send work out in chunks of items (:func:`chunked`, the items of one identity together) to
workers that keep their built faces and scenes between chunks (:mod:`facer.batch.worker`),
and hand each finished chunk to ``on_result(id, files)``: ``files`` is ``{relative path:
bytes}`` when the bytes came back to the client (which then writes them), or None when the
worker wrote them into the shared output folder itself. Items render the same bytes on any
worker, so neither the engine nor the number of workers changes the dataset.

``local``: a ``multiprocessing`` pool (spawned processes) of ``workers`` processes; workers
ignore Ctrl-C, and the client, on Ctrl-C, terminates the pool (the files in progress stay
under their hidden temporary names; :func:`facer.batch.run.run_batch` removes them). With one
worker the client process renders itself.

``dask``: with ``scheduler`` (an address such as ``tcp://10.0.0.5:8786``), chunks go to that
cluster (reached within Dask's connect timeout, else a FacerError); without it a
``LocalCluster`` of ``workers`` single-threaded worker processes on 127.0.0.1 starts and stops
with the run (:func:`local_cluster`: without Dask's sampling profiler, its 20 ms event-loop
tick and its ``MALLOC_TRIM_THRESHOLD_``, which made an item cost 1.2-1.6x what it costs in a
pool worker). ``gather=True`` returns the bytes to the client (for
workers that do not share the output folder); otherwise workers write into ``out``, which must
be the same path on every worker. Input files (face files, clips) are read by the workers, at
the paths the sweep gives.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable

from facer.batch.items import Item
from facer.batch.sweep import Sweep
from facer.errors import FacerError

__all__ = ["ENGINES", "chunked", "run_local", "run_dask", "chunk_size"]

ENGINES = ("local", "dask")
MAX_CHUNK = 8


def chunk_size(n_items: int, workers: int) -> int:
    """Items per chunk: about four chunks per worker, at most :data:`MAX_CHUNK`."""
    return max(1, min(MAX_CHUNK, math.ceil(n_items / max(1, 4 * workers))))


def chunked(items: list[Item], size: int) -> list[list[Item]]:
    """``items`` in chunks of ``size``, the items of one identity together (identities in
    the order they first appear, items in order within each): a worker's chunk then needs one
    face and scene where it can, whatever the order of the axes. Each item renders the same
    bytes wherever and whenever it runs, and ``labels.jsonl`` is assembled in item order, so
    the order work goes out in changes nothing in the dataset."""
    first: dict[str, int] = {}
    for it in items:
        first.setdefault(it.identity, len(first))
    ordered = sorted(items, key=lambda it: (first[it.identity], it.index))
    return [ordered[i:i + size] for i in range(0, len(ordered), size)]


@contextlib.contextmanager
def worker_environment(workers: int):
    """The environment worker processes start with: each gets its share of the cores for
    Mesa's rasteriser threads (``LP_NUM_THREADS``) and one BLAS thread, so N workers do not
    run N x cores threads (values already set are kept). The pixels do not depend on it
    (llvmpipe's tiles are independent; the tests compare a pool's output with one process')."""
    from facer.batch.run import default_workers

    share = str(max(1, default_workers() // max(1, workers)))
    wanted = {"LP_NUM_THREADS": share, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MKL_NUM_THREADS": "1"}
    saved = {k: os.environ.get(k) for k in wanted}
    os.environ.update({k: v for k, v in wanted.items() if k not in os.environ})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def run_local(sweep: Sweep, chunks: list[list[Item]], out: str, workers: int, gather: bool,
              on_result: Callable) -> None:
    import multiprocessing

    from facer.batch.worker import render_chunk, worker_init

    target = None if gather else out
    if workers == 1:  # this process is the worker: no start-up, nothing to pickle
        for chunk in chunks:
            for item_id, files in render_chunk(sweep, chunk, target):
                on_result(item_id, files)
        return
    ctx = multiprocessing.get_context("spawn")
    with worker_environment(workers):
        pool = ctx.Pool(processes=workers, initializer=worker_init)
    try:
        pending = [pool.apply_async(render_chunk, (sweep, chunk, target)) for chunk in chunks]
        for job in pending:  # in submission order; the pool runs ahead of the client
            for item_id, files in job.get():
                on_result(item_id, files)
        pool.close()
        pool.join()
    except BaseException:
        pool.terminate()
        pool.join()
        raise


#: Dask settings of the LocalCluster's workers (measured, bench/batch.py and docs/batch.md):
#: the statistical profiler samples the task thread every 10 ms and the event-loop health
#: check wakes every 20 ms; in a worker rendering items they cost its event loop 28-34 ms of
#: CPU per item (and the GIL hand-overs with the rendering thread), ~30 % of an item. Without
#: them an item costs the CPU it costs in a pool worker.
WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                 "distributed.admin.tick.interval": "1s"}


@contextlib.contextmanager
def _local_cluster_config():
    """The Dask configuration the LocalCluster's nannies and workers start with:
    :data:`WORKER_CONFIG`, and no ``MALLOC_TRIM_THRESHOLD_`` in the workers' environment.
    Dask's nannies set it (``distributed.nanny.pre-spawn-environ``); it turns off glibc's
    adaptive mmap threshold: every large temporary of a frame is then mapped and zeroed
    afresh, and an item rendered 1.3-1.6x slower than in a pool worker here."""
    import dask

    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}) or {})
    environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    with dask.config.set({"distributed.nanny.pre-spawn-environ": environ, **WORKER_CONFIG}):
        yield


def local_cluster(workers: int):
    """The ``LocalCluster`` of the dask engine: ``workers`` single-threaded worker processes on
    127.0.0.1, no dashboard, no memory limit, started with :func:`worker_environment` and
    :func:`_local_cluster_config`."""
    import logging

    from dask.distributed import LocalCluster

    with worker_environment(workers), _local_cluster_config():
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            host="127.0.0.1", dashboard_address=None,
                            silence_logs=logging.ERROR, memory_limit=0)


def _connect(scheduler: str):
    """A ``Client`` of the scheduler at ``scheduler``, or a FacerError that names the option
    and the address, within Dask's connect timeout (``distributed.comm.timeouts.connect``,
    30 s by default; ``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=5s`` shortens it)."""
    import dask
    from dask.distributed import Client

    timeout = dask.config.get("distributed.comm.timeouts.connect")
    try:
        return Client(scheduler, timeout=timeout)
    except ValueError as err:
        raise FacerError(f"--scheduler: expected a Dask scheduler address such as "
                         f"tcp://HOST:8786, got {scheduler!r} ({err})") from None
    except OSError as err:
        raise FacerError(f"--scheduler {scheduler}: no Dask scheduler answered within "
                         f"{timeout} ({err}); start one (dask scheduler) or check the address "
                         f"(the wait is distributed.comm.timeouts.connect)") from None


def run_dask(sweep: Sweep, chunks: list[list[Item]], out: str, workers: int,
             scheduler: str | None, gather: bool, on_result: Callable) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise FacerError("the dask engine needs dask.distributed, which is not installed: "
                         "pip install 'facer[dask]'") from None
    from facer.batch.worker import render_chunk

    target = None if gather else out
    with contextlib.ExitStack() as stack:
        if scheduler:
            client = stack.enter_context(_connect(scheduler))
        else:
            cluster = stack.enter_context(local_cluster(workers))
            client = stack.enter_context(Client(cluster))
        futures = [client.submit(render_chunk, sweep, chunk, target, pure=False)
                   for chunk in chunks]
        try:
            for fut in as_completed(futures):
                for item_id, files in fut.result():
                    on_result(item_id, files)
        except BaseException:
            client.cancel(futures)
            raise
