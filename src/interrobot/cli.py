"""The ``interrobot`` command line.

Each subcommand is a module of :mod:`interrobot.commands` (its parser beside its handler).
Every command that produces results takes ``--seed`` and ``--out DIR`` and writes standard files
(CSV, JSON, NumPy ``.npz``, PNG) into DIR. Errors of the library are printed as one line
(``interrobot: error: ...``) with exit status 2, never as a traceback; so is a file-system error
(``interrobot: error: PATH: PROBLEM``). Arguments are checked by the parser before any work.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from interrobot import studies
from interrobot.commands import COMMANDS
from interrobot.exceptions import InterrobotError


def build_parser() -> argparse.ArgumentParser:
    loaded = studies.load()  # the studies' experiments, initialisations and learners
    parser = argparse.ArgumentParser(
        prog="interrobot",
        description=(
            "Learn robot-arm inverse dynamics online and accelerate it by transferring other "
            "robots' data (Makondo, Rosman & Hasegawa, ICRA 2018)."
        ),
        epilog=(
            "examples:\n"
            "  interrobot reproduce --quick --out results/quick   # the headline result, ~1 min\n"
            "  interrobot learn youbot --star 2 --out out/learn\n"
            "  interrobot transfer --source pincher --target youbot --star 2 --out out/tr\n"
            "'interrobot COMMAND --help' explains each command; docs/usage.md has a worked example."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"interrobot.commands.{name}").add_parser(sub)
    for study in loaded:  # a study's own commands (selection, diagnosis)
        for command in getattr(importlib.import_module(study), "COMMANDS", ()):
            command.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except InterrobotError as exc:
        print(f"interrobot: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file-system error the checks before the work could not foresee
        where = exc.filename if exc.filename is not None else ""
        why = exc.strerror or str(exc) or type(exc).__name__
        print(f"interrobot: error: {f'{where}: ' if where else ''}{why}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrobot: interrupted; finished results are kept", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
