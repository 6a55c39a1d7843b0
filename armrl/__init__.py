"""armrl: sliding-variable RISE with an online actor–critic, for any robot described by a URDF."""

from armrl.control.adp_rise import AdpRiseController
from armrl.control.baselines import PD, ComputedTorque
from armrl.control.basis import BASES, PolynomialBasis
from armrl.control.contracts import ControllerParts, check_controller
from armrl.control.gains import GainDesign, GainOptions, design_gains
from armrl.control.ground_truth import ExactCost, exact_cost
from armrl.control.motion import JointSpline
from armrl.control.reference import REFERENCES, Blend, CustomReference, Sinusoid, Step
from armrl.control.reference_contract import check_reference
from armrl.core.contracts import Controller, Disturbance, Plant, Reference
from armrl.core.errors import ArmrlError, RobotError, ScenarioError
from armrl.plant.disturbance import DISTURBANCES
from armrl.plant.engines import make_plant
from armrl.plant.sensors import VelocityEstimator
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
from armrl.sim.log_summary import summarize_log
from armrl.sim.run_files import save_run
from armrl.sim.simulate import simulate

__version__ = "0.1.0"

__all__ = [
    "BASES",
    "DISTURBANCES",
    "PD",
    "REFERENCES",
    "AdpRiseController",
    "ArmrlError",
    "Blend",
    "ComputedTorque",
    "Controller",
    "ControllerParts",
    "CustomReference",
    "Disturbance",
    "ExactCost",
    "GainDesign",
    "GainOptions",
    "JointSpline",
    "Plant",
    "PolynomialBasis",
    "Reference",
    "Result",
    "Robot",
    "RobotError",
    "Scenario",
    "ScenarioError",
    "Sinusoid",
    "Step",
    "Summary",
    "VelocityEstimator",
    "__version__",
    "build_controller",
    "check_controller",
    "check_reference",
    "design_gains",
    "exact_cost",
    "initial_state",
    "load_robot",
    "load_scenario",
    "make_plant",
    "save_run",
    "scenario_disturbance",
    "scenario_from_dict",
    "scenario_reference",
    "simulate",
    "summarize_log",
]
