import numpy as np
import pytest

from armrl.disturbance import RandomDisturbance, SinusoidalDisturbance
from armrl.reference import Sinusoid, Step


def test_sinusoid_derivatives_and_exosystem(rng):
    ref = Sinusoid(
        np.array([3.0, 1.0]), np.array([1.0, 2.5]), np.array([0.0, 0.3]), np.array([0.0, -1.0])
    )
    h = 1e-5
    for t in rng.uniform(0, 10, 5):
        q, dq, ddq = ref(t)
        np.testing.assert_allclose(dq, (ref(t + h)[0] - ref(t - h)[0]) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(ddq, (ref(t + h)[1] - ref(t - h)[1]) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(ref.accel(q, dq), ddq, atol=1e-12)


def test_step_is_constant():
    ref = Step(np.array([2.0, 3.0]))
    q, dq, ddq = ref(4.2)
    np.testing.assert_array_equal(q, [2.0, 3.0])
    assert not dq.any() and not ddq.any() and not ref.accel(q, dq).any()


def test_random_disturbance_stays_in_range_with_bounded_rate():
    d = RandomDisturbance(np.zeros(2), np.full(2, 10.0), hold=0.5, duration=20.0, seed=3)
    t = np.arange(0, 20, 1e-3)
    values = np.array([d(ti) for ti in t])
    assert values.min() >= 0.0 and values.max() <= 10.0
    zeta1, zeta2 = d.bounds()
    assert zeta1 == 10.0 and zeta2 == pytest.approx(np.pi * 10 / 1.0)
    rate = np.abs(np.diff(values, axis=0)).max() / 1e-3
    assert rate <= zeta2 * 1.001
    # it uses its whole range, and the same seed gives the same draw
    assert values.max() - values.min() > 5.0
    again = RandomDisturbance(np.zeros(2), np.full(2, 10.0), hold=0.5, duration=20.0, seed=3)
    np.testing.assert_array_equal(again(7.3), d(7.3))


def test_sinusoidal_disturbance_bounds_and_batch():
    d = SinusoidalDisturbance(
        np.array([50.0, 50.0]), np.ones(2), np.array([0, np.pi / 2]), np.zeros(2)
    )
    assert d.bounds() == (50.0, 50.0)
    times = np.array([0.1, 0.2, 0.35])
    np.testing.assert_allclose(d.at(times), np.array([d(t) for t in times]))
