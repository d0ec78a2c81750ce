"""PLISS online (Algorithm 1 of the paper): change points, place labels, new places.

Per frame:

1. the frame's likelihood under every place model is computed once;
2. the run-length filter (particles or exact) absorbs the frame; each hypothesis's DCM
   parameter takes one online fixed-point step and its label distribution is multiplied by the
   frame's likelihoods (:mod:`pliss.places.observation`);
3. the MAP hypothesis's segment is tested against every place model (eq. 8, calibrated
   thresholds, :mod:`pliss.places.novelty`); when all reject, a new label is created with the
   segment's own DCM parameter and the label prior ``p(x | new label)``;
4. a place found this way keeps learning from its segment until the segment ends; then its
   model is fitted to the segment and its novelty thresholds are calibrated, so a revisit is
   recognised; with ``learn_revisits`` each later segment labeled as the place is added to
   its frames and the model fitted again (:mod:`pliss.places.learning`).

Decisions where the paper is silent (documented in ``docs/architecture.md``): the novelty test
runs on the MAP hypothesis only (once per frame, not once per particle) and needs a segment of
``min_segment`` frames, rejected at two test lengths in a row; the segment's most recent
``min_segment`` frames, as a segment of their own, must be rejected too, since the filter
notices a change a few frames late and a segment that has run past a door into a known place
is a mixture no single place model explains. When no label exists at all (unsupervised start)
the first frame opens one. When a label is created, hypotheses whose segment lies inside the
novel segment take the new-label prior; older, longer hypotheses give it the probability of
their least likely label.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from pliss.changepoint import ConstantHazard, DCMModel, ExactBOCPD, ParticleBOCPD
from pliss.changepoint.polya import PolyaStatistics
from pliss.errors import PlissInputError
from pliss.places.bootstrap import REFIT_BUDGET, check_replicates
from pliss.places.frames import DEFAULT_MAX_TOTAL, NEW_PLACE_PREFIX, thin_histograms
from pliss.places.learning import (
    FOUND_PLACE_PRIOR_FRAMES,
    PlaceNull,
    SegmentTrail,
    compact_segments,
    fit_place,
)
from pliss.places.mixture import ViewMixture
from pliss.places.models import PlaceModels
from pliss.places.novelty import (
    DEFAULT_LENGTHS,
    Calibration,
    calibrate,
    null_settings,
    stored_calibrations,
)
from pliss.places.observation import PlaceObservationModel, with_new_label, without_label
from pliss.places.results import FrameResult
from pliss.places.segment_test import SegmentTest, segment_strengths
from pliss.places.views import view_concentration
from pliss.validation import SeedLike, as_generator, check_positive, check_probability

DEFAULT_MIN_SEGMENT = 6
"""Frames a segment needs before the novelty test, and the recent frames it also tests."""

DEFAULT_CALIBRATION_REPLICATES = 200
"""Bootstrap draws calibrating a place a run discovers (or the prior, when its models store
no thresholds for it), inside the run; 200 to 500 label the rendered homes equally well. At
1,024 words a calibration stalls the labeler 2-4 s, a little more as a place learns its
revisits (fewer re-fits of more frames, ``REFIT_BUDGET``; ``benchmarks/calibration.py``)."""


class PlaceLabeler:
    """Online place labeling of a histogram stream.

    Parameters
    ----------
    places : PlaceModels, optional
        Trained models (supervised; with views, :mod:`pliss.places.mixture`, a frame is
        scored by them). Without them PLISS runs unsupervised and ``alpha0`` is required.
    alpha0 : (D,) float, optional
        Prior DCM parameter of a new segment; defaults to ``places.alpha0``.
    expected_length : float
        ``lambda`` of the constant hazard, in frames.
    n_particles : int or None
        Particles of the run-length filter; ``None`` runs the exact filter.
    significance : float
        Level of the novelty test.
    new_label_prior : float
        ``p(x = new | new label)``; the other labels share the rest equally. Default 0.75,
        the paper's experiments' (Sec. VII); its method section gives 0.5.
    min_segment : int
        Frames a segment needs before it is tested for novelty; a new place also needs the
        segment's last ``min_segment`` frames rejected as a segment of their own.
    keep_new_places : bool
        Keep discovered places for later revisits (default), or forget them as segments end.
    learn_revisits : bool, optional
        A kept discovered place learns from every later segment labeled as it (of at least
        ``min_segment`` frames): its model is fitted again to all its frames, and calibrated
        again when they have grown by half since its last calibration. Trained places keep
        their models. By default on unsupervised (measured, ``benchmarks/RESULTS.md``).
    frame_total : int, optional
        Counts per histogram used by calibration; defaults to the models' or the first frame's.
    calibration_replicates : int
        Bootstrap draws per calibration (``DEFAULT_CALIBRATION_REPLICATES``).
    prior_strength : float, optional
        Frames' worth of ``alpha0`` regularising each segment's online ``alpha``
        (:class:`pliss.changepoint.DCMModel`): small values take the next view of a room for a
        new segment, large ones miss short visits. 50 with trained places, 100 without
        (``segment_strengths``). Stored thresholds are used only if calibrated for the test's
        value (below) and ``significance``; else each label is calibrated when first tested.
    test_prior_strength : float, optional
        Frames' worth of ``alpha0`` in the segment estimate the novelty test scores
        (:mod:`pliss.places.segment_test`): by default ``prior_strength``, unsupervised 20.
    new_place_prior_strength : float, optional
        Frames' worth of ``alpha0`` that regularise a discovered place's model (fitted when its
        segment ends): 1 with trained places, ``FOUND_PLACE_PRIOR_FRAMES`` (10) without.
    shared_views : bool
        Calibrate the novelty test on bootstrap segments whose frames share a view, with the
        trained models' ``view_ratio`` (:mod:`pliss.places.novelty`): fewer false new places
        in known rooms, and fewer true ones. By default the frames are independent.
    view_ratio : float, optional
        Unsupervised: how much more alike consecutive frames are than frames at large
        (:func:`pliss.places.prior.stream_view_ratio`); the nulls then have segments sharing
        a view and re-fit places as they were fitted. Refused with trained places.
    heldout_null : bool
        Use the novelty test at the level measured on held-out training visits
        (:mod:`pliss.places.heldout`): the trained models' ``heldout_quantiles`` set every
        label's thresholds, the places discovered on the way too. Needs models calibrated
        with it (``calibrate_places(..., heldout=...)``, ``pliss train --heldout-null``).
    model_choice : bool
        Predict each segment's frames by the mixture of the places' models and the segment's
        own DCM, weighted by their posterior given the segment
        (:class:`pliss.places.observation.PlaceObservationModel`): another wall of a known
        room is no new segment, and entering another known room is noticed sooner.
    likelihood_power : float
        With ``model_choice``, the power in (0, 1] on the frames' likelihoods in the mixture
        (the places weigh by the label distribution raised to it; the distribution reported
        stays eq. 7's): consecutive frames share a view, so one is far less evidence than an
        independent draw. 0.05 is measured in ``benchmarks/RESULTS.md``; 1 by default.
    max_total : int, None or "models"
        Thin each histogram to at most this many counts (None: never; "models", the default:
        the models', 2,000 without them; :func:`pliss.places.frames.thin_histograms`).
    rng : int or numpy.random.Generator
        Seeds the thinning, the particles and the calibrations.

    Notes
    -----
    A labeler pickles (``pickle``, ``copy.deepcopy``) between frames and resumes from the
    copy exactly as it would have gone on (same pliss and NumPy versions): a checkpoint of a
    long run. It copies the models' arrays it is given, so changing them later changes
    nothing here. ``pliss run --resume`` replays a RUN's frames instead.
    """

    def __init__(
        self,
        *,
        places: PlaceModels | None = None,
        alpha0=None,
        expected_length: float = 250.0,
        n_particles: int | None = 100,
        significance: float = 0.01,
        new_label_prior: float = 0.75,
        min_segment: int = DEFAULT_MIN_SEGMENT,
        keep_new_places: bool = True,
        learn_revisits: bool | None = None,
        frame_total: int | None = None,
        calibration_replicates: int = DEFAULT_CALIBRATION_REPLICATES,
        prior_strength: float | None = None,
        test_prior_strength: float | None = None,
        new_place_prior_strength: float | None = None,
        shared_views: bool = False,
        view_ratio: float | None = None,
        heldout_null: bool = False,
        model_choice: bool = False,
        likelihood_power: float = 1.0,
        max_total: int | str | None = "models",
        rng: SeedLike = None,
    ):
        if places is None and alpha0 is None:
            raise PlissInputError("alpha0: unsupervised PLISS needs a prior (or trained places)")
        # Copies: the caller's arrays (a notebook's models) may change under a running labeler.
        alpha0 = np.array(places.alpha0 if alpha0 is None else alpha0, dtype=float)
        if max_total == "models":
            max_total = DEFAULT_MAX_TOTAL if places is None else places.max_total
        self.max_total = max_total  # of the frames, as the models' were thinned
        self.significance = check_probability(significance, "significance")
        self.new_label_prior = check_probability(new_label_prior, "new_label_prior")
        self.min_segment = int(check_positive(min_segment, "min_segment", integer=True))
        self.keep_new_places = keep_new_places
        self.learn_revisits = places is None if learn_revisits is None else bool(learn_revisits)
        if new_place_prior_strength is None:
            new_place_prior_strength = FOUND_PLACE_PRIOR_FRAMES if places is None else 1.0
        self.new_place_prior_strength = float(check_positive(new_place_prior_strength,
                                                             "new_place_prior_strength"))
        self.rng = as_generator(rng)
        self._thinning = np.random.default_rng(self.rng.integers(2**63))
        strength, test_strength = segment_strengths(places is None, prior_strength,
                                                    test_prior_strength)
        self.segments = DCMModel(alpha0=alpha0, prior_strength=strength)
        self.test = SegmentTest(self.segments, test_strength)
        self.calibration_replicates = check_replicates(  # now, not at the first place found
            calibration_replicates, self.segments.dim, max_total, name="calibration_replicates",
            total_name="max_total")
        label_alphas = np.zeros((0, alpha0.shape[0])) if places is None else places.alphas.copy()
        if places is not None and places.dim != alpha0.shape[0]:
            raise PlissInputError(f"alpha0: expected {places.dim} values, got {alpha0.shape[0]}")
        self.model = PlaceObservationModel(self.segments, label_alphas, views=ViewMixture.of(
            places), model_choice=model_choice, likelihood_power=likelihood_power)
        self.label_names: list[str] = [] if places is None else list(places.names)
        hazard = ConstantHazard(expected_length)
        self.filter = (ExactBOCPD(self.model, hazard) if n_particles is None else
                       ParticleBOCPD(self.model, hazard, n_particles=n_particles, rng=self.rng))
        # The models' counts per frame hold only for frames thinned as theirs were.
        self.frame_total = (int(check_positive(frame_total, "frame_total", integer=True))
                            if frame_total is not None else None) or (
            int(places.frame_total) if places is not None and places.frame_total
            and max_total == places.max_total else None)
        # Every label's null takes the models' view ratio and held-out quantiles when asked.
        self.view_ratio, self.level_quantiles = null_settings(places, shared_views, heldout_null,
                                                             view_ratio, self.test.model)
        self._unsupervised = places is None  # the places it finds are all the run's places
        self._nulls: list[PlaceNull] = []
        self._default: Calibration | None = None  # the prior's, for discovering places
        if places is not None:
            frames, visits = places.train_counts, places.train_visits
            stored, self._default = stored_calibrations(
                places, self.test.model, self.significance, self.view_ratio,
                self.level_quantiles is not None, self.frame_total)
            self._nulls = [
                PlaceNull(calibration,
                          None if frames is None else int(frames[label]),
                          None if visits is None else int(visits[label]))
                for label, calibration in enumerate(stored)
            ]
        self._last_rejection: tuple[int, int] | None = None
        self._discovering: tuple[int, int] | None = None  # (label index, segment start)
        self._discovery = SegmentTrail()  # the discovered place's segment
        self._segment = SegmentTrail()  # the MAP segment, for revisits (label names)
        self._learnt_until = -1  # the last frame a place learnt from
        self._recent: deque = deque(maxlen=self.min_segment)  # the last thinned frames
        self._nonempty_frames: deque = deque(maxlen=max(DEFAULT_LENGTHS) + 1)  # their times
        self._previous_label, self._n_new = -1, 0
        self._forgotten: list[str] = []  # labels dropped while absorbing the current frame

    def __repr__(self) -> str:
        kind = "unsupervised" if self._unsupervised else "supervised"
        return (f"PlaceLabeler({kind}, labels={tuple(self.label_names)}, "
                f"frames={self.filter.t + 1}, filter={type(self.filter).__name__})")

    # -- public ------------------------------------------------------------------------------
    def update(self, histogram) -> FrameResult:
        """Absorb one histogram ``(D,)``, return its labeling. A refused frame changes nothing; a
        later failure may leave it half absorbed (replay, as ``pliss run --resume`` does)."""
        x = thin_histograms(self.model.check_sample(histogram), self.max_total, self._thinning)
        self._forgotten = []
        if self.frame_total is None and x.sum() > 0:  # calibration draws frames this large
            self.frame_total = int(x.sum())
        if self.segments.compaction_due():
            compact_segments(self.segments, self.filter, [self._segment, self._discovery])
        self.model.set_frame(x)
        step = self.filter.update(x)
        t = step.t
        if x.any():  # an empty frame says nothing about the place: the test skips it
            self.test.append(x)
            self._recent.append(x)
            self._nonempty_frames.append(t)
        best = self.filter.map_index
        start = t - int(self.filter.run_lengths[best])
        # The MAP segment's statistics at this frame, once for the trails that follow it.
        row = (self.segments.take(self.filter.states, [best])
               if self.learn_revisits or self._discovering is not None else None)
        if self.learn_revisits:
            self._follow_segment(row, start)
        self._follow_discovery(best, start, row)
        created = False
        length = sum(frame >= start for frame in self._nonempty_frames)  # the segment's own
        if self.model.n_labels == 0:
            created = True
        elif x.any() and self._is_test_length(length) and self._all_rejected(best, length):
            # (An empty frame leaves the length, so its test would repeat the last one.)
            # Two rejections in a row of the same segment (at consecutive test lengths) make a
            # new place: a single test at 1% per length would fire on every few known visits.
            created = self._last_rejection == (start, self._previous_test_length(length))
            self._last_rejection = (start, length)
            created = created and self._recent_frames_rejected(length)
        if created and (self._discovering is None or self._discovering[1] != start):
            self._create_label(best, start, t)
        else:
            created = False
        labels = self.filter.states["labels"]
        distribution = np.exp(labels[best])
        weights = np.exp(self.filter.log_probs)
        marginal = weights @ np.exp(labels)
        k = int(np.argmax(distribution))
        self._previous_label = k
        return FrameResult(frame=t, label=self.label_names[k], p_label=float(distribution[k]),
                           label_names=tuple(self.label_names), distribution=distribution,
                           marginal=marginal, cp_probability=step.cp_probability,
                           map_run_length=step.map_run_length, new_place=created,
                           forgotten=tuple(self._forgotten))

    def changepoints(self) -> np.ndarray:
        """MAP segmentation of the frames so far."""
        return self.filter.changepoints()

    @property
    def _calibrations(self) -> list[Calibration | None]:
        """Each label's calibration, None until calibrated."""
        return [null.calibration for null in self._nulls]

    # -- novelty -----------------------------------------------------------------------------
    def _calibration(self, label: int) -> Calibration:
        if self.frame_total is None:  # only empty frames so far: nothing can be rejected
            return Calibration(np.array(DEFAULT_LENGTHS), np.full(len(DEFAULT_LENGTHS), np.inf),
                               self.significance, np.inf)
        null = self._nulls[label]
        if null.calibration is None:
            null.calibration = self._calibrate(self.model.label_alphas[label], null)
            null.calibrated_frames = null.training_frames
        return null.calibration

    def _default_calibration(self) -> Calibration:
        if self.frame_total is None:
            return self._calibration(-1)
        self._default = self._default or self._calibrate(self.segments.alpha0, PlaceNull())
        return self._default

    def _calibrate(self, alpha: np.ndarray, null: PlaceNull) -> Calibration:
        """Bootstrap thresholds of place ``alpha`` under this labeler's null, its re-fitted
        models trained as ``null`` says (none for the prior)."""
        return calibrate(
            alpha, self.test.model, total=self.frame_total, significance=self.significance,
            replicates=self.calibration_replicates, training_frames=null.training_frames,
            training_visits=null.training_visits,
            refit_prior=(None if null.prior_strength is None
                         else (self.segments.alpha0, null.prior_strength)),
            view_concentration=(None if self.view_ratio is None
                                else float(view_concentration(alpha.sum(), self.view_ratio))),
            level_quantiles=self.level_quantiles, refit_budget=REFIT_BUDGET, rng=self.rng)

    def _is_test_length(self, length: int) -> bool:
        """Segments are tested at the calibrated lengths from ``min_segment`` on: a handful of
        tests per segment, so false alarms do not add up over its frames."""
        return length >= self.min_segment and length in DEFAULT_LENGTHS

    def _previous_test_length(self, length: int) -> int:
        earlier = [m for m in DEFAULT_LENGTHS if self.min_segment <= m < length]
        return max(earlier) if earlier else -1

    def _all_rejected(self, index: int, length: int) -> bool:
        stats = self.test.of_segment(self.filter.states, index, length, self.model.label_alphas)
        return self._rejected_by_all(stats, length)

    def _recent_frames_rejected(self, length: int) -> bool:
        """The last ``min_segment`` frames, run through the test's estimator on their own,
        are rejected by every place too (a segment of ``length`` frames that holds them)."""
        if length <= len(self._recent):  # they are the whole segment, tested already
            return True
        stats = self.test.of_frames(self._recent, self.model.label_alphas)
        return self._rejected_by_all(stats, len(self._recent))

    def _rejected_by_all(self, stats: np.ndarray, length: int) -> bool:
        for label, value in enumerate(stats):
            discovering = self._discovering is not None and self._discovering[0] == label
            calibration = self._default_calibration() if discovering else self._calibration(label)
            if value <= calibration.threshold(length):
                return False
        return True

    # -- discovered places ---------------------------------------------------------------------
    def _create_label(self, index: int, start: int, t: int) -> None:
        states = self.filter.states
        self._n_new += 1
        self.label_names.append(f"{NEW_PLACE_PREFIX}{self._n_new}")
        self.model.add_label(states["alpha"][index].copy())
        self._nulls.append(PlaceNull())
        inside = t - self.filter.run_lengths >= start
        states["labels"] = with_new_label(states["labels"], inside, self.new_label_prior)
        self.filter.refresh_prior()
        self._discovering = (len(self.label_names) - 1, start)
        self._discovery.restart(start, t, self.segments.take(states, [index]),
                                len(self.label_names) - 1)

    def _follow_discovery(self, index: int, start: int, row: dict | None) -> None:
        """Keep learning a discovered place while its segment lasts; fit it to the segment after."""
        if self._discovering is None:
            return
        label, discovery_start = self._discovering
        if start == discovery_start:
            self.model.set_label_alpha(label, self.filter.states["alpha"][index])
            self._discovery.append(self.filter.t, row, self._previous_label)
            return
        self._discovering = None
        end_row, final_label = self._discovery.at_end(start - 1)
        # A place whose own segment ended up labeled as another (known) place was a false
        # alarm of the test: forget it, or it would take that place over on later visits.
        if not self.keep_new_places or final_label != label:
            self._forget(label)
            return
        # The segment is over: its place model becomes the fit to the whole segment (the
        # online estimate lags), and is calibrated on that model when next needed.
        self._learn(label, self.segments.statistics(end_row, 0), PlaceNull(training_visits=0))
        self._learnt_until = max(self._learnt_until, start - 1)

    def _follow_segment(self, row: dict, start: int) -> None:
        """Follow the MAP segment; at its end the found place it was labeled as learns from it."""
        trail = self._segment
        previous = self.label_names[self._previous_label] if self._previous_label >= 0 else None
        if start == trail.start:
            trail.append(self.filter.t, row, previous)
            return
        if trail.start is not None and start > trail.start:
            self._learn_revisit(trail, start - 1)
        trail.restart(start, self.filter.t, row, previous)

    def _learn_revisit(self, trail: SegmentTrail, end: int) -> None:
        if end - trail.start + 1 < self.min_segment or trail.start <= self._learnt_until:
            return  # too short to trust, or partly learnt already
        if self._discovering is not None and self._discovering[1] == trail.start:
            return  # the discovery's own segment
        row, name = trail.at_end(end)
        label = self.label_names.index(name) if name in self.label_names else None
        if label is None or self._nulls[label].statistics is None:  # forgotten, or trained
            return
        null = self._nulls[label]
        self._learn(label, null.statistics.merged(self.segments.statistics(row, 0)), null)
        self._learnt_until = end

    def _learn(self, label: int, stats: PolyaStatistics, null: PlaceNull) -> None:
        """Fit discovered place ``label`` to ``stats``, one visit more than ``null``'s."""
        alpha, strength = fit_place(self.segments, stats, self.model.label_alphas[label],
                                    self.new_place_prior_strength)
        self.model.set_label_alpha(label, alpha)
        # Unsupervised with the stream's view ratio, its null's models are re-fitted as it
        # was, regularised alike: by maximum likelihood the words a dozen frames lack sink to
        # the floor and the thresholds rise above every real segment's statistic. Without a
        # view ratio, or supervised, the null keeps that laxer test: regularised re-fits of
        # independent frames do worse, and a supervised run's places found are extras
        # (benchmarks/RESULTS.md).
        regularised = self._unsupervised and self.view_ratio is not None
        self._nulls[label] = null.learnt(stats, strength if regularised else None)

    def _forget(self, label: int) -> None:
        states = self.filter.states
        states["labels"] = without_label(states["labels"], label)
        self.model.label_alphas = np.delete(self.model.label_alphas, label, axis=0)
        del self._nulls[label]
        self._forgotten.append(self.label_names.pop(label))
        self.filter.refresh_prior()
