"""Novelty calibration of a place a run finds: seconds per bootstrap, beside its draws alone.

An unsupervised run calibrates each place it finds, and again as the place learns its
revisits (:mod:`pliss.places.learning`): most of its time goes there
(``benchmarks/pipeline.py``). The figure: one ``calibrate`` of a discovered place learnt from
``F`` frames of ``V`` visits (16 of 1, 64 of 2, 200 of 4), with ``pliss run``'s 200 draws, the
regularised re-fits and the stream's view ratio, as the labeler calls it; CENTRIST 3x3 at
320x240 from a rendered home, thinned to the labeler's 2,000 counts a frame (the place's model
fitted to frames of its largest room). The
reference, measured in the same run, is the raw primitive: drawing the same histograms (the
200 replicate segments of 32 frames and the 40 re-fits' training sets) with NumPy's gamma
and multinomial draws and nothing else. Best of three; one core (``OMP_NUM_THREADS=1`` etc.
are set before NumPy is imported).

A second table: a place that has learnt many frames, calibrated as the labeler does (its
re-fits within ``REFIT_BUDGET`` frames in all: fewer of a larger place), against 40 re-fits
of it, with the thresholds' largest difference beside the 40 re-fits' own between two seeds.

Usage: ``python benchmarks/calibration.py [--quick]`` (``--quick``: a small home, 50 draws,
one repeat, one seed).
"""

from __future__ import annotations

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

REPLICATES = 200  # pliss run's default
REFITS = 40  # pliss.places.bootstrap.null_statistics's default


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    from pipeline import rendered_home  # this folder's pipeline benchmark: the same home

    from pliss.changepoint.polya import PolyaStatistics
    from pliss.features import FeatureExtractor
    from pliss.features.extract import ImageSource
    from pliss.places import PlaceLabeler, learn_prior, stream_view_ratio
    from pliss.places.bootstrap import DEFAULT_LENGTHS, REFIT_BUDGET, simulate_dcm
    from pliss.places.frames import thin_histograms
    from pliss.places.learning import fit_place
    from pliss.places.novelty import calibrate
    from pliss.places.views import view_concentration

    width, height, frames = (96, 72, 60) if args.quick else (320, 240, 400)
    replicates, repeats = (50, 1) if args.quick else (REPLICATES, 3)
    with tempfile.TemporaryDirectory() as tmp:
        source = ImageSource(rendered_home(Path(tmp) / "home", width, height, frames))
        extractor = FeatureExtractor("centrist3", levels=1)
        histograms = np.stack([extractor.histogram(source.read(i)) for i in range(len(source))])
        rooms = source.labels()[0]
    labeler = PlaceLabeler(alpha0=learn_prior(histograms), view_ratio=stream_view_ratio(histograms))
    segments = labeler.segments
    histograms = thin_histograms(histograms, labeler.max_total)  # the labeler's frames
    values, counts = np.unique(rooms, return_counts=True)
    room_frames = histograms[rooms == values[np.argmax(counts)]]
    total = int(histograms[0].sum())
    print(f"| place learnt from (frames, visits), {replicates} draws | calibration s | reference: "
          "its draws alone, s | ratio |")
    print("|---|---|---|---|")
    for n_frames, visits in ((16, 1), (64, 2), (200, 4)):
        stats = PolyaStatistics.from_histograms(np.resize(room_frames, (n_frames, room_frames
                                                                       .shape[1])))
        alpha, strength = fit_place(segments, stats, segments.alpha0,
                                    labeler.new_place_prior_strength)
        concentration = float(view_concentration(alpha.sum(), labeler.view_ratio))
        calibration, draws = [], []
        for repeat in range(repeats):
            start = time.perf_counter()
            calibrate(alpha, segments, total=total, replicates=replicates,
                      training_frames=n_frames, training_visits=visits,
                      refit_prior=(segments.alpha0, strength), view_concentration=concentration,
                      rng=repeat)
            calibration.append(time.perf_counter() - start)
            rng = np.random.default_rng(repeat)
            start = time.perf_counter()
            for _ in range(max(DEFAULT_LENGTHS)):
                simulate_dcm(alpha, replicates, total, rng)
            for _ in range(REFITS):
                simulate_dcm(alpha, n_frames, total, rng)
            draws.append(time.perf_counter() - start)
        print(f"| {n_frames}, {visits} | {min(calibration):.2f} | {min(draws):.2f} | "
              f"{min(calibration) / min(draws):.2f} |")
    print()
    print(f"| place learnt from (frames, visits), {replicates} draws | labeler's calibration "
          f"(re-fits within {REFIT_BUDGET:,} frames), s | reference: {REFITS} re-fits, s | ratio "
          "| thresholds, largest difference (nats) / the reference's own spread over seeds |")
    print("|---|---|---|---|---|")
    sizes = ((300, 3),) if args.quick else ((256, 3), (1000, 10), (3000, 30))
    for n_frames, visits in sizes:
        stats = PolyaStatistics.from_histograms(np.resize(room_frames, (n_frames, room_frames
                                                                       .shape[1])))
        alpha, strength = fit_place(segments, stats, segments.alpha0,
                                    labeler.new_place_prior_strength)
        options = {"total": total, "replicates": replicates, "training_frames": n_frames,
                   "training_visits": visits, "refit_prior": (segments.alpha0, strength),
                   "view_concentration": float(view_concentration(alpha.sum(),
                                                                  labeler.view_ratio))}
        seconds, thresholds = {}, {}
        for budget in (REFIT_BUDGET, None):
            for seed in range(1 if args.quick else 2):
                start = time.perf_counter()
                cal = calibrate(alpha, segments, refit_budget=budget, rng=seed, **options)
                seconds.setdefault(budget, []).append(time.perf_counter() - start)
                thresholds.setdefault(budget, []).append(cal.thresholds)
        gap = np.abs(thresholds[REFIT_BUDGET][0] - thresholds[None][0]).max()
        spread = ("-" if args.quick  # one seed
                  else f"{np.abs(thresholds[None][1] - thresholds[None][0]).max():.0f}")
        print(f"| {n_frames}, {visits} | {min(seconds[REFIT_BUDGET]):.2f} | "
              f"{min(seconds[None]):.2f} | {min(seconds[REFIT_BUDGET]) / min(seconds[None]):.2f}"
              f" | {gap:.0f} / {spread} |")


if __name__ == "__main__":
    main()
