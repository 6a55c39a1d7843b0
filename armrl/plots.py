"""The paper's figures of a run, as matplotlib figures (the caller saves or shows them).

``tracking`` (Figs. 2, 6, 13), ``rise_estimate`` (Figs. 3, 7, 10), ``critic_weights`` (Figs. 4, 8,
11) and ``actor_weights`` (Figs. 5, 9, 12), with the exact weights as dashed lines where known.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from armrl.results import Result  # noqa: E402
from armrl.tracking import SETTLE_THRESHOLD  # noqa: E402


def tracking(result: Result) -> Figure:
    """Joint positions against the reference, and the tracking error."""
    n = result.q.shape[1]
    fig, axes = plt.subplots(
        n + 1, 1, figsize=(9, 2.2 * (n + 1)), sharex=True, layout="constrained"
    )
    for j in range(n):
        ax = axes[j]
        ax.plot(result.t, result.q_ref[:, j], "--", color="k", lw=1, label=f"$q_{{ref,{j + 1}}}$")
        ax.plot(result.t, result.q[:, j], color=f"C{j}", lw=1.2, label=f"$q_{j + 1}$")
        ax.set_ylabel(f"joint {j + 1} [rad]")
        ax.legend(loc="upper right", fontsize=8)
    ax = axes[-1]
    for j in range(n):
        ax.plot(result.t, result.e[:, j], color=f"C{j}", lw=1, label=f"$e_{j + 1}$")
    for sign in (1, -1):
        ax.axhline(sign * SETTLE_THRESHOLD, color="grey", ls=":", lw=1)
    ax.set_ylim(-0.2, 0.2)
    ax.set_ylabel("error [rad]")
    ax.set_xlabel("time [s]")
    ax.legend(loc="upper right", fontsize=8)
    settle = result.summary.tracking.settle_time_s
    note = f"settled at {settle:.2f} s" if settle is not None else "not settled"
    fig.suptitle(f"{result.summary.scenario}: tracking ({note}; ±{SETTLE_THRESHOLD} rad dotted)")
    return fig


def _joint_panels(result: Result, solid, dashed, clip_to, title: str) -> Figure:
    """One panel per joint [N m]: ``solid = (label, (T, n))`` in colour, ``dashed`` in black.

    The y axis is limited to the range of ``clip_to`` ``(T, n)`` after settling.
    """
    n = result.q.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.3 * n), sharex=True, layout="constrained")
    for j in range(n):
        ax = axes[j]
        ax.plot(result.t, dashed[1][:, j], "--", color="k", lw=0.9, label=dashed[0])
        ax.plot(result.t, solid[1][:, j], color=f"C{j}", lw=1, label=solid[0])
        ax.set_ylabel(f"joint {j + 1} [N m]")
        _clip_to_steady(ax, result, clip_to[:, j])
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{result.summary.scenario}: {title} (transient clipped)")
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
    W = getattr(result, key)  # noqa: N806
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
        result, (r"$\tau$", result.tau), (r"actor $\hat u$", result.u_actor), result.tau, "torque"
    )


def bellman_error(result: Result) -> Figure:
    """The Bellman error at the measured state, ``|δ|`` on a log scale."""
    fig, ax = plt.subplots(figsize=(9, 3.5), layout="constrained")
    ax.semilogy(result.t, np.abs(result.delta) + 1e-300, lw=0.8, color="C3")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"$|\delta|$ at the measured state")
    ax.set_title(f"{result.summary.scenario}: Bellman error")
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
    ax = axes[0, 0]
    for j in range(n):
        ax.plot(t, result.q_ref[:, j], "--", color="k", lw=0.8)
        ax.plot(t, result.q[:, j], color=f"C{j}", lw=1, label=f"$q_{j + 1}$")
    ax.set(title="joints (reference dashed)", ylabel="[rad]")
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[0, 1]
    for j in range(n):
        ax.plot(t, result.e[:, j], color=f"C{j}", lw=0.8, label=f"$e_{j + 1}$")
    for sign in (1, -1):
        ax.axhline(sign * SETTLE_THRESHOLD, color="grey", ls=":", lw=1)
    ax.set(title="tracking error", ylabel="[rad]", ylim=(-0.2, 0.2))
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[1, 0]
    for j in range(n):
        ax.plot(t, result.f_plus_d[:, j], "--", color="k", lw=0.8)
        ax.plot(t, result.eps_hat[:, j], color=f"C{j}", lw=0.8, label=rf"$\hat\epsilon_{j + 1}$")
    _clip_to_steady(ax, result, result.f_plus_d)
    ax.set(title="RISE estimate (true f + d dashed)", ylabel="[N m]")
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[1, 1]
    for j in range(n):
        ax.plot(t, result.tau[:, j], color=f"C{j}", lw=0.8, label=rf"$\tau_{j + 1}$")
    _clip_to_steady(ax, result, result.tau)
    ax.set(title="torque", ylabel="[N m]")
    ax.legend(fontsize=7, loc="upper right")
    exact = result.summary.learning.exact_weights
    for ax, W, name in ((axes[2, 0], result.Wc, "critic"), (axes[2, 1], result.Wa, "actor")):  # noqa: N806
        for i in range(W.shape[1]):
            ax.plot(t, W[:, i], color=f"C{i % 10}", lw=1)
            if exact is not None:
                ax.axhline(exact[i], color=f"C{i % 10}", ls="--", lw=0.7)
        ax.set(title=f"{name} weights (exact dashed)", xlabel="time [s]")
    s = result.summary
    lr = s.learning
    err = lr.max_weight_error
    tail = f", max |W - W*| = {err:.1e}" if err is not None else ""
    fig.suptitle(f"{s.scenario} seed {s.seed} ({s.mode} mode): {s.status}, {lr.branch}{tail}")
    return fig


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
    """The figures :data:`FIGURES` draws for ``result`` (``friction`` where identified)."""
    identified = result.summary.friction_identified is not None
    return [name for name in FIGURES if name != "friction" or identified]


FIGURES = {
    "tracking": tracking,
    "rise_estimate": rise_estimate,
    "critic_weights": critic_weights,
    "actor_weights": actor_weights,
    "torque": torque,
    "bellman_error": bellman_error,
    "dashboard": dashboard,
    "friction": friction,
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
