"""Command-line interface ``haptic-codegen``.

Subcommands:
    demo: evaluate the generated Pantograph model through the native binding and print the
        figures of SPEC 1.2-1.3 beside the computed values.
"""

from __future__ import annotations

import argparse
import sys

from runtime import model_summary

__all__ = ["main"]


def _demo(_: argparse.Namespace) -> int:
    print(model_summary.format_table(model_summary.pantograph_summary()))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``haptic-codegen`` console script."""
    parser = argparse.ArgumentParser(prog="haptic-codegen", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("demo", help="print the Pantograph model's figures").set_defaults(
        run=_demo)
    arguments = parser.parse_args(argv)
    status: int = arguments.run(arguments)
    return status


if __name__ == "__main__":
    sys.exit(main())
