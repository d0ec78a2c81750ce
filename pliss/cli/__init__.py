"""The ``pliss`` command line: one entry point, one module per subcommand.

Each subcommand module defines ``add_arguments(parser)`` and ``run(args) -> int``; the
registry below names its module and its one-line summary, so the list of commands is visible
at a glance and ``pliss --help`` imports none of them. A command's module is imported only
when it runs (or its ``--help`` is asked for).
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import warnings
from collections.abc import Callable

from pliss.errors import PlissInputError

# name -> (module, one-line summary); the order is the order of ``pliss --help``.
COMMANDS: dict[str, tuple[str, str]] = {
    "segment": ("pliss.cli.segment",
                "Online Bayesian change-point detection on a CSV or .npy/.npz series."),
    "fit-places": ("pliss.cli.fit_places",
                   "Fit one DCM place model per label, the prior alpha0, and the novelty "
                   "thresholds."),
    "label": ("pliss.cli.label",
              "Label places online in a histogram stream (unsupervised without --places)."),
    "features": ("pliss.cli.features",
                 "Turn every frame of a Sequence or image folder into a spatial-pyramid word "
                 "histogram."),
    "codebook": ("pliss.cli.codebook",
                 "Learn a k-means codebook (visual words) from images, image folders or "
                 "Sequences."),
    "map": ("pliss.cli.map",
            "Label a map (laser or visual SLAM) from what the camera viewed, cleaned by a CRF."),
    "import": ("pliss.cli.import_",
               "Import an image folder, video, CARMEN log or ROS1/ROS2 bag into a Sequence "
               "folder."),
    "train": ("pliss.cli.train",
              "Train place models (and the codebook and prior) from labeled Sequences or image "
              "folders."),
    "run": ("pliss.cli.run",
            "Label a Sequence's frames online (change points, places, new places) into a RUN "
            "folder."),
    "eval": ("pliss.cli.eval",
             "Score a RUN (change points, frame labels) and a MAPDIR (map accuracy) vs ground "
             "truth."),
    "report": ("pliss.cli.report",
               "Write a report of a RUN (and its MAPDIR): the Figure-1-like strip, the map "
               "before and after the CRF, and pliss eval's tables (without ground truth: what "
               "the run found), as report.md with PNG figures."),
    "demo": ("pliss.cli.demo",
             "The whole pipeline on small generated homes, ending in a report with figures."),
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The top-level parser with every registered subcommand; with ``only``, the arguments of
    that command alone (the others' modules are not imported)."""
    parser = argparse.ArgumentParser(
        prog="pliss",
        description="Place labeling through image sequence segmentation.",
    )
    from pliss import __version__

    parser.add_argument("--version", action="version", version=f"pliss {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (module_name, summary) in COMMANDS.items():
        command = sub.add_parser(name, help=summary, description=summary)
        if only is None or name == only:
            module = importlib.import_module(module_name)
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
    read or write (``OSError``: permissions, a full disk) are one line naming it, exit 2; so
    is running out of memory, exit 1; Ctrl-C exits 130 and SIGTERM 143, each after the
    temporary outputs are removed. Warnings are one line too (``name: warning: ...``).
    """
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread (embedded): SIGTERM keeps its handler
        previous = None
    streams = _tolerant_streams()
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
    except MemoryError as exc:  # a file declaring more than the machine holds, or a huge job
        what = f" ({exc})" if str(exc) else ""
        print(f"{name}: error: out of memory{what}: an input declares more than this machine "
              "holds, or the work is too large for it", file=sys.stderr)
        return 1
    except Terminated:
        print(f"{name}: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        for stream, errors in streams:
            stream.reconfigure(errors=errors)


def _tolerant_streams() -> list[tuple]:
    """Let stdout and stderr write any label name (a Windows console or a file in a code page
    without it would otherwise fail the command after its work): what cannot be encoded is
    written as an escape. Returns the streams changed and their settings, to set back."""
    changed = []
    for stream in (sys.stdout, sys.stderr):
        errors, encoding = getattr(stream, "errors", None), getattr(stream, "encoding", None)
        if (errors in ("strict", "surrogateescape") and hasattr(stream, "reconfigure")
                and str(encoding).lower().replace("-", "").replace("_", "") != "utf8"):
            try:
                stream.reconfigure(errors="backslashreplace")
            except (ValueError, OSError):  # a stream that takes no new settings
                continue
            changed.append((stream, errors))
    return changed


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 2 bad input)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    # The command is the first word that is not an option (the top level has no valued ones).
    named = next((word for word in argv if not word.startswith("-")), None)
    parser = build_parser(only=named if named in COMMANDS else "")
    args = parser.parse_args(argv)
    return run_guarded(f"pliss {args.command}", lambda: args._run(args))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
