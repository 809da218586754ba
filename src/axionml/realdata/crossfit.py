"""Cross-fitted calibration: every real epoch scored with a noise model and a threshold fitted without it.

The epochs of one pulsar/backend are split into ``K`` folds (``realdata.crossfit.k``; epoch ``e`` is in
fold ``e mod K``, so every fold spans the whole time range).  For fold ``j``:

1. the noise model (pattern, EFAC/EQUAD, Student-t ν; :func:`~axionml.realdata.noise.fit_noise`) is fitted
   on the *other* folds' epochs and applied to fold ``j`` as to new epochs
   (:meth:`~axionml.realdata.noise.FittedNoise.for_new_epochs`: the pattern's estimation variance joins
   the scale, no in-sample leverage);
2. fold ``j``'s epochs are whitened with it and scored by the optimal detector;
3. its threshold is the ``1 − target_fpr`` quantile of that model's simulated nulls on fold ``j``'s masks
   and σ (``n_sim / K`` of them).

The verdict counts epochs above their own fold's threshold; the held-out FPR of real epochs comes with a
Clopper–Pearson interval and the one-sided binomial p-value against the target
(``scipy.stats.binomtest``).  :meth:`CrossFit.simulate_margins` simulates signal epochs from the fold
models on the held-out epochs, so the per-epoch limits use the same cross-fitted thresholds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from axionml.evaluate.metrics import binomial_interval, threshold_at_fpr
from axionml.exceptions import ConfigError
from axionml.realdata.epochs import EpochCurves
from axionml.realdata.noise import FittedNoise, fit_noise
from axionml.realdata.robust import subset


@dataclass(frozen=True)
class CrossFitSettings:
    """``realdata.crossfit``: ``k`` folds over epochs (2 … 20; more folds than epochs is refused)."""

    k: int = 4

    def __post_init__(self) -> None:
        if isinstance(self.k, bool) or not isinstance(self.k, int) or not 2 <= self.k <= 20:
            raise ConfigError("realdata.crossfit.k", f"got {self.k!r}", "an integer in [2, 20]")


@dataclass
class CrossFit:
    """The cross-fitted scores of one pulsar/backend: per epoch its ``fold``, ``score`` and its fold's ``threshold``;
    per fold its model (``models``) and held-out epochs (``held_out``); the simulated-null FPR at the fold
    thresholds."""

    fold: np.ndarray
    score: np.ndarray
    threshold: np.ndarray
    models: list[FittedNoise]
    held_out: list[EpochCurves]
    null_positive: int
    n_null: int
    target_fpr: float

    @property
    def positive(self) -> np.ndarray:
        return self.score > self.threshold

    def verdict(self) -> dict[str, object]:
        """Held-out positive count with its interval and p-value against the target FPR."""
        out = binomial_interval(int(self.positive.sum()), int(self.score.size), self.target_fpr)
        out.update({"detector": "optimal", "folds": len(self.models), "sim_null_fpr_at_fold_thresholds":
                    self.null_positive / max(self.n_null, 1), "n_sim_null": self.n_null,
                    "fold_rule": "epoch e in fold e mod K; each fold scored with a model and threshold fitted "
                                 "without it"})
        return out

    def simulate_margins(self, detector, prior_snr, signal_s: np.ndarray, n: int,
                         rng: np.random.Generator) -> np.ndarray:
        """``score − fold threshold`` of ``n`` simulated epochs carrying ``signal_s`` (n_chan,) s, drawn from every
        fold's model on its held-out epochs (``n`` split evenly over the folds)."""
        out = []
        per_fold = max(1, int(n) // len(self.models))
        for j, (model, test) in enumerate(zip(self.models, self.held_out)):
            sim = model.simulate(test, per_fold, rng, np.broadcast_to(signal_s, (per_fold, test.freqs_hz.size)))
            score = detector.score(sim["x"], sim["mask"], sim["scale_s"], *prior_snr, groups=sim["epoch"])
            out.append(score - self.threshold[self.fold == j][0])
        return np.concatenate(out)


def cross_fit(curves: EpochCurves, settings, detector, rng: np.random.Generator) -> CrossFit:
    """The K-fold scores of the module docstring (``settings``: :class:`~axionml.realdata.settings.RealDataSettings`;
    ``detector``: the pulsar's :class:`~axionml.realdata.detect.ProjectedOptimalDetector`)."""
    k = settings.crossfit.k
    if curves.n_epochs < 2 * k:
        k = max(2, curves.n_epochs // 2)            # a fold needs epochs on both sides
    fold = np.arange(curves.n_epochs) % k
    score, threshold = np.empty(curves.n_epochs), np.empty(curves.n_epochs)
    models, held_out = [], []
    k_null = n_null = 0
    for j in range(k):
        test_idx = fold == j
        model = fit_noise(subset(curves, ~test_idx), settings.nuisance, settings.noise).for_new_epochs()
        test = subset(curves, test_idx)
        x, scale = model.whiten(test)
        sim = model.simulate(test, max(100, settings.n_sim // k), rng)
        null = detector.score(sim["x"], sim["mask"], sim["scale_s"], *settings.prior_snr, groups=sim["epoch"])
        thr = threshold_at_fpr(null, settings.target_fpr)
        score[test_idx] = detector.score(x, test.mask, scale, *settings.prior_snr)
        threshold[test_idx] = thr
        k_null += int(np.sum(null > thr))
        n_null += int(null.size)
        models.append(model)
        held_out.append(test)
    return CrossFit(fold=fold, score=score, threshold=threshold, models=models, held_out=held_out,
                    null_positive=k_null, n_null=n_null, target_fpr=settings.target_fpr)
