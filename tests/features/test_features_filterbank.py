import cv2
import numpy as np
import pytest

from pliss.features import filter_bank
from pliss.features.filterbank import (
    DERIVATIVE_SIGMAS,
    FILTER_NAMES,
    GAUSSIAN_SIGMAS,
    LOG_SIGMAS,
    N_FILTERS,
    gaussian_kernels,
    lab_filter_bank,
)

MARGIN = 25  # beyond the largest kernel radius (3 * 8 + 1)


def interior(responses):
    return responses[MARGIN:-MARGIN, MARGIN:-MARGIN]


def lab_from_lightness(lightness):
    lab = np.zeros((*lightness.shape, 3), np.float32)
    lab[:, :, 0] = lightness
    lab[:, :, 1] = 3.0
    lab[:, :, 2] = -2.0
    return lab


def index(name):
    return FILTER_NAMES.index(name)


def test_seventeen_filters_named():
    assert N_FILTERS == 17 == len(set(FILTER_NAMES))
    assert FILTER_NAMES[:3] == ("gauss1_L", "gauss1_a", "gauss1_b")


@pytest.mark.parametrize("sigma", sorted({*GAUSSIAN_SIGMAS, *LOG_SIGMAS, *DERIVATIVE_SIGMAS}))
def test_kernel_moments(sigma):
    gauss, first, second = (k.ravel().astype(np.float64) for k in gaussian_kernels(sigma))
    k = np.arange(len(gauss)) - len(gauss) // 2
    assert abs(gauss.sum() - 1) < 1e-6
    assert abs((k * first).sum() - 1) < 1e-5 and abs(first.sum()) < 1e-6
    assert abs(second.sum()) < 1e-6 and abs((k**2 / 2 * second).sum() - 1) < 1e-5
    assert np.allclose(gauss, gauss[::-1]) and np.allclose(first, -first[::-1])


def test_gaussians_of_constant_image_are_the_constant():
    lab = np.empty((40, 50, 3), np.float32)
    lab[:] = (61.0, -12.0, 7.5)
    responses = lab_filter_bank(lab)
    for sigma in GAUSSIAN_SIGMAS:
        for c, value in zip("Lab", (61.0, -12.0, 7.5), strict=True):
            np.testing.assert_allclose(responses[:, :, index(f"gauss{sigma:g}_{c}")], value,
                                       rtol=1e-5)  # everywhere: borders reflect a constant
    np.testing.assert_allclose(responses[:, :, 9:], 0.0, atol=1e-4)


def test_derivatives_and_log_of_a_linear_ramp():
    height, width = 80, 90
    rows, cols = np.mgrid[0:height, 0:width].astype(np.float32)
    ramp = 0.3 * cols - 0.2 * rows + 10.0
    responses = interior(lab_filter_bank(lab_from_lightness(ramp)))
    for sigma in LOG_SIGMAS:
        np.testing.assert_allclose(responses[:, :, index(f"log{sigma:g}_L")], 0.0, atol=1e-3)
    for sigma in DERIVATIVE_SIGMAS:  # scale-normalised: sigma * slope
        dx, dy = responses[:, :, index(f"dx{sigma:g}_L")], responses[:, :, index(f"dy{sigma:g}_L")]
        np.testing.assert_allclose(dx, 0.3 * sigma, rtol=1e-4)
        np.testing.assert_allclose(dy, -0.2 * sigma, rtol=1e-4)
    for sigma in GAUSSIAN_SIGMAS:  # a symmetric blur leaves a ramp unchanged
        np.testing.assert_allclose(responses[:, :, index(f"gauss{sigma:g}_L")], ramp[
            MARGIN:-MARGIN, MARGIN:-MARGIN], atol=1e-3)
        np.testing.assert_allclose(responses[:, :, index(f"gauss{sigma:g}_a")], 3.0, rtol=1e-5)


def test_log_of_a_paraboloid_is_four_sigma_squared():
    rows, cols = np.mgrid[0:80, 0:80].astype(np.float64)
    paraboloid = 0.01 * ((rows - 40) ** 2 + (cols - 37) ** 2)  # Laplacian 0.04 everywhere
    responses = interior(lab_filter_bank(lab_from_lightness(paraboloid.astype(np.float32))))
    for sigma in LOG_SIGMAS:
        np.testing.assert_allclose(responses[:, :, index(f"log{sigma:g}_L")], 0.04 * sigma**2,
                                   rtol=2e-3)


def test_log_of_an_impulse_has_the_gaussian_sign_pattern():
    lightness = np.zeros((61, 61), np.float32)
    lightness[30, 30] = 100.0
    responses = lab_filter_bank(lab_from_lightness(lightness))
    for sigma in LOG_SIGMAS:
        log = responses[:, :, index(f"log{sigma:g}_L")]
        assert log[30, 30] < 0 and log.argmin() == 30 * 61 + 30  # a bright blob: negative LoG
        assert abs(log.sum()) < 1e-2  # zero-sum kernel
    blur = responses[:, :, index("gauss2_L")]
    assert abs(blur.sum() - 100.0) < 1e-3


def test_filter_bank_of_rgb_uses_lab_and_grey_has_no_colour():
    rgb = np.zeros((30, 30, 3), np.uint8)
    rgb[:, :15] = (200, 30, 30)
    responses = filter_bank(rgb)
    lab = cv2.cvtColor(rgb.astype(np.float32) / 255, cv2.COLOR_RGB2Lab)
    np.testing.assert_allclose(responses[5, 3, :3], lab[5, 3], rtol=1e-3)  # flat region
    grey = filter_bank(rgb.mean(axis=2).astype(np.uint8))
    np.testing.assert_allclose(grey[:, :, [1, 2, 4, 5, 7, 8]], 0.0, atol=0.05)  # OpenCV Lab
    assert responses.shape == (30, 30, 17) and responses.dtype == np.float32
