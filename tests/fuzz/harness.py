"""Mutation fuzzing of every facer reader through its public API.

Each reader is fed mutants of seed files (the project's own clips and presets, and small
CSE169 / OBJ / capture / glTF files written here). Mutants run in a child process per reader,
batched (one Python start-up serves many mutants), under a memory cap (``RLIMIT_AS``) and a
per-mutant timeout enforced by the parent (a child that stops answering is killed and
replaced). Every mutant must end in one of two ways:

* accepted: the reader returned (and, for clips, the clip played on a small character);
* a clean error: a :class:`~facer.errors.FacerError` whose message names the file and a line
  (``file:line``), at most :data:`MAX_MESSAGE` characters long.

Anything else is an *escape* (another exception, a FacerError without a location, a numpy
RuntimeWarning, a message too long), a *timeout* or a *crash* (the child died, e.g. killed at
the memory cap). Mutants are deterministic: mutant ``i`` of a reader depends on the reader's
name, the seed and ``i`` alone.

    python tests/fuzz/harness.py --mutants 10000          # every reader, summary table
    python tests/fuzz/harness.py --mutants 500 clip skel  # some readers
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import select
import subprocess
import sys
import tempfile
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path

from targets import READERS, ROOT, SELFTEST, SKEL, _character, write_seeds

MAX_MESSAGE = 2000
MEMORY_CAP = 2 * 2**30          # bytes of address space per child
TIMEOUT = 5.0                   # seconds per mutant
STARTUP = 120.0                 # seconds for a child to import facer and build the test rig
SEED = 20261217

# ------------------------------------------------------------------------------------------
# Mutations
# ------------------------------------------------------------------------------------------

NUMBERS = ["1e308", "-1e308", "1e400", "-1e400", "nan", "inf", "-inf", "1" + "0" * 400,
           "9" * 5000, "1\u00b2", "\u0661\u0662", "0", "-0", "-1", "2147483648",
           "9223372036854775808", "18446744073709551616", "1e-400", "0x10", "1_000",
           "100000000", "20000000", "3.5", "1e15", "", "4294967296", "-2147483649"]
TOKENS = ["{", "}", "[", "]", "=", ",", ":", ".", '"', "'", "#", "\n", "\r", "\t", "\x00",
          "\ufeff", "\u00e9", "\\", "[[", "]]", "+", "-", "balljoint", "positions", "keys",
          "channel", "AU", "AU12", "preset:", "valence", "arousal", "f", "v", "vt", "vn",
          "true", "nan", "null", "{}", "[]", "\"\"", "\udcff"]
_NUMBER_RE = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_OPEN = {"rig": ("a = ", "[", "]"), "clip": ("a = ", "[", "]"), "preset": ("a = ", "[", "]"), "au_map": ("a = ", "[", "]"),
         "arkit_table": ("a = ", "[", "]"), "gltf": ("", "[", "]"),
         "skel": ("", "balljoint j { ", "}"), "anim": ("", "channel { ", "}"),
         "skin": ("", "{ ", "}"), "morph": ("", "{ ", "}")}


#: The first mutants of every reader are the known attacks, one each: deep nesting, integers
#: past Python's digit limit and past a float, the largest floats, non-ASCII digits.
ATTACKS = [(9, None), (4, "9" * 5000), (4, "1" + "0" * 400), (4, "1e308"), (4, "-1e308"),
           (4, "1\u00b2"), (4, "18446744073709551616"), (10, None)]


def mutate(text: str, reader: str, rng: random.Random, first: tuple | None = None) -> str:
    """One mutant of ``text``: one to three random edits (``first``: the first edit's
    operation and number)."""
    for step in range(1 if first else rng.choice((1, 1, 2, 3))):
        n = len(text)
        op = first[0] if first else rng.randrange(12)
        i = rng.randrange(n + 1)
        if op == 0 and n:                                   # replace a character
            text = text[:i] + rng.choice(TOKENS + ["x", "9", " "]) + text[i + 1:]
        elif op == 1:                                       # delete a span
            text = text[:i] + text[i + rng.randrange(1, 64):]
        elif op == 2 and n:                                 # repeat a span
            j = min(n, i + rng.randrange(1, 40))
            text = text[:i] + text[i:j] * rng.choice((2, 10, 1000)) + text[j:]
        elif op == 3:                                       # insert a token
            text = text[:i] + rng.choice(TOKENS) + text[i:]
        elif op in (4, 5, 6):                               # replace a number
            nums = list(_NUMBER_RE.finditer(text))
            if nums:
                m = rng.choice(nums)
                number = first[1] if first and first[1] else rng.choice(NUMBERS)
                text = text[:m.start()] + number + text[m.end():]
        elif op == 7:                                       # truncate
            text = text[:i]
        elif op == 8:                                       # a line removed or repeated
            lines = text.splitlines(keepends=True)
            if lines:
                k = rng.randrange(len(lines))
                if rng.random() < 0.5:
                    del lines[k]
                else:
                    lines.insert(k, lines[k] * rng.choice((1, 100)))
                text = "".join(lines)
        elif op == 9 and first and reader in ("clip", "preset", "au_map", "arkit_table",
                                              "rig", "gltf"):
            # deep nesting where a value belongs: in place of a number (TOML, JSON), else as a
            # new first key (TOML)
            lead, o, c = _OPEN[reader]
            nested = o * 100000 + "1" + c * 100000
            nums = list(_NUMBER_RE.finditer(text))
            if nums and reader == "gltf":
                m = rng.choice(nums)
                text = text[:m.start()] + nested + text[m.end():]
            else:
                text = lead + nested + "\n" + text
        elif op == 9:                                       # deep nesting
            lead, o, c = _OPEN.get(reader, ("", "{", "}"))
            if first:                                       # at a line start
                i = text.rfind("\n", 0, i) + 1
            depth = 100000 if first else rng.choice((40, 1000, 100000 if reader == "gltf"
                                                    else 2000))
            text = text[:i] + lead + o * depth + "1" + c * depth + text[i:]
        elif op == 10:                                      # a long token or line
            text = text[:i] + rng.choice(("x", "9", "a.", "1 ")) * rng.choice((300, 100000)) \
                + text[i:]
        else:                                               # swap two lines
            lines = text.splitlines(keepends=True)
            if len(lines) > 1:
                a, b = rng.randrange(len(lines)), rng.randrange(len(lines))
                lines[a], lines[b] = lines[b], lines[a]
                text = "".join(lines)
    return text


def _glb_json(data: bytes, edit) -> bytes:
    """A .glb whose JSON chunk is ``edit(json text)``, lengths in the header kept true."""
    n = int.from_bytes(data[12:16], "little")
    js = edit(data[20:20 + n].decode("utf-8", "replace")).encode("utf-8", "surrogatepass")
    js += b" " * (-len(js) % 4)
    rest = data[20 + n:]
    total = 20 + len(js) + len(rest)
    return (data[:8] + total.to_bytes(4, "little") + len(js).to_bytes(4, "little")
            + data[16:20] + js + rest)


def mutant_bytes(seed_bytes: bytes, reader: str, index: int, seed: int,
                 n_seeds: int = 1) -> bytes:
    """Mutant ``index`` of one seed (``n_seeds``: how many seeds the reader has, taken in
    turn): the first :data:`ATTACKS` go to every seed, then random edits."""
    rng = random.Random(zlib.crc32(f"{reader}:{seed}:{index}".encode()))
    k = index // n_seeds
    first = ATTACKS[k] if k < len(ATTACKS) else None
    if seed_bytes[:4] == b"glTF" and first:
        return _glb_json(seed_bytes, lambda js: mutate(js, reader, rng, first))
    if seed_bytes[:4] == b"glTF":                           # binary: byte-level edits
        data = bytearray(seed_bytes)
        for _ in range(rng.choice((1, 2, 4))):
            op = rng.randrange(4)
            i = rng.randrange(len(data))
            if op == 0:
                data[i] = rng.randrange(256)
            elif op == 1:
                data[i:i + 4] = rng.choice((b"\xff\xff\xff\x7f", b"\x00\x00\x00\x00",
                                            b"\xff\xff\xff\xff", b"\x00\x00\x00\x80"))
            elif op == 2:
                del data[i:]
            else:
                n = 20 + int.from_bytes(data[12:16], "little")
                j = rng.randrange(20, max(21, n))
                js = mutate(data[j:n].decode("utf-8", "replace"), "gltf", rng).encode(
                    "utf-8", "surrogatepass")
                data = data[:j] + js + data[n:]
        return bytes(data)
    text = seed_bytes.decode("utf-8")
    return mutate(text, reader, rng, first).encode("utf-8", "surrogatepass")


# ------------------------------------------------------------------------------------------
# The child: one reader, many mutants
# ------------------------------------------------------------------------------------------

def _located(err: BaseException, path: str, reader: str) -> bool:
    """A text format's error names ``file:line``; a glTF error (JSON or binary, where lines
    mean little) names the file and the JSON path or byte offset after it."""
    text = str(err)
    if reader == "gltf":
        return text.startswith(path + ":") and len(text) > len(path) + 2
    return re.search(re.escape(path) + r":\d+", text) is not None


def child(reader: str, seeds: list[str], seed: int, work: str) -> None:
    import resource
    import warnings

    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))
    sys.setrecursionlimit(1000)
    from facer.errors import FacerError

    fn = READERS.get(reader) or SELFTEST[reader]
    if reader == "anim":
        (Path(work) / "face.skel").write_text(SKEL)
    blobs = [Path(s).read_bytes() for s in seeds]
    _character()
    out = sys.stdout
    out.write("ready\n")
    out.flush()
    for line in sys.stdin:
        index = int(line)
        src = Path(seeds[index % len(seeds)])
        data = mutant_bytes(blobs[index % len(seeds)], reader, index, seed, len(seeds))
        target = Path(work) / src.name
        target.write_bytes(data)
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        t0 = time.perf_counter()
        outcome, detail = "accepted", ""
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                warnings.simplefilter("error", RuntimeWarning)
                fn(target)
        except FacerError as err:
            text = str(err)
            if not _located(err, str(target), reader):
                outcome, detail = "escape", f"{type(err).__name__} (no file:line): {text[:300]}"
            elif len(text) > MAX_MESSAGE:
                outcome, detail = "escape", f"{type(err).__name__} message of {len(text)} chars"
            else:
                outcome = "clean"
        except MemoryError:
            outcome, detail = "escape", "MemoryError"
        except BaseException as err:  # noqa: BLE001 - the point is to catch anything
            outcome, detail = "escape", f"{type(err).__name__}: {str(err)[:300]}"
        secs = time.perf_counter() - t0
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        out.write(json.dumps({"i": index, "outcome": outcome, "detail": detail,
                              "secs": secs, "rss_kb": rss, "grew_kb": rss - rss0}) + "\n")
        out.flush()


# ------------------------------------------------------------------------------------------
# The parent
# ------------------------------------------------------------------------------------------

@dataclass
class Report:
    reader: str
    mutants: int = 0
    accepted: int = 0
    clean: int = 0
    escapes: list = field(default_factory=list)     # (index, detail)
    timeouts: list = field(default_factory=list)    # indices
    crashes: list = field(default_factory=list)     # (index, returncode)
    worst_secs: float = 0.0
    worst_rss_kb: int = 0

    @property
    def failures(self) -> int:
        return len(self.escapes) + len(self.timeouts) + len(self.crashes)


def _spawn(reader: str, seeds: list[Path], seed: int, work: Path) -> subprocess.Popen:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
               MKL_NUM_THREADS="1", PYTHONPATH=os.pathsep.join(
                   [str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen(
        [sys.executable, __file__, "--child", reader, "--seed", str(seed), "--work", str(work),
         *map(str, seeds)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL, env=env, text=True, bufsize=1)


def run_readers(seeds: dict[str, list[Path]], mutants: int, readers: list[str] | None = None,
                seed: int = SEED, timeout: float = TIMEOUT, workers: int = 2
                ) -> dict[str, Report]:
    """:func:`run_reader` for several readers, ``workers`` children at a time."""
    from concurrent.futures import ThreadPoolExecutor

    names = list(readers or READERS)
    with ThreadPoolExecutor(workers) as pool:
        futures = {r: pool.submit(run_reader, r, seeds[r], mutants, seed, timeout)
                   for r in names}
        return {r: f.result() for r, f in futures.items()}


def run_reader(reader: str, seeds: list[Path], mutants: int, seed: int = SEED,
               timeout: float = TIMEOUT) -> Report:
    """Run ``mutants`` mutants of ``seeds`` through ``reader`` in child processes."""
    report = Report(reader)
    with tempfile.TemporaryDirectory(prefix=f"fuzz-{reader}-") as work:
        proc = None
        for index in range(mutants):
            if proc is None or proc.poll() is not None:
                proc = _spawn(reader, seeds, seed, Path(work))
                up, _, _ = select.select([proc.stdout], [], [], STARTUP)
                if not up or proc.stdout.readline() != "ready\n":
                    proc.kill()
                    raise RuntimeError(f"fuzz child for {reader} did not start")
            proc.stdin.write(f"{index}\n")
            proc.stdin.flush()
            ready, _, _ = select.select([proc.stdout], [], [], timeout)
            line = proc.stdout.readline() if ready else ""
            report.mutants += 1
            if not line:
                if ready:                                   # EOF: the child died
                    proc.wait()
                    report.crashes.append((index, proc.returncode))
                else:
                    proc.kill()
                    proc.wait()
                    report.timeouts.append(index)
                proc = None
                continue
            r = json.loads(line)
            report.worst_secs = max(report.worst_secs, r["secs"])
            report.worst_rss_kb = max(report.worst_rss_kb, r["rss_kb"])
            if r["outcome"] == "accepted":
                report.accepted += 1
            elif r["outcome"] == "clean":
                report.clean += 1
            else:
                report.escapes.append((index, r["detail"]))
        if proc is not None:
            proc.stdin.close()
            proc.wait()
    return report


def mutant_text(reader: str, seeds: list[Path], index: int, seed: int = SEED) -> bytes:
    """The bytes of mutant ``index`` (to reproduce an escape)."""
    return mutant_bytes(seeds[index % len(seeds)].read_bytes(), reader, index, seed,
                        len(seeds))


def distinct(escapes: list) -> list:
    """One escape per kind (its message with numbers, quotes and paths left out)."""
    seen, out = set(), []
    for index, detail in escapes:
        key = re.sub(r"'[^']*'|\"[^\"]*\"|/\S+|\d+", "", detail)[:80]
        if key not in seen:
            seen.add(key)
            out.append((index, detail))
    return out


def table(reports: list[Report]) -> str:
    head = ("reader", "mutants", "accepted", "clean errors", "escapes", "timeouts", "crashes",
            "worst time", "worst memory")
    rows = [head] + [(r.reader, str(r.mutants), str(r.accepted), str(r.clean),
                      str(len(r.escapes)), str(len(r.timeouts)), str(len(r.crashes)),
                      f"{r.worst_secs:.2f} s", f"{r.worst_rss_kb / 1024:.0f} MB")
                     for r in reports]
    widths = [max(len(row[k]) for row in rows) for k in range(len(head))]
    return "\n".join("  ".join(c.ljust(w) if k == 0 else c.rjust(w)
                               for k, (c, w) in enumerate(zip(row, widths))) for row in rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("readers", nargs="*", help=f"readers (default all): {', '.join(READERS)}")
    ap.add_argument("--mutants", type=int, default=10000)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--timeout", type=float, default=TIMEOUT)
    ap.add_argument("--workers", type=int, default=2, help="readers fuzzed at once")
    ap.add_argument("--show", type=int, default=8, help="escapes shown per reader (distinct)")
    ap.add_argument("--repro", type=int, help="run mutant REPRO of one reader in-process")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--work", help=argparse.SUPPRESS)
    args, rest = ap.parse_known_args(argv)
    if args.child:
        child(args.child, args.readers + rest, args.seed, args.work)
        return 0
    if args.repro is not None:                      # run one mutant here, with its traceback
        with tempfile.TemporaryDirectory(prefix="fuzz-repro-") as folder:
            seeds = write_seeds(Path(folder))[args.readers[0]]
            src = seeds[args.repro % len(seeds)]
            target = Path(folder) / "mutant" / src.name
            target.parent.mkdir()
            target.write_bytes(mutant_text(args.readers[0], seeds, args.repro, args.seed))
            print(target.read_bytes()[:2000], file=sys.stderr)
            READERS[args.readers[0]](target)
        return 0
    unknown = [r for r in args.readers if r not in READERS]
    if unknown:
        ap.error(f"unknown readers {unknown}; known: {', '.join(READERS)}")
    with tempfile.TemporaryDirectory(prefix="fuzz-seeds-") as folder:
        seeds = write_seeds(Path(folder))
        t0 = time.perf_counter()
        reports = list(run_readers(seeds, args.mutants, args.readers or None, args.seed,
                                   args.timeout, args.workers).values())
        print(f"{sum(r.mutants for r in reports)} mutants in {time.perf_counter() - t0:.1f} s",
              file=sys.stderr)
        for rep in reports:
            print(f"{rep.reader}:", file=sys.stderr)
            for index, detail in distinct(rep.escapes)[:args.show]:
                print(f"  escape #{index}: {detail}", file=sys.stderr)
            for index in rep.timeouts[:5]:
                print(f"  timeout #{index}", file=sys.stderr)
            for index, code in rep.crashes[:5]:
                print(f"  crash #{index}: exit {code}", file=sys.stderr)
    print(table(reports))
    return 1 if any(r.failures for r in reports) else 0


if __name__ == "__main__":
    sys.exit(main())
