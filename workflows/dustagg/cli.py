"""``dustagg`` command line: a thin dispatcher over subcommands registered by modules.

Each module listed in :data:`COMMAND_MODULES` exposes ``register(subparsers)`` that adds
its subcommand(s) with ``subparsers.add_parser(...)`` and sets ``func`` (a callable taking
the parsed ``argparse.Namespace`` and returning an exit code or None) with
``parser.set_defaults(func=...)``.  To add a subcommand (e.g. ``campaign`` or ``demo``),
write such a module and append its dotted name here.

Errors: a ``ValueError`` raised by a command (bad input) exits with status 2, an
``OSError`` or ``RuntimeError`` (the run could not be done) with status 1; both print
``dustagg <command>: error: <message>`` on stderr.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__

#: modules providing ``register(subparsers)``, in the order their commands are listed
COMMAND_MODULES = [
    "dustagg.aggregates.commands",      # build, measure, render
    "dustagg.campaign.cli",             # campaign (run, ensemble, slurm, status, analyse), demo
    "dustagg.campaign.recipe_study",    # recipe-study (spec, export, tables, recipe)
    "dustagg.material.cli",             # material (stick, damping, sound, compress)
    "dustagg.coagulation.cli",          # coagulate (run, plot, study, verify, recipe, ...)
]


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog="dustagg",
        description="Dust-aggregate collisions with Dominik-Tielens contact physics: build "
                    "aggregates, measure their structure, run and analyse LAMMPS campaigns. "
                    "Run 'dustagg COMMAND --help' for the options of each command.")
    parser.add_argument("--version", action="version", version=f"dustagg {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``dustagg`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return 2
    label = getattr(args, "command_label", None) or f"dustagg {args.command}"
    try:
        rc = func(args)
    except ValueError as e:
        print(f"{label}: error: {e}", file=sys.stderr)
        return 2
    except (OSError, RuntimeError) as e:
        print(f"{label}: error: {e}", file=sys.stderr)
        return 1
    return 0 if rc is None else int(rc)


if __name__ == "__main__":
    sys.exit(main())
