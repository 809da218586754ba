"""Build objects from composed config nodes: :func:`instantiate_checked` and :func:`settings_from`.

Composing the configuration (finding ``conf/``, Hydra's composer) is :mod:`axionml.config`, the
entry points' business; this module is what the library itself uses once it holds a node, so
``data/``, ``training/`` and the commands depend on it and never on the composer.  Every failure is a
:class:`~axionml.exceptions.ConfigError` naming the field.
"""

from __future__ import annotations

from dataclasses import fields

from hydra.errors import InstantiationException
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from axionml.exceptions import ConfigError, config_error_in


def config_error_from(err: BaseException, field: str, allowed: str) -> ConfigError:
    """The :class:`ConfigError` behind a Hydra ``InstantiationException``, or a new one naming ``field``.

    Hydra wraps whatever a ``_target_`` raises; our own validation errors are found among the
    causes and returned as they are, so that the command line reports them on one line.
    """
    found = config_error_in(err)
    if found is not None:
        return found
    inner = err.__cause__ or err
    first_line = str(inner).strip().splitlines()[0] if str(inner).strip() else type(inner).__name__
    return ConfigError(field, f"cannot instantiate ({first_line})", allowed)


def instantiate_checked(node, field: str, expected: type | None = None, **kwargs):
    """``hydra.utils.instantiate(node, **kwargs)`` with errors reported as :class:`ConfigError`.

    Parameters
    ----------
    node
        The config node (with ``_target_``); ``None`` is an error naming ``field``.
    field
        Config path used in error messages, e.g. ``"physics"``.
    expected
        If given, the object built must be an instance of this class.
    """
    wanted = f"a node whose _target_ builds {expected.__name__}" if expected else f"a valid {field} config"
    if node is None:
        raise ConfigError(field, "missing from the config", wanted)
    try:
        obj = instantiate(node, **kwargs)
    except InstantiationException as err:
        raise config_error_from(err, field, wanted) from err
    except OmegaConfBaseException as err:   # an interpolation of this node that does not resolve: name the node
        key = getattr(err, "full_key", None) or getattr(err, "key", None)
        problem = (str(err).split("full_key:")[0].strip().splitlines() or [type(err).__name__])[0]
        raise ConfigError(f"{field}.{key}" if key and not str(key).startswith(field) else (key or field), problem,
                          wanted) from None
    if expected is not None and not isinstance(obj, expected):
        raise ConfigError(f"{field}._target_", f"built {type(obj).__name__}",
                          f"{expected.__module__}.{expected.__name__}")
    return obj


def settings_from(cfg: DictConfig, path: str, settings_class: type):
    """Build the dataclass ``settings_class`` from the optional node at ``path`` (defaults if absent).

    Unknown keys are an error naming ``path`` and listing the known fields.
    """
    node = OmegaConf.select(cfg, path, default=None)
    known = {f.name for f in fields(settings_class)}
    if node is not None and not isinstance(node, DictConfig):
        raise ConfigError(path, f"got {node!r}", f"a mapping with keys among {', '.join(sorted(known))}")
    values = OmegaConf.to_container(node, resolve=True) if node is not None else {}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ConfigError(path, f"unknown keys {unknown}", ", ".join(sorted(known)))
    return settings_class(**values)
