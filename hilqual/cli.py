"""The ``hilqual`` command line (DESIGN.md §9).

Each sub-command lives in its own module, which provides
``add_arguments(parser)`` and ``run(args) -> int``.  Exit codes: 0 every
required verdict passes, 1 a verdict fails or regresses, 2 usage or input error.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from hilqual import __version__
from hilqual.errors import InputError

__all__ = ["main", "build_parser"]

#: sub-command name -> (module implementing it, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "analyze": ("hilqual.analyze", "compute metrics of a recorded trace (CSV or .mat)"),
    "report": ("hilqual.report_cli", "re-render report.html and report.pdf of a run folder"),
    "list": ("hilqual.suite.cli_list", "list the experiments of the catalogue"),
    "run": ("hilqual.suite.cli_run", "run chosen experiments and write their results"),
    "run-suite": ("hilqual.suite.cli_run_suite",
                  "run the qualification suite; exit 0/1/2 for CI (the gate)"),
    "history": ("hilqual.suite.cli_history", "metric values of past runs"),
    "approve": ("hilqual.suite.cli_approve", "approve a full run's verdicts (reference_data/"
                "approved/), or --check a run against them"),
    "sweep": ("hilqual.sweep_cli", "sweep or Monte Carlo over uncertain parameters: "
              "distributions, pass probabilities, sensitivity"),
    "size": ("hilqual.sizing.cli", "size servo and gear motors for an environment (thesis ch. VI)"),
    "stimuli": ("hilqual.adapters.cli", "command profiles and a recording manifest for a real rig"),
    "identify": ("hilqual.identify.cli", "calibrate the twin's declared uncertain parameters on training figures, judge it on held-out ones"),
}

EXIT_OK, EXIT_FAIL, EXIT_USAGE = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse that exits with code 2 and our message style on usage errors."""

    def error(self, message: str) -> None:  # pragma: no cover - exercised end to end
        self.print_usage(sys.stderr)
        print(f"hilqual: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hilqual", description="Hydraulic HIL emulator qualification harness.")
    parser.add_argument("--version", action="version", version=f"hilqual {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, (module_name, help_text) in COMMANDS.items():
        module = importlib.import_module(module_name)
        p = sub.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(p)
        p.set_defaults(_module=module)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hilqual`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._module.run(args))
    except InputError as exc:
        print(f"hilqual: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("hilqual: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
