"""Option types that check a value when it is parsed, before any work is done.

Every count and measure of the ``pliss`` and ``simworld`` command lines is parsed by one of
these, so a bad value is argparse's error naming the option and what it expects, exit 2::

    parser.add_argument("--frames", type=positive_int)
    parser.add_argument("--noise", type=number_in(0.0, 1.0, closed_low=True, closed_high=True))

Each parser carries what it accepts as ``parse.expects`` (for help texts and tests).
"""

from __future__ import annotations

import argparse
import math


def integer_at_least(minimum: int, maximum: int | None = None):
    """A ``type=`` for options that count (draws, frames, a tolerance): an integer >=
    ``minimum`` (and <= ``maximum``), or argparse's error naming the option."""
    wanted = (f"an integer >= {minimum}" if maximum is None
              else f"an integer in [{minimum}, {maximum}]")

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum or (maximum is not None and value > maximum):
            got = repr(text) if value is None else value
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {got}")
        return value

    parse.expects = wanted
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

    parse.expects = wanted
    return parse


probability = number_in(0.0, 1.0)  # a test's level
positive_number = number_in(0.0)
non_negative_number = number_in(0.0, closed_low=True)
finite_number = number_in()
segment_length = number_in(1.0)  # a hazard's expected length, in frames or samples


def number_range(low: float, high: float):
    """A ``type=`` for a range ``LOW,HIGH`` (e.g. metres a size is drawn from): two finite
    numbers with ``low <= LOW <= HIGH <= high``, as a tuple."""
    wanted = f"LOW,HIGH with {low:g} <= LOW <= HIGH <= {high:g}"

    def parse(text: str) -> tuple[float, float]:
        parts = text.split(",")
        try:
            first, second = (float(p) for p in parts) if len(parts) == 2 else (math.nan,) * 2
        except ValueError:
            first = second = math.nan
        if not (math.isfinite(first) and math.isfinite(second) and low <= first <= second <= high):
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}")
        return first, second

    parse.expects = wanted
    return parse


def keyed(value_type):
    """A ``type=`` for ``KEY=VALUE`` with ``VALUE`` parsed by ``value_type`` (a parser of
    this module), as a tuple ``(KEY, value)``."""
    wanted = f"KEY=VALUE, VALUE {value_type.expects}"

    def parse(text: str):
        key, sep, value = text.partition("=")
        if not sep or not key.strip():
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}")
        return key.strip(), value_type(value)

    parse.expects = wanted
    return parse
