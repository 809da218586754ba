"""Real pulsar-timing data (par/tim pairs) turned into masked per-epoch curves, a noise model fitted to
them, detectors that honour masks and the timing fit's nuisance terms, and the 1/f_a limit they imply.

Modules, one job each:

* :mod:`~axionml.realdata.toas` — read and check one par/tim pair with PINT, offline; residuals (s).
* :mod:`~axionml.realdata.epochs` — cut the TOAs of one receiver/backend into epochs on a channel grid (masks).
* :mod:`~axionml.realdata.noise` — the noise model fitted to the real residuals; whitening; simulated nulls.
* :mod:`~axionml.realdata.detect` — peak search and Bayes-optimal detector on masked, projected curves.
* :mod:`~axionml.realdata.limits` — injected-signal efficiency and the 95% upper limit on 1/f_a.

From the core: the per-epoch projection of the offset/DM/FD terms (:mod:`axionml.denoise.epoch_projection`)
and the real-grid simulation level that trains a network on a real data set's grid
(:mod:`axionml.simulate.realgrid`, :mod:`axionml.denoise.realgrid`).
"""
