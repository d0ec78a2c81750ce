"""The ``pliss`` command line: one entry point, one module per subcommand.

Each subcommand module defines ``HELP`` (a one-line summary), ``add_arguments(parser)`` and
``run(args) -> int``. The registry below is an explicit dict so the list of commands is
visible at a glance; modules are imported only when their command runs.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import warnings
from collections.abc import Callable

from pliss.errors import PlissInputError

# name -> module; the order is the order of ``pliss --help``.
COMMANDS: dict[str, str] = {
    "segment": "pliss.cli.segment",
    "fit-places": "pliss.cli.fit_places",
    "label": "pliss.cli.label",
    "features": "pliss.cli.features",
    "codebook": "pliss.cli.codebook",
    "map": "pliss.cli.map",
    "import": "pliss.cli.import_",
    "train": "pliss.cli.train",
    "run": "pliss.cli.run",
    "eval": "pliss.cli.eval",
    "report": "pliss.cli.report",
    "demo": "pliss.cli.demo",
}


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog="pliss",
        description="Place labeling through image sequence segmentation.",
    )
    from pliss import __version__

    parser.add_argument("--version", action="version", version=f"pliss {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(module_name)
        command = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(command)
        command.set_defaults(_run=module.run)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the process is so that temporary outputs are removed as on
    Ctrl-C."""


def _terminate(signum, frame):
    raise Terminated


def run_guarded(name: str, run: Callable[[], int | None]) -> int:
    """Run a command (``name``: e.g. ``"pliss map"``) and return its exit status.

    Bad input (:class:`~pliss.errors.PlissInputError`) and a file the system refuses to
    read or write (``OSError``: permissions, a full disk) are one line naming it, exit 2;
    Ctrl-C exits 130 and SIGTERM 143, each after the temporary outputs are removed. Warnings
    are one line too (``name: warning: ...``).
    """
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread (embedded): SIGTERM keeps its handler
        previous = None
    try:
        with warnings.catch_warnings():
            # A warning is one line for the user, as an error is (not a source line).
            warnings.showwarning = lambda message, *_, **__: print(
                f"{name}: warning: {message}", file=sys.stderr)
            return int(run() or 0)
    except PlissInputError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{name}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"{name}: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    return run_guarded(f"pliss {args.command}", lambda: args._run(args))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
