"""The per-epoch projection of a real grid's offset/DM/FD terms: the design, the hat matrices, the whitening."""

from __future__ import annotations

import numpy as np
import pytest

from axionml.denoise.epoch_projection import Nuisance, whiten_epochs
from axionml.exceptions import ConfigError

FREQS_HZ = 1.1495e9 + 1.25e7 * np.arange(50)


@pytest.mark.parametrize("kwargs, field", [({"terms": ("dm",)}, "terms"), ({"terms": ("offset", "x")}, "terms"),
                                           ({"terms": ("offset", "offset")}, "terms"),
                                           ({"terms": ("offset", "fd"), "fd_order": 5}, "fd_order")])
def test_bad_terms_name_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=f"realdata.nuisance.{field}"):
        Nuisance(**kwargs)


def test_hat_matrices_have_the_terms_as_trace_and_ignore_masked_channels():
    nuisance = Nuisance(("offset", "dm", "fd"), fd_order=2)
    assert nuisance.n_params == 4 and nuisance.design(FREQS_HZ).shape == (50, 4)
    rng = np.random.default_rng(0)
    mask = rng.random((6, 50)) > 0.2
    hat = nuisance.hat(FREQS_HZ, rng.uniform(1, 2, (6, 50)), mask)
    assert np.allclose(np.trace(hat, axis1=1, axis2=2), 4.0) and np.all(hat[~mask] == 0)
    with pytest.raises(ConfigError, match="mask"):
        nuisance.hat(FREQS_HZ, np.ones((1, 50)), np.r_[np.ones(4), np.zeros(46)].astype(bool)[None])


def test_whiten_epochs_projects_out_the_nuisance_terms():
    rng = np.random.default_rng(3)
    nuisance = Nuisance(("offset", "dm"))
    mask = rng.random((20, 50)) > 0.1
    scale = rng.uniform(1.0, 2.0, size=mask.shape)
    resid = scale * rng.standard_normal(mask.shape) + (nuisance.design(FREQS_HZ) @ rng.normal(size=(2, 20))).T
    x = whiten_epochs(nuisance, FREQS_HZ, resid, scale, mask)
    plain = whiten_epochs(nuisance, FREQS_HZ, np.where(mask, resid - (nuisance.design(FREQS_HZ) @ [[1.0], [2.0]]).T,
                                                       0.0), scale, mask)
    assert np.allclose(x, plain) and np.all(x[~mask] == 0)                 # offset/DM changes are invisible
    groups = np.repeat(np.arange(4), 5)
    same = np.repeat(mask[::5], 5, axis=0), np.repeat(scale[::5], 5, axis=0)
    assert np.allclose(whiten_epochs(nuisance, FREQS_HZ, resid, same[1], same[0], groups=groups),
                       whiten_epochs(nuisance, FREQS_HZ, resid, same[1], same[0]))
