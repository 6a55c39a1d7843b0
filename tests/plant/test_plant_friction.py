"""The plant's friction: what [uncertainty] makes it, how accurately it is integrated, armature."""

import dataclasses

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.core.errors import ScenarioError
from armrl.plant.disturbance import NoDisturbance
from armrl.plant.pinocchio_plant import PinocchioPlant
from armrl.scenario import UncertaintySpec


def _swing(h: float, duration: float = 0.5) -> np.ndarray:
    """The paper arm swinging freely from rest, damping 2, Coulomb 0.5 N m: ``q`` at the end."""
    sc = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=duration)
    sc = dataclasses.replace(
        sc,
        simulation=dataclasses.replace(sc.simulation, dt=h),
        uncertainty=UncertaintySpec(
            viscous_friction=np.full(2, 2.0), coulomb_friction=np.full(2, 0.5)
        ),  # fmt: skip
    )
    plant = PinocchioPlant.from_scenario(sc, NoDisturbance(2))
    assert plant.h == h
    q, dq = np.array([0.3, -0.4]), np.zeros(2)
    for k in range(round(duration / h)):
        q, dq = plant.advance(k * h, q, dq, np.zeros(2), h)
    return q


def test_the_plant_with_coulomb_friction_converges_at_second_order():
    # a first-order splitting (the rigid-body step, then the friction) halved its error with h
    reference = _swing(1e-3 / 32)
    errors = [np.abs(_swing(h) - reference).max() for h in (1e-3, 5e-4, 2.5e-4)]
    ratios = [errors[k] / errors[k + 1] for k in range(2)]
    assert min(ratios) >= 3.5, (errors, ratios)


def _kkt_residual(M, v, hf, w):
    """How far ``w`` is from the friction step's optimum (0 at it), [N m s]."""
    lam = M @ (v - w)  # the impulse the friction applied
    sliding = w != 0
    slide = np.abs(lam - hf * np.sign(w))[sliding]
    held = np.maximum(np.abs(lam) - hf, 0.0)[~sliding]
    return max(slide.max(initial=0.0), held.max(initial=0.0))


def test_the_friction_solver_reaches_the_optimum_on_the_panda():
    # 200 sweeps of coordinate descent left up to 5e-5 rad/s on the Panda's coupled joints
    from armrl.plant.integrators import friction_step
    from armrl.robot.model import joint_ranges

    robot = armrl.load_robot("panda", lock=["*finger*"])
    lo, hi = joint_ranges(robot)
    gen = np.random.default_rng(0)
    hf = 0.5e-3 * np.array([4.35] * 4 + [0.6] * 3)  # h f_c at 1 ms [N m s]
    worst = 0.0
    for _ in range(100):
        M = robot.mass_matrix(gen.uniform(lo, hi))
        v = gen.normal(0.0, 0.05, robot.nv)
        w = friction_step(M, v, np.zeros(robot.nv), hf)
        worst = max(worst, _kkt_residual(M, v, hf, w) / hf.max())
    assert worst < 1e-9


def _z1_held():
    sc = armrl.load_scenario(SCENARIOS / "ground_truth.toml", robot="z1", duration=0.2)
    plant = PinocchioPlant.from_scenario(sc, NoDisturbance(sc.n))
    q, dq = sc.reference.params["offset"].copy(), np.zeros(sc.n)
    hold = plant.robot.gravity(q)
    return sc, plant, q, dq, hold


def test_the_logged_friction_is_what_the_constraint_applied_while_a_joint_sticks():
    sc, plant, q, dq, hold = _z1_held()
    for k in range(20):
        q, dq = plant.advance(k * 1e-3, q, dq, hold + 0.2, 1e-3)
    assert np.abs(dq).max() == 0.0  # stuck: sign(q̇) would say no friction
    zero, lam = np.zeros(sc.n), np.eye(sc.n)
    f = plant.f_plus_d(0.02, q, dq, q, zero, zero, lam) - plant.robot.gravity(q)
    np.testing.assert_allclose(f, 0.2, atol=1e-5)  # the friction holding the 0.2 N m push


def test_uncertainty_scales_the_urdfs_friction_and_adds_static_friction():
    for robot in ("xarm7", "ur5"):
        sc = armrl.load_scenario(SCENARIOS / "track_friction.toml", robot=robot)
        plant, urdf = PinocchioPlant.from_scenario(sc, NoDisturbance(sc.n)), sc.model
        effort = urdf.effort_scale()
        stated = urdf.friction_coulomb > 0
        expect = np.where(stated, 2.0 * urdf.friction_coulomb, 0.05 * effort)
        np.testing.assert_allclose(plant.coulomb, expect)
        expect = np.where(urdf.damping > 0, 2.0 * urdf.damping, 0.05 * effort)
        np.testing.assert_allclose(plant.viscous, expect)
        np.testing.assert_allclose(plant.friction.static, 1.5 * plant.coulomb)
        report = plant.friction_report()
        assert report["coulomb_Nm"] == plant.coulomb.tolist() and report["model"] == "set-valued"
    over = armrl.load_scenario(SCENARIOS / "track_friction_overstated.toml", robot="xarm7")
    plant = PinocchioPlant.from_scenario(over, NoDisturbance(over.n))
    assert over.model.friction_coulomb.any() and not plant.coulomb.any()
    assert not plant.viscous.any()


def test_static_friction_holds_a_push_that_coulomb_friction_alone_would_not():
    sc, _, q, dq, hold = _z1_held()
    fc = PinocchioPlant.from_scenario(sc, NoDisturbance(sc.n)).coulomb
    u = dataclasses.replace(sc.uncertainty, static_friction_ratio=1.5)
    plant = PinocchioPlant.from_scenario(
        dataclasses.replace(sc, uncertainty=u), NoDisturbance(sc.n)
    )
    push = hold + 1.2 * fc  # above Coulomb, below static friction: the arm stays
    for k in range(20):
        q, dq = plant.advance(k * 1e-3, q, dq, push, 1e-3)
    assert np.abs(dq).max() == 0.0


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("static_friction_ratio", 0.5, "must be >= 1"),
        ("coulomb_friction_scale", -1.0, "must be >= 0"),
        ("stribeck_velocity", 0.0, "must be > 0"),
    ],
)
def test_bad_friction_keys_are_refused_in_one_line(key, value, needle):
    import tomllib

    data = tomllib.loads((SCENARIOS / "track.toml").read_text())
    data["uncertainty"][key] = value
    with pytest.raises(ScenarioError, match=f"uncertainty.{key}.*{needle}"):
        armrl.scenario_from_dict(data, source="x")


def test_armature_is_in_both_models_and_the_gain_design():
    bare = armrl.load_scenario(SCENARIOS / "track.toml", duration=1.0)
    sc = armrl.scenario_from_dict(
        {**_track_table(), "armature": 0.1, "duration": 1.0}, source="armature"
    )
    q = np.zeros(sc.n)
    np.testing.assert_allclose(np.diag(sc.model.mass_matrix(q) - bare.model.mass_matrix(q)), 0.1)
    controller = armrl.build_controller(sc)
    np.testing.assert_allclose(controller.robot.armature, 0.1)  # the controller's model knows it
    for joint, plain in zip(sc.controller.design.joints, bare.controller.design.joints,
                            strict=True):  # fmt: skip
        assert joint.inertia_min >= 0.1 and joint.inertia_min > plain.inertia_min
    with pytest.raises(ScenarioError, match="armature must be one number >= 0 or 6"):
        armrl.scenario_from_dict({**_track_table(), "armature": [0.1, 0.2]}, source="x")


def test_mujoco_has_the_armature_and_either_friction_model():
    pytest.importorskip("mujoco")
    from armrl.plant.mujoco_plant import MujocoPlant

    table = {**_track_table(), "armature": 0.1, "robot": "z1"}
    for choice, model in (("stiff", "stiffened"), ("default", "defaults")):
        table["simulation"] = {**table["simulation"], "engine": "mujoco",
                               "mujoco_friction": choice}  # fmt: skip
        sc = armrl.scenario_from_dict(table, source="x")
        plant = MujocoPlant.from_scenario(sc, NoDisturbance(sc.n))
        np.testing.assert_allclose(plant._m.dof_armature, 0.1)
        solref = plant._m.dof_solref[:, 0]
        assert np.all(solref == 0.02) == (choice == "default")  # MuJoCo's default: 0.02 s
        assert model in plant.friction_report()["model"]


def _track_table() -> dict:
    import tomllib

    return tomllib.loads((SCENARIOS / "track.toml").read_text())


def test_mujocos_logged_friction_is_its_constraint_force():
    pytest.importorskip("mujoco")
    from armrl.plant.mujoco_plant import MujocoPlant

    table = tomllib_scenario("ground_truth.toml")
    table["robot"] = "z1"
    table["simulation"] = {**table.get("simulation", {}), "engine": "mujoco"}
    sc = armrl.scenario_from_dict(table, source="x", base_dir=SCENARIOS)
    plant = MujocoPlant.from_scenario(sc, NoDisturbance(sc.n))
    q, dq = sc.reference.params["offset"].copy(), np.zeros(sc.n)
    hold = plant.robot.gravity(q)
    for k in range(50):
        q, dq = plant.advance(k * 1e-3, q, dq, hold + 0.2, 1e-3)
    zero = np.zeros(sc.n)
    f = plant.f_plus_d(0.05, q, dq, q, zero, zero, np.eye(sc.n)) - plant.robot.gravity(q)
    np.testing.assert_allclose(f, 0.2, atol=1e-3)  # sign(q̇) of a creeping joint: ±1 N m


def tomllib_scenario(name: str) -> dict:
    import tomllib

    return tomllib.loads((SCENARIOS / name).read_text())


def test_a_push_past_the_coulomb_friction_breaks_away_and_slides_at_the_damping_balance():
    # the Strang splitting held joints pushed 10 % past their Coulomb friction (its first half
    # step stopped what the last step's second half let through) and sent the Z1's light wrist
    # (6e-4 kg m², damped in 0.6 ms) past the speed where torque, friction and damping balance
    sc, plant, q, dq, hold = _z1_held()
    push = hold + 1.1 * plant.coulomb
    for k in range(100):
        q, dq = plant.advance(k * 1e-3, q, dq, push, 1e-3)
    assert np.all(dq > 0.0)  # every joint slides
    wrist = int(np.argmin(np.diag(plant.robot.mass_matrix(q))))
    balance = 0.1 * plant.coulomb[wrist] / plant.viscous[wrist]  # [rad/s]
    assert dq[wrist] == pytest.approx(balance, rel=0.02)


def test_on_geared_joints_the_controller_tracks_friction_it_does_not_know():
    # track_friction_geared.toml on the Z1, whose wrist links alone move 1e-4 kg m²: the
    # plant's friction twice the URDF's, static friction 1.5x Coulomb; with the armature the
    # controller tracks within the bar on every joint, inside the effort limits
    sc = armrl.load_scenario(SCENARIOS / "track_friction_geared.toml", robot="z1", duration=12.0)
    np.testing.assert_allclose(sc.model.model.armature, 0.1)
    result = armrl.simulate(sc, progress=False)
    summary = result.summary
    late = np.abs(result.e[result.t >= 10.0]).max(axis=0)
    assert summary.status == "ok" and summary.clipped_steps == 0
    assert late.max() <= 0.005, late
    assert max(summary.peak_torque_over_effort) <= 1.0
    friction = summary.to_dict()["plant_friction"]
    assert min(friction["static_Nm"]) > min(friction["coulomb_Nm"]) > 0.0  # the plant's own
