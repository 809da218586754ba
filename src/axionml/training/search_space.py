"""Optuna search spaces that Hydra's ``params:`` grammar cannot say: one parameter bounded by another.

``conf/hydra/sweeper/optuna_medium.yaml`` names :func:`medium_lr_schedule` as the sweeper's
``custom_search_space``; hydra-optuna-sweeper calls it with the sweep config and each new
``optuna.trial.Trial`` after the ``params:`` have been suggested, and turns every parameter the
trial then holds into a command-line override.

The cosine schedule anneals ``lr`` → ``lr_end`` (:meth:`axionml.training.protocol.StageSpec.lr_at`),
so ``lr_end`` is searched as ``lr × r``: ``lr`` and the ratio ``r`` are sampled from fixed
log-uniform ranges (:data:`LR`, :data:`END_RATIO` ≤ 1), then ``lr_end = r·lr`` is set as a
one-point parameter (Optuna records it without sampling), so it can never exceed ``lr`` and the
sampler models two independent parameters with fixed bounds.  The ratio reaches the job as
``+search.<stage>_lr_end_ratio`` (recorded in its config, read by nothing).  Independent intervals
for ``lr`` and ``lr_end`` (the sweeper's old space) proposed ``lr_end > lr`` — a schedule that
*warms up* over the stage — in one trial in seven (P = 0.52²/2 for the decades they shared).
"""

from __future__ import annotations

from typing import Any

from axionml.exceptions import ConfigError

#: Learning-rate range of the medium stage (log-uniform, 1/s of nothing: a plain step size).
LR = (3.0e-4, 3.0e-3)
#: ``lr_end / lr`` range (log-uniform); 1.0 = constant learning rate.
END_RATIO = (0.1, 1.0)


def annealed_lr(trial: Any, stage: str, lr: tuple[float, float] = LR,
                end_ratio: tuple[float, float] = END_RATIO) -> tuple[float, float]:
    """Suggest ``stage.protocol.<stage>.lr`` and ``.lr_end`` with ``lr_end = r·lr``, ``r ∈ end_ratio``.

    Parameters
    ----------
    trial
        An ``optuna.trial.Trial``.
    stage
        Protocol stage whose schedule is searched (``"medium"``).
    lr, end_ratio
        ``(low, high)`` of the log-uniform learning rate and of the ratio ``lr_end / lr``
        (``0 < low <= high``, ``end_ratio`` high ``<= 1``).

    Returns
    -------
    (lr, lr_end)
        The values the trial now holds (``trial.params`` also holds the ratio).
    """
    if not (0 < lr[0] <= lr[1]):
        raise ConfigError("lr", f"got {lr!r}", "(low, high) with 0 < low <= high")
    if not (0 < end_ratio[0] <= end_ratio[1] <= 1.0):
        raise ConfigError("end_ratio", f"got {end_ratio!r}", "(low, high) with 0 < low <= high <= 1")
    prefix = f"stage.protocol.{stage}"
    value = trial.suggest_float(f"{prefix}.lr", lr[0], lr[1], log=True)
    ratio = trial.suggest_float(f"+search.{stage}_lr_end_ratio", end_ratio[0], end_ratio[1], log=True)
    end = min(value * ratio, value)
    trial.suggest_float(f"{prefix}.lr_end", end, end)   # one point: derived, not sampled
    return value, end


def medium_lr_schedule(cfg: Any, trial: Any) -> None:
    """``custom_search_space`` of ``hydra/sweeper=optuna_medium``: the medium stage's lr → lr_end."""
    annealed_lr(trial, "medium")
