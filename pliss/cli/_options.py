"""Options several subcommands share, defined once so their names, defaults and help agree."""

from __future__ import annotations

import argparse
import math

from pliss.errors import PlissInputError
from pliss.places.models import DEFAULT_PRIOR_STRENGTH


def integer_at_least(minimum: int):
    """A ``type=`` for options that count (draws, frames, a tolerance): an integer >=
    ``minimum``, or argparse's error naming the option."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            got = repr(text) if value is None else value
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {got}")
        return value

    return parse


positive_int = integer_at_least(1)
non_negative_int = integer_at_least(0)


def number_in(low: float = -math.inf, high: float = math.inf, *, closed_low: bool = False,
              closed_high: bool = False):
    """A ``type=`` for options that measure (seconds, metres, a level): a finite number in
    the interval from ``low`` to ``high`` (open unless ``closed_*``), or argparse's error
    naming the option and the interval."""
    if high == math.inf:
        wanted = "a finite number" if low == -math.inf else (
            f"a number {'>=' if closed_low else '>'} {low:g}")
    else:
        wanted = (f"a number in {'[' if closed_low else '('}{low:g}, {high:g}"
                  f"{']' if closed_high else ')'}")

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}") from None
        above = value >= low if closed_low else value > low
        below = value <= high if closed_high else value < high
        if not (math.isfinite(value) and above and below):
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text}")
        return value

    return parse


probability = number_in(0.0, 1.0)  # a test's level
positive_number = number_in(0.0)
non_negative_number = number_in(0.0, closed_low=True)
finite_number = number_in()
segment_length = number_in(1.0)  # a hazard's expected length, in frames or samples


def add_seed(parser: argparse.ArgumentParser, what: str = "the whole run") -> None:
    parser.add_argument("--seed", type=non_negative_int, default=0,
                        help=f"seed of {what} (default 0): the same seed gives the same output")


def add_significance(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--significance", type=probability, default=0.01, metavar="A",
                        help="level of the novelty test (default 0.01, the paper's): lower "
                             "takes fewer known places for new and finds fewer new ones")


def add_particles(parser: argparse.ArgumentParser, default: int = 100) -> None:
    parser.add_argument("--particles", type=non_negative_int, default=default, metavar="N",
                        help=f"run-length particles (0: the exact filter; default {default})")


def particle_count(args: argparse.Namespace) -> int | None:
    """``--particles`` as the filters take it: None (the exact filter) for 0."""
    return args.particles or None


def likelihood_power(args: argparse.Namespace) -> float:
    """``--likelihood-power``, checked: it tempers ``--model-choice`` only."""
    if args.likelihood_power != 1.0 and not args.model_choice:
        raise PlissInputError("--likelihood-power: tempers the mixture of --model-choice; "
                              "give both")
    return args.likelihood_power


def add_labeler_options(parser: argparse.ArgumentParser) -> None:
    """The online labeler's options (``pliss run``, ``pliss label``)."""
    add_particles(parser)
    parser.add_argument("--hazard", type=segment_length, default=250.0, metavar="LAMBDA",
                        help="expected place length in frames, > 1 (default 250)")
    add_significance(parser)
    parser.add_argument("--forget-new-places", action="store_true",
                        help="forget a discovered place when its segment ends (default: kept, "
                             "so a revisit gets its label)")
    parser.add_argument("--learn-revisits", action=argparse.BooleanOptionalAction,
                        default=None,
                        help="a discovered place learns from every later segment labeled as "
                             "it (default: on when unsupervised, off with trained places)")
    parser.add_argument("--prior-strength", type=positive_number, default=DEFAULT_PRIOR_STRENGTH,
                        metavar="K",
                        help="frames' worth of the prior alpha0 regularising each segment's "
                             "model: lower finds more changes, and more false ones (default "
                             f"{DEFAULT_PRIOR_STRENGTH:g}; another value recalibrates the "
                             "model's novelty thresholds at the start)")
    parser.add_argument("--found-place-prior", type=positive_number, metavar="K",
                        help="frames' worth of the prior alpha0 a place the run finds is "
                             "fitted with (default 10 unsupervised, 1 beside trained places; "
                             "benchmarks/RESULTS.md)")
    parser.add_argument("--shared-views", action="store_true",
                        help="calibrate the novelty test for segments whose frames share a "
                             "view (the model's view ratio) and for models trained on few "
                             "visits: fewer false new places, and fewer true ones; needs a "
                             "model, recalibrates its thresholds at the start unless it was "
                             "trained with --shared-views (benchmarks/RESULTS.md)")
    parser.add_argument("--heldout-null", action="store_true",
                        help="the novelty test at the level measured on held-out training "
                             "visits; needs a model trained with --heldout-null "
                             "(benchmarks/RESULTS.md)")
    parser.add_argument("--model-choice", action="store_true",
                        help="predict each segment's frames by the trained (and discovered) "
                             "places' models as well as its own, weighted by their posterior: "
                             "a segment lasts while its place explains the frames, whichever "
                             "view they show (benchmarks/RESULTS.md)")
    parser.add_argument("--likelihood-power", type=number_in(0.0, 1.0, closed_high=True),
                        default=1.0, metavar="P",
                        help="with --model-choice, the power in (0, 1] on the frames' "
                             "likelihoods in the mixture: consecutive frames share a view and "
                             "are less evidence than independent draws (default 1; 0.05 is "
                             "measured in benchmarks/RESULTS.md)")


def add_null_options(parser: argparse.ArgumentParser) -> None:
    """The novelty test's null the stored thresholds are calibrated for (``pliss train``,
    ``pliss fit-places``); a run asks for the same one with the labeler's options."""
    parser.add_argument("--shared-views", action="store_true",
                        help="store thresholds for segments whose frames share a view (for "
                             "runs with --shared-views)")
    parser.add_argument("--heldout-null", action="store_true",
                        help="store thresholds at the level measured on held-out training "
                             "visits (for runs with --heldout-null; a label needs two "
                             "visits, or two Sequences, to contribute)")
