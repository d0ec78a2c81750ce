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

Usage: ``python benchmarks/calibration.py [--quick]`` (``--quick``: a small home, 50 draws,
one repeat).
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
    from pliss.places.bootstrap import DEFAULT_LENGTHS, simulate_dcm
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


if __name__ == "__main__":
    main()
