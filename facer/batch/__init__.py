"""Batch rendering: stimulus sets and labelled datasets from a sweep file (``facer batch``).

    from facer.batch.sweep import load_sweep
    from facer.batch.run import run_batch
    run_batch(load_sweep("stimuli.toml"), "out/stimuli", engine="local", workers=2)

Modules, one responsibility each:

- :mod:`~facer.batch.sweep` reads and validates sweep TOML (errors at file:line:col);
- :mod:`~facer.batch.items` expands a sweep into items with stable ids (axes or seeded samples);
- :mod:`~facer.batch.labels` computes labels (AUs as shown, camera, head pose), numeric only;
- :mod:`~facer.batch.worker` renders items (picture, part mask, label) in a worker process,
  keeping built faces and scenes between items;
- :mod:`~facer.batch.engines` runs chunks of items on a local process pool or on Dask;
- :mod:`~facer.batch.output` knows the output folder: what is done, ``labels.jsonl``, the
  manifest, leftovers of a killed run;
- :mod:`~facer.batch.run` puts them together (and the dry run).

The format of sweeps and of the outputs is in ``docs/batch.md``.
"""
