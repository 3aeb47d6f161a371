import math

import numpy as np
import pytest

from gestures.filters import OneEuroFilter


def test_constant_signal_is_unchanged():
    f = OneEuroFilter(1.0, 0.3)
    out = [f(i / 30, [5.0, -2.0]) for i in range(30)]
    assert np.allclose(out[-1], [5.0, -2.0])


def test_noise_is_reduced_at_rest():
    rng = np.random.default_rng(0)
    f = OneEuroFilter(1.0, 0.3)
    raw = 100 + rng.normal(0, 2.0, 300)
    out = np.array([f(i / 30, v, scale=50.0) for i, v in enumerate(raw)])
    assert out[30:].std() < 0.4 * raw[30:].std()


def test_beta_cuts_lag_on_fast_motion():
    # a 2 Hz swing: with beta the filtered amplitude stays close to the raw one
    def amp(beta):
        f = OneEuroFilter(1.0, beta)
        xs = [float(f(i / 60, 100 * math.sin(2 * math.pi * 2 * i / 60), scale=100.0)) for i in range(240)]
        return np.ptp(xs[120:]) / 200

    assert amp(0.0) < 0.7
    assert amp(0.5) > 0.85


def test_time_must_not_go_back():
    f = OneEuroFilter()
    f(1.0, 0.0)
    f(1.1, 1.0)
    with pytest.raises(ValueError):
        f(1.05, 1.0)


def test_bad_parameters():
    with pytest.raises(ValueError):
        OneEuroFilter(min_cutoff=0.0)
