"""Figures of the paper, one module per figure, each drawing from settings objects and arrays into a folder.

Reached from the command line as ``axionml figure <name> [overrides...]`` (:mod:`axionml.commands.figure`
turns the config into the arguments).  Shared helpers (backend, atomic PNG writing) live in
:mod:`axionml.figures.style`.
"""
