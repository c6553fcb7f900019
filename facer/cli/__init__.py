"""The ``facer`` command line: argparse wiring only.

Each module in this package defines ``register(subparsers)``, adding its subcommand(s) with a
``func(args) -> int`` default. Modules are discovered, so a command group lives in one file.
A :class:`~facer.errors.FacerError` (or an OS error reading or writing a file) becomes a
one-line ``error: ...`` message and exit code 2; Ctrl-C exits with 130 and SIGTERM with 143,
both through the same clean-up (outputs are written atomically, so nothing half-written is
left; a part left by a process killed outright is removed by the next write of that output).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import signal
import sys

from facer import __version__
from facer.errors import FacerError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="facer",
        description="Facial animation: play clips to video, blend emotions by (valence, arousal), "
        "author FACS presets. Works on the built-in procedural face unless --face names a file.",
    )
    parser.add_argument("--version", action="version", version=f"facer {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    previous = _on_sigterm()
    _TERM.clear()
    try:
        code = int(args.func(args) or 0)
        check_terminated()       # a SIGTERM whose exception a C callback swallowed
        return code
    except FacerError as err:
        print(f"facer {args.command}: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:      # a file the checks could not foresee (a full disk, /proc)
        name = f"{err.filename}: " if err.filename else ""
        print(f"facer {args.command}: error: {name}{err.strerror or err}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"facer {args.command}: terminated", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print(f"facer {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


class Terminated(BaseException):
    """SIGTERM, raised where the program runs so every ``finally`` and atomic write cleans
    up as for Ctrl-C."""


_TERM: list = []         # not empty once SIGTERM arrived


def check_terminated() -> None:
    """Raise :class:`Terminated` if SIGTERM arrived (renders hold it until VTK is done,
    :mod:`facer.render.scene`; this catches one that a C library swallowed all the same)."""
    if _TERM:
        raise Terminated()


def _on_sigterm():
    """Turn SIGTERM into :class:`Terminated` (main thread only); the previous handler."""
    def handler(signum, frame):
        _TERM.append(signum)
        raise Terminated()

    try:
        return signal.signal(signal.SIGTERM, handler)
    except ValueError:          # not the main thread: leave signals alone
        return None


if __name__ == "__main__":
    sys.exit(main())
