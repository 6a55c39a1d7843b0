"""armrl: sliding-variable RISE with an online actor–critic, for any robot described by a URDF."""

from armrl.control.basis import PolynomialBasis
from armrl.control.gains import GainDesign, GainOptions, design_gains
from armrl.control.ground_truth import ExactCost, exact_cost
from armrl.core.errors import ArmrlError, RobotError, ScenarioError
from armrl.results.log_summary import summarize_log
from armrl.results.result import Result
from armrl.results.summary import Summary
from armrl.robot.model import Robot, load_robot
from armrl.scenario import Scenario, load_scenario, scenario_from_dict
from armrl.sim.build import (
    build_controller,
    initial_state,
    scenario_disturbance,
    scenario_reference,
)
from armrl.sim.run_files import save_run
from armrl.sim.simulate import simulate

__version__ = "0.1.0"

__all__ = [
    "ArmrlError",
    "ExactCost",
    "GainDesign",
    "GainOptions",
    "PolynomialBasis",
    "Result",
    "Robot",
    "RobotError",
    "Scenario",
    "ScenarioError",
    "Summary",
    "__version__",
    "build_controller",
    "design_gains",
    "exact_cost",
    "initial_state",
    "load_robot",
    "load_scenario",
    "save_run",
    "scenario_disturbance",
    "scenario_from_dict",
    "scenario_reference",
    "simulate",
    "summarize_log",
]
