"""Detection metrics: the paper's Table 1 quantities, ROC AUC and the true-positive rate at a fixed FPR.

Definitions (paper, note of Table 1), with TP, TN, FP, FN the confusion-matrix counts and N their sum:

* Accuracy  = (TP + TN) / N
* Recall    = TPR = TP / (TP + FN)
* Precision = TP / (TP + FP)
* F1        = 2 · Precision · Recall / (Precision + Recall)
* FPR       = FP / (FP + TN)

Rates measured on ``n`` trials come with their exact (Clopper–Pearson) binomial interval
(:func:`clopper_pearson`, scipy's ``binomtest``; :func:`binomial_interval` adds the one-sided p-value
against a target rate).

A ratio whose denominator is zero (e.g. the precision of a detector that never fires) is NaN, and so
is an F1 built from it; the tables print NaN as "n/a" rather than inventing a value.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from axionml.exceptions import ConfigError


@dataclass(frozen=True)
class Confusion:
    """Confusion-matrix counts of a binary detector (positive = "axion signal present")."""

    tp: int
    tn: int
    fp: int
    fn: int

    @property
    def n(self) -> int:
        """Number of curves scored."""
        return self.tp + self.tn + self.fp + self.fn


def _ratio(num: float, den: float) -> float:
    return float(num) / float(den) if den else float("nan")


def _check_labels_scores(labels: np.ndarray, scores: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    labels = np.asarray(labels).ravel()
    scores = np.asarray(scores, dtype=np.float64).ravel()
    if labels.shape != scores.shape:
        raise ConfigError("scores", f"{scores.size} scores for {labels.size} labels", "one score per label")
    if labels.size and not np.isin(labels, (0, 1)).all():
        raise ConfigError("label", f"values {np.unique(labels)[:5].tolist()}", "0 or 1")
    if not np.isfinite(scores).all():
        raise ConfigError("scores", f"{int((~np.isfinite(scores)).sum())} non-finite values", "finite numbers")
    return labels.astype(np.int8), scores


def confusion(labels: np.ndarray, decisions: np.ndarray) -> Confusion:
    """Count TP, TN, FP, FN from true ``labels`` and boolean/0-1 ``decisions`` (both shape (n,))."""
    labels = np.asarray(labels).ravel().astype(bool)
    decisions = np.asarray(decisions).ravel().astype(bool)
    if labels.shape != decisions.shape:
        raise ConfigError("decisions", f"{decisions.size} decisions for {labels.size} labels", "one per label")
    return Confusion(
        tp=int(np.sum(labels & decisions)),
        tn=int(np.sum(~labels & ~decisions)),
        fp=int(np.sum(~labels & decisions)),
        fn=int(np.sum(labels & ~decisions)),
    )


@dataclass(frozen=True)
class DetectionMetrics:
    """One detector's Table-1 row on one set of curves, plus threshold-free ROC summaries."""

    n: int
    n_signal: int
    accuracy: float
    precision: float
    recall: float
    f1: float
    fpr: float
    auc: float
    tpr_at_fpr_5: float
    tpr_at_fpr_1: float
    threshold: float

    def as_dict(self) -> dict[str, float]:
        """Plain ``dict`` (for CSV rows)."""
        return asdict(self)


def table1_from_confusion(c: Confusion) -> dict[str, float]:
    """Accuracy, precision, recall, F1 and FPR (paper Table 1 definitions) from counts."""
    precision = _ratio(c.tp, c.tp + c.fp)
    recall = _ratio(c.tp, c.tp + c.fn)
    # 2PR/(P+R) = 2TP/(2TP+FP+FN); the count form is 0 (not 0/0) when P = R = 0 (fires, never right)
    f1 = _ratio(2 * c.tp, 2 * c.tp + c.fp + c.fn) if np.isfinite(precision + recall) else float("nan")
    return {
        "accuracy": _ratio(c.tp + c.tn, c.n),
        "precision": precision,
        "recall": recall,
        "f1": f1,
        "fpr": _ratio(c.fp, c.fp + c.tn),
    }


def roc_auc(labels: np.ndarray, scores: np.ndarray) -> float:
    """Area under the ROC curve (scikit-learn; ties count one half); NaN when one class is absent."""
    from sklearn.metrics import roc_auc_score  # deferred: scikit-learn (~3 s) only when a ROC is computed

    labels, scores = _check_labels_scores(labels, scores)
    if labels.min(initial=1) == labels.max(initial=0):
        return float("nan")
    return float(roc_auc_score(labels, scores))


def roc_points(labels: np.ndarray, scores: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ROC curve ``(fpr, tpr)`` arrays (scikit-learn ``roc_curve``, every threshold kept)."""
    from sklearn.metrics import roc_curve  # deferred: scikit-learn (~3 s)

    labels, scores = _check_labels_scores(labels, scores)
    fpr, tpr, _ = roc_curve(labels, scores, drop_intermediate=False)
    return fpr, tpr


def tpr_at_fpr(labels: np.ndarray, scores: np.ndarray, target_fpr: float) -> float:
    """True-positive rate at false-positive rate ``target_fpr`` (in [0, 1]).

    Linear interpolation between the empirical ROC points, i.e. the TPR of the randomised test that
    mixes the two neighbouring thresholds so that its FPR is exactly ``target_fpr``.  Ties in the
    scores (saturated probabilities) are therefore handled without bias.
    """
    if not 0.0 <= float(target_fpr) <= 1.0:
        raise ConfigError("target_fpr", f"got {target_fpr!r}", "a number in [0, 1]")
    labels, _ = _check_labels_scores(labels, scores)
    if labels.min(initial=1) == labels.max(initial=0):
        return float("nan")
    fpr, tpr = roc_points(labels, scores)
    # roc_curve is monotone in fpr; for repeated fpr take the largest tpr (the upper ROC envelope).
    return float(np.interp(target_fpr, fpr, tpr, left=0.0, right=1.0)) if fpr.size > 1 else float("nan")


def detection_metrics(labels: np.ndarray, scores: np.ndarray, threshold: float) -> DetectionMetrics:
    """All metrics of one detector: decisions are ``scores > threshold``.

    Parameters
    ----------
    labels
        (n,) true labels, 1 = signal injected.
    scores
        (n,) detector statistic, larger = more signal-like.
    threshold
        Operating threshold on ``scores`` for the Table-1 quantities.
    """
    labels, scores = _check_labels_scores(labels, scores)
    counts = confusion(labels, scores > threshold)
    row = table1_from_confusion(counts)
    return DetectionMetrics(
        n=counts.n,
        n_signal=int(labels.sum()),
        accuracy=row["accuracy"],
        precision=row["precision"],
        recall=row["recall"],
        f1=row["f1"],
        fpr=row["fpr"],
        auc=roc_auc(labels, scores),
        tpr_at_fpr_5=tpr_at_fpr(labels, scores, 0.05),
        tpr_at_fpr_1=tpr_at_fpr(labels, scores, 0.01),
        threshold=float(threshold),
    )


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper–Pearson) binomial interval for ``k`` successes in ``n`` trials (scipy's ``binomtest``)."""
    from scipy.stats import binomtest

    if n == 0:
        return 0.0, 1.0
    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=level, method="exact")
    return float(ci.low), float(ci.high)


def binomial_interval(k: int, n: int, target: float, level: float = 0.95) -> dict[str, object]:
    """``k/n`` with its Clopper–Pearson interval and the one-sided p-value of ``k`` or more at rate ``target``."""
    from scipy.stats import binomtest

    test = binomtest(int(k), int(n), float(target), alternative="greater")
    return {"positive": int(k), "n": int(n), "fraction": k / n if n else float("nan"),
            "clopper_pearson_95": clopper_pearson(int(k), int(n), level), "target": float(target),
            "p_value_k_or_more": float(test.pvalue)}


def threshold_at_fpr(null_scores: np.ndarray, target_fpr: float) -> float:
    """Smallest threshold ``t`` with empirical FPR ``mean(null_scores > t) <= target_fpr``: the one threshold rule
    of the network's operating point and of every real-data detector (an order statistic of the nulls)."""
    if not 0.0 < float(target_fpr) < 1.0:
        raise ConfigError("target_fpr", f"got {target_fpr!r}", "a number in (0, 1)")
    null_scores = np.sort(np.asarray(null_scores, dtype=np.float64).ravel())
    if null_scores.size == 0:
        raise ConfigError("null_scores", "empty", "at least one label-0 score")
    n_allowed = int(np.floor(target_fpr * null_scores.size + 1e-9))
    return float(null_scores[null_scores.size - 1 - n_allowed])
