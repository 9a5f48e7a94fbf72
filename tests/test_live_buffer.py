"""The live EEG buffer: windows by sample index, gaps and NaN refused, memory bounded."""

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.bci.live.buffer import SampleBuffer, WindowRefused

FS = 200.0


def _stream(n, n_channels=3, t0=100.0, skip=()):
    """``n`` samples at FS, stamps from ``t0``; the indices in ``skip`` are dropped."""
    stamps = t0 + np.arange(n) / FS
    x = np.arange(n * n_channels, dtype=float).reshape(n, n_channels)
    keep = np.setdiff1d(np.arange(n), np.asarray(skip, int))
    return x[keep], stamps[keep]


def test_windows_in_any_chunking_equal_the_samples_pushed():
    x, t = _stream(1000)
    for chunk in (1, 7, 64, 1000):
        buf = SampleBuffer(3, 1 / FS, capacity_s=10)
        for i in range(0, 1000, chunk):
            buf.extend(x[i:i + chunk], t[i:i + chunk])
        assert buf.n_received == 1000 and buf.n_gaps == 0
        np.testing.assert_array_equal(buf.window(250, 100), x[250:350].T)
        # the span received (what a soak counts lost samples against), past the ring
        assert (buf.first_stamp, buf.last_stamp) == (t[0], t[-1])


def test_index_at_searches_the_ring_as_a_sorted_copy_of_the_kept_stamps_would():
    """index_at searches the ring's two runs in place; it must find what a search of the
    kept stamps in order finds, whatever the ring's wrap, with jittered stamps and gaps."""
    rng = np.random.default_rng(8)
    x, t = _stream(5000, skip=rng.choice(5000, 40, replace=False))
    t = t + rng.uniform(-0.2, 0.2, len(t)) / FS  # jitter, still increasing
    assert np.all(np.diff(t) > 0)
    buf = SampleBuffer(3, 1 / FS, capacity_s=3.0)  # 600 samples: wraps many times
    for i in range(0, len(t), 37):
        buf.extend(x[i:i + 37], t[i:i + 37])
        first = buf.first_kept
        kept = t[first:buf.n_received]
        for query in rng.uniform(kept[0] - 0.1, kept[-1] + 0.05, 30):
            earliest = query - 0.5 / FS
            want = None if kept[-1] < earliest else first + int(np.searchsorted(kept,
                                                                                earliest))
            assert buf.index_at(query) == want, (i, query)
        assert buf.index_at(kept[-1]) == buf.n_received - 1
        assert buf.index_at(kept[0]) == first


def test_index_at_finds_the_nearest_sample_whatever_a_small_clock_offset():
    x, t = _stream(400)
    buf = SampleBuffer(3, 1 / FS)
    buf.extend(x, t)
    assert buf.index_at(t[123]) == 123
    # a marker on a sample's time, seen through another inlet's clock correction
    assert buf.index_at(t[123] + 20e-6) == 123 and buf.index_at(t[123] - 20e-6) == 123
    assert buf.index_at(t[123] + 0.4 / FS) == 123
    assert buf.index_at(t[123] + 0.6 / FS) == 124
    assert buf.index_at(t[-1] + 0.4 / FS) == len(t) - 1
    assert buf.index_at(t[-1] + 1.0) is None  # not arrived yet
    assert buf.stamp(123) == t[123]


def test_a_window_whose_end_has_not_arrived_is_none_then_complete():
    x, t = _stream(300)
    buf = SampleBuffer(3, 1 / FS)
    buf.extend(x[:200], t[:200])
    assert buf.window(150, 100) is None
    buf.extend(x[200:], t[200:])
    np.testing.assert_array_equal(buf.window(150, 100), x[150:250].T)


def test_a_gap_inside_the_window_is_refused_with_its_length():
    x, t = _stream(600, skip=range(300, 340))  # 40 samples dropped by the source
    buf = SampleBuffer(3, 1 / FS)
    buf.extend(x, t)
    assert buf.n_gaps == 1
    with pytest.raises(WindowRefused, match=r"205 ms gap"):
        buf.window(250, 100)  # running indices: the gap lies between 299 and 300
    assert buf.window(0, 300) is not None  # before it: fine
    assert buf.window(300, 200) is not None  # after it: fine


def test_nan_or_infinite_samples_inside_the_window_are_refused():
    x, t = _stream(400)
    x[210, 1] = np.nan
    x[215, 0] = np.inf
    buf = SampleBuffer(3, 1 / FS)
    buf.extend(x, t)
    with pytest.raises(WindowRefused, match="2 NaN or infinite"):
        buf.window(200, 50)
    assert buf.n_bad == 2
    assert buf.window(250, 100) is not None


def test_memory_is_bounded_and_old_windows_are_refused():
    buf = SampleBuffer(3, 1 / FS, capacity_s=2.0)
    x, t = _stream(5000)
    for i in range(0, 5000, 33):
        buf.extend(x[i:i + 33], t[i:i + 33])
    assert buf._data.shape == (400, 3)
    assert buf.first_kept == 4600
    np.testing.assert_array_equal(buf.window(4700, 300), x[4700:5000].T)
    with pytest.raises(WindowRefused, match="older than the buffer keeps"):
        buf.window(4500, 200)
    with pytest.raises(WindowRefused, match="no longer kept"):
        buf.stamp(10)
    data, stamps = buf.latest(50)
    np.testing.assert_array_equal(data, x[4950:].T)
    np.testing.assert_array_equal(stamps, t[4950:])


def test_a_chunk_longer_than_the_ring_keeps_its_last_samples():
    buf = SampleBuffer(3, 1 / FS, capacity_s=1.0)
    x, t = _stream(1000)
    buf.extend(x, t)
    assert buf.n_received == 1000
    np.testing.assert_array_equal(buf.window(800, 200), x[800:].T)


@pytest.mark.parametrize("shape", [(10,), (10, 2), (10, 4)])
def test_samples_of_the_wrong_shape_are_refused(shape):
    with pytest.raises(InputError, match=r"shape \(n, 3\)"):
        SampleBuffer(3, 1 / FS).extend(np.zeros(shape), np.zeros(10))


def test_arrival_times_are_kept_per_sample():
    x, t = _stream(100)
    buf = SampleBuffer(3, 1 / FS)
    buf.extend(x[:50], t[:50], arrival_s=5.0)
    buf.extend(x[50:], t[50:])
    assert buf.arrival(49) == 5.0 and np.isnan(buf.arrival(50))
