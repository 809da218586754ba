"""Every ``evaluate.*`` setting, validated at once before any evaluation work (issue 11, class 3).

``axionml evaluate`` used to read most of these only when it reached them — after building and
scoring the test set, and after writing Table 1 and the ROC — so ``evaluate.efficiency.snr_step=0``
failed at the end with a ``ZeroDivisionError`` and a half-finished output folder.
:func:`check_evaluate_settings` reads them all first and raises
:class:`~axionml.exceptions.ConfigError` naming the first bad one; the command calls it before it
loads the checkpoint or builds anything.
"""

from __future__ import annotations

import math
from typing import Any

from axionml.exceptions import ConfigError

SNR_DEFINITIONS = ("peak", "matched")


def _get(node: Any, key: str, field: str) -> Any:
    from omegaconf import DictConfig

    if node is None or not isinstance(node, (DictConfig, dict)):
        raise ConfigError(field.rsplit(".", 1)[0], f"got {node!r}", "a mapping (see conf/evaluate/default.yaml)")
    if key not in node:
        raise ConfigError(field, "missing", "see conf/evaluate/default.yaml")
    return node[key]


def integer(field: str, value: Any, minimum: int) -> int:
    """``value`` as an ``int >= minimum`` (bools and non-integral floats refused)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(field, f"got {value!r}", f"an integer >= {minimum}")
    return int(value)


def real(field: str, value: Any, low: float = -math.inf, high: float = math.inf, *, low_open: bool = False,
         high_open: bool = False) -> float:
    """``value`` as a finite float in the interval ``[low, high]`` (ends open on request)."""
    lo_b, hi_b = "(" if low_open else "[", ")" if high_open else "]"
    if math.isinf(low) and math.isinf(high):
        allowed = "a finite number"
    elif math.isinf(high):
        allowed = f"a finite number {'>' if low_open else '>='} {low:g}"
    else:
        allowed = f"a number in {lo_b}{low:g}, {high:g}{hi_b}"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(field, f"got {value!r}", allowed)
    v = float(value)
    if v < low or v > high or (low_open and v == low) or (high_open and v == high):
        raise ConfigError(field, f"got {value!r}", allowed)
    return v


def boolean(field: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(field, f"got {value!r}", "true | false")
    return value


def probability(field: str, value: Any, *, open_ends: bool = False) -> float:
    return real(field, value, 0.0, 1.0, low_open=open_ends, high_open=open_ends)


def _list(field: str, value: Any) -> list:
    from omegaconf import ListConfig

    if not isinstance(value, (list, tuple, ListConfig)) or len(value) == 0:
        raise ConfigError(field, f"got {value!r}", "a non-empty list")
    return list(value)


def check_evaluate_settings(ev: Any, *, with_network: bool = True) -> None:
    """Validate the ``evaluate`` node (``cfg.evaluate``); :class:`ConfigError` names the first bad field.

    ``with_network=False`` (``bound_only``) skips the network-only parts (threshold, negative
    control, ensemble) the run will not use.
    """
    p = "evaluate"
    bound_only = boolean(f"{p}.bound_only", _get(ev, "bound_only", f"{p}.bound_only"))
    with_network = with_network and not bound_only
    if with_network:
        probability(f"{p}.threshold", _get(ev, "threshold", f"{p}.threshold"))
    integer(f"{p}.seed", _get(ev, "seed", f"{p}.seed"), 0)
    subdir = ev.get("output_subdir")
    if subdir is not None:
        from axionml.io.paths import check_relative_name

        check_relative_name(f"{p}.output_subdir", str(subdir))

    opt = _get(ev, "optimal", f"{p}.optimal")
    integer(f"{p}.optimal.offsets_per_channel", _get(opt, "offsets_per_channel", f"{p}.optimal.offsets_per_channel"), 1)
    real(f"{p}.optimal.threshold", _get(opt, "threshold", f"{p}.optimal.threshold"))
    integer(f"{p}.optimal.fitting_factor_draws", _get(opt, "fitting_factor_draws",
                                                      f"{p}.optimal.fitting_factor_draws"), 1)
    peak = _get(ev, "peak_search", f"{p}.peak_search")
    probability(f"{p}.peak_search.target_fpr", _get(peak, "target_fpr", f"{p}.peak_search.target_fpr"), open_ends=True)

    eff = _get(ev, "efficiency", f"{p}.efficiency")
    q = f"{p}.efficiency"
    if boolean(f"{q}.enabled", _get(eff, "enabled", f"{q}.enabled")):
        for definition in _list(f"{q}.definitions", _get(eff, "definitions", f"{q}.definitions")):
            if definition not in SNR_DEFINITIONS:
                raise ConfigError(f"{q}.definitions", f"got {definition!r}", " | ".join(map(repr, SNR_DEFINITIONS)))
        snr_min = real(f"{q}.snr_min", _get(eff, "snr_min", f"{q}.snr_min"), 0.0)
        snr_max = real(f"{q}.snr_max", _get(eff, "snr_max", f"{q}.snr_max"), 0.0)
        if snr_max < snr_min:
            raise ConfigError(f"{q}.snr_max", f"{snr_max:g} < {q}.snr_min {snr_min:g}", f">= {q}.snr_min")
        real(f"{q}.snr_step", _get(eff, "snr_step", f"{q}.snr_step"), 0.0, low_open=True)
        integer(f"{q}.n_signal_per_point", _get(eff, "n_signal_per_point", f"{q}.n_signal_per_point"), 1)
        integer(f"{q}.n_null", _get(eff, "n_null", f"{q}.n_null"), 2)
        for fpr in _list(f"{q}.fprs", _get(eff, "fprs", f"{q}.fprs")):
            probability(f"{q}.fprs", fpr, open_ends=True)
    if not with_network:
        return

    nc = _get(ev, "negative_control", f"{p}.negative_control")
    q = f"{p}.negative_control"
    if boolean(f"{q}.enabled", _get(nc, "enabled", f"{q}.enabled")):
        integer(f"{q}.n_curves", _get(nc, "n_curves", f"{q}.n_curves"), 1)
        real(f"{q}.extra_noise_sigma", _get(nc, "extra_noise_sigma", f"{q}.extra_noise_sigma"), 0.0, low_open=True)
        band = _list(f"{q}.ambiguous_band", _get(nc, "ambiguous_band", f"{q}.ambiguous_band"))
        if len(band) != 2:
            raise ConfigError(f"{q}.ambiguous_band", f"got {band!r}", "[low, high] with 0 <= low < high <= 1")
        lo, hi = (probability(f"{q}.ambiguous_band", v) for v in band)
        if not lo < hi:
            raise ConfigError(f"{q}.ambiguous_band", f"got {band!r}", "[low, high] with 0 <= low < high <= 1")
        for key in ("ambiguous_min_fraction", "null_max_positive_fraction"):
            probability(f"{q}.{key}", _get(nc, key, f"{q}.{key}"))
    ens = _get(ev, "ensemble", f"{p}.ensemble")
    q = f"{p}.ensemble"
    if boolean(f"{q}.enabled", _get(ens, "enabled", f"{q}.enabled")):
        probability(f"{q}.min_positive_fraction", _get(ens, "min_positive_fraction", f"{q}.min_positive_fraction"))
        integer(f"{q}.min_epochs", _get(ens, "min_epochs", f"{q}.min_epochs"), 1)
        integer(f"{q}.n_epochs", _get(ens, "n_epochs", f"{q}.n_epochs"), 1)
        snr = ens.get("signal_snr")
        if snr is not None:
            real(f"{q}.signal_snr", snr, 0.0, low_open=True)
        probability(f"{q}.target_false_alarm", _get(ens, "target_false_alarm", f"{q}.target_false_alarm"),
                    open_ends=True)
