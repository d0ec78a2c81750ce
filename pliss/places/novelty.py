"""The likelihood-ratio novelty test (eq. 8 of the PLISS paper) and its calibration.

For the current segment ``y^c`` and a place model ``alpha_l`` the statistic is::

    -2 ln R = 2 [ log p(y^c | alpha_hat) - log p(y^c | alpha_l) ]

with ``alpha_hat`` the segment's own (online, regularised) DCM parameter, by default the one
the change-point filter already keeps (:class:`pliss.changepoint.DCMModel`; one of the test's
own with :mod:`pliss.places.segment_test`), and both
log-likelihoods summed over the segment's histograms from its sufficient statistics.

Calibration
-----------
The paper compares the statistic with a chi-square of ``k - 1`` degrees of freedom (``k`` the
number of words). At the dimensions PLISS uses (1,024 words and more, a few hundred features a
frame) that approximation does not hold: most bins are empty or hold one count, ``alpha_hat``
is a regularised online estimate rather than the maximum-likelihood one, and the segment is
short. Measured on segments drawn from the tested model itself, the chi-square threshold
rejects almost never on short segments and several times too often on long ones.

PLISS therefore calibrates the threshold by a parametric bootstrap: it draws ``replicates``
segments from each place model, runs the same online estimator over them
(:mod:`pliss.places.bootstrap`), and takes the ``1 - significance`` quantile of the statistic
at each segment length in ``lengths``. A place model is itself estimated from
``training_frames`` histograms, and a likelihood-ratio test against a point estimate gains
power against that estimate's own error as the segment grows; so each bootstrap segment is
tested against a model re-fitted to a fresh training set of that
size (``refits`` of them, shared among the replicates). Between lengths the threshold is
interpolated linearly. Segments are tested only while their length lies within the calibrated
range (``lengths[-1]`` frames): novelty is decided early in a segment, as a robot decides on
entering a room. On fresh draws from the model calibrated the false-rejection rate then
matches the significance (tested). The model is itself an estimate, and the bootstrap is
centred on it: on segments of the room it was fitted to, the rate runs above the level, the
more so the fewer its training frames and the longer the segment (measured on 64 words and
100 training frames: 1.2, 2.0, 2.6 and 3.4 % at 1 %, segments of 1, 6, 12 and 32 frames;
5.7-7.6 % at 5 % with 400 training frames). A double bootstrap would correct it; not built.

Frames of one segment share a view
----------------------------------
A place model spreads over every view of its room, but the frames of one segment show one
view: consecutive frames are more alike than two frames drawn from the model. A segment's
own estimate fits them correspondingly better than the room's model does, and a null whose
frames are independent draws from the model rejects real visits of known rooms more often
than ``significance`` (dense SIFT most, ``benchmarks/RESULTS.md``). With a
``view_concentration`` ``c`` (the DCM precision of a few consecutive frames of one place: the
models' ``view_ratio``, :func:`pliss.places.views.estimate_view_ratio`, carried over to the
place's precision by :func:`pliss.places.views.view_concentration`), each bootstrap segment
first draws its view, ``theta ~ Dir(s_v m)``, and then its frames from ``DCM(c theta)``; ``m`` and
``s`` are the model's mean and precision, and the view precision ``s_v`` splits the model's
spread between views and frames so that one frame varies as much as under the model,
``s / (s + 1) = s_v / (s_v + 1) * c / (c + 1)`` (the proportions' variance factors into a
view's and a frame's around it). When ``c <= s``, a segment's frames vary as much as the
room's, every view is the mean view and the frames are independent draws again. A model
trained on a few visits has seen only a few views, and its error is that of a few views rather
than of as many independent frames: each re-fitted model's training set draws its frames
from ``train_visits`` views too (:attr:`pliss.places.PlaceModels.train_visits`). Such
thresholds are higher: fewer false new places, and fewer true ones, so the labeler uses them
only when asked (``PlaceLabeler(shared_views=True)``, ``--shared-views``).

The level of held-out training visits
-------------------------------------
Either null is a model of real visits. With ``calibrate_places(..., heldout=...)`` the
thresholds are set instead at the level the labeler's decision has on the training data's own
visits, each held out from the models in turn (:mod:`pliss.places.heldout`): the bootstrap
gives each label's shape, the held-out visits the level (``PlaceLabeler(heldout_null=True)``,
``--heldout-null``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from pliss.changepoint import DCMModel
from pliss.errors import PlissInputError
from pliss.places import heldout as held_out
from pliss.places import views as place_views
from pliss.places.bootstrap import DEFAULT_LENGTHS, null_statistics
from pliss.places.models import DEFAULT_PRIOR_STRENGTH, PlaceModels
from pliss.places.views import DEFAULT_VIEW_WINDOW
from pliss.validation import SeedLike, as_generator, check_positive, check_probability


def statistic(model: DCMModel, state: dict, index: int, alphas: np.ndarray) -> np.ndarray:
    """``-2 ln R`` of hypothesis ``index``'s segment against each row of ``alphas``; ``(L,)``."""
    own = model.segment_log_likelihood(state, index, state["alpha"][index][None, :])[0]
    return 2.0 * (own - model.segment_log_likelihood(state, index, alphas))


@dataclass(frozen=True)
class Calibration:
    """Calibrated thresholds of one place model.

    Attributes
    ----------
    lengths : (M,) int
        Segment lengths in frames.
    thresholds : (M,) float
        Reject when the statistic exceeds ``thresholds`` at the segment's length.
    significance : float
    chi_square_threshold : float
        The paper's uncorrected threshold, for reference.
    """

    lengths: np.ndarray
    thresholds: np.ndarray
    significance: float
    chi_square_threshold: float

    def __post_init__(self):  # its own arrays: a model's stored rows may change later
        object.__setattr__(self, "lengths", np.array(self.lengths))
        object.__setattr__(self, "thresholds", np.array(self.thresholds, dtype=float))

    @property
    def max_length(self) -> int:
        """Longest calibrated segment: longer segments are not tested."""
        return int(self.lengths[-1])

    def threshold(self, length: int) -> float:
        return float(np.interp(length, self.lengths, self.thresholds))


def thresholds_from(draws: np.ndarray, significance: float, level_quantiles=None) -> np.ndarray:
    """``(M,)`` thresholds from the bootstrap ``draws`` ``(R, M)``: their ``1 - significance``
    quantile, raised to ``mean + q * sd`` where the held-out quantile ``q`` is known
    (:mod:`pliss.places.heldout`)."""
    thresholds = np.quantile(draws, 1.0 - significance, axis=0)
    if level_quantiles is None:
        return thresholds
    empirical = draws.mean(axis=0) + np.asarray(level_quantiles) * draws.std(axis=0)
    return np.where(np.isnan(empirical), thresholds, np.maximum(thresholds, empirical))


def calibrate(
    alpha: np.ndarray,
    model: DCMModel,
    *,
    total: int,
    significance: float = 0.01,
    lengths=DEFAULT_LENGTHS,
    replicates: int = 500,
    training_frames: int | None = None,
    view_concentration: float | None = None,
    training_visits: int | None = None,
    refit_prior: tuple[np.ndarray, float] | None = None,
    level_quantiles: np.ndarray | None = None,
    refit_budget: int | None = None,
    rng: SeedLike = None,
) -> Calibration:
    """Bootstrap thresholds of the novelty test for place model ``alpha`` (module docstring);
    with ``level_quantiles`` (:func:`pliss.places.heldout.level_quantiles`), set at the
    empirical level of held-out training visits; with ``refit_budget``, a large place's re-fits
    are fewer, as many as fit in that many training frames in all
    (:func:`pliss.places.bootstrap.refit_plan`)."""
    check_probability(significance, "significance")
    replicates = int(check_positive(replicates, "replicates", integer=True))
    draws = null_statistics(
        alpha,
        model,
        total=total,
        lengths=lengths,
        replicates=replicates,
        training_frames=training_frames,
        view_concentration=view_concentration,
        training_visits=training_visits,
        refit_prior=refit_prior,
        refit_budget=refit_budget,
        rng=rng,
    )
    return Calibration(
        lengths=np.array(sorted(int(m) for m in lengths)),
        thresholds=thresholds_from(draws, significance, level_quantiles),
        significance=float(significance),
        # The paper's k - 1 degrees of freedom (a DCM's alpha has k free components, so
        # Wilks would give k); a reference only, the bootstrap's thresholds decide.
        chi_square_threshold=float(chi2.ppf(1.0 - significance, alpha.shape[0] - 1)),
    )


def calibrate_places(
    places: PlaceModels,
    model: DCMModel | None = None,
    *,
    significance: float = 0.01,
    lengths=DEFAULT_LENGTHS,
    replicates: int = 500,
    shared_views: bool = False,
    heldout=None,
    rng: SeedLike = None,
    progress=None,
) -> PlaceModels:
    """Calibrate every label of ``places`` (a :class:`pliss.places.PlaceModels`) and return a
    copy that stores the thresholds; ``progress``, if given, is called with 1 after each label
    and after the prior (``n_labels + 1`` calls).

    ``model`` is the segment estimator the labeler will run (its ``prior_strength`` is stored
    with the thresholds); by default the labeler's default one,
    ``DCMModel(alpha0=places.alpha0, prior_strength=DEFAULT_PRIOR_STRENGTH)``. With
    ``shared_views``, a segment's frames share a view of each label's view concentration
    (``places.view_concentrations()``, module docstring), and so do the frames of each
    re-fitted model's training set, in ``places.train_visits`` views; by default, and when
    the models' ``view_ratio`` is unknown, they are independent. With ``heldout``, the
    ``(histograms, labels, groups)`` the models were fitted to, the thresholds are set at the
    level of held-out training visits (:mod:`pliss.places.heldout`), and the models keep its
    quantiles for the places a run discovers.
    """
    rng = as_generator(rng)
    check_probability(significance, "significance")
    check_positive(replicates, "replicates", integer=True)
    if model is None:
        model = DCMModel(alpha0=places.alpha0, prior_strength=DEFAULT_PRIOR_STRENGTH)
    total = int(places.frame_total) or 1
    views = places.view_concentrations() if shared_views else None
    draws = []
    for label in range(places.n_labels):
        frames = None if places.train_counts is None else int(places.train_counts[label])
        visits = None if places.train_visits is None else int(places.train_visits[label])
        draws.append(
            null_statistics(
                places.alphas[label],
                model,
                total=total,
                lengths=lengths,
                replicates=replicates,
                training_frames=frames,
                view_concentration=None if views is None else float(views[label]),
                training_visits=visits,
                rng=rng,
            )
        )
        if progress is not None:
            progress(1)
    quantiles = None
    if heldout is not None:
        histograms, labels, groups = heldout
        quantiles = held_out.level_quantiles(
            draws,
            held_out.heldout_statistics(histograms, labels, groups, places, model,
                                        lengths=lengths),
            significance,
        )
    rows = [thresholds_from(d, significance, quantiles) for d in draws]
    # The prior's null last, so the labels' thresholds do not depend on it; as the labeler
    # would calibrate it: independent frames or views of alpha0's own concentration.
    prior_views = (None if views is None
                   else float(place_views.view_concentration(places.alpha0.sum(),
                                                             places.view_ratio)))
    prior = calibrate(places.alpha0, model, total=total, significance=significance,
                      lengths=lengths, replicates=replicates, view_concentration=prior_views,
                      level_quantiles=quantiles, rng=rng)
    if progress is not None:
        progress(1)
    return places.with_thresholds(np.array(rows), sorted(int(m) for m in lengths), significance,
                                  model.prior_strength,
                                  None if views is None else places.view_ratio, quantiles,
                                  prior.thresholds)


def stored_calibrations(places, model: DCMModel, significance: float, view_ratio, heldout: bool,
                        frame_total: int | None):
    """The calibrations trained ``places`` store, for a labeler testing at ``significance``
    with the segment estimator ``model`` and the null ``view_ratio`` / ``heldout``, on frames
    of ``frame_total`` counts (None: not known yet).

    Returns
    -------
    labels : list of (Calibration or None)
        One per label; all None when the stored thresholds hold for another test (the
        statistic's null distribution depends on the estimator and on the counts per frame:
        thresholds calibrated for another would make the test far too lax or too strict) or
        were calibrated at lengths other than exactly those the labeler tests
        (``DEFAULT_LENGTHS``; past the last one stored, the threshold would be held at it).
    prior : Calibration or None
        The prior's, for discovering places; None when absent, when the labels' do not hold,
        or when ``model`` starts segments from another ``alpha0``.
    """
    if (frame_total != (int(places.frame_total) or 1)  # as calibrate_places drew them
            or not np.array_equal(places.threshold_lengths, sorted(DEFAULT_LENGTHS))
            or not places.thresholds_hold_for(significance, model.prior_strength, view_ratio,
                                              heldout)):
        return [None] * places.n_labels, None  # calibrated lazily, once the frame total is known
    labels = [Calibration(places.threshold_lengths, row, places.significance, np.nan)
              for row in places.thresholds]
    if places.prior_thresholds is None or not np.array_equal(places.alpha0, model.alpha0):
        return labels, None
    return labels, Calibration(places.threshold_lengths, places.prior_thresholds,
                               places.significance, np.nan)


def null_settings(places, shared_views: bool, heldout_null: bool, stream_view_ratio=None,
                  test_model: DCMModel | None = None):
    """The labeler's null from trained ``places`` (a :class:`pliss.places.PlaceModels` or
    None): ``(view_ratio, level_quantiles)``, each None when not asked for; an unsupervised
    run's view ratio is the stream's, ``stream_view_ratio``, when given. ``test_model`` is
    the estimator the novelty test scores (the held-out level holds for the one it was
    measured with).

    Raises
    ------
    PlissInputError
        When the models cannot give what is asked: no view ratio, no held-out quantiles, or
        quantiles measured against the other null, at other lengths or for another estimator.
    """
    view_ratio = _view_ratio(places) if shared_views else None
    if stream_view_ratio is not None:
        if places is not None:
            raise PlissInputError("view_ratio: trained places carry their own view ratio (use "
                                  "shared_views); a stream's is for unsupervised runs")
        view_ratio = float(check_positive(stream_view_ratio, "view_ratio"))
    return view_ratio, _level_quantiles(places, view_ratio, test_model) if heldout_null else None


def _view_ratio(places) -> float:
    if places is None or places.view_ratio is None:
        raise PlissInputError(
            "shared_views (--shared-views): needs trained place models with a view_ratio (none "
            + ("for an unsupervised run, whose null takes its stream's view_ratio)"
               if places is None else
               "in these models: trained before it was recorded, or no label had "
               f"{DEFAULT_VIEW_WINDOW} consecutive training frames; train again)"))
    return places.view_ratio


def _level_quantiles(places, view_ratio, test_model: DCMModel | None) -> np.ndarray:
    if places is None or places.heldout_quantiles is None:
        raise PlissInputError(
            "heldout_null (--heldout-null): needs trained place models calibrated on held-out "
            "training visits ("
            + ("none for an unsupervised run)" if places is None else
               "these were not; train them with --heldout-null)"))
    if (places.threshold_view_ratio is None) != (view_ratio is None):
        # The quantiles are in units of the null they were measured against.
        raise PlissInputError(
            "heldout_null: the models' held-out level was measured against the null of "
            + ("shared views" if places.threshold_view_ratio is not None else
               "independent frames") + "; calibrate them again for this one")
    if tuple(places.threshold_lengths) != DEFAULT_LENGTHS:
        raise PlissInputError(
            f"heldout_null: the models' threshold lengths {places.threshold_lengths.tolist()} "
            f"are not the labeler's {list(DEFAULT_LENGTHS)}; calibrate them again")
    measured = places.threshold_prior_strength or DEFAULT_PRIOR_STRENGTH
    if test_model is not None and not np.isclose(test_model.prior_strength, measured):
        raise PlissInputError(
            "test_prior_strength: the models' held-out level was measured for a test estimate "
            f"of {measured:g} frames' prior, got {test_model.prior_strength:g}; give that value "
            "or calibrate them again")
    return places.heldout_quantiles.copy()
