"""The paper's figures of a run, as matplotlib figures (the caller saves or shows them).

``tracking`` (Figs. 2, 6, 13), ``rise_estimate`` (Figs. 3, 7, 10), ``critic_weights`` (Figs. 4, 8,
11) and ``actor_weights`` (Figs. 5, 9, 12), with the exact weights as dashed lines where known;
and the run's own: ``torque``, ``bellman_error``, ``dashboard``, ``friction``, ``task_space``
(:mod:`armrl.results.task_figure`).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from armrl.results.result import Result
from armrl.results.task_figure import has_task_space, task_space


def _joints(result: Result) -> tuple[list[str], list[str], list[str]]:
    """Each joint's name, position unit and effort unit, from the summary."""
    s = result.summary
    n = result.q.shape[1]
    names = list(s.joint_names) if s.joint_names else [f"joint {j + 1}" for j in range(n)]
    units = s.joint_units or {}
    return names, units.get("position") or ["rad"] * n, units.get("effort") or ["N m"] * n


def _envelope(t: np.ndarray, y: np.ndarray, width: float) -> np.ndarray:
    """The running maximum of ``y`` ``(T, n)`` over the last ``width`` [s] at each sample."""
    if t.size < 2:
        return y
    k = max(1, int(round(width / float(np.median(np.diff(t))))))
    padded = np.concatenate([np.full((k - 1, y.shape[1]), -np.inf), y])
    return np.lib.stride_tricks.sliding_window_view(padded, k, axis=0).max(axis=-1)


def _error_limits(e: np.ndarray) -> tuple[float, float]:
    """A log range that holds ``|e|`` ``(T, n)`` (from its smallest 0.1 %) and the settle bar."""
    finite = e[np.isfinite(e) & (e > 0)]
    if not finite.size:
        return 1e-6, 1.0
    return max(float(np.quantile(finite, 0.001)), 1e-12) / 2, max(float(finite.max()), 0.1) * 2


def error_panel(ax, result: Result, joints=None, envelope: float | None = None) -> None:
    """``|e|`` of ``joints`` (all by default) on a log axis, the windows' maxima, the settle bar.

    Each window of :data:`armrl.results.tracking.WINDOWS` the run has is drawn as the joint's
    maximum over its span (last half dashed, the late window dotted), so the summary's figures are
    on the plot. ``envelope`` [s]: draw the running maximum over that time instead of ``|e|``
    itself, one distinct line per joint.
    """
    names, units, _ = _joints(result)
    joints = range(len(names)) if joints is None else joints
    t, e = result.t, np.abs(result.e)
    tr, duration = result.summary.tracking, result.summary.requested_duration_s
    windows = (
        (tr.max_abs_error_last_half_rad, 0.5 * duration, "--"),
        (tr.max_abs_error_late_rad, tr.late_start_s, ":"),
    )
    shown = _envelope(t, e, envelope) if envelope else e
    floor = np.finfo(float).tiny
    for j in joints:
        colour = f"C{j % 10}"
        ax.semilogy(t, np.maximum(shown[:, j], floor), color=colour, lw=0.8,
                    label=f"{names[j]} [{units[j]}]")  # fmt: skip
        for values, start, style in windows:
            if values is not None and t.size:
                ax.hlines(values[j], start, t[-1], colors=colour, linestyles=style, lw=1.3)
    bands = tr.settle_band or []  # (an old summary may not state them)
    for band in sorted({float(bands[j]) for j in joints if j < len(bands)}):  # each joint's own
        ax.axhline(band, color="grey", ls="-.", lw=1)
    ax.set_ylim(*_error_limits(e))


def _error_note(result: Result) -> str:
    late = result.summary.tracking.late_start_s
    tail = f", after {late:g} s :" if late is not None else ""
    return f"|e|, log axis; settle band -.; maxima: last half --{tail}"


def tracking(result: Result) -> Figure:
    """Each joint: its position against the reference, and its ``|e|`` on a log axis."""
    n = result.q.shape[1]
    names, units, _ = _joints(result)
    fig, axes = plt.subplots(n, 2, figsize=(13, 1.9 * n + 1.4), sharex=True, squeeze=False,
                             layout="constrained")  # fmt: skip
    for j in range(n):
        ax = axes[j, 0]
        ax.plot(result.t, result.q_ref[:, j], "--", color="k", lw=1, label="reference")
        ax.plot(result.t, result.q[:, j], color=f"C{j % 10}", lw=1.2, label=names[j])
        ax.set_ylabel(f"{names[j]} [{units[j]}]", fontsize=8)
        ax.legend(loc="upper right", fontsize=7)
        ax = axes[j, 1]
        error_panel(ax, result, joints=[j])
        ax.set_ylabel(f"|e| [{units[j]}]", fontsize=8)
        tr = result.summary.tracking
        if tr.max_abs_error_late_rad is not None and tr.settle_band:
            ax.text(0.01, 0.04, f"{names[j]}: max |e| after {tr.late_start_s:g} s "
                    f"{tr.max_abs_error_late_rad[j]:.3g} {units[j]} "
                    f"(settle band {tr.settle_band[j]:g})",
                    transform=ax.transAxes, fontsize=7, va="bottom",
                    bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})  # fmt: skip
    axes[0, 0].set_title("position (reference dashed)", fontsize=9)
    axes[0, 1].set_title(_error_note(result), fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    settle = result.summary.tracking.settle_time_s
    note = f"settled at {settle:.3g} s" if settle is not None else "not settled"
    fig.suptitle(f"{result.summary.scenario}: tracking ({note})")
    return fig


def _joint_panels(result: Result, solid, dashed, clip_to, title: str, limits=False) -> Figure:
    """One panel per joint, in its effort unit: ``solid = (label, (T, n))``, ``dashed`` black.

    The y axis is limited to the range of ``clip_to`` ``(T, n)`` after settling, or, with
    ``limits``, to the joint's effort limits (drawn red) and what reached beyond them.
    """
    n = result.q.shape[1]
    names, _, effort_units = _joints(result)
    effort = result.summary.effort_Nm
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.0 * n + 1.0), sharex=True, layout="constrained")
    axes = np.atleast_1d(axes)
    for j in range(n):
        ax = axes[j]
        ax.plot(result.t, dashed[1][:, j], "--", color="k", lw=0.9, label=dashed[0])
        ax.plot(result.t, solid[1][:, j], color=f"C{j % 10}", lw=1, label=solid[0])
        ax.set_ylabel(f"{names[j]} [{effort_units[j]}]", fontsize=8)
        limit = np.inf if effort is None or effort[j] is None else float(effort[j])
        if limits and not np.isfinite(limit):
            _clip_to_steady(ax, result, clip_to[:, j])
            ax.text(0.01, 0.04, "no effort limit stated", transform=ax.transAxes, fontsize=7,
                    va="bottom", bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})  # fmt: skip
        elif limits:
            for sign in (1, -1):
                ax.axhline(sign * limit, color="C3", lw=1, ls="-")
            peak = float(np.nanmax(np.abs(solid[1][:, j]))) if result.t.size else 0.0
            top = 1.1 * max(limit, peak)
            ax.set_ylim(-top, top)
            ax.text(0.01, 0.04, f"limit ±{limit:.3g}, peak {peak:.3g} ({peak / limit:.0%})",
                    transform=ax.transAxes, fontsize=7, va="bottom",
                    bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})  # fmt: skip
        else:
            _clip_to_steady(ax, result, clip_to[:, j])
        ax.legend(loc="upper right", fontsize=7)
    axes[-1].set_xlabel("time [s]")
    tail = "effort limits red" if limits else "transient clipped"
    fig.suptitle(f"{result.summary.scenario}: {title} ({tail})")
    return fig


def rise_estimate(result: Result) -> Figure:
    """RISE's estimate ``ε̂`` against the true ``f + d``."""
    return _joint_panels(
        result,
        (r"RISE $\hat\epsilon$", result.eps_hat),
        ("true $f + d$", result.f_plus_d),
        result.f_plus_d,
        "RISE estimate of f + d",
    )


def _weights(result: Result, key: str, title: str) -> Figure:
    W = getattr(result, key)
    names = result.summary.learning.basis
    exact = result.summary.learning.exact_weights
    fig, ax = plt.subplots(figsize=(9, 4.5), layout="constrained")
    for i in range(W.shape[1]):
        label = names[i] if i < len(names) else f"W{i + 1}"
        ax.plot(result.t, W[:, i], color=f"C{i % 10}", lw=1.2, label=label)
        if exact is not None:
            ax.axhline(exact[i], color=f"C{i % 10}", ls="--", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("weight")
    if W.shape[1] <= 12:
        ax.legend(loc="upper right", fontsize=7, ncol=2)
    err = result.summary.learning.max_weight_error
    tail = f"; max |W - W*| = {err:.1e} (exact dashed)" if err is not None else ""
    ax.set_title(f"{result.summary.scenario}: {title} ({result.summary.learning.branch}{tail})")
    return fig


def torque(result: Result) -> Figure:
    """Joint torques ``τ`` and the actor's share ``û``."""
    return _joint_panels(
        result,
        (r"$\tau$", result.tau),
        (r"actor $\hat u$", result.u_actor),
        result.tau,
        "torque",
        limits=True,
    )


def bellman_error(result: Result) -> Figure:
    """The Bellman error at the measured state, ``|δ|`` on a log scale."""
    fig, ax = plt.subplots(figsize=(9, 3.5), layout="constrained")
    ax.semilogy(result.t, np.abs(result.delta) + 1e-300, lw=0.8, color="C3")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"$|\delta|$ at the measured state")
    ax.set_title(f"{result.summary.scenario}: Bellman error (the controller's model's dynamics)")
    return fig


def _clip_to_steady(ax, result: Result, y: np.ndarray) -> None:
    """Limit the y axis to the range after settling, so the transient does not hide the rest."""
    settle = result.summary.tracking.settle_time_s
    if settle is None or result.t.size == 0:
        return
    tail = y[result.t >= settle]
    if tail.size:
        lo, hi = float(tail.min()), float(tail.max())
        pad = 0.15 * max(hi - lo, 1e-9)
        ax.set_ylim(lo - pad, hi + pad)


def critic_weights(result: Result) -> Figure:
    """Critic weights ``Ŵc`` over time."""
    return _weights(result, "Wc", "critic weights")


def actor_weights(result: Result) -> Figure:
    """Actor weights ``Ŵa`` over time."""
    return _weights(result, "Wa", "actor weights")


def dashboard(result: Result) -> Figure:
    """All panels of a run on one page."""
    n = result.q.shape[1]
    fig, axes = plt.subplots(3, 2, figsize=(14, 10), layout="constrained")
    t = result.t
    names, units, efforts = _joints(result)
    ax = axes[0, 0]
    for j in range(n):
        ax.plot(t, result.q_ref[:, j], "--", color="k", lw=0.8)
        ax.plot(t, result.q[:, j], color=f"C{j % 10}", lw=1, label=f"{names[j]} [{units[j]}]")
    ax.set(title="joints (reference dashed)", ylabel="position")
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[0, 1]
    error_panel(ax, result, envelope=0.25)
    ax.set_title(_error_note(result).replace("|e|", "|e| (max over 0.25 s)"), fontsize=9)
    ax.legend(fontsize=7, loc="lower right", ncol=min(n, 4))
    ax = axes[1, 0]
    for j in range(n):
        ax.plot(t, result.f_plus_d[:, j], "--", color="k", lw=0.8)
        ax.plot(t, result.eps_hat[:, j], color=f"C{j % 10}", lw=0.8, label=names[j])
    _clip_to_steady(ax, result, result.f_plus_d)
    ax.set(
        title="RISE estimate (true f + d dashed)", ylabel=f"[{' or '.join(dict.fromkeys(efforts))}]"
    )
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[1, 1]
    effort = np.array([np.inf if e is None else e for e in result.summary.effort_Nm], float)
    peak = np.nanmax(np.abs(result.tau), axis=0, initial=0.0)
    scale = np.where(np.isfinite(effort), effort, np.where(peak > 0, peak, 1.0))
    for j in range(n):
        label = names[j] if np.isfinite(effort[j]) else f"{names[j]} (no limit: over its peak)"
        ax.plot(t, result.tau[:, j] / scale[j], color=f"C{j % 10}", lw=0.8, label=label)
    for sign in (1, -1):
        ax.axhline(sign, color="C3", lw=1)
    ax.set(title="torque over each joint's effort limit (limits red)", ylabel=r"$\tau$ / limit")
    top = 1.1 * max(1.0, float(np.nanmax(np.abs(result.tau) / scale, initial=0.0)))
    ax.set_ylim(-top, top)
    ax.legend(fontsize=7, loc="upper right")
    _weight_panels(axes[2], result)
    s, lr = result.summary, result.summary.learning
    err = None if lr is None else lr.max_weight_error
    tail = (f", {lr.branch}" if lr is not None else "") + (
        f", max |W - W*| = {err:.1e}" if err is not None else "")  # fmt: skip
    fig.suptitle(f"{s.scenario} seed {s.seed} ({s.mode} mode): {s.status}{tail}")
    return fig


def _weight_panels(axes, result: Result) -> None:
    """The critic's and the actor's weights against the exact ones; empty where none learned."""
    learning = result.summary.learning
    if learning is None:  # a controller that does not learn
        for ax in axes:
            ax.set_axis_off()
        return
    exact = learning.exact_weights
    for ax, W, name in ((axes[0], result.Wc, "critic"), (axes[1], result.Wa, "actor")):
        for i in range(W.shape[1]):
            ax.plot(result.t, W[:, i], color=f"C{i % 10}", lw=1)
            if exact is not None:
                ax.axhline(exact[i], color=f"C{i % 10}", ls="--", lw=0.7)
        ax.set(title=f"{name} weights (exact dashed)", xlabel="time [s]")


def friction(result: Result) -> Figure:
    """The friction identified per joint against the plant's and the URDF's (Coulomb, viscous)."""
    s = result.summary
    found = s.friction_identified
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5), layout="constrained")
    panels = (("coulomb_Nm", "Coulomb friction [N m]"),
              ("viscous_Nms_per_rad", "viscous friction [N m s/rad]"))  # fmt: skip
    for ax, (key, label) in zip(axes, panels, strict=True):
        model_key = "model_" + key
        bars = [(found[model_key], "URDF (start)", "0.7"), (found[key], "identified", "C0")]
        plant = s.plant_friction
        if plant is not None:
            bars.insert(1, (plant[key], "plant (true)", "C3"))
        x = np.arange(len(found[key]))
        width = 0.8 / len(bars)
        for k, (values, name, color) in enumerate(bars):
            ax.bar(x + (k - (len(bars) - 1) / 2) * width, values, width, label=name, color=color)
        ax.set_xticks(x, [f"{j + 1}" for j in x])
        ax.set_xlabel("joint")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=8)
    fig.suptitle(
        f"{s.scenario}: friction identified over {found['identified_s']:.1f} s, seed {s.seed}"
    )
    return fig


def figure_names(result: Result) -> list[str]:
    """The figures :data:`FIGURES` draws for ``result``.

    ``friction`` where the friction was identified, ``task_space`` where the run has a frame's
    path (:func:`armrl.results.task_figure.has_task_space`), the weights and the Bellman error
    where the controller learned.
    """
    learned = result.summary.learning is not None
    drawn = {"friction": result.summary.friction_identified is not None,
             "task_space": has_task_space(result), "critic_weights": learned,
             "actor_weights": learned, "bellman_error": learned}  # fmt: skip
    return [name for name in FIGURES if drawn.get(name, True)]


FIGURES = {
    "tracking": tracking,
    "rise_estimate": rise_estimate,
    "critic_weights": critic_weights,
    "actor_weights": actor_weights,
    "torque": torque,
    "bellman_error": bellman_error,
    "dashboard": dashboard,
    "friction": friction,
    "task_space": task_space,
}


def save_figure(name: str, result: Result, folder: Path) -> Path:
    """Draw the figure ``name`` of :data:`FIGURES` into ``folder/name.png``; return the path."""
    fig = FIGURES[name](result)
    path = folder / f"{name}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def save_figures(result: Result, folder: Path) -> list[Path]:
    """Draw every figure of :data:`FIGURES` into ``folder`` as PNG; return the paths."""
    folder.mkdir(parents=True, exist_ok=True)
    return [save_figure(name, result, folder) for name in figure_names(result)]
