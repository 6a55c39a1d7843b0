import dataclasses
import json
import os
import re
import subprocess
import sys
import types

import numpy as np
import pytest
from conftest import SCENARIOS, run_cli

import armrl
from armrl.core.errors import ArmrlError, ScenarioError
from armrl.scenario import UncertaintySpec

CASE1 = SCENARIOS / "paper_case1.toml"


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
    s = armrl.simulate(sc, controller=controller, progress=False).summary.to_dict()
    assert s["status"] == "ok"
    assert s["tracking"]["settle_time_s"] is not None and s["tracking"]["settle_time_s"] < 6.0


def test_divergence_stops_the_run_and_keeps_what_was_computed():
    sc = _case1(duration=5.0)
    sc = dataclasses.replace(sc, simulation=dataclasses.replace(sc.simulation, max_speed=2.0))
    result = armrl.simulate(sc, progress=False)
    s = result.summary.to_dict()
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
    from armrl.plant.base import STABLE_DECAY_STEP
    from armrl.plant.disturbance import make_disturbance
    from armrl.plant.pinocchio_plant import PinocchioPlant

    def plant(robot):
        sc = armrl.load_scenario(SCENARIOS / "ground_truth.toml", robot=robot, duration=0.2)
        return sc, PinocchioPlant.from_scenario(sc, make_disturbance(sc.disturbance, sc.n, 1.0, 0))

    sc, arm = plant("xarm7")
    rate = arm.damping_rate()  # [1/s]
    assert rate * sc.simulation.dt > 2.8  # RK4 at dt alone would be unstable
    assert arm.h < sc.simulation.dt and arm.h * rate <= STABLE_DECAY_STEP
    q = sc.reference.params["offset"].copy()
    q, dq = arm.advance(0.0, q, np.zeros(sc.n), np.zeros(sc.n), 0.1)  # 0.1 s falling, damped
    assert np.all(np.isfinite(dq)) and np.linalg.norm(dq) < 10.0
    sc, ur5 = plant("ur5")  # no damping in its URDF: the scenario's step as it is
    assert ur5.damping_rate() == 0.0 and ur5.h == sc.simulation.dt


def test_a_diverging_run_reports_instead_of_raising(tmp_path):
    # paper mode without the watchdog: seed 4242 used to raise LinAlgError inside the compiled
    # step, seed 3 to fail writing NaN into summary.json
    bare = tmp_path / "bare.toml"
    bare.write_text(f'extends = "{CASE1}"\n[controller]\nwatchdog = false\n')
    for seed in (4242, 3):
        out = tmp_path / str(seed)
        proc = run_cli(
            "run", bare, "--mode", "paper", "--seed", seed, "--out", out, "--no-html",
            "--no-figures",
        )  # fmt: skip
        assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
        summary = json.loads((out / "summary.json").read_text(), parse_constant=_no_constants)
        assert summary["status"] == "diverged"
        assert re.match(r"diverged at t = \d+\.\d{3} s: ", summary["message"])
        assert "not finite" in summary["message"] or "exceeds" in summary["message"]
        with np.load(out / "result.npz", allow_pickle=False) as data:
            assert 0 < data["t"].size and data["t"][-1] <= summary["duration_s"]


def _no_constants(name):
    raise AssertionError(f"summary.json holds {name}")


def test_the_watchdog_turns_the_paper_modes_divergence_into_a_degraded_run():
    sc = armrl.load_scenario(CASE1, mode="paper", seed=4242, duration=5.0)
    r = armrl.simulate(sc, progress=False)
    assert r.summary.status == "degraded" and r.success
    assert r.summary.watchdog["learning_resets"] >= 1
    assert r.summary.watchdog["events"][0]["reason"] in r.summary.message
    assert np.all(np.isfinite(r.tau)) and np.all(np.isfinite(r.q))


def test_a_non_finite_gain_matrix_is_reported_not_raised():
    controller = armrl.build_controller(_case1(duration=0.2))
    controller.watchdog = None  # the bare controller: the loop itself must report it
    controller.learner.gamma_inv[0, 0] = np.inf
    result = armrl.simulate(_case1(duration=0.2), controller=controller, progress=False)
    assert result.summary.to_dict()["status"] == "diverged"
    assert "Gamma" in result.summary.to_dict()["message"]


class Damper:
    """A user's controller: nothing but step()."""

    def __init__(self, n):
        self.n = n

    def step(self, t, q, dq):
        return [-50.0 * v for v in dq]  # a list: the loop takes any sequence of n numbers


def test_any_object_with_step_is_a_controller():
    result = armrl.simulate(_case1(duration=0.5), controller=Damper(2), progress=False)
    s = result.summary.to_dict()
    assert s["status"] == "ok" and s["controller"] == "Damper"
    assert s["critic_weights"] is None and s["branch"] is None and s["cost_u"] is None
    assert result.Wc.shape == (50, 0) and s["tracking"]["max_abs_error_rad"] > 0


@pytest.mark.parametrize(
    "controller, needle",
    [
        (object(), "has no method step"),
        (types.SimpleNamespace(step=lambda t, q, dq: np.zeros(2), period=0.01), "period"),
    ],
)
def test_bad_controllers_are_refused_before_the_run(controller, needle):
    with pytest.raises(ArmrlError, match=needle) as info:
        armrl.simulate(_case1(duration=0.5), controller=controller, progress=False)
    assert "\n" not in str(info.value)


class Chatty:
    """A controller whose step returns words, not torques."""

    def step(self, t, q, dq):
        return ["a", "b"]


class Short:
    """A controller whose step returns one torque for two joints."""

    def step(self, t, q, dq):
        return np.zeros(1)


@pytest.mark.parametrize(
    ("controller", "needle", "faults"),
    [
        (Chatty(), r"Chatty: step\(t, q, dq\) returned list \['a', 'b'\], not numbers", {}),
        (Chatty(), r"controller Chatty: step.* returned list", {"sensor_noise_q": 1e-4}),
        (Short(), r"Short: step\(t, q, dq\) returned shape \(1,\), expected \(2,\)", {}),
    ],
    ids=["words", "words through faults", "short"],
)
def test_a_step_returning_no_torque_is_refused_naming_the_controller(controller, needle, faults):
    sc = armrl.scenario_from_dict({**_case1(duration=0.5).table, "faults": faults})
    with pytest.raises(ArmrlError, match=needle) as info:
        armrl.simulate(sc, controller=controller, progress=False)
    assert "\n" not in str(info.value)


def test_a_basis_without_names_is_refused_when_built():
    from armrl.control.basis import PaperBasis

    class Nameless:
        size = 8

        def __init__(self):
            self._b = PaperBasis()
            self.values, self.grad_s, self.rate = self._b.values, self._b.grad_s, self._b.rate

    sc = _case1(duration=0.5)
    with pytest.raises(ScenarioError, match="learning.basis: .* has no names"):
        armrl.scenario_from_dict(
            {**_case1_data(), "learning": {**_case1_data()["learning"], "basis": Nameless()}},
            source="x",
        )
    assert sc.learning.basis.kind == "paper"


def _case1_data():
    import tomllib

    data = tomllib.loads(CASE1.read_text())
    data["robot"] = "paper_arm"
    data["learning"].pop("exact_weights")
    return data


def test_a_user_basis_prints_no_library_warning(tmp_path):
    # a basis whose grad_s is a non-contiguous view used to make Numba warn about np.dot
    script = tmp_path / "user.py"
    script.write_text(
        "import numpy as np, tomllib, armrl\n"
        "from armrl.control.basis import CustomBasis\n"
        f"data = tomllib.loads(open({str(CASE1)!r}).read())\n"
        "data['robot'] = 'paper_arm'\n"
        "data['duration'] = 0.05\n"
        "data['learning'].pop('exact_weights')\n"
        "def psi(X):\n"
        "    e, s = X[:2], X[2:4]\n"
        "    return np.array([e[0]**2, e[0]*e[1], e[1]**2, s[0]**2, s[0]*s[1], s[1]**2, "
        "e[0]*s[0], e[1]*s[1]])\n"
        "data['learning']['basis'] = CustomBasis(psi, 2)\n"
        "r = armrl.simulate(armrl.scenario_from_dict(data), progress=False)\n"
        "print(r.summary.success)\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}  # compile afresh
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env,
                          timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "True" and "Warning" not in proc.stderr, proc.stderr


def test_coulomb_friction_lets_a_joint_stick_and_slides_as_sign_friction():
    from armrl.plant.integrators import friction_step

    M = np.array([[2.0, 0.01], [0.01, 1e-4]])
    h, fc = 1e-3, np.array([0.5, 1.0])
    # a push below the friction: the light joint stops instead of flipping sign every step
    v = np.array([0.0, 0.5 * h * fc[1] / M[1, 1]])
    assert friction_step(M, v, np.zeros(2), h * fc)[1] == 0.0
    # sliding fast: the step is M (v+ - v) = -h f_c sign(v+), as sign(q̇) friction
    v = np.array([3.0, -200.0])
    w = friction_step(M, v, np.zeros(2), h * fc)
    np.testing.assert_allclose(M @ (w - v), -h * fc * np.sign(w), atol=1e-12)
    # damping alone: implicit, (M + h B) v+ = M v, stable for any step
    b = np.array([0.0, 50.0])
    w = friction_step(M, v, h * b, np.zeros(2))
    np.testing.assert_allclose((M + h * np.diag(b)) @ w, M @ v, atol=1e-9)


def test_the_z1_s_friction_no_longer_chatters_the_plant():
    # 1 N m of Coulomb friction on a 7e-4 kg m² joint: integrated as sign(q̇) at 1 ms the
    # velocity flipped by 1.4 rad/s every step; as a constraint the joint holds at rest
    sc = armrl.load_scenario(SCENARIOS / "ground_truth.toml", robot="z1", duration=0.2)
    sc = dataclasses.replace(sc, initial=dataclasses.replace(sc.initial, on_reference=False,
                             q=sc.reference.params["offset"], dq=np.zeros(sc.n)))  # fmt: skip
    from armrl.plant.disturbance import NoDisturbance
    from armrl.plant.pinocchio_plant import PinocchioPlant

    plant = PinocchioPlant.from_scenario(sc, NoDisturbance(sc.n))
    q, dq = sc.reference.params["offset"].copy(), np.zeros(sc.n)
    hold = plant.robot.gravity(q)  # hold the arm against gravity, leave friction to stick
    for k in range(100):
        q, dq = plant.advance(k * 1e-3, q, dq, hold + np.full(sc.n, 0.2), 1e-3)
    assert np.abs(dq).max() == 0.0  # a 0.2 N m push is below every joint's friction
