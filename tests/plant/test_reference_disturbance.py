import numpy as np
import pytest
from conftest import SCENARIOS

from armrl.control.reference import Sinusoid, Step
from armrl.plant.disturbance import RandomDisturbance, SinusoidalDisturbance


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


def test_a_blended_reference_starts_at_the_robot_and_joins_the_nominal():
    from armrl.control.reference import Blend, Sinusoid

    nominal = Sinusoid(np.array([1.0, 2.0]), np.array([1.0, 2.0]), np.zeros(2), np.zeros(2))
    blend = Blend(nominal, 2.0)
    np.testing.assert_array_equal(blend(0.3)[0], nominal(0.3)[0])  # not anchored yet
    q0, dq0 = np.array([0.5, -1.0]), np.array([0.3, 0.0])
    blend.anchor(0.0, q0, dq0)
    q, dq, _ = blend(0.0)
    np.testing.assert_allclose(q, q0) and np.testing.assert_allclose(dq, dq0)
    for t in (2.0, 3.5):
        np.testing.assert_allclose(np.concatenate(blend(t)), np.concatenate(nominal(t)))
    h = 1e-6
    for t in (0.3, 1.0, 1.7):  # velocity and acceleration are the derivatives
        fd_v = (blend(t + h)[0] - blend(t - h)[0]) / (2 * h)
        fd_a = (blend(t + h)[1] - blend(t - h)[1]) / (2 * h)
        np.testing.assert_allclose(fd_v, blend(t)[1], atol=1e-7)
        np.testing.assert_allclose(fd_a, blend(t)[2], atol=1e-6)


def test_a_sum_of_disturbances_adds_values_and_bounds():
    from armrl.plant.disturbance import RandomDisturbance, SinusoidalDisturbance, SumDisturbance

    a = SinusoidalDisturbance(np.array([1.0, 2.0]), np.ones(2), np.zeros(2), np.zeros(2))
    b = RandomDisturbance(np.array([-1.0, 0.0]), np.array([1.0, 3.0]), 0.5, 5.0, 3)
    total = SumDisturbance((a, b))
    times = np.linspace(0, 4, 41)
    np.testing.assert_allclose(total.at(times), a.at(times) + b.at(times))
    z1, z2 = total.joint_bounds()
    np.testing.assert_allclose(z1, a.joint_bounds()[0] + b.joint_bounds()[0])
    assert np.all(np.abs(total.at(np.linspace(0, 4, 4001))) <= z1 + 1e-12)
    rate = np.abs(np.diff(total.at(np.linspace(0, 4, 40001)), axis=0)) / 1e-4
    assert np.all(rate <= z2 + 1e-6)


def test_fractions_of_the_effort_limit_follow_the_robot():
    import armrl

    sc = armrl.load_scenario(SCENARIOS / "track.toml", robot="panda")
    effort = armrl.load_robot("panda", lock=sc.lock).effort
    sine, levels = sc.disturbance.params["parts"]
    np.testing.assert_allclose(sine.params["amplitude"], 0.05 * effort)
    np.testing.assert_allclose(levels.params["high"], 0.05 * effort)
    np.testing.assert_allclose(sc.uncertainty.coulomb_friction, 0.005 * effort)
