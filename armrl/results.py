"""Run results: the logged time series, the summary, and how they are written to disk.

``summary.json`` keys are a contract (see the README); ``result.npz`` holds the time series at the
log rate, each ``(T, ·)`` with ``T`` samples.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armrl.build import check_terms
from armrl.controllers.actor_critic import assess_branch

SETTLE_THRESHOLD = 0.05  # [rad] max |e| below which tracking counts as settled

#: Time series in ``result.npz``, with their shapes (T samples, n joints, N weights).
SERIES = {
    "t": "(T,) time [s]",
    "q": "(T, n) joint position [rad]",
    "dq": "(T, n) joint velocity [rad/s]",
    "q_ref": "(T, n) reference [rad]",
    "e": "(T, n) tracking error q_ref - q [rad]",
    "s": "(T, n) sliding variable [rad/s]",
    "tau": "(T, n) torque [N m]",
    "u": "(T, n) input of the nominal system, actor + probe [N m]",
    "u_actor": "(T, n) actor's input [N m]",
    "eps_hat": "(T, n) RISE estimate of f + d [N m]",
    "f_plus_d": "(T, n) true f + d of the sliding dynamics [N m]",
    "Wc": "(T, N) critic weights",
    "Wa": "(T, N) actor weights",
    "gamma_eig": "(T, N) eigenvalues of the critic gain matrix, ascending",
    "delta": "(T,) Bellman error at the measured state",
}


class RunLog:
    """Preallocated logs: per controller step (``e``, ``s``, ``u``) and per log sample (all)."""

    def __init__(self, steps: int, log_every: int, n: int, N: int, period: float):  # noqa: N803
        self.log_every = log_every
        self.period = period  # [s]
        self.t_fast = np.arange(steps) * period
        self._e = np.zeros((steps, n))
        self._s = np.zeros((steps, n))
        self._u = np.zeros((steps, n))
        rows = -(-steps // log_every) if steps else 0
        shapes = {"t": (), "delta": (), "Wc": (N,), "Wa": (N,), "gamma_eig": (N,)}
        self._data = {key: np.zeros((rows, *shapes.get(key, (n,)))) for key in SERIES}
        self._row = 0
        self.steps_done = 0
        self.emax = self.esq = None
        self.cost = 0.0

    def fast(self, k: int, rec) -> None:
        """Per controller step: error, sliding variable and input of the nominal system."""
        self._e[k] = rec.e
        self._s[k] = rec.s
        self._u[k] = rec.u

    def record(self, t, q, dq, rec, f_plus_d, learner) -> None:
        """Per log sample."""
        d, i = self._data, self._row
        d["t"][i] = t
        d["q"][i], d["dq"][i], d["q_ref"][i] = q, dq, rec.q_ref
        d["e"][i], d["s"][i], d["tau"][i] = rec.e, rec.s, rec.tau
        d["u"][i], d["u_actor"][i], d["eps_hat"][i] = rec.u, rec.u_actor, rec.eps_hat
        d["f_plus_d"][i] = f_plus_d
        d["Wc"][i], d["Wa"][i] = learner.Wc, learner.Wa
        d["gamma_eig"][i] = learner.gamma_eigenvalues()
        d["delta"][i] = rec.delta
        self._row += 1

    def finish(self, steps_done: int, Q: np.ndarray, R: np.ndarray) -> None:  # noqa: N803
        """Cut the logs to what was computed; reduce the per-step logs to errors and cost.

        The cost is ``J = Σ ½ (xᵀ Q x + uᵀ R u) dt`` over the controller steps, ``x = [e, s]``.
        """
        self.steps_done = steps_done
        self.t_fast = self.t_fast[:steps_done]
        e, s, u = self._e[:steps_done], self._s[:steps_done], self._u[:steps_done]
        self.emax = np.abs(e).max(axis=1) if steps_done else np.zeros(0)
        self.esq = (e * e).mean(axis=1) if steps_done else np.zeros(0)
        x = np.concatenate([e, s], axis=1)
        self.cost = float(
            0.5
            * self.period
            * (np.einsum("ki,ij,kj->", x, Q, x) + np.einsum("ki,ij,kj->", u, R, u))
        )
        for key in self._data:
            self._data[key] = self._data[key][: self._row]

    def arrays(self) -> dict[str, np.ndarray]:
        """The logged series by name."""
        return dict(self._data)


@dataclass
class Result:
    """A finished (or diverged) run: ``summary`` (the ``summary.json`` dict) and time series.

    Each series of :data:`SERIES` is an attribute, e.g. ``result.e`` ``(T, n)``.
    """

    summary: dict
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_ref: np.ndarray
    e: np.ndarray
    s: np.ndarray
    tau: np.ndarray
    u: np.ndarray
    u_actor: np.ndarray
    eps_hat: np.ndarray
    f_plus_d: np.ndarray
    Wc: np.ndarray  # noqa: N815
    Wa: np.ndarray  # noqa: N815
    gamma_eig: np.ndarray
    delta: np.ndarray

    @property
    def ok(self) -> bool:
        """True when the run finished without diverging."""
        return self.summary["status"] == "ok"

    def series(self) -> dict[str, np.ndarray]:
        """The time series by name."""
        return {key: getattr(self, key) for key in SERIES}


def versions() -> dict:
    """Versions of armrl and of the libraries that decide a run's numbers."""
    import numba
    import pinocchio

    import armrl

    return {
        "armrl": armrl.__version__,
        "pinocchio": pinocchio.__version__,
        "numpy": np.__version__,
        "numba": numba.__version__,
    }


def scenario_hash(scenario) -> str:
    """SHA-256 of the resolved scenario.

    Every value after defaults and overrides counts; the name of the file it came from does not.
    """
    resolved = {k: v for k, v in scenario.to_dict().items() if k != "source"}
    text = json.dumps(resolved, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def tracking_metrics(log: RunLog, probe_until: float | None) -> dict:
    """Tracking figures from the per-step errors.

    ``settle_time_s`` is the first time after which ``max |e| ≤ 0.05 rad`` for the rest of the
    run (0 if it always was; None if it never settles); ``max_abs_error_after_settle_rad`` and
    ``rms_error_rad`` are over ``t ≥ settle_time_s``; ``max_abs_error_after_probe_rad`` over
    ``t ≥ probe_until`` (None if the probe lasts the whole run).
    """
    if log.emax.size == 0:
        return {
            "settle_time_s": None,
            "max_abs_error_after_settle_rad": None,
            "rms_error_rad": None,
            "max_abs_error_after_probe_rad": None,
            "max_abs_error_rad": None,
        }
    above = np.nonzero(log.emax > SETTLE_THRESHOLD)[0]
    if above.size and above[-1] == log.emax.size - 1:
        settle, start = None, None
    else:
        start = 0 if above.size == 0 else above[-1] + 1
        settle = float(log.t_fast[start])
    after_probe = None
    if probe_until is not None:
        mask = log.t_fast >= probe_until
        after_probe = float(log.emax[mask].max()) if mask.any() else None
    return {
        "settle_time_s": settle,
        "max_abs_error_after_settle_rad": None if start is None else float(log.emax[start:].max()),
        "rms_error_rad": None if start is None else float(np.sqrt(log.esq[start:].mean())),
        "max_abs_error_after_probe_rad": after_probe,
        "max_abs_error_rad": float(log.emax.max()),
    }


def _floats(a) -> list | None:
    return None if a is None else [float(v) for v in np.asarray(a)]


def summarize(scenario, controller, log: RunLog, status, message, condition, period, wall0) -> dict:
    """Build the ``summary.json`` dict of a run."""
    learner = controller.learner
    Wc, Wa = learner.Wc, learner.Wa  # noqa: N806
    exact = scenario.learning.exact_weights
    terms = check_terms(scenario, controller)
    finite = np.all(np.isfinite(Wc)) and np.all(np.isfinite(Wa))
    branch = assess_branch(terms, Wc, Wa) if finite else "unknown"
    _, delta = terms.errors(Wc, Wa) if finite else (None, np.array([np.inf]))
    s_dependent = np.abs(terms.D).sum(axis=(0, 2)) > 0  # weights that enter the policy
    weight_error = other_error = None
    if exact is not None and finite:
        weight_error = float(max(np.abs(Wc - exact).max(), np.abs(Wa - exact).max()))
        mirrored = np.where(s_dependent, -exact, exact)
        other_error = float(max(np.abs(Wc - mirrored).max(), np.abs(Wa - mirrored).max()))
    probe = scenario.probe
    probe_on = probe.amplitude > 0 and bool(probe.frequencies)
    tracking = tracking_metrics(
        log, probe.until if probe_on and probe.until < scenario.duration else None
    )
    injecting = None
    if finite:
        # d/dt ½ sᵀMs = sᵀû on the nominal system: > 0 where the actor's policy injects energy
        n = scenario.n
        u = terms.policy(Wa, np.linalg.inv(scenario.R))
        injecting = float(np.mean(np.einsum("ki,ki->k", terms.x[:, n:], u) > 0.0))
    if status != "ok":
        message = (
            f"{message}; at the stop max |Wc| = {np.max(np.abs(Wc)):.3g}, "
            f"max |Wa| = {np.max(np.abs(Wa)):.3g}"
        )
    if status == "ok":
        message = _outcome(
            branch, weight_error, other_error, tracking, float(np.max(np.abs(delta))), injecting
        )
    setup = controller.setup
    return {
        "scenario": scenario.name,
        "scenario_file": scenario.source,
        "scenario_hash": scenario_hash(scenario),
        "versions": versions(),
        "robot": scenario.robot,
        "lock": list(scenario.lock),
        "seed": scenario.seed,
        "mode": scenario.mode,
        "duration_s": float(log.steps_done * period),
        "requested_duration_s": scenario.duration,
        "dt_s": scenario.simulation.dt,
        "controller_period_s": period,
        "status": status,
        "message": message,
        "critic_weights": _floats(Wc),
        "actor_weights": _floats(Wa),
        "exact_weights": _floats(exact),
        "max_weight_error": weight_error,
        "max_weight_error_to_mirrored_solution": other_error,
        "branch": branch,
        "max_abs_bellman_error_at_check_states": float(np.max(np.abs(delta))) if finite else None,
        "policy_injects_energy_fraction": injecting,
        "basis": list(controller.basis.names),
        "initial_weights": {
            "critic_drawn": _floats(setup.initial_critic_weights),
            "actor_drawn": _floats(setup.initial_actor_weights),
            "critic_start": _floats(setup.start_critic_weights),
            "actor_start": _floats(setup.start_actor_weights),
            "adjustment": setup.warm_start,
        },
        "extrapolation_points": setup.extrapolation_points,
        "actor_deployed_at_s": getattr(controller, "deployed_at", None),
        "covariance_resets": learner.resets,
        "rise_gain_condition": condition,
        "tracking": tracking,
        "cost": float(log.cost),
        "wall_time_s": time.perf_counter() - wall0,
    }


def _outcome(branch, weight_error, other_error, tracking, bellman, injecting) -> str:
    settle = tracking["settle_time_s"]
    track = (
        f"tracking settled at {settle:.2f} s (max |e| after: "
        f"{tracking['max_abs_error_after_settle_rad']:.3f} rad)"
        if settle is not None
        else "tracking never settled below 0.05 rad"
    )
    if branch == "stabilizing":
        tail = f"; max |W - W*| = {weight_error:.2e}" if weight_error is not None else ""
        return f"weights on the stabilizing HJB solution{tail}; {track}"
    if branch == "anti-stabilizing":
        tail = (
            f"; max |W - W'| = {other_error:.2e} to the mirrored solution W' (s-weights negated), "
            f"max |W - W*| = {weight_error:.2e}"
            if weight_error is not None
            else ""
        )
        return (
            "weights solve the HJB on its anti-stabilizing branch: the learned policy would "
            f"destabilise the nominal system, yet {track}, because RISE cancels the actor's input"
            + tail
        )
    distances = (
        f"max |W - W*| = {weight_error:.3g}, max |W - W'| = {other_error:.3g} to the mirrored "
        "solution; "
        if weight_error is not None
        else ""
    )
    return (
        f"weights do not solve the HJB at the check states (max |delta| = {bellman:.3g}); "
        f"{distances}the actor's policy injects energy into the sliding dynamics at "
        f"{100 * injecting:.0f}% of them; {track}"
    )


def current_umask() -> int:
    """The process's file-creation mask (reading it means setting it, so it is set back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_expectations(expect: dict, summary: dict) -> dict | None:
    """Compare a run with the bounds its scenario states (``[expect]``).

    Returns ``{"holds": bool, key: {"bound", "value", "holds"}}``, or None without bounds.
    """
    if not expect:
        return None
    out, holds = {}, True
    for key, bound in expect.items():
        if key == "status":
            value, ok = summary["status"], summary["status"] == bound
        else:
            value = summary["tracking"].get(key)
            ok = value is not None and value <= bound
        out[key] = {"bound": bound, "value": value, "holds": ok}
        holds = holds and ok
    out["holds"] = holds
    return out


def atomic_write(path: Path, write) -> None:
    """Write through a temporary file in the same folder, then rename it into place."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.chmod(tmp, 0o666 & ~current_umask())  # mkstemp's file is private; use the usual mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_result(result: Result, out_dir: Path) -> None:
    """Write ``summary.json`` and ``result.npz`` into ``out_dir``, each atomically."""
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write(out_dir / "result.npz", lambda fh: np.savez_compressed(fh, **result.series()))
    text = json.dumps(result.summary, indent=2, allow_nan=False, default=str) + "\n"
    atomic_write(out_dir / "summary.json", lambda fh: fh.write(text.encode()))
