"""Whole-pipeline speed: frames per second of PLISS online at 320x240 with CENTRIST 3x3.

Per frame: read the PNG, CENTRIST 3x3 two-level histogram, one ``PlaceLabeler.update``
(supervised, 100 particles, 200 bootstrap draws when a discovered place is calibrated,
discovered places forgotten at their segment's end), as ``pliss run --model`` does, and
again with segments predicted by the places' models (``model_choice=True,
likelihood_power=0.05``), and with the places' training frames kept as their views
(``pliss train --views``); rendering excluded (the frames are rendered first). The place
models hold their novelty thresholds, as ``pliss train`` stores them: calibrating the
trained places and the prior is training's work, timed on its own line (100 draws each, as
``pliss demo`` trains). Then unsupervised, as ``pliss run --unsupervised`` does: the prior
fitted to 500 frames of the stream before the loop, every place found kept, learning its
revisits and calibrated inside the loop, with ``pliss run``'s 200 draws and with 500
(``--replicates 500``; 100 and 50 with ``--quick``), and at 200 without learning
(``--no-learn-revisits``); the time those calibrations take is printed apart. The
reference, measured in the same run, is the raw primitive alone: reading and CENTRIST
features. One core (``OMP_NUM_THREADS=1`` etc. are set
before NumPy is imported).

Usage: ``python benchmarks/pipeline.py [--quick]``.
"""

from __future__ import annotations

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import contextlib  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402


def rendered_home(out: Path, width: int, height: int, frames: int) -> Path:
    """The benchmarks' home: 4 rooms (seed 3) toured at 3 frames/s, rendered into ``out``."""
    command = [sys.executable, "-c", "from simworld.cli import main; raise SystemExit(main())",
               "generate", "--rooms", "4", "--seed", "3", "--frames", str(frames),
               "--frame-rate", "3", "--width", str(width), "--height", str(height),
               "--out", str(out)]
    subprocess.run(command, check=True, capture_output=True)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    from pliss.features import FeatureExtractor
    from pliss.features.extract import ImageSource
    from pliss.places import PlaceLabeler, fit_place_models, unsupervised_prior
    from pliss.places.novelty import calibrate_places

    width, height, frames = (96, 72, 40) if args.quick else (320, 240, 400)
    with tempfile.TemporaryDirectory() as tmp:
        source = ImageSource(rendered_home(Path(tmp) / "home", width, height, frames))
        extractor = FeatureExtractor("centrist3", levels=1)

        def run(labeler) -> float:
            """Seconds to read, describe and label every frame."""
            start = time.perf_counter()
            for i in range(len(source)):
                labeler.update(extractor.histogram(source.read(i)))
            return time.perf_counter() - start

        start = time.perf_counter()
        histograms = np.stack([extractor.histogram(source.read(i)) for i in range(len(source))])
        features_time = time.perf_counter() - start
        categories = source.labels()[0]
        # One fit and calibration: the views change no DCM and no threshold.
        viewed = fit_place_models(histograms[::3], categories[::3], keep_views=True, rng=0)
        start = time.perf_counter()
        viewed = calibrate_places(viewed, replicates=100, rng=0)
        calibration_time = time.perf_counter() - start
        places = replace(viewed, views=None)
        times = {}
        for name, models, options in (
                ("", places, {}),
                (", model choice", places, {"model_choice": True, "likelihood_power": 0.05}),
                (f", places' views ({viewed.views.labels.size})", viewed, {}),
                (", places' views, model choice", viewed,
                 {"model_choice": True, "likelihood_power": 0.05})):
            times[name] = run(PlaceLabeler(places=models, n_particles=100,
                                           keep_new_places=False, rng=0, **options))
        found = {}
        few, many = (100, 50) if args.quick else (200, 500)
        for draws, learn in ((few, True), (many, True), (few, False)):
            rng = np.random.default_rng(0)
            alpha0, view_ratio = unsupervised_prior(histograms, rng=rng)
            unsupervised = PlaceLabeler(alpha0=alpha0, view_ratio=view_ratio,
                                        n_particles=100, calibration_replicates=draws,
                                        learn_revisits=learn, rng=rng)
            name = f", unsupervised, {draws} draws" + ("" if learn else ", revisits not learnt")
            with _timed_calibrations() as calibrations:
                times[name] = run(unsupervised)
            found[name] = (calibrations, unsupervised.model.n_labels)
    n = len(source)
    print(f"| measure ({width}x{height}, {n} frames, 1 core) | frames/s | reference: read + "
          "CENTRIST only, frames/s | ratio |")
    print("|---|---|---|---|")
    for name, pipeline_time in times.items():
        print(f"| PLISS online (read, CENTRIST 3x3, labeler{name}) | {n / pipeline_time:.1f} | "
              f"{n / features_time:.1f} | {features_time / pipeline_time:.2g} |")
    print(f"\ntraining's calibration of the {places.n_labels} trained places and the prior "
          f"(once per model, not per frame): {calibration_time:.1f} s")
    for name, (calibrations, labels) in found.items():
        print(f"{name.lstrip(', ')}: {len(calibrations)} calibrations in the loop (the prior "
              f"and the places found, {labels} labels) took {sum(calibrations):.1f} of "
              f"{times[name]:.1f} s")

@contextlib.contextmanager
def _timed_calibrations():
    """Seconds of each novelty calibration the labeler runs meanwhile (a list, filled)."""
    import pliss.places.labeler as labeler_module

    seconds: list[float] = []
    calibrate = labeler_module.calibrate

    def timed(*args, **kwargs):
        start = time.perf_counter()
        result = calibrate(*args, **kwargs)
        seconds.append(time.perf_counter() - start)
        return result

    labeler_module.calibrate = timed
    try:
        yield seconds
    finally:
        labeler_module.calibrate = calibrate


if __name__ == "__main__":
    main()
