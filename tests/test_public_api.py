"""The docs' examples use armrl's public names only (``armrl.__all__``), never a submodule.

A user's own controller, reference, loop and robot need nothing from an internal module: the
examples (``docs/examples/*.py``) and the Python code of the pages are parsed, and every
``armrl.X`` and ``from armrl import X`` must be a public name.
"""

import ast
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_ARM, SCENARIOS

import armrl
from armrl.core.errors import RobotError

DOCS = Path(__file__).resolve().parents[1] / "docs"
BLOCK = re.compile(r"^```(?:python|\{code-cell\} python)\n(.*?)^```$", re.S | re.M)


def _sources():
    for path in sorted((DOCS / "examples").glob("*.py")):
        yield pytest.param(path.read_text(encoding="utf-8"), id=path.name)
    for page in sorted(DOCS.rglob("*.md")):
        if "_build" in page.parts:
            continue
        for k, block in enumerate(BLOCK.findall(page.read_text(encoding="utf-8"))):
            code = "\n".join(line for line in block.splitlines() if not line.startswith(":"))
            yield pytest.param(code, id=f"{page.relative_to(DOCS)}[{k}]")


def _private_uses(code: str) -> list[str]:
    """What ``code`` takes from armrl that is not in ``armrl.__all__``, or from a submodule."""
    out = []
    for node in ast.walk(ast.parse(code)):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names if a.name.startswith("armrl.")]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("armrl"):
            if node.module != "armrl":
                out.append(f"from {node.module} import ...")
            out += [a.name for a in node.names if a.name not in armrl.__all__]
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            if node.value.id == "armrl" and node.attr not in armrl.__all__:
                out.append(f"armrl.{node.attr}")
    return out


@pytest.mark.parametrize("code", list(_sources()))
def test_the_docs_examples_use_only_public_names(code):
    assert not _private_uses(code)


def test_the_check_sees_a_private_name():
    assert _private_uses("from armrl.plant.sensors import VelocityEstimator") == [
        "from armrl.plant.sensors import ..."
    ]
    assert _private_uses("import armrl\narmrl.sim.simulate") == ["armrl.sim"]


def test_what_a_users_loop_and_robot_need_is_public():
    for name in ("VelocityEstimator", "make_plant", "REFERENCES", "DISTURBANCES", "BASES",
                 "AdpRiseController", "Sinusoid", "Step", "CustomReference", "Blend",
                 "JointSpline", "Robot", "check_controller", "check_reference"):  # fmt: skip
        assert name in armrl.__all__ and hasattr(armrl, name), name


def _two_link() -> pin.Model:
    """A two-joint planar arm built in memory: 1 kg links of 0.5 m, limits on the first."""
    model = pin.Model()
    link = pin.Inertia.FromCylinder(1.0, 0.02, 0.5)
    down = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.25]))
    j1 = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "shoulder")
    model.appendBodyToJoint(j1, link, down)
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0, 0, 0.5])), "elbow")
    model.appendBodyToJoint(j2, link, down)
    model.lowerPositionLimit[0], model.upperPositionLimit[0] = -2.0, 2.0
    model.effortLimit[:] = 40.0
    model.damping[:] = 0.1
    return model


def test_a_robot_from_a_pinocchio_model_built_in_memory_runs():
    model = _two_link()
    robot = armrl.Robot.from_model(model, name="two_link")
    assert robot.joint_names == ("shoulder", "elbow")
    np.testing.assert_allclose(robot.lower, [-2.0, -np.inf])
    np.testing.assert_allclose(robot.effort, [40.0, 40.0])
    np.testing.assert_allclose(robot.damping, [0.1, 0.1])
    data = model.createData()
    for q in np.random.default_rng(0).uniform(-1.5, 1.5, size=(5, 2)):
        np.testing.assert_allclose(robot.mass_matrix(q), pin.crba(model, data, q), atol=1e-12)
        np.testing.assert_allclose(robot.gravity(q), pin.computeGeneralizedGravity(model, data, q),
                                   atol=1e-12)  # fmt: skip
    track = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(PAPER_ARM))
    scenario = armrl.scenario_from_dict({**track.table, "robot": robot, "lock": [],
                                         "duration": 0.3})  # fmt: skip
    assert armrl.simulate(scenario, progress=False).summary.status in ("ok", "degraded")


def test_a_model_a_urdf_cannot_hold_is_refused_in_one_line():
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    said = "joint 'ball' is a JointModelSpherical, which armrl does not support; build the arm"
    with pytest.raises(RobotError, match=said):
        armrl.Robot.from_model(model)
    with pytest.raises(RobotError, match="it has no joints"):
        armrl.Robot.from_model(pin.Model())


def test_a_model_that_is_not_a_pinocchio_model_is_refused_in_one_line():
    with pytest.raises(RobotError, match="must be a pinocchio.Model, got str 'hello'") as info:
        armrl.Robot.from_model("hello")
    assert "\n" not in str(info.value)
