"""Figures of the paper, one module per figure, each with ``run(cfg) -> Path``.

Reached from the command line as ``axionml figure <name> [overrides...]``.  Shared helpers
(backend, atomic PNG writing) live in :mod:`axionml.figures.style`.
"""
