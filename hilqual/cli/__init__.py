"""The ``hilqual`` command line: every command is a module of this package.

Each command module provides ``add_arguments(parser)`` and ``run(args) -> int`` and imports
what it needs inside ``run``, so ``hilqual --help`` and ``hilqual CMD --help`` load nothing
heavy.  Only the command being run is imported.  Exit codes: 0 every required verdict passes,
1 a verdict fails or regresses (or the run could not be recorded or written: a message says
which file and why), 2 usage or input error, 130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from hilqual import __version__

__all__ = ["main", "console", "build_parser", "COMMANDS"]

#: sub-command name -> one-line help; the command is the module of its name ("-" read as "_")
_HELP = {
    "list": "list the experiments of the catalogue",
    "run": "run chosen experiments and write their results",
    "run-suite": "run the qualification suite; exit 0/1/2 for CI (the gate)",
    "approve": "approve a full run's verdicts (reference_data/approved/), or --check a run against them",
    "history": "metric values of past runs",
    "report": "re-render report.html and report.pdf of a run folder",
    "compare": "side-by-side report of two or more run folders",
    "envelope": "envelope map: which rig can emulate which environment",
    "analyze": "compute metrics of a recorded trace (CSV or .mat)",
    "linearize": "linearise the twin at an instant of an experiment: modes, damping, loop margins, sensitivities",
    "sweep": "sweep or Monte Carlo over uncertain parameters: distributions, pass probabilities, sensitivity",
    "size": "size servo and gear motors for an environment (thesis ch. VI)",
    "stimuli": "command profiles and a recording manifest for a real rig",
    "identify": "calibrate the twin's declared uncertain parameters on training figures, judge it on held-out ones",
}
#: sub-command name -> (module implementing it, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    name: (f"hilqual.cli.{name.replace('-', '_')}", help_text) for name, help_text in _HELP.items()}

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class _Parser(argparse.ArgumentParser):
    """argparse that exits with code 2 and our message style on usage errors."""

    def error(self, message: str) -> None:  # pragma: no cover - exercised end to end
        self.print_usage(sys.stderr)
        print(f"hilqual: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def _chosen(argv: list[str]) -> str | None:
    """The command named on the command line (the first word that is not an option)."""
    return next((word for word in argv if not word.startswith("-")), None)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only ``command``'s module is imported and given its arguments."""
    parser = _Parser(prog="hilqual", description="Hydraulic HIL emulator qualification harness.")
    parser.add_argument("--version", action="version", version=f"hilqual {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser,
                                metavar="COMMAND")
    for name, (module_name, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            module = importlib.import_module(module_name)
            module.add_arguments(p)
            p.set_defaults(_module=module)
    return parser


def _unknown_command(word: str) -> int:
    from hilqual.errors import did_you_mean

    hint = did_you_mean(word, COMMANDS)
    hint = f" ({hint})" if hint else ""
    print(f"hilqual: error: unknown command {word!r}{hint}; commands: {', '.join(COMMANDS)}",
          file=sys.stderr)
    return EXIT_USAGE


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hilqual`` console script; returns the exit code."""
    from hilqual.cli.options import check_path_lengths
    from hilqual.errors import HilqualError, InputError

    argv = list(sys.argv[1:] if argv is None else argv)
    command = _chosen(argv)
    if command is not None and command not in COMMANDS:
        return _unknown_command(command)
    parser = build_parser(command)
    args = parser.parse_args(argv)
    try:
        check_path_lengths(parser, args)
        return int(args._module.run(args))
    except InputError as exc:
        print(f"hilqual: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        return _closed_pipe()
    except (HilqualError, OSError) as exc:  # a run not written (disk full), a report not made
        print(f"hilqual: error: {exc}", file=sys.stderr)
        return EXIT_FAIL
    except KeyboardInterrupt:
        print("hilqual: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def console() -> int:
    """The ``hilqual`` console script and ``python -m hilqual.cli``: :func:`main`, then every
    object the process made is frozen out of the cyclic garbage collector (``gc.freeze``), so
    the interpreter's exit does not walk them all once more (about half a second after a run
    that loaded numba, scipy and pandas).  The exit handlers still run; in-process callers of
    :func:`main` (tests, the pytest plugin) keep their collector as it was."""
    import gc

    code = main()
    gc.freeze()
    return code


def _closed_pipe() -> int:
    """`hilqual history | head`: the reader has gone; exit quietly."""
    import os

    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(console())
