"""The PsrSigSim 1.0.1 / numpy 2.4 compatibility layer: each known trap and its fix."""

import numpy as np
import pytest
from astropy import units as u

from axionml.physics import PINT_DISPERSION_CONSTANT_S_HZ2, dispersion_delay_s
from axionml.simulate import psrsigsim_compat as compat
from axionml.simulate.observation import Observation
from axionml.simulate.pulsar import PSRSIGSIM_J1713_PROFILE, Pulsar

N_ODD = 3543  # J1933-6211 at 1 MHz


def _gaussian(n, centre, width):
    x = np.arange(n)
    return np.exp(-0.5 * (((x - centre + n / 2) % n - n / 2) / width) ** 2)


def test_psrsigsim_shift_t_shortens_odd_rows_and_ours_does_not():
    compat.quiet_import_psrsigsim()
    from psrsigsim.utils.utils import shift_t

    row = _gaussian(N_ODD, 1000.0, 40.0)
    assert shift_t(row, 10.5).shape == (N_ODD - 1,)  # the trap, still present upstream
    shifted = compat.fourier_shift(row, 10.5)
    assert shifted.shape == (N_ODD,)
    assert np.allclose(shifted, _gaussian(N_ODD, 1010.5, 40.0), atol=1e-9)


@pytest.mark.parametrize("n", [64, 65])
def test_fourier_shift_integer_is_roll_and_vectorised(n):
    rows = np.random.default_rng(0).standard_normal((3, n))
    out = compat.fourier_shift(rows, np.array([0.0, 3.0, -5.0]))
    for row, got, s in zip(rows, out, (0, 3, -5)):
        assert np.allclose(got, np.roll(row, s), atol=1e-12)


def test_filterbank_signal_uses_channel_centres():
    obs = Observation()
    centre = obs.tile_centres_hz()[3]
    signal = compat.filterbank_signal(centre, obs.tile_width_hz, obs.channels_per_tile, obs.sample_rate_hz)
    got = signal.dat_freq.to_value(u.Hz)
    assert got.shape == (32,)
    assert np.allclose(got, obs.freqs_hz[96:128], rtol=0, atol=1e-3)


def test_data_profile_needs_nchan_and_keeps_input():
    compat.quiet_import_psrsigsim()
    from psrsigsim.pulsar import DataProfile

    psr = Pulsar(profile=PSRSIGSIM_J1713_PROFILE)
    raw = np.load(psr.profile_path())
    assert raw.min() < 0  # the bundled profile has negative noise samples
    profile = compat.make_profile(psr, 4)
    profile.init_profiles(512, 4)
    assert profile.profiles.shape == (4, 512)
    assert np.load(psr.profile_path()).min() == raw.min()  # file content untouched
    upstream = DataProfile(raw.copy())  # upstream trap: without Nchan a 1-D profile has one channel
    upstream.init_profiles(512, 4)
    assert upstream.profiles.shape == (1, 512)
    clipped_in_place = raw.copy()
    DataProfile(clipped_in_place)
    assert clipped_in_place.min() == 0.0  # ...and it clips the caller's array in place


def _render(pss_pulsar, n_chan=2):
    obs = Observation()
    signal = compat.filterbank_signal(obs.tile_centres_hz()[0], obs.tile_width_hz, n_chan, obs.sample_rate_hz)
    with compat.global_numpy_seed(np.random.default_rng(0)):
        pss_pulsar.make_pulses(signal, tobs=1.0)
    return np.asarray(pss_pulsar.Profiles.profiles[0], dtype=float)


def _peak_phase_bins(profile):
    spec = np.fft.rfft(profile)
    return (-np.angle(spec[1]) / (2 * np.pi) * profile.size) % profile.size


def test_reused_pulsar_drifts_fresh_pulsar_does_not():
    psr = Pulsar()
    first = _render(compat.fresh_psrsigsim_pulsar(psr, 2))
    second = _render(compat.fresh_psrsigsim_pulsar(psr, 2))
    assert np.array_equal(first, second)
    reused = compat.fresh_psrsigsim_pulsar(psr, 2)
    a, b = _render(reused), _render(reused)
    drift = _peak_phase_bins(b) - _peak_phase_bins(a)
    assert abs(drift) > 0.2  # upstream trap: ≈ half a 1 µs bin per reuse


def test_dispersing_ism_delays_odd_rows_by_dm_and_extra():
    obs = Observation()
    signal = compat.filterbank_signal(obs.tile_centres_hz()[0], obs.tile_width_hz, 4, obs.sample_rate_hz)
    signal._data = np.tile(_gaussian(N_ODD, 500.0, 30.0), (4, 1)).astype(np.float32)
    signal._nsamp = N_ODD
    extra = np.array([0.0, 5e-6, -7e-6, 0.0])
    compat.dispersing_ism().disperse(signal, 11.52, extra_delay_s=extra)
    assert signal.data.shape == (4, N_ODD)
    freqs = signal.dat_freq.to_value(u.Hz)
    expected_s = dispersion_delay_s(freqs, 11.52, constant="pint") + extra
    assert np.allclose(signal.delay.to_value(u.s), expected_s, rtol=1e-12)
    for row, delay in zip(signal.data, expected_s):
        want = _gaussian(N_ODD, 500.0 + delay * obs.sample_rate_hz, 30.0)
        assert np.allclose(row, want, atol=1e-5)
    with pytest.raises(ValueError, match="already been dispersed"):
        compat.dispersing_ism().disperse(signal, 11.52)


def test_pint_dispersion_constant_is_pints_and_psrsigsims():
    from pint import DMconst
    from psrsigsim.utils.constants import DM_K

    unit = u.s * u.MHz**2 * u.cm**3 / u.pc
    assert PINT_DISPERSION_CONSTANT_S_HZ2 / 1e12 == pytest.approx(DMconst.to_value(unit), rel=1e-12)
    assert PINT_DISPERSION_CONSTANT_S_HZ2 / 1e12 == pytest.approx(DM_K.to_value(unit), rel=1e-12)
    assert dispersion_delay_s(np.array([1e9]), 11.52, constant="pint")[0] == pytest.approx(11.52 / 2.41e-4 / 1e6)


def test_numpy_trapz_alias_is_temporary_and_idempotent():
    had = hasattr(np, "trapz")
    with compat.numpy_trapz_alias():
        with compat.numpy_trapz_alias():
            assert np.trapz(np.ones(3)) == pytest.approx(2.0)
        assert hasattr(np, "trapz")
    assert hasattr(np, "trapz") == had


def test_null_pulses_runs_on_numpy_2_4():
    psr = Pulsar()
    pss = compat.fresh_psrsigsim_pulsar(psr, 2)
    obs = Observation()
    signal = compat.filterbank_signal(obs.tile_centres_hz()[0], obs.tile_width_hz, 2, obs.sample_rate_hz)
    with compat.global_numpy_seed(np.random.default_rng(1)):
        pss.make_pulses(signal, tobs=1.0)
    peak_before = float(signal.data.max())
    compat.null_pulses(pss, signal, 1.0, np.random.default_rng(2))  # every (single) sub-int nulled
    assert float(signal.data.max()) < 0.5 * peak_before


def test_global_numpy_seed_is_deterministic_and_restores_state():
    np.random.seed(123)
    expected_next = np.random.random()
    np.random.seed(123)
    with compat.global_numpy_seed(np.random.default_rng(7)):
        a = np.random.random(3)
    assert np.random.random() == expected_next
    with compat.global_numpy_seed(np.random.default_rng(7)):
        b = np.random.random(3)
    assert np.array_equal(a, b)


def test_fold_noise_parameters_match_psrsigsim_draw():
    from axionml.simulate.radiometer import gain_k_per_jy

    obs, psr = Observation(t_obs_s=60.0), Pulsar()
    compat.quiet_import_psrsigsim()
    from psrsigsim.telescope.telescope import GBT

    signal = compat.filterbank_signal(1.4e9, 50e6, 32, obs.sample_rate_hz)
    pss = compat.fresh_psrsigsim_pulsar(psr, 32)
    with compat.global_numpy_seed(np.random.default_rng(3)):
        pss.make_pulses(signal, tobs=obs.t_obs_s)
        before = np.array(signal.data, dtype=float)
        GBT().systems["Lband_GUPPI"][0].radiometer_noise(signal, pss, gain=gain_k_per_jy(obs), Tsys=35.0 * u.K)
    noise = np.asarray(signal.data, dtype=float) - before
    norm, df = compat.fold_noise_parameters(signal, pss, gain_k_per_jy(obs), 35.0)
    assert noise.mean() == pytest.approx(norm * df, rel=1e-4)
    assert noise.std() == pytest.approx(norm * np.sqrt(2 * df), rel=0.01)


def test_render_pulses_draws_again_on_every_call():
    """render_pulses has side effects: a repeated call must draw new pulses, not be a cached no-op."""
    obs = Observation()
    pss = compat.fresh_psrsigsim_pulsar(Pulsar(), 4)
    signal = compat.filterbank_signal(obs.tile_centres_hz()[0], obs.tile_width_hz, 4, obs.sample_rate_hz)
    with compat.global_numpy_seed(np.random.default_rng(1)):
        compat.render_pulses(pss, signal, obs.t_obs_s)
    first = np.array(signal.data, dtype=float)
    with compat.global_numpy_seed(np.random.default_rng(2)):
        compat.render_pulses(pss, signal, obs.t_obs_s)
    assert not np.array_equal(first, np.asarray(signal.data, dtype=float))
