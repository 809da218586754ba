"""Power-law red noise in PINT's PLRedNoise convention."""

import numpy as np
import pytest

from axionml.exceptions import ConfigError
from axionml.simulate.rednoise import NoiseModel, PowerLawRedNoise

EPOCHS = 55000.0 + 14.0 * np.arange(64)


def test_basis_and_weights_match_pint():
    from pint.models.noise_model import create_fourier_design_matrix, get_rednoise_freqs, powerlaw

    rn = PowerLawRedNoise(-13.0, 3.5, 20)
    t_s = (EPOCHS - EPOCHS[0]) * 86400.0
    f = get_rednoise_freqs(t_s, 20)
    assert np.allclose(rn.frequencies_hz(EPOCHS), f, rtol=1e-12)
    assert np.allclose(rn.basis(EPOCHS), create_fourier_design_matrix(t_s, f), atol=1e-12)
    df = np.diff(np.concatenate([[0], f]))
    assert np.allclose(rn.weights_s2(EPOCHS), powerlaw(f.repeat(2), 1e-13, 3.5) * df.repeat(2), rtol=1e-12)
    assert rn.par_parameters() == {"TNREDAMP": -13.0, "TNREDGAM": 3.5, "TNREDC": 20}


def test_sample_statistics_follow_covariance():
    rn = PowerLawRedNoise(-13.0, 3.0, 30)
    rng = np.random.default_rng(1)
    draws = np.array([rn.sample(EPOCHS, rng) for _ in range(4000)])
    cov = rn.covariance_s2(EPOCHS)
    # variance at each epoch within 3σ of the sample-variance error (√(2/n) ≈ 2.2 %)
    assert np.allclose(draws.var(axis=0), np.diag(cov), rtol=0.08)
    # neighbouring epochs are strongly correlated (red)
    corr = cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1])
    assert corr > 0.9
    assert np.corrcoef(draws[:, 0], draws[:, 1])[0, 1] == pytest.approx(corr, abs=0.02)


def test_amplitude_scaling_and_determinism():
    a = PowerLawRedNoise(-13.0, 3.0, 10).sample(EPOCHS, np.random.default_rng(5))
    b = PowerLawRedNoise(-12.0, 3.0, 10).sample(EPOCHS, np.random.default_rng(5))
    assert np.allclose(b, 10 * a)
    assert np.array_equal(a, PowerLawRedNoise(-13.0, 3.0, 10).sample(EPOCHS, np.random.default_rng(5)))


def test_noise_model_switches():
    off = NoiseModel(red_noise=False)
    assert np.array_equal(off.sample_red_noise(EPOCHS, np.random.default_rng(0)), np.zeros(64))
    on = NoiseModel()
    assert np.std(on.sample_red_noise(EPOCHS, np.random.default_rng(0))) > 1e-8


@pytest.mark.parametrize("kwargs, field", [({"radiometer_scale": -1.0}, "noise.radiometer_scale"),
                                           ({"n_harmonics": 0}, "noise.n_harmonics"),
                                           ({"log10_amplitude": float("inf")}, "noise.log10_amplitude"),
                                           ({"radiometer": "false"}, "noise.radiometer"),
                                           ({"red_noise": "no"}, "noise.red_noise"),
                                           ({"radiometer_scale": True}, "noise.radiometer_scale")])
def test_bad_noise_config(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        NoiseModel(**kwargs)


def test_bad_epochs():
    with pytest.raises(ConfigError, match="epochs_mjd"):
        PowerLawRedNoise().sample(np.array([55000.0]), np.random.default_rng(0))
