"""The controller: sliding variable, RISE, online actor–critic, and what it is designed from.

Owns the controller and its compiled step (``step_kernel``, ``learning_kernel``), the watchdog,
the probe and warm start, the bases ψ (:mod:`armrl.control.basis`), the gains and their design,
the reference and its exosystem, the joint limits and the exact value to check learning against,
the baselines it is compared with (:mod:`~armrl.control.baselines`) and the check of a
controller's and a reference's contract (:mod:`~armrl.control.contracts`).
It sees only ``t, q, q̇`` and the robot's model, so the same controller object drives a
simulated plant and a real robot's loop (``step(t, q, dq) -> τ``).
May import: robot, core.
Must not import: plant, results, viz, scenario, sim, commands.
"""

from armrl.control.actor_critic import ActorCritic, LearningGains, assess_branch
from armrl.control.adp_rise import AdpRiseController, StepRecord
from armrl.control.bellman import BellmanTerms, bellman_terms
from armrl.control.controller_config import ControllerConfig
from armrl.control.motion import JointSpline
from armrl.control.probe import Probe, ProbeConfig
from armrl.control.rise import Rise, RiseGains, gain_condition
from armrl.control.step_state import StepState
from armrl.control.warm_start import admissible_weights

__all__ = [
    "ActorCritic",
    "AdpRiseController",
    "BellmanTerms",
    "ControllerConfig",
    "JointSpline",
    "LearningGains",
    "Probe",
    "ProbeConfig",
    "Rise",
    "RiseGains",
    "StepRecord",
    "StepState",
    "admissible_weights",
    "assess_branch",
    "bellman_terms",
    "gain_condition",
]
