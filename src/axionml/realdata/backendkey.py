"""The backend of every TOA, read the way enterprise reads it (:func:`backend_keys`).

Per TOA the first non-empty value of the tim flags ``-group``, ``-g``, ``-sys``, ``-i``, ``-f`` (in that
order), else ``<fe>_<be>`` — the ranking of ``enterprise.pulsar.Pulsar.backend_flags``; flag names lower
case without the dash, as PINT stores them; a key whose TOAs carry several ``-fe`` values is split as
``<key>@<fe>`` (a grid never spans two receivers); TOAs without any backend flag: ``all``.  No other
axionml module is imported here (:mod:`axionml.realdata.toas` and :mod:`axionml.realdata.backends` use it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

#: ``realdata.grid.flag`` that asks for the backend key of the module docstring.
AUTO = "auto"
#: Backend flags in order of preference (enterprise's ranking), before the ``fe``+``be`` fallback.
BACKEND_FLAG_ORDER = ("group", "g", "sys", "i", "f")
#: The backend of TOAs without any backend flag.
NO_FLAG_BACKEND = "all"


def normalise_flag(name: object) -> str:
    """A tim flag name as PINT stores it: lower case, no leading dash."""
    return str(name).strip().lstrip("-").lower()


def backend_keys(flags: Sequence[Mapping[str, str]], flag: str = AUTO) -> np.ndarray:
    """The backend of every TOA (``flags``: one mapping of flag name → value per TOA; module docstring).

    ``flag`` other than ``auto``: that flag's value ('' where absent).
    """
    flag = normalise_flag(flag)
    if flag != AUTO:
        return np.array([str(f.get(flag, "")) for f in flags], dtype=object).astype(str)
    keys = []
    for f in flags:
        key = next((str(f[name]) for name in BACKEND_FLAG_ORDER if str(f.get(name, ""))), "")
        if not key and str(f.get("fe", "")) and str(f.get("be", "")):
            key = f"{f['fe']}_{f['be']}"
        keys.append(key)
    keys = np.array(keys, dtype=object).astype(str) if keys else np.array([], dtype=str)
    if keys.size and not np.any(keys != ""):
        return np.full(keys.size, NO_FLAG_BACKEND)
    fe = np.array([str(f.get("fe", "")) for f in flags], dtype=object).astype(str)
    for key in set(keys.tolist()) - {""}:
        sel = keys == key
        receivers = set(fe[sel].tolist()) - {""}
        if len(receivers) > 1:          # one key, two receivers: one grid per receiver
            keys = np.where(sel & (fe != ""), np.char.add(f"{key}@", fe), keys)
    return keys
