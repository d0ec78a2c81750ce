"""A filter step that raises leaves the filter as it was: going on gives the run it would have
given had the failed sample never come."""

import numpy as np
import pytest

from pliss.changepoint import ConstantHazard, DCMModel, ExactBOCPD, GaussianModel, ParticleBOCPD


class Failing:
    """``model`` whose ``method`` raises on its ``when``-th call (counted from 1)."""

    def __init__(self, model, method: str, when: int):
        self._model, self._method, self._when, self.calls = model, method, when, 0

    def __getattr__(self, name):
        attribute = getattr(self._model, name)
        if name != self._method:
            return attribute

        def failing(*args, **kwargs):
            self.calls += 1
            if self.calls == self._when:
                raise RuntimeError("injected")
            return attribute(*args, **kwargs)

        return failing


def gaussian_series(rng, length=120):
    return np.concatenate([rng.normal(mean, 1.0, length // 3) for mean in (0.0, 4.0, -2.0)])


def dcm_series(rng, length=90, dim=24, total=200):
    parts = [rng.multinomial(total, rng.dirichlet(rng.gamma(0.5, size=dim) * 3.0), length // 3)
             for _ in range(3)]
    return np.vstack(parts)


def make_filter(kind, model):
    hazard = ConstantHazard(30.0)
    if kind == "exact":
        return ExactBOCPD(model, hazard, record_threshold=1e-4, max_run_length=50)
    return ParticleBOCPD(model, hazard, n_particles=12, record_threshold=1e-4, rng=7)


def run(detector, data, fail_at=None):
    """Every step's result; at sample ``fail_at`` one failed attempt comes first."""
    results = []
    for t, x in enumerate(data):
        if t == fail_at:
            with pytest.raises(RuntimeError, match="injected"):
                detector.update(x)
        results.append(detector.update(x))
    return results


# The methods a step calls after the first: the pure ones, or the copy-saving ones the DCM has.
STEP_METHODS = [("gaussian", m) for m in ("log_predictive", "update", "concat", "take")] + [
    ("dcm", m) for m in ("log_predictive", "concat_take", "update_in_place")]


@pytest.mark.parametrize("kind", ["exact", "particles"])
@pytest.mark.parametrize(("series", "method"), STEP_METHODS)
def test_a_failed_step_changes_nothing(kind, series, method):
    rng = np.random.default_rng(3)
    if series == "gaussian":
        data, base = gaussian_series(rng), GaussianModel()
    else:
        data = dcm_series(rng)
        base = DCMModel(alpha0=np.full(data.shape[1], 0.5), prior_strength=10.0)
    fail_at = 70  # past the particles' first resampling, inside the second segment
    plain = make_filter(kind, base)
    expected = run(plain, data)
    failing_model = Failing(base, method, when=10**9)
    failing = make_filter(kind, failing_model)
    for x in data[:fail_at]:
        failing.update(x)
    failing_model._when = failing_model.calls + 1  # its next call: inside the next step
    got = run(failing, data[fail_at:], fail_at=0)
    assert got == expected[fail_at:]
    assert failing.t == plain.t == len(data) - 1
    np.testing.assert_array_equal(failing.changepoints(), plain.changepoints())
    np.testing.assert_array_equal(failing.posterior_triplets(), plain.posterior_triplets())
    np.testing.assert_array_equal(failing.run_lengths, plain.run_lengths)
    np.testing.assert_array_equal(failing.log_probs, plain.log_probs)


def test_the_particles_resample_in_the_failed_step():
    # The particle case above only tests the random stream if the failed step drew from it.
    rng = np.random.default_rng(3)
    detector = make_filter("particles", GaussianModel())
    data = gaussian_series(rng)
    for x in data[:70]:
        detector.update(x)
    state = detector.rng.bit_generator.state
    detector.update(data[70])
    assert detector.rng.bit_generator.state != state


@pytest.mark.parametrize("kind", ["exact", "particles"])
def test_a_step_interrupted_after_its_new_hypotheses_are_assigned_changes_nothing(
        kind, monkeypatch):
    import pliss.changepoint.filter as filter_module

    rng = np.random.default_rng(3)
    data = gaussian_series(rng)
    expected = run(make_filter(kind, GaussianModel()), data)
    detector = make_filter(kind, GaussianModel())
    results = [detector.update(x) for x in data[:70]]
    real = filter_module.StepResult

    def interrupted(*args, **kwargs):  # the step's very last statement
        monkeypatch.setattr(filter_module, "StepResult", real)
        raise KeyboardInterrupt

    monkeypatch.setattr(filter_module, "StepResult", interrupted)
    with pytest.raises(KeyboardInterrupt):
        detector.update(data[70])
    results += [detector.update(x) for x in data[70:]]
    assert results == expected
