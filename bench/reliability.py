"""TOML guard benchmark: the limits facer checks before parsing (nesting depth, number size,
dotted key parts) and the position scanner that locates errors must stay linear in the size of
the file, and cheap beside the parse itself.

Everything is measured in this one run, as CPU time (best of ``--repeat``, garbage collection
off while timing); nothing is pass/fail:

* the guard, the position scanner and ``tomllib`` on files of N and 4N tables: the ratio of
  their costs (linear: about 4; quadratic: about 16);
* the guard and the scanner as a fraction of ``tomllib``'s own time on the larger file;
* a header of 100,000 dotted parts: the guard's refusal against ``tomllib`` parsing it.

    .venv/bin/python bench/reliability.py [--tables 4000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import gc
import time
import tomllib

from facer.errors import FormatError
from facer.tomlpos import TomlPositions, guard


def cpu(fn, repeat: int) -> float:
    """Best CPU seconds of ``repeat`` calls of ``fn()``, with the collector off."""
    best = float("inf")
    for _ in range(repeat):
        gc.collect()
        gc.disable()
        try:
            t0 = time.process_time()
            fn()
            best = min(best, time.process_time() - t0)
        finally:
            gc.enable()
    return best


def tables(n: int) -> str:
    return "".join(f"[t{i}.u]\nk = {i}\n" for i in range(n))


def refuse(text: str) -> None:
    try:
        guard(text, "t")
    except FormatError:
        return
    raise AssertionError("the guard accepted a header of 100,000 dotted parts")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tables", type=int, default=4000, help="N, the smaller file's tables")
    ap.add_argument("--repeat", type=int, default=5, help="timings per measurement (best kept)")
    args = ap.parse_args()
    n = args.tables
    small, large = tables(n), tables(4 * n)
    steps = {"guard": lambda text: guard(text, "t"),
             "position scanner": lambda text: TomlPositions(text, "t"),
             "tomllib": tomllib.loads}
    print(f"{n} and {4 * n} tables ({len(small) / 1e3:.0f} and {len(large) / 1e3:.0f} kB), "
          f"best of {args.repeat}, CPU time")
    cost = {}
    for name, step in steps.items():
        a = cpu(lambda: step(small), args.repeat)
        b = cpu(lambda: step(large), args.repeat)
        cost[name] = b
        print(f"  {name:17s} 4x the tables: {b / a:5.2f}x the time  (linear 4, quadratic 16)")
    for name in ("guard", "position scanner"):
        print(f"  {name:17s} {cost[name] / cost['tomllib']:5.2f}x tomllib's time on the larger")
    dotted = "[" + ".".join(["a"] * 100_000) + "]\nx = 1\n"
    g = cpu(lambda: refuse(dotted), args.repeat)
    t = cpu(lambda: tomllib.loads(dotted), 1)
    print(f"  100,000 dotted parts: the guard refuses them {t / g:.0f}x faster than tomllib "
          f"parses them")


if __name__ == "__main__":
    main()
