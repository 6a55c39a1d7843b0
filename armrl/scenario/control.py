"""Readers of the scenario's control sections, resolved against the robot.

The cost, the controller's gains (designed where ``gains = "auto"``) and the learning options.
"""

from __future__ import annotations

import numpy as np

from armrl.control.basis import BASES, BasisSpec, check_basis, make_basis
from armrl.control.gains import GainOptions, design_gains
from armrl.control.ground_truth import exact_cost
from armrl.control.reference import ReferenceSpec, make_reference
from armrl.control.reference_check import ACTIONS as LIMIT_ACTIONS
from armrl.core.errors import ArmrlError
from armrl.plant.disturbance import make_disturbance
from armrl.plant.sensors import encoder_resolution, velocity_transfers
from armrl.robot.model import Robot
from armrl.scenario.cutoffs import with_cutoffs
from armrl.scenario.reader import Reader
from armrl.scenario.specs import (
    BALANCES,
    ControllerSpec,
    InitialSpec,
    LearningSpec,
    UncertaintySpec,
)


def read_cost(rd: Reader, value, robot: Robot, controller: ControllerSpec, reference):
    """``(Q, R, exact weights or None)``: ``Q`` as given, or built from ``P`` (ground truth)."""
    n = robot.nv
    cost = rd.table("cost", value)
    if ("R" in cost) == ("R_bandwidth" in cost):
        rd.fail("cost.R", "give exactly one of R and R_bandwidth")
    m = joint_inertia(robot, reference)
    if "R" in cost:
        R = rd.spd("cost.R", cost.pop("R"), n)
    else:  # R = diag(1 / (ω m_j)): u* = -R⁻¹ s then acts at ω [rad/s] on every joint
        omega = rd.number("cost.R_bandwidth", cost.pop("R_bandwidth"), positive=True)
        R = np.diag(1.0 / rd.product("cost.R_bandwidth", omega, m))
    if "P_per_inertia" in cost:
        if "P" in cost:
            rd.fail("cost.P", "give P or P_per_inertia, not both")
        p = rd.number("cost.P_per_inertia", cost.pop("P_per_inertia"), positive=True)
        cost["P"] = np.diag(rd.product("cost.P_per_inertia", p, m))
    if "Q" in cost and "P" in cost:
        rd.fail("cost", "give Q, or P (for the cost whose optimal value is known), not both")
    if "P" in cost:
        P = rd.spd("cost.P", cost.pop("P"), n)
        rd.leftovers("cost", cost, {"P", "P_per_inertia", "R", "R_bandwidth"})
        try:
            exact = exact_cost(robot, P, controller.lambda1, R)
        except ArmrlError as exc:
            rd.fail("cost.P", str(exc).removeprefix("exact_cost: "))
        return exact.Q, R, exact.weights
    if "Q" not in cost:
        rd.fail("cost.Q", "is required (or P, for the cost whose optimal value is known)")
    Q = rd.spd("cost.Q", cost.pop("Q"), 2 * n)
    rd.leftovers("cost", cost, {"Q", "R", "R_bandwidth", "P", "P_per_inertia"})
    return Q, R, None


def read_controller(  # noqa: C901
    rd: Reader, value, robot: Robot, reference: ReferenceSpec, auto: dict
) -> ControllerSpec:
    """The ``[controller]`` table; ``auto`` has what ``gains = "auto"`` designs from."""
    n = robot.nv
    # a stated gain beyond 1e6 (lambda [1/s], ks, gamma1 [N m]) is not a physical one
    pos = lambda k, v: rd.vector(k, v, n, positive=True, high=GAIN_CAP)  # noqa: E731
    got = rd.keys(
        "controller",
        value,
        {
            "gains": lambda k, v: rd.choice(k, v, ("auto",)),
            "gain_margin": lambda k, v: rd.number(k, v, low=1.0),
            "model_error": lambda k, v: rd.number(k, v, nonnegative=True),
            "lambda1_max": lambda k, v: rd.number(k, v, positive=True),
            "gain_schedule": rd.boolean,
            "feedforward": lambda k, v: rd.choice(k, v, ("none", "model", "identify")),
            "lambda1": lambda k, v: rd.spd(k, v, n, high=GAIN_CAP),
            "lambda2": pos,
            "ks": pos,
            "gamma1": pos,
            "rise_bandwidth": lambda k, v: rd.number(k, v, positive=True),
            "gamma1_per_inertia": lambda k, v: rd.number(k, v, positive=True),
            "zeta1": lambda k, v: rd.number(k, v, nonnegative=True),
            "zeta2": lambda k, v: rd.number(k, v, nonnegative=True),
            "anti_windup": rd.boolean,
            "watchdog": rd.boolean,
            "watchdog_weight_limit": lambda k, v: rd.number(k, v, positive=True, high=1e150),
            "joint_limits": rd.boolean,
            "joint_limit_margin": lambda k, v: rd.number(k, v, nonnegative=True, high=0.45),
            "velocity_limits": lambda k, v: rd.choice(k, v, LIMIT_ACTIONS),
            "position_limits": lambda k, v: rd.choice(k, v, LIMIT_ACTIONS),
            "effort_limits": lambda k, v: rd.choice(k, v, LIMIT_ACTIONS),
        },
    )
    design_keys = ("gain_margin", "model_error", "lambda1_max", "gain_schedule")
    if got.pop("gains", None) == "auto":
        given = [k for k in GAIN_KEYS if k in got and k != "lambda1"]
        if given:
            rd.fail(f"controller.{given[0]}", 'is designed by gains = "auto"; remove it')
        options = {k: got.pop(k) for k in design_keys if k in got}
        got.update(_design(rd, robot, reference, auto, got, options))
        return ControllerSpec(**got)
    for key in design_keys:
        if key in got:
            rd.fail(f"controller.{key}", 'applies to gains = "auto" only')
    for plain, scaled in (("ks", "rise_bandwidth"), ("gamma1", "gamma1_per_inertia")):
        if (plain in got) == (scaled in got):
            rd.fail(f"controller.{plain}", f"give exactly one of {plain} and {scaled}")
    if "rise_bandwidth" in got or "gamma1_per_inertia" in got:
        m = joint_inertia(robot, reference)
        if "rise_bandwidth" in got:  # (Ks + I)_j = bandwidth · m_j
            got["ks"] = rd.product("controller.rise_bandwidth", got.pop("rise_bandwidth"), m) - 1.0
        if "gamma1_per_inertia" in got:
            got["gamma1"] = rd.product(
                "controller.gamma1_per_inertia", got.pop("gamma1_per_inertia"), m
            )
    for key in ("lambda1", "lambda2"):
        if key not in got:
            rd.fail(f"controller.{key}", "is required")
    return ControllerSpec(**got)


#: The largest entry of a stated gain (``lambda1``, ``lambda2`` [1/s], ``ks``, ``gamma1`` [N m]).
GAIN_CAP = 1e6
GAIN_KEYS = ("lambda1", "lambda2", "ks", "gamma1", "rise_bandwidth", "gamma1_per_inertia")
_DESIGN_ARGS = {"gain_margin": "margin", "gain_schedule": "schedule"}


def _design(rd: Reader, robot: Robot, reference: ReferenceSpec, auto: dict, got, options):
    """Gains from :func:`~armrl.control.gains.design_gains` for the controller's ``robot``."""
    n = robot.nv
    disturbance = make_disturbance(auto["disturbance"], n, auto["horizon"], 0)
    z1, z2 = disturbance.joint_bounds() if hasattr(disturbance, "joint_bounds") else (None, None)
    if "zeta1" in got:
        z1 = np.full(n, got["zeta1"])
    if "zeta2" in got:
        z2 = np.full(n, got["zeta2"])
    if z1 is None or z2 is None:
        rd.fail(
            "controller.gains",
            "needs zeta1 and zeta2 for a disturbance that states no bounds: state them",
        )
    rates = None  # bounds on the rate and acceleration of d, where the disturbance states them
    if hasattr(disturbance, "joint_rate_bounds") and "zeta2" not in got:
        rates = disturbance.joint_rate_bounds()
        rates = None if rates[0] is None or rates[1] is None else rates
    sensors, period = auto["sensors"], auto["period"]

    def designed(cutoff=None):
        asked = GainOptions(
            zeta1=z1,
            zeta2=z2,
            rates=rates,
            feedforward=got.get("feedforward", "none"),
            horizon=auto["horizon"],
            lambda1=got.get("lambda1"),
            start_range=auto["start_range"],
            velocity=velocity_transfers(sensors, period, n, cutoff),
            **{_DESIGN_ARGS.get(k, k): v for k, v in options.items()},
        )
        return design_gains(auto["model"], period, make_reference(reference, blend=False), asked)

    try:
        with np.errstate(over="ignore", invalid="ignore"):  # huge bounds: refused just below
            if sensors.auto_cutoff:
                resolution = encoder_resolution(sensors, auto["kinds"])
                design = with_cutoffs(designed, sensors, period, resolution)
            else:
                design = designed()
    except ArmrlError as exc:
        rd.fail("controller.gains", str(exc).removeprefix('gains = "auto": '))
    gains = (design.lambda1, design.lambda2, design.ks, design.gamma1)
    if not all(np.all(np.isfinite(g)) for g in gains):
        rd.fail("controller.gains", "the design gives gains that are not finite numbers; lower "
                "gain_margin, model_error, zeta1 or zeta2")  # fmt: skip
    if not np.all(design.ks + 1.0 > 0.0) or not np.all(design.lambda2 > 0.0):
        rd.fail("controller.gains", "the design gives no gain (Ks + I or lambda2 is zero); "
                "lower gain_margin")  # fmt: skip
    return {
        "lambda1": design.lambda1,
        "lambda2": design.lambda2,
        "ks": design.ks,
        "gamma1": design.gamma1,
        "design": design,
    }


def joint_inertia(robot: Robot, reference: ReferenceSpec) -> np.ndarray:
    """``1 / (M⁻¹)_jj`` at the reference's centre, ``(n,)``: the inertia each joint moves alone."""
    q = make_reference(reference, blend=False).centre()
    return 1.0 / np.diag(robot.mass_matrix_inverse(q))


def read_basis(rd: Reader, value, robot: Robot):
    """A :class:`BasisSpec` from a kind's name or a table with ``kind``; or a basis object."""
    where = "learning.basis"
    if isinstance(value, str | dict):
        table = {"kind": value} if isinstance(value, str) else dict(value)
        if "kind" not in table and ("terms" in table or "monomials" in table):
            table["kind"] = "polynomial"  # a basis written in the file
        if "kind" not in table:
            rd.fail(where, "give terms = [...] and/or monomials = {of = [...], degrees = [...]}, "
                    f"or a kind ({', '.join(BASES.names())})")  # fmt: skip
        kind = rd.choice(f"{where}.kind" if isinstance(value, dict) else where,
                         table.pop("kind", None), BASES.names())  # fmt: skip
        return BasisSpec(kind, BASES[kind].read(rd, where, table, robot))
    try:
        check_basis(value)
    except ArmrlError as exc:
        kinds = ", ".join(BASES.names())
        rd.fail(where, f"must be a basis kind ({kinds}) or a basis object: {exc}")
    return value


def read_learning(rd: Reader, value, robot: Robot, reference) -> LearningSpec:
    """The ``[learning]`` table; its vectors sized for the basis."""
    table = rd.table("learning", value)
    basis = read_basis(rd, table.pop("basis", "inertia"), robot)
    try:
        size = int(make_basis(basis, robot).size)
    except ArmrlError as exc:
        rd.fail("learning.basis", str(exc))
    weights = lambda k, v: rd.vector(k, v, size)  # noqa: E731
    got = rd.keys(
        "learning",
        table,
        {
            "kc": lambda k, v: rd.number(k, v, positive=True),
            "nu": lambda k, v: rd.number(k, v, positive=True),
            "ka1": lambda k, v: rd.number(k, v, nonnegative=True),
            "ka2": lambda k, v: rd.number(k, v, nonnegative=True),
            "gamma0": lambda k, v: rd.spd(k, v, size),
            "phi1": lambda k, v: rd.number(k, v, positive=True),
            "initial_weights": lambda k, v: (
                None if isinstance(v, str) and v == "random" else weights(k, v)
            ),
            "initial_weight_range": rd.interval,
            "exact_weights": lambda k, v: None if v == "none" else weights(k, v),
            "extrapolation_points": lambda k, v: (
                max(30, 4 * size)
                if isinstance(v, str) and v == "auto"
                else rd.integer(k, v, low=0, high=100_000)
            ),
            "extrapolation_batch": lambda k, v: rd.integer(k, v, low=1, high=100_000),
            "extrapolation_range": lambda k, v: tuple(rd.vector(k, v, 2, positive=True).tolist()),
            "extrapolation_balance": lambda k, v: rd.choice(k, v, BALANCES),
            "extrapolation_weight": lambda k, v: rd.number(k, v, positive=True),
            "warm_start_gain": lambda k, v: rd.number(k, v, positive=True),
            "warm_start_bandwidth": lambda k, v: rd.number(k, v, positive=True),
            "check_points": lambda k, v: rd.integer(k, v, low=1, high=100_000),
            "normalize": rd.boolean,
            "deploy_tolerance": lambda k, v: rd.number(k, v, positive=True),
            "projection_margin": lambda k, v: rd.number(k, v, nonnegative=True),
            "reset_keep": lambda k, v: rd.fraction(k, v),
        },
    )
    for key in ("kc", "nu", "ka1", "ka2", "gamma0", "phi1"):
        if key not in got:
            rd.fail(f"learning.{key}", "is required")
    if "warm_start_gain" in got and "warm_start_bandwidth" in got:
        rd.fail(
            "learning.warm_start_gain", "give warm_start_gain or warm_start_bandwidth, not both"
        )
    if "warm_start_bandwidth" in got:  # u0 = -ω0 diag(m) s
        got["warm_start_gain"] = rd.product("learning.warm_start_bandwidth",
                                            got.pop("warm_start_bandwidth"),
                                            joint_inertia(robot, reference))  # fmt: skip
    lam0 = float(np.linalg.eigvalsh(got["gamma0"]).min())
    if got["phi1"] >= lam0:
        rd.fail(
            "learning.phi1",
            f"must be below the smallest eigenvalue of gamma0 ({lam0:g}); got {got['phi1']:g}",
        )
    return LearningSpec(basis=basis, **got)


def start_range(initial: InitialSpec) -> tuple[np.ndarray, np.ndarray] | None:
    """Where the robot may start, ``(low, high)`` per joint (None: on the reference)."""
    if initial.on_reference:
        return None
    if initial.q is not None:
        return initial.q, initial.q
    return tuple(np.asarray(v, float) for v in initial.q_range)


def scaled(robot: Robot, u: UncertaintySpec) -> Robot:
    """The controller's model: ``robot`` with the uncertainty's mass and inertia scales."""
    if u.mass_scale == 1.0 and u.inertia_scale == 1.0:
        return robot
    return robot.scaled(u.mass_scale, u.inertia_scale)
