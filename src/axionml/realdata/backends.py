"""Which backend each TOA belongs to, read the way PTA software reads it, and checked before PINT runs.

**The backend key** (``realdata.grid.flag=auto``, the default): per TOA the first non-empty value of the
tim flags ``-group``, ``-g``, ``-sys``, ``-i``, ``-f`` (in that order), else ``<fe>_<be>`` from ``-fe`` and
``-be`` — the ranking of ``enterprise.pulsar.Pulsar.backend_flags``, so the backend names here are the
ones an enterprise noise dictionary uses (:mod:`axionml.realdata.noisedict`).  Flag names are compared
as PINT stores them: lower case, without the dash (``-FE`` in a tim file is ``fe``).  A grid never spans
two receivers: where the TOAs of one key carry several ``-fe`` values, the key is split as
``<key>@<fe>``.  A tim file without any backend flag (Princeton/Parkes formats) gets one backend,
``all``.  ``realdata.grid.flag=<name>`` uses that one flag instead.

**Checked on the text, before PINT reads anything** (:func:`check_pair_text`, :func:`check_flag_value`):
wideband TOAs (``-pp_dm``/``-pp_dme``: one TOA per observation with its own DM measurement) are refused,
since the search needs narrowband per-channel TOAs; a ``realdata.grid.flag_value`` that no TOA carries
is refused at once, listing the backends and the flags the TOAs do carry.

:func:`backend_table` is the one-screen overview printed before the analyses; :func:`analysis_line`
the one line printed after each.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from axionml.exceptions import ConfigError, DataFileError
from axionml.realdata.backendkey import AUTO, backend_keys, normalise_flag

#: Flags that mark a wideband TOA (PINT's and Tempo's names).
WIDEBAND_FLAGS = ("pp_dm", "pp_dme")
#: Flags PINT adds itself when it reads a tim file (not the observer's).
PINT_OWN_FLAGS = frozenset({"format", "name", "ddm"})
#: How to get TOAs this search can use.
NARROWBAND_FIX = ("needs narrowband per-channel TOAs (one TOA per frequency channel and sub-integration, "
                  "e.g. a NANOGrav narrowband release)")


def scan_tim_flags(text: str) -> list[dict[str, str]]:
    """The flags of every TOA line of a Tempo2 (``FORMAT 1``) tim text, names lower case; ``[]`` for other
    formats (they carry no flags).  Cheap: no PINT."""
    from axionml.realdata.toas import _TIM_COMMANDS

    lines = text.splitlines()
    if not any(line.strip().upper().startswith("FORMAT 1") for line in lines):
        return []
    out = []
    for line in lines:
        stripped = line.strip()
        if not stripped or stripped.startswith("#") or (stripped[0] == "C" and stripped[1:2] in ("", " ", "\t")):
            continue
        words = stripped.split()
        if words[0].upper() in _TIM_COMMANDS or len(words) < 5:
            continue
        flags, rest = {}, words[5:]
        for i, word in enumerate(rest):
            if word.startswith("-") and len(word) > 1 and not _is_number(word):
                value = rest[i + 1] if i + 1 < len(rest) else ""
                flags[normalise_flag(word)] = "" if (value.startswith("-") and not _is_number(value)) else value
        out.append(flags)
    return out


def _is_number(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def carried_flags(flags: Sequence[Mapping[str, str]]) -> str:
    """The flag names the TOAs carry, as ``-be -f -fe ...`` (for error messages)."""
    names = sorted({name for f in flags for name in f} - PINT_OWN_FLAGS)
    return " ".join(f"-{n}" for n in names) if names else "(no flags)"


def describe_backends(flags: Sequence[Mapping[str, str]], flag: str = AUTO, limit: int = 12) -> str:
    """``'430_ASP' (1,234 TOAs), ...`` for the backends of ``flags``."""
    counts = Counter(k for k in backend_keys(flags, flag).tolist() if k)
    parts = [f"{k!r} ({n:,} TOAs)" for k, n in sorted(counts.items())[:limit]]
    return ", ".join(parts) + (" ..." if len(counts) > limit else "") if parts else "(none)"


def check_narrowband(flags: Sequence[Mapping[str, str]], name: str) -> None:
    """DataFileError when any TOA is wideband (module docstring)."""
    wide = sum(1 for f in flags if any(w in f for w in WIDEBAND_FLAGS))
    if wide:
        raise DataFileError("tim", f"{name}: {wide:,} of {len(flags):,} TOAs are wideband (-pp_dm/-pp_dme: one TOA "
                            f"per observation with its own DM; flags carried: {carried_flags(flags)})", NARROWBAND_FIX)


def check_pair_text(par: Path, tim: Path) -> list[dict[str, str]]:
    """The tim file's flags after the text checks that need no PINT (wideband TOAs refused)."""
    from axionml.realdata.toas import read_text

    read_text(Path(par), "par")
    flags = scan_tim_flags(read_text(Path(tim), "tim"))
    check_narrowband(flags, Path(tim).name)
    return flags


def check_flag_value(pairs: Sequence[tuple[Path, Path]], flag: str, flag_value: str) -> None:
    """ConfigError, before any TOA is loaded, when no TOA of ``pairs`` has backend ``flag_value``.

    Only for a named backend (``flag_value`` other than ``auto``) and Tempo2 tim files without INCLUDE
    (the others are checked once PINT has read them).  Unreadable files are left to the full checks.
    """
    from axionml.realdata.toas import read_text

    if flag_value == AUTO:
        return
    seen: list[dict[str, str]] = []
    for _par, tim in pairs:
        try:
            text = read_text(Path(tim), "tim")
        except DataFileError:
            return
        commands = {line.split()[0].upper() for line in text.splitlines() if line.strip()}
        if "INCLUDE" in commands or "FORMAT" not in commands:
            return
        flags = scan_tim_flags(text)
        if flag_value in set(backend_keys(flags, flag).tolist()):
            return
        seen.extend(flags)
    how = "backend key (-group, -g, -sys, -i, -f, else -fe_-be)" if normalise_flag(flag) == AUTO else f"-{flag}"
    raise ConfigError("realdata.grid.flag_value", f"no TOA has {how} {flag_value!r}; the TOAs carry the flags "
                      f"{carried_flags(seen)}", f"auto, or one of the backends {describe_backends(seen, flag)}")


def backend_table(datasets, grids: Mapping[str, object], skipped: Sequence[Mapping[str, str]], flag: str) -> str:
    """The one-screen overview: per pulsar and backend, TOAs, epochs, the grid's channels and band; then
    every backend without a grid, with the reason."""
    from axionml.realdata.epochs import cluster_epochs

    lines = [f"{'pulsar':<12} {'backend':<22} {'TOAs':>6} {'epochs':>6} {'chan':>5} {'width MHz':>9} {'band MHz':>15}"]
    for data in datasets:
        keys = backend_keys(data.flags, flag)
        for value in sorted(set(keys.tolist()) - {""}):
            sel = keys == value
            grid = grids.get(value)
            n_ep = int(cluster_epochs(np.asarray(data.mjd)[sel], getattr(grid, "epoch_gap_days", 0.5)).max()) + 1
            if grid is None:
                chan = width = band = "-"
            else:
                chan, width = str(grid.n_chan), f"{grid.channel_width_hz / 1e6:.4g}"
                band = f"{grid.freqs_hz[0] / 1e6:.0f}-{grid.freqs_hz[-1] / 1e6:.0f}"
            lines.append(f"{data.psr[:12]:<12} {value[:22]:<22} {int(sel.sum()):>6} {n_ep:>6} {chan:>5} {width:>9} "
                         f"{band:>15}")
    for item in skipped:
        what = " ".join(str(item[k]) for k in ("psr", "backend") if k in item) or str(item.get("par", ""))
        lines.append(f"skipped {what}: {item.get('reason', '')}")
    return "\n".join(lines)


def analysis_line(result, limits: Sequence[Mapping[str, object]]) -> str:
    """One line per analysis: epochs, the optimal detector's k/N positive beside its simulated-null FPR,
    and the persistent 95% limits on 1/f_a at the three reported masses (physical convention)."""
    scores, threshold = result.scores["optimal"], result.thresholds["optimal"]
    k, n = int(np.sum(scores > threshold)), int(scores.size)
    null_fpr = float(np.mean(result.null_scores["optimal"] > threshold))
    three = [r for r in result.summary.get("limits_at_three_masses", []) if r.get("convention") == "physical"]
    lim = ", ".join(f"{r['persistent_inv_fa_95_gev']:.3g} at {r['resonance_hz'] / 1e6:.0f} MHz" for r in three)
    gate = result.summary.get("whiteness_gate", "pass")
    return (f"{result.psr} {result.flag_value}: {n} epochs x {result.curves.freqs_hz.size} chan; optimal "
            f"{k}/{n} positive vs null FPR {null_fpr:.1%}; persistent 1/f_a < {lim or 'n/a'} GeV^-1"
            + ("" if gate == "pass" else f"; whiteness gate: {str(gate)[:60]}"))
