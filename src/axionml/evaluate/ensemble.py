"""The paper's ensemble criterion for a detection claim (§5.2).

Over ``K`` independent epochs of one pulsar, each classified by the per-epoch detector, a detection is
claimed only if ``K >= min_epochs`` (the paper: 1,000) and *more than* a fraction ``f`` (the paper:
95%) of the epochs are positive, i.e. the positive count ``X`` satisfies ``X > f·K``, equivalently
``X >= k_crit = floor(f·K) + 1``.

If the per-epoch decisions of a signal-free pulsar are independent with false-positive rate ``p0``,
``X ~ Binomial(K, p0)`` and the rule's false-alarm probability is

    P_FA = P(X >= k_crit | K, p0) = binom.sf(k_crit - 1, K, p0),

and with a per-epoch true-positive rate ``p1`` its detection probability is ``binom.sf(k_crit - 1, K, p1)``.
(Independence is the assumption: correlated noise between epochs, e.g. unmodelled red noise, makes the
real false-alarm probability larger.)
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from axionml.exceptions import ConfigError, require_int, require_number


def _check_fraction(value: float) -> float:
    return require_number("evaluate.ensemble.min_positive_fraction", value, gt=0, lt=1)


def critical_count(n_epochs: int, min_positive_fraction: float) -> int:
    """Smallest positive count ``k`` with ``k > f·K`` (strictly more than the fraction)."""
    f = _check_fraction(min_positive_fraction)
    return int(math.floor(f * n_epochs + 1e-9)) + 1


def false_alarm_probability(n_epochs: int, per_epoch_fpr: float, min_positive_fraction: float = 0.95) -> float:
    """Binomial probability that a signal-free pulsar passes the rule: ``P(X >= k_crit)``, X ~ B(K, p0)."""
    from scipy.stats import binom  # deferred: scipy.stats (~2 s) only when the rule is evaluated

    per_epoch_fpr = require_number("per_epoch_fpr", per_epoch_fpr, ge=0, le=1)
    k_crit = critical_count(n_epochs, min_positive_fraction)
    return float(binom.sf(k_crit - 1, n_epochs, per_epoch_fpr))


def log10_false_alarm_probability(n_epochs: int, per_epoch_fpr: float, min_positive_fraction: float = 0.95) -> float:
    """``log10 P(X >= k_crit)`` summed from the binomial log-pmf, so it stays finite where
    :func:`false_alarm_probability` underflows to 0 (e.g. ≈ −800 for K = 1000, p0 = 0.1)."""
    from scipy.special import logsumexp  # deferred: scipy.special (~0.4 s)
    from scipy.stats import binom  # deferred: scipy.stats (~2 s) only when the rule is evaluated

    per_epoch_fpr = require_number("per_epoch_fpr", per_epoch_fpr, ge=0, le=1)
    k = np.arange(critical_count(n_epochs, min_positive_fraction), n_epochs + 1)
    if k.size == 0:
        return float("-inf")
    with np.errstate(divide="ignore"):
        return float(logsumexp(binom.logpmf(k, n_epochs, per_epoch_fpr)) / np.log(10.0))


@dataclass(frozen=True)
class EnsembleVerdict:
    """Outcome of the ensemble rule on one pulsar's epochs."""

    n_epochs: int
    n_positive: int
    positive_fraction: float
    min_positive_fraction: float
    min_epochs: int
    critical_count: int
    enough_epochs: bool
    detection: bool
    per_epoch_fpr: float
    false_alarm_probability: float
    log10_false_alarm_probability: float

    def as_dict(self) -> dict[str, float | int | bool]:
        """Plain ``dict``."""
        return asdict(self)

    def outcome(self) -> str:
        """One line: ``"detection"``, or why not (too few epochs, or too small a positive fraction)."""
        if self.detection:
            return "detection"
        if not self.enough_epochs:
            return f"no detection ({self.n_epochs} epochs < {self.min_epochs} required)"
        return f"no detection ({self.positive_fraction:.1%} <= {self.min_positive_fraction:.0%} positive)"


@dataclass(frozen=True)
class EnsembleRule:
    """Detection only if ``K >= min_epochs`` and more than ``min_positive_fraction`` of epochs are positive.

    Parameters
    ----------
    min_positive_fraction
        Supermajority fraction ``f`` (the paper: 0.95); "more than", strictly.
    min_epochs
        Smallest ensemble the rule accepts (the paper: 1,000 epochs).
    """

    min_positive_fraction: float = 0.95
    min_epochs: int = 1000

    def __post_init__(self) -> None:
        _check_fraction(self.min_positive_fraction)
        require_int("evaluate.ensemble.min_epochs", self.min_epochs, ge=1)

    def apply(self, decisions: np.ndarray, per_epoch_fpr: float) -> EnsembleVerdict:
        """Apply the rule to one pulsar's per-epoch ``decisions`` (K booleans).

        ``per_epoch_fpr`` is the false-positive rate the rule assumes for one epoch (measured on
        label-0 curves at the same operating threshold); the verdict carries the false-alarm
        probability it implies for this ``K``.
        """
        decisions = np.asarray(decisions).ravel().astype(bool)
        k = int(decisions.size)
        if k == 0:
            raise ConfigError("decisions", "no epochs", f">= {self.min_epochs} epochs")
        n_pos = int(decisions.sum())
        k_crit = critical_count(k, self.min_positive_fraction)
        enough = k >= self.min_epochs
        return EnsembleVerdict(
            n_epochs=k,
            n_positive=n_pos,
            positive_fraction=n_pos / k,
            min_positive_fraction=self.min_positive_fraction,
            min_epochs=self.min_epochs,
            critical_count=k_crit,
            enough_epochs=enough,
            detection=bool(enough and n_pos >= k_crit),
            per_epoch_fpr=float(per_epoch_fpr),
            false_alarm_probability=false_alarm_probability(k, per_epoch_fpr, self.min_positive_fraction),
            log10_false_alarm_probability=log10_false_alarm_probability(k, per_epoch_fpr,
                                                                        self.min_positive_fraction),
        )

    def detection_probability(self, n_epochs: int, per_epoch_tpr: float) -> float:
        """Probability that a pulsar with per-epoch TPR ``per_epoch_tpr`` passes (``binom.sf``)."""
        return false_alarm_probability(n_epochs, per_epoch_tpr, self.min_positive_fraction)

    def max_per_epoch_fpr(self, n_epochs: int, target_false_alarm: float) -> float:
        """Largest per-epoch FPR whose rule false-alarm probability stays below ``target_false_alarm``."""
        from scipy.optimize import brentq  # deferred: scipy.optimize (~1 s)

        def excess(p: float) -> float:
            return false_alarm_probability(n_epochs, p, self.min_positive_fraction) - target_false_alarm

        return float(brentq(excess, 0.0, 1.0, xtol=1e-12)) if excess(1.0) > 0 else 1.0
