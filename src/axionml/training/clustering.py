"""K-Means (k = 2) read-out of the autoencoder's encoder features (paper §3).

The unsupervised stages cannot produce a class directly: the pooled encoder features are
standardised and clustered into two groups with scikit-learn's :class:`~sklearn.cluster.KMeans`,
and each cluster is mapped to the label that most of its members carry (majority vote on the
validation split, DESIGN §6).  The resulting accuracy is what the pre-training stop rule watches.

:class:`ClusterReadout` keeps only plain arrays (scaler mean/scale, centres, cluster→label map), so
it can be stored in a checkpoint and used by :meth:`AxionModule.predict_proba` for an
autoencoder-only model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Number of K-Means clusters (pure noise vs. signal).
N_CLUSTERS = 2


@dataclass
class ClusterReadout:
    """Standardise → nearest K-Means centre → majority label.

    Attributes
    ----------
    mean, scale
        Per-feature standardisation, shape ``(F,)``.
    centers
        Cluster centres in standardised units, shape ``(2, F)``.
    cluster_to_label
        Label (0 or 1) of each cluster, shape ``(2,)``.
    """

    mean: np.ndarray
    scale: np.ndarray
    centers: np.ndarray
    cluster_to_label: np.ndarray

    @classmethod
    def fit(cls, features: np.ndarray, labels: np.ndarray, seed: int = 0) -> ClusterReadout:
        """Cluster ``features`` ``(n, F)`` and map each cluster to the majority of ``labels`` ``(n,)``.

        A cluster whose members are evenly split, or that is empty, takes the label the other
        cluster does not have, so the two clusters always stand for different classes when possible.
        """
        from sklearn.cluster import KMeans

        feats = np.asarray(features, dtype=np.float64)
        labels = np.asarray(labels).astype(int)
        mean = feats.mean(axis=0)
        scale = feats.std(axis=0)
        scale = np.where(scale > 0, scale, 1.0)
        z = (feats - mean) / scale
        kmeans = KMeans(n_clusters=N_CLUSTERS, n_init=4, random_state=seed).fit(z)
        mapping = np.full(N_CLUSTERS, -1)
        for cluster in range(N_CLUSTERS):
            members = labels[kmeans.labels_ == cluster]
            if members.size and members.mean() != 0.5:
                mapping[cluster] = int(members.mean() > 0.5)
        for cluster in range(N_CLUSTERS):
            if mapping[cluster] < 0:
                other = mapping[1 - cluster]
                mapping[cluster] = 1 - other if other >= 0 else cluster
        return cls(mean=mean, scale=scale, centers=kmeans.cluster_centers_, cluster_to_label=mapping)

    def _squared_distances(self, features: np.ndarray) -> np.ndarray:
        z = (np.asarray(features, dtype=np.float64) - self.mean) / self.scale
        return ((z[:, None, :] - self.centers[None, :, :]) ** 2).sum(axis=-1)  # (n, 2)

    def predict(self, features: np.ndarray) -> np.ndarray:
        """Label of the nearest centre for each row of ``features`` ``(n, F)``."""
        return self.cluster_to_label[np.argmin(self._squared_distances(features), axis=1)]

    def proba(self, features: np.ndarray) -> np.ndarray:
        """Soft probability of label 1, ``(n,)``.

        Soft K-Means assignment ``w_c ∝ exp(−d_c² / (2F))`` (``d_c`` the standardised distance to
        centre ``c``, ``F`` features), summed over the clusters mapped to label 1.
        """
        logits = -0.5 * self._squared_distances(features) / self.centers.shape[1]
        logits -= logits.max(axis=1, keepdims=True)
        weights = np.exp(logits)
        weights /= weights.sum(axis=1, keepdims=True)
        return (weights * (self.cluster_to_label[None, :] == 1)).sum(axis=1)

    def to_state(self) -> dict:
        """Plain lists (safe for ``torch.load(weights_only=True)``)."""
        return {name: np.asarray(getattr(self, name)).tolist()
                for name in ("mean", "scale", "centers", "cluster_to_label")}

    @classmethod
    def from_state(cls, state: dict) -> ClusterReadout:
        return cls(mean=np.asarray(state["mean"], dtype=np.float64),
                   scale=np.asarray(state["scale"], dtype=np.float64),
                   centers=np.asarray(state["centers"], dtype=np.float64),
                   cluster_to_label=np.asarray(state["cluster_to_label"], dtype=int))


def cluster_accuracy(features: np.ndarray, labels: np.ndarray, seed: int = 0) -> tuple[float, ClusterReadout]:
    """Fit a :class:`ClusterReadout` on ``features`` and return (accuracy on the same curves, readout)."""
    readout = ClusterReadout.fit(features, labels, seed)
    accuracy = float(np.mean(readout.predict(features) == np.asarray(labels).astype(int)))
    return accuracy, readout
