"""K-Means read-out of the autoencoder's latent vectors (paper §3, DESIGN §9).

The unsupervised stages cannot produce a class directly: the latent vectors are standardised and
clustered into ``k`` groups with scikit-learn's :class:`~sklearn.cluster.KMeans`, and each cluster is
mapped to the label that most of its members carry.  Both the clustering and the cluster→label map
are fitted on **training** latents; the accuracy the pre-training stop rule watches is scored on
**validation** latents (:func:`readout_accuracy`), so the read-out is never judged on the curves
it was fitted to.

:class:`ClusterReadout` keeps only plain arrays (scaler mean/scale, centres, cluster→label map), so
it can be stored in a checkpoint and used by :meth:`AxionModule.predict_proba` for an
autoencoder-only model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from axionml.exceptions import ConfigError, DataFileError, require_int

#: Default number of K-Means clusters (pure noise vs. signal).
N_CLUSTERS = 2


@dataclass
class ClusterReadout:
    """Standardise → nearest K-Means centre → that cluster's label.

    Attributes
    ----------
    mean, scale
        Per-feature standardisation, shape ``(D,)``.
    centers
        Cluster centres in standardised units, shape ``(k, D)``.
    cluster_to_label
        Label (0 or 1) of each cluster, shape ``(k,)``.
    """

    mean: np.ndarray
    scale: np.ndarray
    centers: np.ndarray
    cluster_to_label: np.ndarray

    @classmethod
    def fit(cls, features: np.ndarray, labels: np.ndarray, n_clusters: int = N_CLUSTERS,
            seed: int = 0) -> ClusterReadout:
        """Cluster ``features`` ``(n, D)`` into ``n_clusters`` and label each by the majority of ``labels``.

        A cluster with no members, or evenly split, takes label 0; if every cluster ends up with the
        same label (and both labels occur), the cluster with the largest share of label 1 is set
        to 1, so the read-out can always say both things.
        """
        from sklearn.cluster import KMeans  # deferred: scikit-learn (~1-2 s), only to fit a read-out

        require_int("stage.n_clusters", n_clusters, ge=2)
        feats = np.asarray(features, dtype=np.float64)
        labels = np.asarray(labels).astype(int)
        if feats.ndim != 2 or feats.shape[0] < n_clusters or labels.shape != (feats.shape[0],):
            raise ConfigError("readout", f"{feats.shape} features for {labels.shape} labels",
                              f"(n, D) features and (n,) labels with n >= {n_clusters}")
        mean = feats.mean(axis=0)
        scale = feats.std(axis=0)
        scale = np.where(scale > 0, scale, 1.0)
        z = (feats - mean) / scale
        kmeans = KMeans(n_clusters=n_clusters, n_init=4, random_state=seed).fit(z)
        share = np.array([labels[kmeans.labels_ == c].mean() if np.any(kmeans.labels_ == c) else 0.0
                          for c in range(n_clusters)])
        mapping = (share > 0.5).astype(int)
        if np.unique(mapping).size == 1 and np.unique(labels).size == 2:
            mapping = np.zeros(n_clusters, dtype=int)
            mapping[int(np.argmax(share))] = 1
        return cls(mean=mean, scale=scale, centers=kmeans.cluster_centers_, cluster_to_label=mapping)

    def _squared_distances(self, features: np.ndarray) -> np.ndarray:
        z = (np.asarray(features, dtype=np.float64) - self.mean) / self.scale
        return ((z[:, None, :] - self.centers[None, :, :]) ** 2).sum(axis=-1)  # (n, k)

    def predict(self, features: np.ndarray) -> np.ndarray:
        """Label of the nearest centre for each row of ``features`` ``(n, D)``."""
        return self.cluster_to_label[np.argmin(self._squared_distances(features), axis=1)]

    def proba(self, features: np.ndarray) -> np.ndarray:
        """Soft probability of label 1, ``(n,)``.

        Soft K-Means assignment ``w_c ∝ exp(−d_c² / (2D))`` (``d_c`` the standardised distance to
        centre ``c``, ``D`` features), summed over the clusters mapped to label 1.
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
        """Rebuild from :meth:`to_state`; a malformed state is a :class:`DataFileError`."""
        try:
            out = cls(mean=np.asarray(state["mean"], dtype=np.float64),
                      scale=np.asarray(state["scale"], dtype=np.float64),
                      centers=np.asarray(state["centers"], dtype=np.float64),
                      cluster_to_label=np.asarray(state["cluster_to_label"], dtype=int))
        except (KeyError, TypeError, ValueError) as err:
            raise DataFileError("ckpt: axionml.readout", f"malformed ({type(err).__name__})",
                                "the K-Means read-out written by train.py") from err
        k, d = out.centers.shape if out.centers.ndim == 2 else (0, 0)
        if k < 2 or out.mean.shape != (d,) or out.scale.shape != (d,) or out.cluster_to_label.shape != (k,) \
                or not np.all(np.isfinite(out.centers)) or not np.all(out.scale > 0) \
                or not np.isin(out.cluster_to_label, (0, 1)).all():
            raise DataFileError("ckpt: axionml.readout", "inconsistent shapes or values",
                                "the K-Means read-out written by train.py")
        return out


def readout_accuracy(train_features: np.ndarray, train_labels: np.ndarray, val_features: np.ndarray,
                     val_labels: np.ndarray, n_clusters: int = N_CLUSTERS,
                     seed: int = 0) -> tuple[float, float, ClusterReadout]:
    """Fit a :class:`ClusterReadout` on training latents; return (accuracy, F1, readout) on validation ones."""
    readout = ClusterReadout.fit(train_features, train_labels, n_clusters, seed)
    pred = readout.predict(val_features)
    truth = np.asarray(val_labels).astype(int)
    accuracy = float(np.mean(pred == truth))
    tp = float(np.sum((pred == 1) & (truth == 1)))
    f1 = 2 * tp / max(float(np.sum(pred == 1) + np.sum(truth == 1)), 1.0)
    return accuracy, f1, readout
