"""Feature extraction speed: ms per frame per kind, against the raw OpenCV/NumPy primitive.

For each kind and image size the table gives the full histogram (``FeatureExtractor.histogram``:
checks, colour conversion, descriptors, word assignment, pyramid) and, measured in the same run,
the primitive it cannot avoid, which is the limit:

- sift: ``cv2.SIFT.compute`` on the prebuilt keypoint grid of a grey image;
- centrist3: the 8 NumPy comparisons of the 3x3 census transform of a grey image;
- centrist5: the 24 comparisons of the 5x5 census plus one matrix product of the distinct codes'
  bit vectors with the K centres;
- texton: RGB to Lab, the filter bank's 21 ``cv2.sepFilter2D`` passes, and one matrix product
  of the (H W, 17) responses with the K centres.

It also times codebook learning (``MiniBatchKMeans``, 100k x 128 into 256 words) and the
matrix-product assignment of one frame's SIFT descriptors. OpenCV and BLAS are pinned to one
thread: the figures are one core's. Images are synthetic indoor-like scenes (flat walls, boxes,
sensor noise). Usage: ``python benchmarks/features.py [--quick]``.
"""

from __future__ import annotations

import argparse
import time

import cv2
import numpy as np
import sklearn.cluster  # noqa: F401  (loaded before threadpool_limits, so its OpenMP is pinned too)
from threadpoolctl import threadpool_limits

from pliss.features import FeatureExtractor, dense_sift, learn_codebook
from pliss.features.census import census_bits, census_transform, centrist5_descriptors
from pliss.features.dense_sift import grid_keypoints
from pliss.features.filterbank import (
    DERIVATIVE_SIGMAS,
    GAUSSIAN_SIGMAS,
    LOG_SIGMAS,
    gaussian_kernels,
    texton_descriptors,
)
from pliss.features.synthetic import synthetic_scene

TARGET_FPS = {"centrist3": 300.0, "sift": 60.0, "texton": 30.0}  # at 320x240, one core
TARGET_RATIO = 1.5


def scene(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """``(height, width, 3)`` uint8 RGB with 25 coloured boxes (a busier room than the tests')."""
    return synthetic_scene(rng, height, width, n_boxes=25)


def best_ms(*functions, repeats: int) -> list[float]:
    """Best-of-``repeats`` milliseconds of each function, called in alternation.

    The machine is shared, so the least disturbed run (as ``timeit`` advises) is the figure,
    and alternating the calls exposes the figure and its reference to the same load.
    """
    for function in functions:
        function()  # warm caches (keypoint grid, kernels)
    times = [[] for _ in functions]
    for _ in range(repeats):
        for function, record in zip(functions, times, strict=True):
            start = time.perf_counter()
            function()
            record.append(time.perf_counter() - start)
    return [1e3 * min(record) for record in times]


def primitive(kind: str, image: np.ndarray, codebook):
    """The raw library work of ``kind`` on ``image``, as a zero-argument callable."""
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    if kind == "sift":
        sift, keypoints = cv2.SIFT_create(), grid_keypoints(grey.shape)
        return lambda: sift.compute(grey, keypoints)
    if kind == "centrist3":
        return lambda: census_transform(grey, patch=3)
    if kind == "centrist5":
        weights = np.ascontiguousarray(codebook.centres.T)
        bits = census_bits(np.unique(census_transform(grey, patch=5)), patch=5)
        return lambda: (census_transform(grey, patch=5), bits @ weights)
    weights = np.ascontiguousarray(codebook.centres.T)
    responses = texton_descriptors(image)
    kernels = [gaussian_kernels(s) for s in (*GAUSSIAN_SIGMAS, *LOG_SIGMAS, *DERIVATIVE_SIGMAS)]

    def texton():
        lab = cv2.cvtColor(image.astype(np.float32) / 255.0, cv2.COLOR_RGB2Lab)
        lightness = np.ascontiguousarray(lab[:, :, 0])
        for i, (gauss, first, second) in enumerate(kernels):
            if i < 3:
                cv2.sepFilter2D(lab, cv2.CV_32F, gauss, gauss)
            elif i < 7:
                cv2.sepFilter2D(lightness, cv2.CV_32F, second, gauss)
                cv2.sepFilter2D(lightness, cv2.CV_32F, gauss, second)
            else:
                cv2.sepFilter2D(lightness, cv2.CV_32F, first, gauss)
                cv2.sepFilter2D(lightness, cv2.CV_32F, gauss, first)
        return responses @ weights

    return texton


def learn_codebooks(rng, n_words: int, n_images: int, size: tuple[int, int]):
    images = [scene(rng, *size) for _ in range(n_images)]
    per_image = 40 * n_words // n_images + 1
    sample = {
        "sift": np.concatenate([dense_sift(im) for im in images]),
        "centrist5": np.concatenate(
            [rng.permutation(centrist5_descriptors(im))[:per_image] for im in images]),
        "texton": np.concatenate(
            [rng.permutation(texton_descriptors(im))[:per_image] for im in images]),
    }
    return {kind: learn_codebook(x, kind=kind, n_words=n_words, standardise=kind == "texton",
                                 rng=0) for kind, x in sample.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny images, few repeats (CI)")
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    rng = np.random.default_rng(0)
    if args.quick:
        sizes, repeats, n_words, n_images, n_kmeans = [(48, 64)], 3, 16, 4, 2000
    else:
        sizes, repeats, n_words, n_images, n_kmeans = [(240, 320), (480, 640)], 50, 256, 12, 100_000
    with threadpool_limits(limits=1):
        codebooks = learn_codebooks(rng, n_words, n_images, (240, 320) if not args.quick else
                                    sizes[0])
        print(f"one core (OpenCV and BLAS pinned to 1 thread), K = {n_words}, best of {repeats}")
        print("| kind | size | histogram ms/frame | frames/s | primitive ms | ratio | target |")
        print("|---|---|---|---|---|---|---|")
        for height, width in sizes:
            image = scene(rng, height, width)
            for kind in ("centrist3", "sift", "centrist5", "texton"):
                codebook = codebooks.get(kind)
                extractor = FeatureExtractor(kind, codebook=codebook, levels=1, max_side=None)
                full, limit = best_ms(lambda e=extractor, im=image: e.histogram(im),
                                      primitive(kind, image, codebook), repeats=repeats)
                target = ""
                if (height, width) == (240, 320) and kind in TARGET_FPS:
                    met = 1e3 / full >= TARGET_FPS[kind] and full / limit <= TARGET_RATIO
                    target = (f">= {TARGET_FPS[kind]:.0f} f/s, <= {TARGET_RATIO}x: "
                              f"{'met' if met else 'NOT met'}")
                print(f"| {kind} | {width}x{height} | {full:.2f} | {1e3 / full:.0f} | "
                      f"{limit:.2f} | {full / limit:.2f} | {target} |")
        descriptors = np.concatenate(
            [dense_sift(scene(rng, 240, 320)) for _ in range(-(-n_kmeans // 1131))])[:n_kmeans]
        start = time.perf_counter()
        big = learn_codebook(descriptors, kind="sift", n_words=n_words, rng=0)
        learn_s = time.perf_counter() - start
        frame = descriptors[:1131]
        weights = np.ascontiguousarray(big.centres.T)
        assign, gemm = best_ms(lambda: big.assign(frame), lambda: frame @ weights, repeats=repeats)
        print()
        print("| codebook step | ms | primitive | primitive ms | ratio |")
        print("|---|---|---|---|---|")
        print(f"| learn {len(descriptors)} x 128 -> {n_words} (MiniBatchKMeans) | "
              f"{1e3 * learn_s:.0f} | - | - | - |")
        print(f"| assign 1131 x 128 -> {n_words} | {assign:.3f} | one matrix product | "
              f"{gemm:.3f} | {assign / gemm:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
