"""The controller and its parts: RISE, the actor–critic learner, the probe, the warm start."""

from armrl.controllers.actor_critic import ActorCritic, LearningGains, assess_branch
from armrl.controllers.adp_rise import AdpRiseController, StepRecord
from armrl.controllers.bellman import BellmanTerms, bellman_terms
from armrl.controllers.probe import Probe, ProbeConfig
from armrl.controllers.rise import Rise, RiseGains, gain_condition
from armrl.controllers.warm_start import admissible_weights

__all__ = [
    "ActorCritic",
    "AdpRiseController",
    "BellmanTerms",
    "LearningGains",
    "Probe",
    "ProbeConfig",
    "Rise",
    "RiseGains",
    "StepRecord",
    "admissible_weights",
    "assess_branch",
    "bellman_terms",
    "gain_condition",
]
