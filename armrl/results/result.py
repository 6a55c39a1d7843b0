"""Run results: the logged time series, the run's summary, and how they are written to disk.

``summary.json`` keys are a contract (see docs/reference/summary.md and
:mod:`armrl.results.summary`);
``result.npz`` holds the time series at the log rate, each ``(T, ·)`` with ``T`` samples.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np

from armrl.core.contracts import Learner, StepRecord
from armrl.results.summary import Summary
from armrl.results.writing import atomic_write, write_npz

#: Time series in ``result.npz``, with their shapes (T samples, n joints, N weights). The
#: learning series (``u``, ``u_actor``, ``eps_hat``, ``delta``: NaN; ``Wc``, ``Wa``,
#: ``gamma_eig``: ``N = 0``) are empty for a controller that does not learn.
SERIES = {
    "t": "(T,) time [s]",
    "q": "(T, n) joint position [rad]",
    "dq": "(T, n) joint velocity [rad/s]",
    "q_ref": "(T, n) reference [rad]",
    "e": "(T, n) tracking error q_ref - q of the true state [rad]",
    "s": "(T, n) sliding variable of the true state [rad/s]",
    "tau": "(T, n) torque applied to the plant [N m]",
    "u": "(T, n) input of the nominal system, actor + probe [N m]",
    "u_actor": "(T, n) actor's input [N m]",
    "eps_hat": "(T, n) RISE estimate of f + d [N m]",
    "f_plus_d": "(T, n) true f + d of the sliding dynamics [N m]",
    "Wc": "(T, N) critic weights",
    "Wa": "(T, N) actor weights",
    "gamma_eig": "(T, N) eigenvalues of the critic gain matrix, ascending",
    "delta": "(T,) Bellman error at the measured state",
    "frame_pos": "(T, 3) position of the task-space frame at q, in the base frame [m]",
    "frame_pos_ref": "(T, 3) position of the task-space frame at q_ref, in the base frame [m]",
}
_PER_WEIGHT = ("Wc", "Wa", "gamma_eig")
_FRAME = ("frame_pos", "frame_pos_ref")


class RunLog:
    """Preallocated logs: per controller step (``e``, ``s``, ``u``, ``τ``) and per log sample.

    Args:
        steps: controller steps of the run.
        log_every: controller steps per log sample.
        n: joints.
        N: weights (0 for a controller that does not learn).
        period: controller period [s].
        effective: also keep ``u_eff = f + d - τ`` per step, for the cost ``J_eff``.
        limits: ``(lower, upper)`` ``(n,)`` [rad or m], the joint limits whose excursions
            :attr:`past_limit` keeps; None: unbounded.
    """

    def __init__(self, steps: int, log_every: int, n: int, N: int, period: float,
                 effective: bool = False, limits=None):  # fmt: skip
        self.log_every = log_every
        lower, upper = limits if limits is not None else (np.full(n, -np.inf), np.full(n, np.inf))
        # (3, n) [rad or m]: the lower and upper limits, and the largest excursion past them
        self._limits = np.stack([lower, upper, np.zeros(n)]).astype(float)
        # (2, n): the largest |q̇| of the true state [rad/s or m/s], and the step it was reached
        self._speed = np.zeros((2, n))
        self.period = period  # [s]
        self.t_fast = np.arange(steps) * period
        self.e = np.zeros((steps, n))
        self.s = np.zeros((steps, n))
        self.u = np.full((steps, n), np.nan)
        self.tau = np.zeros((steps, n))
        self.u_eff = np.zeros((steps, n)) if effective else None
        rows = -(-steps // log_every) if steps else 0
        shapes = {"t": (), "delta": (), **{key: (N,) for key in _PER_WEIGHT}}
        shapes.update({key: (3,) for key in _FRAME})
        self._data = {key: np.full((rows, *shapes.get(key, (n,))), np.nan) for key in SERIES}
        self._row = 0
        self.steps_done = 0

    @property
    def past_limit(self) -> np.ndarray:
        """``(n,)`` [rad or m]: how far the true state went past a limit, at any step so far."""
        return self._limits[2]

    @property
    def peak_speed(self) -> tuple[np.ndarray, np.ndarray]:
        """``(peak, time)``, each ``(n,)``: the largest ``|q̇_j|`` of the true state, and when.

        Over every controller step so far, [rad/s or m/s] and [s].
        """
        return self._speed[0].copy(), self._speed[1] * self.period

    def fast(self, k: int, q, dq, ref, lambda1, tau, u=None) -> float:
        """Per controller step: score the true state against the reference; return ``|τ|²``.

        Logs ``e = q_ref - q``, ``s = ė + λ1 e`` (``ref`` ``(3, n)``: the reference, its rate and
        acceleration), the torque and, where known, the nominal input ``u``; keeps the largest
        excursion past a limit (:attr:`past_limit`) and the largest ``|q̇|``
        (:attr:`peak_speed`).
        """
        has_u = u is not None
        return _fast(k, q, dq, ref, lambda1, tau, u if has_u else tau, has_u, self.e, self.s,
                     self.tau, self.u, self._limits, self._speed)  # fmt: skip

    def record(self, t, q, dq, q_ref, k: int, f_plus_d, rec: StepRecord | None = None,
               learner: Learner | None = None) -> None:  # fmt: skip
        """Per log sample, at controller step ``k``; ``rec``, ``learner``: those of a learner."""
        d, i = self._data, self._row
        d["t"][i] = t
        d["q"][i], d["dq"][i], d["q_ref"][i] = q, dq, q_ref
        d["e"][i], d["s"][i], d["tau"][i] = self.e[k], self.s[k], self.tau[k]
        d["f_plus_d"][i] = f_plus_d
        if rec is not None:
            d["u"][i], d["u_actor"][i], d["eps_hat"][i] = rec.u, rec.u_actor, rec.eps_hat
            d["delta"][i] = rec.delta
        if learner is not None:
            d["Wc"][i], d["Wa"][i] = learner.Wc, learner.Wa
            d["gamma_eig"][i] = learner.gamma_eigenvalues()
        self._row += 1

    def frame_paths(self, p: np.ndarray, p_ref: np.ndarray) -> None:
        """Keep the task-space frame's positions ``(T, 3)`` [m] at ``q`` and at ``q_ref``.

        After :meth:`finish`, one row per log sample (the frame is ``summary.task_space.frame``).
        """
        self._data["frame_pos"][:], self._data["frame_pos_ref"][:] = p, p_ref

    def finish(self, steps_done: int) -> None:
        """Cut the logs to what was computed."""
        self.steps_done = steps_done
        for key in ("t_fast", "e", "s", "u", "tau", "u_eff"):
            value = getattr(self, key)
            if value is not None:
                setattr(self, key, value[:steps_done])
        for key in self._data:
            self._data[key] = self._data[key][: self._row]

    def cost(self, Q: np.ndarray, R: np.ndarray, u: np.ndarray | None) -> float | None:
        """``J = Σ ½ (xᵀ Q x + uᵀ R u) dt`` over the controller steps, ``x = [e, s]``.

        None where ``u`` ``(K, n)`` is unknown (a controller that reports no input).
        """
        if u is None or (u.size and np.isnan(u).all()):
            return None
        x = np.concatenate([self.e, self.s], axis=1)
        quad = np.einsum("ki,ij,kj->", x, Q, x) + np.einsum("ki,ij,kj->", u, R, u)
        return float(0.5 * self.period * quad)

    def arrays(self) -> dict[str, np.ndarray]:
        """The logged series by name."""
        return dict(self._data)


@numba.njit(cache=True)
def _fast(k, q, dq, ref, lam, tau, u, has_u, e_log, s_log, tau_log, u_log, limits, speed):
    n = q.size
    e, s = e_log[k], s_log[k]
    for i in range(n):
        e[i] = ref[0, i] - q[i]
        out = max(limits[0, i] - q[i], q[i] - limits[1, i])  # NaN compares false: not kept
        if out > limits[2, i]:
            limits[2, i] = out
        if abs(dq[i]) > speed[0, i]:  # NaN compares false: not kept
            speed[0, i] = abs(dq[i])
            speed[1, i] = k
    power = 0.0
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += lam[i, j] * e[j]
        s[i] = ref[1, i] - dq[i] + acc
        tau_log[k, i] = tau[i]
        power += tau[i] * tau[i]
        if has_u:
            u_log[k, i] = u[i]
    return power


@dataclass(frozen=True)
class Result:
    """A finished (or diverged) run: its :class:`~armrl.results.summary.Summary` and time series.

    Each series of :data:`SERIES` is an attribute, e.g. ``result.e`` ``(T, n)``.
    ``step_time_us`` ``(K,)`` holds the wall time of each ``controller.step`` [µs] where the run
    was timed (``simulate(..., time_steps=True)``), else None; ``loop_time_s`` is the wall time
    of the simulation loop alone [s] (``summary.wall_time_s`` adds building the controller and
    summarizing). Neither is written to disk.
    """

    summary: Summary
    arrays: dict[str, np.ndarray] = field(repr=False)
    step_time_us: np.ndarray | None = None
    loop_time_s: float | None = None

    def __post_init__(self):
        missing = set(SERIES) - set(self.arrays)
        if missing:
            raise ValueError(f"a result needs every series of SERIES; missing {sorted(missing)}")

    def __getattr__(self, name: str) -> np.ndarray:
        if name in SERIES:
            return self.arrays[name]
        raise AttributeError(name)

    @property
    def success(self) -> bool:
        """True when the run finished without diverging (``"ok"``, or ``"degraded"``)."""
        return self.summary.success

    ok = success

    @property
    def message(self) -> str:
        """What the run reached, or why it stopped."""
        return self.summary.message

    def series(self) -> dict[str, np.ndarray]:
        """The time series by name, in the order of :data:`SERIES`."""
        return {key: self.arrays[key] for key in SERIES}


def save_result(result: Result, out_dir: Path) -> None:
    """Write ``summary.json`` and ``result.npz`` into ``out_dir``, each atomically."""
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write(out_dir / "result.npz", lambda fh: write_npz(fh, result.series()))
    text = result.summary.to_json()
    atomic_write(out_dir / "summary.json", lambda fh: fh.write(text))


def table1(result: Result) -> str:
    """Learned against exact weights, as the paper's Table 1, in Markdown."""
    s = result.summary
    lr = s.learning
    exact = lr.exact_weights
    lines = [
        f"# {s.scenario}, seed {s.seed}, {s.mode} mode: learned and exact weights",
        "",
        f"Branch: {lr.branch}. Max weight error: "
        + (f"{lr.max_weight_error:.2e}." if lr.max_weight_error is not None else "n/a."),
        "",
        "| W | basis function | critic | actor | exact |",
        "|---|---|---|---|---|",
    ]
    for i, (wc, wa) in enumerate(zip(lr.critic_weights, lr.actor_weights, strict=True)):
        ex = f"{exact[i]:.4f}" if exact is not None else "–"
        lines.append(f"| W{i + 1} | {lr.basis[i]} | {wc:.4f} | {wa:.4f} | {ex} |")
    return "\n".join(lines) + "\n"
