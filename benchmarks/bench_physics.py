"""Benchmark: the sensitivity boundary 1/f_a,min(m_a) for 200 masses over the 115 GHz band at 100 kHz.

Run:  .venv/bin/python benchmarks/bench_physics.py [--chunk 4096] [--masses 200]

Prints, per convention, the wall time and the peak traced memory (tracemalloc, which sees NumPy's
allocations) of ``max_delay_over_band`` + ``boundary_inv_fa_gev`` on the 1,150,000-channel grid
1-116 GHz, the time of the exact ``method="candidates"`` shortcut and its agreement with the scan,
and the boundary at m_a = 1e-5 eV for both paper scenarios.
"""

from __future__ import annotations

import argparse
import resource
import time
import tracemalloc

import numpy as np

from axionml.physics import ChannelGrid, PhysicsSettings, boundary_inv_fa_gev, max_delay_over_band


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--masses", type=int, default=200)
    parser.add_argument("--chunk", type=int, default=4096)
    args = parser.parse_args()
    masses = np.geomspace(1e-11, 10.0, args.masses)
    future = ChannelGrid(1e9, 1.16e11, 1e5)
    current = ChannelGrid(1e9, 2e9, 1e5)
    print(f"grid: {future.n_chan:,} channels (1-116 GHz at 100 kHz), {masses.size} masses, chunk {args.chunk}")
    for convention in ("physical", "paper"):
        physics = PhysicsSettings(convention=convention)
        tracemalloc.start()
        start = time.perf_counter()
        t_unit = max_delay_over_band(masses, future, physics, chunk_channels=args.chunk)
        boundary = boundary_inv_fa_gev(t_unit, 1e-19)
        wall = time.perf_counter() - start
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        print(f"{convention:>8}: scan wall {wall:.2f} s, peak traced memory {peak / 2**20:.1f} MiB, "
              f"min boundary {np.min(boundary):.3g} GeV^-1")
        start = time.perf_counter()
        fast = max_delay_over_band(masses, future, physics, method="candidates")
        fast_wall = time.perf_counter() - start
        agree = np.max(np.abs(fast / t_unit - 1))
        print(f"{'':>8}  candidates wall {fast_wall * 1e3:.2f} ms, max relative difference to the scan {agree:.1e}")
        at = np.array([1e-5])
        red = boundary_inv_fa_gev(max_delay_over_band(at, future, physics), 1e-19)[0]
        pink = boundary_inv_fa_gev(max_delay_over_band(at, current, physics), 1e-8)[0]
        print(f"{'':>8}  1/f_a,min(1e-5 eV): 1e-8 s over 1-2 GHz {pink:.4g} GeV^-1, "
              f"1e-19 s over 1-116 GHz {red:.4g} GeV^-1")
    print(f"process max RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
