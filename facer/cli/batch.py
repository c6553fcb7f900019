"""``facer batch``: render a sweep of stimuli or a labelled dataset, locally or on Dask."""

from __future__ import annotations

import argparse
import textwrap

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "batch",
        help="render a sweep (TOML) into images or clips with masks and labels",
        description=textwrap.dedent("""\
            Render every item of SWEEP (a .toml: axes of expressions x identities x cameras,
            or seeded random samples) into DIR: images/<id>.png (or clips/<id>.mp4),
            masks/<id>.png (one id per face part), labels.jsonl (AUs as shown, emotion
            coordinates, camera intrinsics and extrinsics, head pose, 2-D landmarks with
            visibility, render settings) and manifest.json. docs/batch.md has the format.

            The same sweep gives the same bytes whatever the engine or the number of
            workers. A second run renders only what is missing; an interrupted run leaves
            no half-written file (Ctrl-C, then run again to finish).

            Examples:
              facer batch stimuli.toml -o out/stimuli
              facer batch dataset.toml -o out/ds --dry-run
              facer batch dataset.toml -o out/ds --engine dask --workers 4
              facer batch dataset.toml -o /shared/ds --engine dask --scheduler tcp://head:8786"""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("sweep", metavar="SWEEP", help="the sweep file (.toml)")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="the output folder")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes (default: the cores; with --scheduler: unused)")
    p.add_argument("--engine", default="local", choices=("local", "dask"),
                   help="local: a process pool (default); dask: dask.distributed")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="a Dask scheduler to submit to (default: a LocalCluster of --workers)")
    p.add_argument("--gather", action="store_true",
                   help="workers return the bytes and this process writes them (for workers "
                        "that do not share DIR)")
    p.add_argument("--limit", type=int, metavar="N", help="render at most N missing items")
    p.add_argument("--dry-run", action="store_true",
                   help="print the item count and an estimate of time and disk (renders one "
                        "item in memory to measure), write nothing")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import sys

    from facer.batch.run import default_workers, dry_run, human_bytes, run_batch
    from facer.batch.sweep import load_sweep
    from facer.progress import Progress, format_duration

    sweep = load_sweep(args.sweep)
    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=sys.stderr))
    workers = args.workers if args.workers is not None else default_workers()
    if args.dry_run:
        est = dry_run(sweep, args.output, workers=workers, limit=args.limit)
        print(f"{sweep.name}: {est.total} items ({sweep.kind}, {sweep.size[0]}x{sweep.size[1]}),"
              f" {est.done} done, {est.to_render} to render")
        if est.to_render:
            print(f"measured: {est.seconds_per_item * 1000:.0f} ms per item here, "
                  f"{est.setup_seconds:.1f} s to set up a worker, "
                  f"{human_bytes(est.bytes_per_item)} per item")
            print(f"estimate: {format_duration(est.seconds)} on {workers} worker(s), "
                  f"{human_bytes(est.bytes)} on disk")
        return 0
    from facer.batch.items import expand
    from facer.batch.output import Dataset

    todo = len(Dataset(args.output, sweep, expand(sweep)).missing())
    if args.limit is not None:
        todo = min(todo, max(args.limit, 0))
    where = args.scheduler or f"{workers} worker(s)"
    say(f"facer batch: {sweep.name}: {todo} item(s) to render on {args.engine} ({where})")
    with Progress(todo, "facer batch", quiet=args.quiet, unit="items") as bar:
        report = run_batch(sweep, args.output, engine=args.engine, workers=workers,
                           scheduler=args.scheduler, gather=args.gather, limit=args.limit,
                           progress=bar)
    rate = report.rendered / report.seconds if report.seconds > 0 else 0.0
    say(f"facer batch: rendered {report.rendered}, {report.skipped} already there, "
        f"{report.done}/{report.total} done in {format_duration(report.seconds)} "
        f"({rate:.1f} items/s)")
    print(args.output)
    return 0
