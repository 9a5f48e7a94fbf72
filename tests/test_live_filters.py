"""Causal filters across chunks equal scipy's and MNE's offline forward pass; quality flags."""

import mne
import numpy as np
import pytest
import scipy.signal

from neurocoach._validate import InputError
from neurocoach.bci.live.filters import (
    StreamingFilter,
    butter_bandpass_sos,
    channel_quality,
    notch_sos,
)

FS = 256.0


@pytest.fixture
def eeg():
    return np.random.default_rng(0).normal(scale=10e-6, size=(4, 3000))


@pytest.mark.parametrize("chunk", [1, 8, 33, 3000])
def test_chunked_equals_scipy_sosfilt_over_the_whole_recording(eeg, chunk):
    sos = np.vstack([notch_sos(50.0, FS), butter_bandpass_sos(0.5, 10.0, FS)])
    f = StreamingFilter(sos, 4)
    y = np.concatenate([f.process(eeg[:, i:i + chunk]) for i in range(0, 3000, chunk)], axis=1)
    np.testing.assert_allclose(y, scipy.signal.sosfilt(sos, eeg, axis=1), rtol=0, atol=1e-18)


def test_the_design_and_the_stream_equal_mne_forward_iir(eeg):
    """MNE's own Butterworth design (order 4, band-pass) and its causal filter_data."""
    params = mne.filter.construct_iir_filter(
        dict(order=4, ftype="butter", output="sos"), [0.5, 10.0], None, FS, "bandpass",
        return_copy=False, phase="forward", verbose=False)
    sos = butter_bandpass_sos(0.5, 10.0, FS, order=4)
    np.testing.assert_allclose(sos, params["sos"], rtol=1e-10, atol=1e-14)
    offline = mne.filter.filter_data(eeg, FS, 0.5, 10.0, method="iir", iir_params=params,
                                     phase="forward", verbose=False)
    f = StreamingFilter(sos, 4)
    y = np.concatenate([f.process(eeg[:, i:i + 8]) for i in range(0, 3000, 8)], axis=1)
    np.testing.assert_allclose(y, offline, rtol=0, atol=1e-15)


def test_notch_removes_the_mains_and_keeps_eeg_band():
    t = np.arange(int(20 * FS)) / FS
    x = (np.sin(2 * np.pi * 50 * t) + np.sin(2 * np.pi * 6 * t))[None]
    f = StreamingFilter(notch_sos(50.0, FS), 1)
    y = f.process(x)[:, int(5 * FS):]
    freqs, p = scipy.signal.welch(y, fs=FS, nperseg=512)
    at = lambda hz: p[0, np.argmin(np.abs(freqs - hz))]  # noqa: E731
    assert at(50) < 1e-3 * at(6)


def test_reset_starts_from_rest_again(eeg):
    sos = butter_bandpass_sos(1.0, 20.0, FS)
    f = StreamingFilter(sos, 4)
    f.process(eeg[:, :500])
    f.reset()
    np.testing.assert_allclose(f.process(eeg[:, 500:]),
                               scipy.signal.sosfilt(sos, eeg[:, 500:], axis=1))


@pytest.mark.parametrize("low, high, match", [(0.0, 10.0, "l_freq_hz"), (5.0, 200.0, "h_freq_hz"),
                                              (12.0, 10.0, "l_freq_hz")])
def test_bad_bands_are_refused_by_name(low, high, match):
    with pytest.raises(InputError, match=match):
        butter_bandpass_sos(low, high, FS)


def test_channel_quality_flags_flat_saturated_and_mains_channels():
    rng = np.random.default_rng(1)
    t = np.arange(int(2 * FS)) / FS
    good = rng.normal(scale=10e-6, size=t.size)
    flat = np.full(t.size, 3e-6) + rng.normal(scale=1e-8, size=t.size)
    saturated = good.copy()
    saturated[100:120] = 900e-6
    mains = good + 200e-6 * np.sin(2 * np.pi * 50 * t)
    report = channel_quality(np.vstack([good, flat, saturated, mains]),
                             ["good", "flat", "sat", "mains"], FS, line_freq_hz=50.0)
    assert [q.flags for q in report] == [[], ["flat"], ["out of range"], ["line noise"]]
    assert report[0].rms_uv == pytest.approx(10.0, rel=0.1)
    # at 60 Hz mains the 50 Hz sine is not mains noise
    assert channel_quality(mains[None], ["m"], FS, line_freq_hz=60.0)[0].flags == []


class _Engine:
    sfreq_hz = FS
    buffer_s = 60.0


@pytest.mark.parametrize("chunk", [1, 7, 256, 2000])
def test_seed001_filtering_restarts_at_the_fault_whatever_the_chunk_size(chunk):
    """A NaN sample and a gap restart the filters where they are: the filtered stream
    and its settling end equal a one-sample-at-a-time pass's (a replay's chunks differ
    from the session's)."""
    from neurocoach.bci.live.config import load_lab_config
    from neurocoach.experiments.live.seed001 import SEED001_CHANNELS, Seed001Live

    config = load_lab_config(None, "seed001")
    n_ch = len(config.pick_channels(SEED001_CHANNELS))
    rng = np.random.default_rng(1)
    x = rng.normal(scale=10e-6, size=(2000, n_ch))
    x[700] = np.nan
    t = np.arange(2000) / FS
    t[1200:] += 0.5  # a gap: 128 samples lost

    def run(size):
        p = Seed001Live(config, 0, _Engine())
        for i in range(0, 2000, size):
            p.on_eeg(x[i:i + size], t[i:i + size])
        return p.filtered.latest(2000)[0], p.settle_until

    y_one, settle_one = run(1)
    y, settle = run(chunk)
    np.testing.assert_allclose(y, y_one, rtol=0, atol=1e-18)
    assert np.isnan(y[:, 700]).all() and np.isfinite(y[:, 701]).all()
    assert settle == settle_one == 1200 + int(round(3.0 * FS))
    # the samples before the NaN are those of a clean pass: no restart reaches back
    clean = Seed001Live(config, 0, _Engine())
    clean.on_eeg(x[:700], t[:700])
    np.testing.assert_allclose(y[:, :700], clean.filtered.latest(700)[0], rtol=0, atol=1e-18)
