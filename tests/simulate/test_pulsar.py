"""Tests of the Pulsar description: config, profiles, bad input."""


import numpy as np
import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from axionml.config import conf_dir
from axionml.exceptions import ConfigError, DataFileError
from axionml.simulate.pulsar import PSRSIGSIM_J1713_PROFILE, Pulsar


def test_config_builds_j1933():
    psr = instantiate(OmegaConf.load(conf_dir() / "pulsar" / "j1933.yaml"))
    assert isinstance(psr, Pulsar)
    assert psr.name == "J1933-6211"
    assert psr.period_s == pytest.approx(3.543e-3)
    assert psr.dm_pc_cm3 == pytest.approx(11.520)
    assert psr.f0_hz == pytest.approx(1 / 3.543e-3)


def test_gaussian_profile_fwhm_is_duty_cycle():
    psr = Pulsar(duty_cycle=0.08, peak_phase=0.3)
    n = 10000
    shape = psr.profile_shape(n)
    assert shape.max() == pytest.approx(1.0)
    assert np.argmax(shape) == pytest.approx(0.3 * n, abs=1)
    assert np.count_nonzero(shape >= 0.5) / n == pytest.approx(0.08, abs=2e-4)


def test_flux_spectrum():
    psr = Pulsar(flux_mjy=2.0, ref_freq_hz=1.4e9, spectral_index=-2.0)
    assert psr.flux_mjy_at(np.array([1.4e9, 2.8e9])) == pytest.approx([2.0, 0.5])


def test_psrsigsim_data_profile_resamples():
    psr = Pulsar(profile=PSRSIGSIM_J1713_PROFILE)
    raw = psr.load_data_profile()
    assert raw.shape == (2048,)
    shape = psr.profile_shape(4096)
    assert shape.max() == pytest.approx(1.0)
    # Fourier resampling keeps the original samples (every second bin at twice the rate)
    assert np.allclose(shape[::2] / shape[::2].max(), raw / raw.max(), atol=1e-9)


def test_missing_profile_file_names_field(tmp_path):
    with pytest.raises(DataFileError, match="pulsar.profile"):
        Pulsar(profile=str(tmp_path / "nope.npy"))


def test_corrupt_profile_file_names_field(tmp_path):
    bad = tmp_path / "bad.npy"
    bad.write_bytes(b"not a numpy file at all")
    psr = Pulsar(profile=str(bad))
    with pytest.raises(DataFileError, match="pulsar.profile"):
        psr.profile_shape(64)


def test_two_dimensional_profile_rejected(tmp_path):
    path = tmp_path / "two_d.npy"
    np.save(path, np.ones((4, 32)))
    with pytest.raises(DataFileError, match="1-D"):
        Pulsar(profile=str(path)).load_data_profile()


@pytest.mark.parametrize("field, value", [("flux_mjy", -1.0), ("period_s", 0.0), ("dm_pc_cm3", -3.0),
                                          ("duty_cycle", 0.7), ("spectral_index", float("nan"))])
def test_bad_values_name_the_field(field, value):
    with pytest.raises(ConfigError, match=f"pulsar.{field}"):
        Pulsar(**{field: value})


@pytest.mark.parametrize("field", ["duty_cycle", "peak_phase"])
def test_non_numeric_shape_parameters_name_the_field(field):
    with pytest.raises(ConfigError, match=f"pulsar\\.{field}"):
        Pulsar(**{field: "abc"})
