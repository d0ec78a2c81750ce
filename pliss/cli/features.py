"""``pliss features``: spatial-pyramid histograms of every frame of a Sequence or image folder."""

from __future__ import annotations

import argparse
import sys

from pliss.cli.types import non_negative_int
from pliss.features.codebook import load_codebook
from pliss.features.extract import ImageSource, extract_histograms, save_histograms
from pliss.features.registry import DEFAULT_MAX_SIDE, KINDS, FeatureExtractor


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", metavar="SEQUENCE_OR_IMAGE_DIR",
                        help="a Sequence folder (frames/ and, optionally, labels.csv) or a folder "
                             "of images (natural name order: img2 before img10)")
    parser.add_argument("--kind", required=True, choices=list(KINDS),
                        help="; ".join(f"{k}: {v.summary}" for k, v in KINDS.items()))
    parser.add_argument("--codebook", metavar="CB",
                        help="codebook .npz from `pliss codebook` (every kind but centrist3)")
    parser.add_argument("--levels", type=non_negative_int, default=1, metavar="V",
                        help="finest pyramid level: 0 whole image, 1 a 2x2 grid (default), ...; "
                             "the histogram has 4^V * K bins")
    parser.add_argument("--max-side", type=non_negative_int, default=DEFAULT_MAX_SIDE, metavar="PX",
                        help="shrink images whose longer side exceeds PX (area averaging, never "
                             f"enlarged; default {DEFAULT_MAX_SIDE}); 0 keeps every size")
    parser.add_argument("--out", required=True, metavar="HIST.npz",
                        help="output: histograms (T, D) int64, and labels/room_ids when known")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    codebook = load_codebook(args.codebook) if args.codebook else None
    extractor = FeatureExtractor(args.kind, codebook=codebook, levels=args.levels,
                                 max_side=args.max_side or None)
    source = ImageSource(args.source)
    table = extract_histograms(source, extractor, progress=not args.quiet)
    save_histograms(args.out, table)
    labelled = "with labels" if table.labels is not None else "no labels"
    print(f"{args.out}: {len(table.histograms)} histograms of {extractor.dimension} bins "
          f"({args.kind}, levels {args.levels}, {extractor.n_words} words, {labelled})",
          file=sys.stderr)
    return 0
