"""A tiny inline par/tim pair (isolated pulsar, Tempo2 TOAs on a 4-channel grid)."""

from __future__ import annotations

PAR = """PSR J1000+1000
RAJ 10:00:00.0
DECJ 10:00:00.0
F0 100.0 1
F1 -1e-15
PEPOCH 55000
DM 10.0
EPHEM DE421
UNITS TDB
"""


def tim_text(n_epochs: int = 3, freqs_mhz=(1400.0, 1410.0, 1420.0, 1430.0), skip: dict | None = None) -> str:
    """Tempo2 TOAs: ``n_epochs`` epochs 10 days apart, one TOA per channel, ``-f L`` flags;
    ``skip`` = {epoch: channel index} leaves that channel out of that epoch."""
    lines = ["FORMAT 1"]
    for e in range(n_epochs):
        for k, f in enumerate(freqs_mhz):
            if skip and skip.get(e) == k:
                continue
            mjd = 55000.0 + 10.0 * e + 0.001 * k
            lines.append(f"toa{e}_{k} {f:.3f} {mjd:.15f}   1.000  ao  -f L")
    return "\n".join(lines) + "\n"


