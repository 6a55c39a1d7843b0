"""Readers of the scenario's control sections, resolved against the robot.

The cost, the controller's gains (designed where ``gains = "auto"``) and the learning options:
each table parsed by its model (:mod:`armrl.scenario.models`), its values then resolved.
"""

from __future__ import annotations

import numpy as np

from armrl.control.basis import BASES, BasisSpec, check_basis, make_basis
from armrl.control.gains import GainOptions, design_gains
from armrl.control.ground_truth import exact_cost
from armrl.control.reference import ReferenceSpec, make_reference
from armrl.core.errors import ArmrlError
from armrl.core.schema import default_of, parse
from armrl.plant.disturbance import make_disturbance
from armrl.plant.sensors import encoder_resolution, velocity_transfers
from armrl.robot.model import Robot
from armrl.scenario.cutoffs import with_cutoffs
from armrl.scenario.models import DESIGN_KEYS, GAIN_CAP, Controller, Cost, Learning
from armrl.scenario.reader import Reader
from armrl.scenario.specs import ControllerSpec, InitialSpec, LearningSpec, UncertaintySpec


def read_cost(rd: Reader, value, robot: Robot, controller: ControllerSpec, reference):
    """``(Q, R, exact weights or None)``: ``Q`` as given, or built from ``P`` (ground truth)."""
    n = robot.nv
    cost = parse(Cost, value, rd.source, "cost")
    m = joint_inertia(robot, reference)
    if cost.R is not None:
        R = rd.spd("cost.R", cost.R, n)
    else:  # R = diag(1 / (ω m_j)): u* = -R⁻¹ s then acts at ω [rad/s] on every joint
        R = np.diag(1.0 / rd.product("cost.R_bandwidth", cost.R_bandwidth, m))
    if cost.Q is not None:
        return rd.spd("cost.Q", cost.Q, 2 * n), R, None
    if cost.P_per_inertia is not None:
        P = np.diag(rd.product("cost.P_per_inertia", cost.P_per_inertia, m))
    else:
        P = rd.spd("cost.P", cost.P, n)
    try:
        exact = exact_cost(robot, P, controller.lambda1, R)
    except ArmrlError as exc:
        rd.fail("cost.P", str(exc).removeprefix("exact_cost: "))
    return exact.Q, R, exact.weights


def read_controller(
    rd: Reader, value, robot: Robot, reference: ReferenceSpec, auto: dict
) -> ControllerSpec:
    """The ``[controller]`` table; ``auto`` has what ``gains = "auto"`` designs from."""
    got = parse(Controller, value, rd.source, "controller")
    n = robot.nv
    gains = {k: got.given()[k] for k in GAIN_KEYS if k in got.given()}
    if "lambda1" in gains:  # a stated gain beyond 1e6 (lambda [1/s], ks, gamma1 [N m]) is not
        gains["lambda1"] = rd.spd("controller.lambda1", gains["lambda1"], n, high=GAIN_CAP)
    for name in ("lambda2", "ks", "gamma1"):
        if name in gains:
            gains[name] = rd.vector(f"controller.{name}", gains[name], n, positive=True,
                                    high=GAIN_CAP)  # fmt: skip
    options = {k: v for k, v in dict(got).items() if k not in (*GAIN_KEYS, *DESIGN_KEYS, "gains")}
    if got.gains == "auto":
        design = {k: getattr(got, k) for k in DESIGN_KEYS}
        gains.update(_design(rd, robot, reference, auto, {**options, **gains}, design))
        return ControllerSpec(**options, **gains)
    for name in DESIGN_KEYS:
        if name in got.given():
            rd.fail(f"controller.{name}", 'applies to gains = "auto" only')
    return ControllerSpec(**options, **_hand_gains(rd, robot, reference, gains))


def _hand_gains(rd: Reader, robot: Robot, reference: ReferenceSpec, gains: dict) -> dict:
    """The gains stated by hand, ``ks`` and ``gamma1`` also per inertia, all of them required."""
    for plain, scaled in (("ks", "rise_bandwidth"), ("gamma1", "gamma1_per_inertia")):
        if (plain in gains) == (scaled in gains):
            rd.fail(f"controller.{plain}", f"give exactly one of {plain} and {scaled}")
    if "rise_bandwidth" in gains or "gamma1_per_inertia" in gains:
        m = joint_inertia(robot, reference)
        if "rise_bandwidth" in gains:  # (Ks + I)_j = bandwidth · m_j
            gains["ks"] = rd.product("controller.rise_bandwidth", gains.pop("rise_bandwidth"),
                                     m) - 1.0  # fmt: skip
        if "gamma1_per_inertia" in gains:
            gains["gamma1"] = rd.product(
                "controller.gamma1_per_inertia", gains.pop("gamma1_per_inertia"), m
            )
    for key in ("lambda1", "lambda2"):
        if key not in gains:
            rd.fail(f"controller.{key}", "is required")
    return gains


GAIN_KEYS = ("lambda1", "lambda2", "ks", "gamma1", "rise_bandwidth", "gamma1_per_inertia")
_DESIGN_ARGS = {"gain_margin": "margin", "gain_schedule": "schedule"}


def _design(rd: Reader, robot: Robot, reference: ReferenceSpec, auto: dict, got, options):
    """Gains from :func:`~armrl.control.gains.design_gains` for the controller's ``robot``."""
    n = robot.nv
    disturbance = make_disturbance(auto["disturbance"], n, auto["horizon"], 0)
    z1, z2 = disturbance.joint_bounds() if hasattr(disturbance, "joint_bounds") else (None, None)
    if got["zeta1"] is not None:
        z1 = np.full(n, got["zeta1"])
    if got["zeta2"] is not None:
        z2 = np.full(n, got["zeta2"])
    if z1 is None or z2 is None:
        rd.fail(
            "controller.gains",
            "needs zeta1 and zeta2 for a disturbance that states no bounds: state them",
        )
    rates = None  # bounds on the rate and acceleration of d, where the disturbance states them
    if hasattr(disturbance, "joint_rate_bounds") and got["zeta2"] is None:
        rates = disturbance.joint_rate_bounds()
        rates = None if rates[0] is None or rates[1] is None else rates
    sensors, period = auto["sensors"], auto["period"]

    def designed(cutoff=None):
        asked = GainOptions(
            zeta1=z1,
            zeta2=z2,
            rates=rates,
            feedforward=got["feedforward"],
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
    got = dict(parse(Learning, value, rd.source, "learning"))
    basis = read_basis(rd, got.pop("basis"), robot)
    try:
        size = int(make_basis(basis, robot).size)
    except ArmrlError as exc:
        rd.fail("learning.basis", str(exc))
    got["gamma0"] = rd.spd("learning.gamma0", got["gamma0"], size)
    for name, unknown in (("initial_weights", "random"), ("exact_weights", "none")):
        value = got[name]
        got[name] = None if value in (unknown, None) else rd.vector(f"learning.{name}", value, size)
    got["initial_weight_range"] = rd.interval("learning.initial_weight_range",
                                              got["initial_weight_range"])  # fmt: skip
    spread = rd.vector("learning.extrapolation_range", got["extrapolation_range"], 2)
    got["extrapolation_range"] = tuple(spread.tolist())
    if got["extrapolation_points"] == "auto":
        got["extrapolation_points"] = max(default_of(Learning, "extrapolation_points"), 4 * size)
    bandwidth = got.pop("warm_start_bandwidth")
    if bandwidth is not None:  # u0 = -ω0 diag(m) s
        got["warm_start_gain"] = rd.product("learning.warm_start_bandwidth", bandwidth,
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
