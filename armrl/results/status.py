"""A run's status: ``ok`` only where nothing happened that a user would want to know about.

A run that finished is ``degraded``, with one reason per finding (``status_reasons`` in the
summary, and on the printout), where:

- the torque was clipped at the effort limits in any step (by the controller's anti-windup or
  by the actuators' saturation), or went past a stated effort limit unclipped;
- any joint's true velocity, at any controller step, went past its velocity limit;
- the reference needed more than a joint's velocity limit, left a joint's limits or needed more
  than its effort limit, and ran anyway (``controller.velocity_limits``, ``position_limits``,
  ``effort_limits = "warn"``: :mod:`armrl.control.reference_check`);
- the run ends in a sustained oscillation (:mod:`armrl.results.oscillation`);
- the controller was asked to learn and did not converge: its weights do not solve the model's
  HJB (:class:`armrl.results.summary.Learning` ``branch`` other than stabilizing, where the
  basis can hold the value function at all), or are further than :data:`LEARNED_WITHIN` from
  ``W*`` where ``W*`` is the model's own solution, or the actor's input was never deployed;
- the controller's watchdog acted;
- the scenario's ``[expect]`` does not hold.
"""

from __future__ import annotations

import numpy as np

from armrl.results.summary import Expectations, Learning

#: Largest max ``|W − W*|``, relative to ``max(1, max |W*|)``, of a learning that converged.
LEARNED_WITHIN = 0.01
#: Largest max ``|δ(W*)|`` over the running cost at the check states for the stated ``W*`` to be
#: the model's own HJB solution (a model that differs from the one ``W*`` was written for has
#: another solution, and the distance to ``W*`` says nothing of the learning).
GROUND_TRUTH_DELTA = 1e-6
#: Relative slack of a peak against its limit: a value held at the limit is not over it.
ROUNDING = 1e-9


def clip_reason(clipped: int, saturated: int, period: float) -> str | None:
    """The torque clipped by the controller (``clipped`` steps) or the actuators (``saturated``)."""
    parts = []
    if clipped:
        parts.append(f"the controller clipped the torque at the effort limits in {clipped} steps")
    if saturated:
        parts.append(f"the actuators saturated the torque in {saturated} steps")
    if not parts:
        return None
    return " and ".join(parts) + f" ({(clipped + saturated) * period:.3g} s)"


def effort_reason(tau: np.ndarray, effort: np.ndarray, names, units) -> str | None:
    """The joints whose torque ``tau`` ``(T, n)`` went past their stated ``effort`` ``(n,)``."""
    if tau.size == 0:
        return None
    peak = np.abs(tau).max(axis=0)
    over = np.nonzero(peak > effort * (1.0 + ROUNDING))[0]
    if over.size == 0:
        return None
    return "torque over its effort limit, unclipped: " + "; ".join(
        f"joint '{names[j]}' {peak[j]:.4g} {units[j]}, {peak[j] / effort[j]:.3g} of its limit "
        f"{effort[j]:.4g} {units[j]}"
        for j in over
    )


def speed_reason(velocity: dict, names, units) -> str | None:
    """The joints whose true velocity went past its limit, each with its peak and when."""
    peak, at, limit = velocity["peak"], velocity["peak_time_s"], velocity["limit"]
    over = [j for j, name in enumerate(names) if name in velocity["over_limit"]]
    if not over:
        return None
    return "velocity over its limit: " + "; ".join(
        f"joint '{names[j]}' reached {peak[j]:.4g} {units[j]} at t = {at[j]:.3g} s, limit "
        f"{limit[j]:.4g} {units[j]}"
        for j in over
    )


def oscillation_reason(report: dict | None, names, units) -> str | None:
    """The joints that end the run oscillating, with the figures that say so."""
    if report is None or not report["oscillating"]:
        return None
    parts = []
    for name in report["oscillating"]:
        j = list(names).index(name)
        parts.append(
            f"joint '{name}' velocity error {report['velocity_error_rms'][j]:.3g} {units[j]} "
            f"RMS at {report['velocity_error_hz'][j]:.0f} Hz, torque line "
            f"{100 * report['torque_line'][j]:.3g} % of effort at "
            f"{report['torque_line_hz'][j]:.0f} Hz"
        )
    return (
        f"a sustained oscillation over the last {report['window_s']:.3g} s (a lasting tone above "
        f"{report['velocity_error_rms_limit']:g} RMS of velocity error above 10 Hz, or a torque "
        f"line above {100 * report['torque_line_limit']:g} % of effort): " + "; ".join(parts)
    )


def learning_reason(learned: Learning, deployable: bool) -> str | None:
    """Why a learning that was asked to learn did not converge (None where it did).

    Args:
        learned: the learning part of the summary.
        deployable: whether the actor's input may be applied at all (False: switched off, so
            that it never deploys says nothing).
    """
    if learned.branch != "stabilizing" and not learned.approximation:
        delta = learned.max_abs_bellman_error_at_check_states
        figure = "not finite" if delta is None else f"{delta:.3g}"
        return (
            f"the learning did not converge: its weights do not solve the model's HJB (branch "
            f"{learned.branch}, max |delta| = {figure} at the check states)"
        )
    error, exact = learned.max_weight_error, learned.exact_weights
    truth = learned.exact_weights_relative_bellman_error_at_check_states
    if error is not None and truth is not None and truth <= GROUND_TRUTH_DELTA:
        scale = max(1.0, float(np.max(np.abs(exact))))
        if error > LEARNED_WITHIN * scale:
            return (
                f"the learning did not converge: max |W - W*| = {error:.3g}, above "
                f"{LEARNED_WITHIN:g} of max(1, max |W*|) = {scale:.3g}"
            )
    if deployable and learned.actor_deployed_at_s is None:
        return "the learning did not converge: the actor's input was never deployed"
    return None


def expect_reason(expectations: Expectations | None) -> str | None:
    """The bounds of ``[expect]`` that do not hold, each with the run's value."""
    if expectations is None or expectations.holds:
        return None
    failed = [
        f"{key} = {_shown(check.value)} (bound {_shown(check.bound)})"
        for key, check in expectations.checks.items()
        if not check.holds
    ]
    return "[expect] not met: " + "; ".join(failed)


def _shown(value) -> str:
    if value is None:
        return "none for this run"
    if isinstance(value, list):
        return "[" + ", ".join(_shown(v) for v in value) + "]"
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def decide(status: str, reasons: list[str]) -> str:
    """``diverged`` stays; a finished run is ``degraded`` with any reason, else ``ok``."""
    if status not in ("ok", "degraded"):
        return status
    return "degraded" if reasons else "ok"
