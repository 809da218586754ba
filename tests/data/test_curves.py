"""CurveSet: the HDF5 contract of DESIGN §3 — round trip, validation, selection, atomic writes."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from axionml.data.curves import SPLIT_TRAIN, SPLIT_VAL, CurveSet
from axionml.exceptions import DataFileError

N_CHAN = 16


def make_set(n: int = 6, *, template: bool = True, seed: int = 0) -> CurveSet:
    rng = np.random.default_rng(seed)
    label = np.array([0, 1] * (n // 2), dtype=np.int8)
    sig = label == 1
    return CurveSet(
        freqs_hz=1e9 + (np.arange(N_CHAN) + 0.5) * 1e6,
        x=rng.standard_normal((n, N_CHAN)),
        sigma_s=np.full(N_CHAN, 2e-6),
        label=label,
        snr_peak=np.where(sig, 1.7, 0.0),
        snr_matched=np.where(sig, 3.1, 0.0),
        m_a_ev=np.where(sig, 1.2e-5, np.nan),
        inv_fa_gev=np.where(sig, 0.5, np.nan),
        tier=np.where(sig, 1, 0),
        split=np.where(np.arange(n) % 3 == 0, SPLIT_VAL, SPLIT_TRAIN),
        template=rng.standard_normal((n, N_CHAN)) * sig[:, None] if template else None,
        attrs={"config_yaml": "seed: 0\n", "seed": 0, "simulator": "analytic", "convention": "physical",
               "tier_names": ["high", "low"], "snr_definition": "peak", "which": "high"},
    )


def test_round_trip_keeps_every_field_and_dtype(tmp_path):
    original = make_set()
    path = original.save(tmp_path / "set.h5")
    loaded = CurveSet.load(path)
    assert len(loaded) == len(original) == 6
    for name in ("freqs_hz", "x", "sigma_s", "label", "snr_peak", "snr_matched", "tier", "split", "template"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(original, name))
    np.testing.assert_array_equal(loaded.m_a_ev, original.m_a_ev)  # NaN positions equal too
    assert loaded.x.dtype == np.float32 and loaded.label.dtype == np.int8 and loaded.tier.dtype == np.int8
    assert loaded.m_a_ev.dtype == np.float64 and loaded.snr_peak.dtype == np.float32
    assert loaded.tier_names == ["high", "low"]
    assert loaded.attrs["simulator"] == "analytic" and loaded.attrs["seed"] == 0
    assert loaded.attrs["version"]
    assert not list(tmp_path.glob("*.tmp"))


def test_round_trip_without_template_and_with_per_curve_sigma(tmp_path):
    original = make_set(template=False)
    original.sigma_s = np.tile(original.sigma_s, (6, 1)) * np.arange(1, 7)[:, None]
    loaded = CurveSet.load(original.save(tmp_path / "s.h5"))
    assert loaded.template is None
    assert loaded.sigma_s.shape == (6, N_CHAN)
    np.testing.assert_array_equal(loaded.sigma_per_curve_s(), original.sigma_s)


@pytest.mark.parametrize(("field", "value", "match"), [
    ("x", "nan", "x"),
    ("freqs_hz", "descending", "freqs_hz"),
    ("label", "two", "label"),
    ("m_a_ev", "label0", "m_a_ev"),
    ("tier", "too_big", "tier"),
    ("sigma_s", "negative", "sigma_s"),
])
def test_constructor_rejects_bad_arrays_naming_the_field(field, value, match):
    cs = make_set()
    kwargs = {name: getattr(cs, name) for name in ("freqs_hz", "x", "sigma_s", "label", "snr_peak", "snr_matched",
                                                    "m_a_ev", "inv_fa_gev", "tier", "split", "template")}
    kwargs["attrs"] = cs.attrs
    if value == "nan":
        kwargs["x"] = kwargs["x"].copy()
        kwargs["x"][2, 3] = np.nan
    elif value == "descending":
        kwargs["freqs_hz"] = kwargs["freqs_hz"][::-1]
    elif value == "two":
        kwargs["label"] = np.full(6, 2)
    elif value == "label0":
        kwargs["m_a_ev"] = np.full(6, 1e-5)
    elif value == "too_big":
        kwargs["tier"] = np.full(6, 5)
    elif value == "negative":
        kwargs["sigma_s"] = -kwargs["sigma_s"]
    with pytest.raises(DataFileError, match=match):
        CurveSet(**kwargs)


def test_load_rejects_missing_field_wrong_dtype_and_garbage(tmp_path):
    path = make_set().save(tmp_path / "a.h5")
    with h5py.File(path, "a") as h5:
        del h5["snr_matched"]
    with pytest.raises(DataFileError, match="snr_matched"):
        CurveSet.load(path)

    path = make_set().save(tmp_path / "b.h5")
    with h5py.File(path, "a") as h5:
        x = h5["x"][()]
        del h5["x"]
        h5["x"] = x.astype(np.float64)
    with pytest.raises(DataFileError, match="x.*float64"):
        CurveSet.load(path)

    path = make_set().save(tmp_path / "c.h5")
    with h5py.File(path, "a") as h5:
        h5["x"][0, 0] = np.inf
    with pytest.raises(DataFileError, match="x"):
        CurveSet.load(path)

    garbage = tmp_path / "garbage.h5"
    garbage.write_bytes(b"not an hdf5 file")
    with pytest.raises(DataFileError, match="garbage.h5"):
        CurveSet.load(garbage)
    with pytest.raises(DataFileError, match="no such file"):
        CurveSet.load(tmp_path / "missing.h5")


def test_failed_save_leaves_no_file(tmp_path):
    cs = make_set()
    del cs.attrs["snr_definition"]
    with pytest.raises(DataFileError, match="attrs"):
        cs.save(tmp_path / "x.h5")
    assert list(tmp_path.iterdir()) == []


def test_subset_split_part_and_concat():
    cs = make_set(8)
    sub = cs.subset([1, 3])
    assert len(sub) == 2 and np.all(sub.label == 1)
    np.testing.assert_array_equal(sub.x, cs.x[[1, 3]])
    np.testing.assert_array_equal(sub.template, cs.template[[1, 3]])
    mask = cs.label == 0
    assert len(cs.subset(mask)) == 4
    val = cs.split_part(SPLIT_VAL)
    assert len(val) == int(np.sum(cs.split == SPLIT_VAL))
    both = CurveSet.concat([cs, sub])
    assert len(both) == 10
    np.testing.assert_array_equal(both.x[8:], sub.x)
    assert both.sigma_s.shape == (N_CHAN,)
    with pytest.raises(DataFileError, match="idx"):
        cs.subset([99])
    other = make_set()
    other.freqs_hz = other.freqs_hz * 1.5
    with pytest.raises(DataFileError, match="freqs_hz"):
        CurveSet.concat([cs, other])


def test_mask_round_trip_subset_concat_and_checks(tmp_path):
    from axionml.data.curves import CurveSet
    from axionml.exceptions import DataFileError

    n, k = 4, 5
    mask = np.ones((n, k), dtype=bool)
    mask[1, 2] = False
    x = np.random.default_rng(0).normal(size=(n, k)).astype(np.float32)
    x[~mask] = 0.0
    fields = dict(freqs_hz=np.arange(1, k + 1) * 1e9, sigma_s=np.ones(k), label=np.zeros(n), snr_peak=np.zeros(n),
                  snr_matched=np.zeros(n), m_a_ev=np.full(n, np.nan), inv_fa_gev=np.full(n, np.nan), tier=np.zeros(n),
                  attrs={"config_yaml": "", "seed": 0, "simulator": "real", "convention": "physical",
                         "tier_names": ["t"], "snr_definition": "peak"})
    cs = CurveSet(x=x, mask=mask, **fields)
    back = CurveSet.load(cs.save(tmp_path / "m.h5"))
    assert np.array_equal(back.mask, mask) and back.subset([1]).mask[0, 2] == np.False_
    both = CurveSet.concat([cs, CurveSet(x=x * 0, **fields)])
    assert both.mask.shape == (2 * n, k) and both.mask[n:].all()
    unmasked = CurveSet(x=x, **fields)
    assert unmasked.mask.dtype == np.bool_ and unmasked.mask.shape == (n, k) and unmasked.mask.all()
    path = unmasked.save(tmp_path / "nomask.h5")
    with h5py.File(path, "r") as h5:
        assert "mask" not in h5                           # all True: not written, the same bytes as before masks
    assert CurveSet.load(path).mask.all() and CurveSet.load(path).mask.shape == (n, k)
    with h5py.File(CurveSet(x=x, mask=np.ones((n, k), bool), **fields).save(tmp_path / "ones.h5"), "r") as h5:
        assert "mask" not in h5                           # an explicit all-True mask is the same set
    with pytest.raises(DataFileError, match="mask"):
        CurveSet(x=np.ones((n, k), dtype=np.float32), mask=mask, **fields)   # data on a masked channel
    with pytest.raises(DataFileError, match="mask"):
        CurveSet(x=x, mask=mask.astype(np.int8), **fields)
