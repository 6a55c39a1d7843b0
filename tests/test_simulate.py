import dataclasses

import numpy as np
from conftest import SCENARIOS

import armrl
from armrl.scenario import UncertaintySpec


def _case1(**overrides):
    return armrl.load_scenario(SCENARIOS / "paper_case1.toml", **overrides)


def test_same_seed_same_run_other_seed_other_run():
    a = armrl.simulate(_case1(duration=1.0, seed=4), progress=False)
    b = armrl.simulate(_case1(duration=1.0, seed=4), progress=False)
    c = armrl.simulate(_case1(duration=1.0, seed=5), progress=False)
    for key, value in a.series().items():
        np.testing.assert_array_equal(value, b.series()[key], err_msg=key)
    assert not np.array_equal(a.q, c.q)


def test_controller_works_with_a_wrong_model_and_unknown_friction():
    sc = dataclasses.replace(
        _case1(duration=12.0, seed=1),
        uncertainty=UncertaintySpec(
            mass_scale=1.3,
            inertia_scale=0.8,
            viscous_friction=np.array([2.0, 1.0]),
            coulomb_friction=np.array([1.0, 0.5]),
        ),
    )
    controller = armrl.build_controller(sc)
    truth = armrl.load_robot("paper_arm")
    q = np.array([0.3, -0.4])
    assert not np.allclose(controller.robot.mass_matrix(q), truth.mass_matrix(q))
    s = armrl.simulate(sc, controller=controller, progress=False).summary
    assert s["status"] == "ok"
    assert s["tracking"]["settle_time_s"] is not None and s["tracking"]["settle_time_s"] < 6.0


def test_divergence_stops_the_run_and_keeps_what_was_computed():
    sc = _case1(duration=5.0)
    sc = dataclasses.replace(sc, simulation=dataclasses.replace(sc.simulation, max_speed=2.0))
    result = armrl.simulate(sc, progress=False)
    s = result.summary
    assert s["status"] == "diverged" and "exceeds simulation.max_speed = 2" in s["message"]
    assert 0 < s["duration_s"] < 5.0
    assert (
        result.t.size > 0
        and result.t[-1] < s["duration_s"]
        and result.q.shape == (result.t.size, 2)
    )


def test_controller_in_a_users_own_loop():
    """controller.step(t, q, dq) is all a torque loop needs."""
    sc = _case1(duration=2.0)
    controller = armrl.build_controller(sc)
    robot = armrl.load_robot("paper_arm")
    q, dq = np.array([0.0, 3.0]), np.zeros(2)
    dt = controller.period
    for k in range(2000):
        tau = controller.step(k * dt, q, dq)
        ddq = robot.forward_dynamics(q, dq, tau - 50 * np.sin(k * dt))
        dq = dq + dt * ddq
        q = q + dt * dq
    assert np.abs(controller.last.e).max() < 0.05


def test_stiff_joint_damping_splits_the_plant_step():
    """The xArm7's URDF damps joints far faster than 1 ms: the plant integrates in smaller steps."""
    from armrl.build import make_disturbance
    from armrl.simulate import STABLE_DECAY_STEP, Plant

    def plant(robot):
        sc = armrl.load_scenario(SCENARIOS / "ground_truth.toml", robot=robot, duration=0.2)
        return sc, Plant(sc, make_disturbance(sc.disturbance, sc.n, 1.0, 0))

    sc, arm = plant("xarm7")
    rate = arm.damping_rate()  # [1/s]
    assert rate * sc.simulation.dt > 2.8  # RK4 at dt alone would be unstable
    assert arm.h < sc.simulation.dt and arm.h * rate <= STABLE_DECAY_STEP
    q = sc.reference.offset.copy()
    q, dq = arm.advance(0.0, q, np.zeros(sc.n), np.zeros(sc.n), 0.1)  # 0.1 s falling, damped
    assert np.all(np.isfinite(dq)) and np.linalg.norm(dq) < 10.0
    sc, ur5 = plant("ur5")  # no damping in its URDF: the scenario's step as it is
    assert ur5.damping_rate() == 0.0 and ur5.h == sc.simulation.dt
