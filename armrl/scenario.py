"""Scenarios: what to simulate, read from TOML (or a dict) and validated on the way in.

A scenario is data: the robot, the reference, the disturbance, the cost, the gains, the learning
options and the simulation settings. Every value is checked when it is read; a bad one raises
:class:`~armrl.errors.ScenarioError` naming the file, the key and the value. The objects that a
seed drives (initial state, initial weights, random disturbance, extrapolation states) are built
later from the scenario and its ``seed``, so ``dataclasses.replace(scenario, seed=k)`` is a new run.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armrl.basis.base import check_basis
from armrl.errors import ArmrlError, ScenarioError
from armrl.faults import FaultSpec
from armrl.robot import Robot, joint_ranges, load_robot
from armrl.tracking import SCALARS, WINDOWS

MODES = ("default", "paper")
BASES = ("paper", "quadratic", "inertia")


@dataclass(frozen=True)
class SimulationSpec:
    """Time steps.

    Attributes:
        dt: plant integration step [s].
        controller_rate: controller sampling rate [Hz]; its period is a multiple of ``dt``.
        integrator: ``"rk4"`` or ``"euler"`` (semi-implicit) for the plant.
        log_rate: rate of the logged time series [Hz]; its period is a multiple of the
            controller's.
        max_speed: a joint-velocity norm above this [rad/s or m/s] counts as divergence.
    """

    dt: float = 0.001
    controller_rate: float = 1000.0
    integrator: str = "rk4"
    log_rate: float = 100.0
    max_speed: float = 1e3


@dataclass(frozen=True)
class InitialSpec:
    """Initial joint state: explicit ``(n,)`` vectors, or ``None`` for uniform random draws.

    Attributes:
        q, dq: ``(n,)`` or None.
        on_reference: start on the reference (``q = "reference"``): ``q(0) = q_ref(0)``,
            ``q̇(0) = q̇_ref(0)``.
        q_range: ``(low, high)`` of random ``q(0)`` [rad or m], numbers or ``(n,)`` each (a
            scenario's ``q_range_fraction`` gives them as fractions of each joint's range).
        dq_range: ``(low, high)`` of random ``q̇(0)`` [rad/s or m/s].
    """

    q: np.ndarray | None = None
    dq: np.ndarray | None = None
    q_range: tuple[float, float] = (-1.0, 1.0)
    dq_range: tuple[float, float] = (-1.0, 1.0)
    on_reference: bool = False


@dataclass(frozen=True)
class ReferenceSpec:
    """The reference: ``kind`` is ``"sinusoid"``, ``"step"`` or ``"custom"``.

    Attributes:
        amplitude, frequency, phase, offset: sinusoid, ``(n,)`` each ([rad], [rad/s], [rad], [rad]).
        value: step, ``(n,)`` [rad].
        trajectory, exosystem: custom callables (see :class:`armrl.reference.CustomReference`).
        blend: where > 0, the reference starts at the measured state and blends into this one
            over ``blend`` [s] (:class:`armrl.reference.Blend`).
    """

    kind: str
    amplitude: np.ndarray | None = None
    frequency: np.ndarray | None = None
    phase: np.ndarray | None = None
    offset: np.ndarray | None = None
    value: np.ndarray | None = None
    trajectory: Callable | None = None
    exosystem: Callable | None = None
    blend: float = 0.0


@dataclass(frozen=True)
class DisturbanceSpec:
    """The disturbance: ``kind`` is none, sinusoid, random, custom or sum (of ``parts``).

    Attributes:
        amplitude, frequency, phase, offset: sinusoid, ``(n,)`` each ([N m], [rad/s], [rad], [N m]).
        low, high, hold: random levels in ``[low, high]`` [N m] redrawn every ``hold`` [s].
        function: custom ``t -> d`` callable.
    """

    kind: str = "none"
    amplitude: np.ndarray | None = None
    frequency: np.ndarray | None = None
    phase: np.ndarray | None = None
    offset: np.ndarray | None = None
    low: np.ndarray | None = None
    high: np.ndarray | None = None
    hold: float | None = None
    function: Callable | None = None
    parts: tuple = ()


@dataclass(frozen=True)
class ControllerSpec:
    """Sliding variable and RISE gains.

    Attributes:
        lambda1: ``λ1`` ``(n, n)``, symmetric positive definite [1/s].
        lambda2: ``Λ2`` diagonal ``(n,)`` [1/s].
        ks: ``Ks`` diagonal ``(n,)``. A scenario may give ``rise_bandwidth`` ``ω`` [rad/s]
            instead: then ``(Ks + I)_j = ω m_j`` with ``m_j = 1 / (M⁻¹)_jj`` at the reference's
            centre, which keeps the sliding dynamics near ``ω`` on light and heavy joints alike
            (and may give ``-1 < ks_j < 0`` on light joints).
        gamma1: ``Γ1`` diagonal ``(n,)`` [N m]; or ``gamma1_per_inertia`` ``g``: ``Γ1_j = g m_j``.
        zeta1, zeta2: bounds for the gain condition (27) [N m], [N m/s]; None derives them from
            the disturbance.
        anti_windup: clip the torque at the model's effort limits and hold RISE's integral on
            the joints that saturate.
        feedforward: ``"none"`` (the paper's ``τ = ε̂ - u``) or ``"model"`` (``τ = f̂ + ε̂ - u``
            with the model's ``f̂`` at the reference).
        design: the :class:`armrl.gains.GainDesign` where ``gains = "auto"``, else None.
    """

    lambda1: np.ndarray
    lambda2: np.ndarray
    ks: np.ndarray
    gamma1: np.ndarray
    zeta1: float | None = None
    zeta2: float | None = None
    anti_windup: bool = False
    feedforward: str = "none"
    design: Any = None


@dataclass(frozen=True)
class LearningSpec:
    """Basis and actor–critic options.

    Attributes:
        basis: ``"paper"``, ``"quadratic"``, ``"inertia"``, or a basis object.
        kc, nu, ka1, ka2: gains of the laws (21)–(24).
        gamma0: ``Γ(0)`` ``(N, N)``, symmetric positive definite.
        phi1: covariance resetting threshold on ``λmin(Γ)``.
        initial_weights: ``(N,)``, or None for uniform draws in ``initial_weight_range``.
        initial_weight_range: ``(low, high)``.
        exact_weights: the known optimal weights ``(N,)``, or None.
        extrapolation_points: number of fixed extrapolation states (default mode); ``"auto"``
            in a file: ``max(30, 4 N)``.
        extrapolation_batch: how many of them each step uses, in turn.
        extrapolation_range: half-widths ``(e [rad], s [rad/s])`` of the sampled errors.
        extrapolation_weight: total weight of the extrapolation states in the critic law.
        warm_start_gain: ``k0`` of the admissible initial policy ``u0 = -k0 s`` (default mode)
            [N m s/rad], a number or one per joint ``(n,)``; a scenario may give
            ``warm_start_bandwidth`` ``ω0`` [1/s] instead, for ``k0_j = ω0 m_j``.
        check_points: number of states the learned branch is checked at.
        projection_margin: ``μ``: project the actor's weights so that its policy removes at least
            ``μ sᵀ R⁻¹ s`` of energy at the states used (default mode); 0: no projection.
        deploy_tolerance: apply the actor's input only once the weights solve the HJB at the
            extrapolation states to within this relative Bellman error (default mode).
        normalize: run the laws for the basis scaled to unit RMS over the sampled states
            (``Γ(0)`` and ``φ1`` then refer to the scaled basis; initial weights do not).
        reset_keep: ``κ`` in ``[0, 1)``: a covariance reset sets ``Γ⁻¹ ← κ Γ⁻¹ + Γ(0)⁻¹``;
            0 is the paper's ``Γ ← Γ(0)``.
    """

    basis: Any
    kc: float
    nu: float
    ka1: float
    ka2: float
    gamma0: np.ndarray
    phi1: float
    initial_weights: np.ndarray | None = None
    initial_weight_range: tuple[float, float] = (-1.0, 1.0)
    exact_weights: np.ndarray | None = None
    extrapolation_points: int = 30
    extrapolation_batch: int = 30
    extrapolation_range: tuple[float, float] = (0.5, 1.0)
    extrapolation_weight: float = 1.0
    warm_start_gain: float | np.ndarray = 1.0
    check_points: int = 200
    normalize: bool = False
    deploy_tolerance: float | None = None
    projection_margin: float = 0.0
    reset_keep: float = 0.0


@dataclass(frozen=True)
class ProbeSpec:
    """Exploration: ``amplitude`` [N m] per sinusoid, ``frequencies`` [rad/s], ``until`` [s]."""

    amplitude: float = 0.0
    frequencies: tuple[float, ...] = ()
    until: float = 0.0


@dataclass(frozen=True)
class UncertaintySpec:
    """How the controller's model and the plant differ.

    Attributes:
        mass_scale, inertia_scale: factors on the controller's link masses and inertias.
        viscous_friction: plant damping the controller does not know, ``(n,)`` [N m s/rad].
        coulomb_friction: plant Coulomb friction the controller does not know, ``(n,)`` [N m].
    """

    mass_scale: float = 1.0
    inertia_scale: float = 1.0
    viscous_friction: np.ndarray | None = None
    coulomb_friction: np.ndarray | None = None


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``n`` is the robot's number of joints, ``N`` the basis size."""

    name: str
    source: str
    robot: str
    duration: float
    seed: int
    mode: str
    simulation: SimulationSpec
    initial: InitialSpec
    reference: ReferenceSpec
    disturbance: DisturbanceSpec
    Q: np.ndarray
    R: np.ndarray
    controller: ControllerSpec
    learning: LearningSpec
    probe: ProbeSpec
    uncertainty: UncertaintySpec
    n: int = field(default=0)
    lock: tuple[str, ...] = ()
    faults: FaultSpec = field(default_factory=FaultSpec)
    expect: dict = field(default_factory=dict)

    def with_overrides(self, **overrides) -> Scenario:
        """A copy with top-level fields replaced (``seed``, ``duration``, ``mode``), re-checked."""
        for key in overrides:
            if key not in ("seed", "duration", "mode", "name"):
                raise ScenarioError(
                    self.source, key, "only seed, duration, mode and name can be replaced"
                )
        data = dict(overrides)
        reader = _Reader(self.source)
        if "seed" in data:
            data["seed"] = reader.integer("seed", data["seed"], low=0, high=2**32 - 1)
        if "duration" in data:
            data["duration"] = reader.number("duration", data["duration"], positive=True)
        if "mode" in data:
            data["mode"] = reader.choice("mode", data["mode"], MODES)
        return dataclasses.replace(self, **data)

    def to_dict(self) -> dict:
        """The resolved scenario as plain JSON-ready data (callables by name)."""
        return _plain(dataclasses.asdict(self))


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if callable(value) or not isinstance(value, str | int | float | bool | type(None)):
        return getattr(value, "__name__", type(value).__name__)
    return value


class _Reader:
    """Typed, checked reads of scenario values; every failure names the source and key."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, problem: str):
        raise ScenarioError(self.source, key, problem)

    def table(self, key: str, value) -> dict:
        if not isinstance(value, dict):
            self.fail(key, f"must be a table of keys, got {type(value).__name__} {value!r}")
        return dict(value)

    def leftovers(self, prefix: str, table: dict, known) -> None:
        for key in table:
            where = f"{prefix}.{key}" if prefix else key
            self.fail(where, f"unknown key; known keys here are: {', '.join(sorted(known))}")

    def number(
        self, key, value, *, positive=False, nonnegative=False, low=None, high=None
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(key, f"must be a number, got {type(value).__name__} {value!r}")
        value = float(value)
        if not math.isfinite(value):
            self.fail(key, f"must be finite, got {value}")
        if positive and value <= 0:
            self.fail(key, f"must be > 0, got {value:g}")
        if nonnegative and value < 0:
            self.fail(key, f"must be >= 0, got {value:g}")
        if low is not None and value < low:
            self.fail(key, f"must be >= {low:g}, got {value:g}")
        if high is not None and value > high:
            self.fail(key, f"must be <= {high:g}, got {value:g}")
        return value

    def fraction(self, key, value) -> float:
        """A number in ``[0, 1)``."""
        value = self.number(key, value, nonnegative=True)
        if value >= 1.0:
            self.fail(key, f"must be below 1, got {value:g}")
        return value

    def integer(self, key, value, *, low=None, high=None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be a whole number, got {type(value).__name__} {value!r}")
        if low is not None and value < low:
            self.fail(key, f"must be >= {low}, got {value}")
        if high is not None and value > high:
            self.fail(key, f"must be <= {high}, got {value}")
        return int(value)

    def boolean(self, key, value) -> bool:
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false, got {type(value).__name__} {value!r}")
        return value

    def string(self, key, value) -> str:
        if not isinstance(value, str):
            self.fail(key, f"must be a string, got {type(value).__name__} {value!r}")
        return value

    def choice(self, key, value, options) -> str:
        value = self.string(key, value)
        if value not in options:
            self.fail(key, f"must be one of {', '.join(options)}; got {value!r}")
        return value

    def array(self, key, value, shape) -> np.ndarray:
        """A numeric array of ``shape``; a scalar fills a vector, a vector fills a diagonal."""
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if isinstance(value, bool) or not isinstance(value, int | float | list | tuple):
            self.fail(
                key, f"must be a number or a list of numbers, got {type(value).__name__} {value!r}"
            )
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError):
            self.fail(
                key, f"must be numbers in a regular {_shape_text(shape)} array, got {value!r}"
            )
        if arr.dtype == object or not np.issubdtype(arr.dtype, np.floating):
            self.fail(key, f"must be numbers, got {value!r}")
        if arr.ndim == 0:
            arr = (
                np.full(shape[0], float(arr)) if len(shape) == 1 else float(arr) * np.eye(shape[0])
            )
        elif len(shape) == 2 and arr.ndim == 1 and shape[0] == shape[1] and arr.size == shape[0]:
            arr = np.diag(arr)
        if arr.shape != tuple(shape):
            self.fail(
                key, f"must have shape {_shape_text(shape)}, got shape {_shape_text(arr.shape)}"
            )
        if not np.all(np.isfinite(arr)):
            self.fail(key, "must be finite numbers")
        return arr

    def vector(self, key, value, n, *, positive=False, nonnegative=False) -> np.ndarray:
        arr = self.array(key, value, (n,))
        if positive and np.any(arr <= 0):
            self.fail(key, f"every entry must be > 0, got {arr.tolist()}")
        if nonnegative and np.any(arr < 0):
            self.fail(key, f"every entry must be >= 0, got {arr.tolist()}")
        return arr

    def spd(self, key, value, n) -> np.ndarray:
        arr = self.array(key, value, (n, n))
        if not np.allclose(arr, arr.T, rtol=0, atol=1e-12 * max(1.0, np.abs(arr).max())):
            self.fail(key, "must be symmetric")
        lam = np.linalg.eigvalsh(arr).min()
        if lam <= 0:
            self.fail(key, f"must be positive definite; its smallest eigenvalue is {lam:.4g}")
        return arr

    def interval(self, key, value) -> tuple[float, float]:
        arr = self.array(key, value, (2,))
        if not arr[0] <= arr[1]:
            self.fail(key, f"must be [low, high] with low <= high, got {arr.tolist()}")
        return float(arr[0]), float(arr[1])


def _shape_text(shape) -> str:
    return str(tuple(int(s) for s in shape))


def basis_size(basis, robot: Robot) -> int:
    """Number of functions of a named basis (or a basis object) for ``robot``."""
    from armrl.build import make_basis

    return int(make_basis(basis, robot).size)


def scenario_from_dict(
    data: dict, source: str = "<dict>", base_dir: Path | None = None
) -> Scenario:
    """Validate a scenario given as nested dicts (the TOML layout) and return it.

    Args:
        data: the scenario's tables and keys.
        source: what to call it in messages (a file path for files).
        base_dir: folder that a relative ``robot`` path is resolved against.

    Raises:
        ScenarioError: any missing, unknown or invalid key.
    """
    rd = _Reader(source)
    top = rd.table("scenario", data)
    sections = {
        "simulation",
        "initial",
        "reference",
        "disturbance",
        "cost",
        "controller",
        "learning",
        "probe",
        "uncertainty",
        "faults",
        "expect",
    }
    known_top = {"name", "robot", "lock", "duration", "seed", "mode", *sections}
    got = {k: top.pop(k) for k in list(top) if k in known_top}
    rd.leftovers("", top, known_top)
    for key in ("robot", "duration", "reference", "cost", "controller", "learning"):
        if key not in got:
            rd.fail(key, "is required")

    robot_key = rd.string("robot", got["robot"])
    robot_ref = robot_key
    if "/" in robot_key or robot_key.endswith(".urdf"):  # a path: made absolute, so that the
        # run can be replayed from any folder
        robot_ref = str((Path(base_dir or ".") / robot_key).resolve())
    lock = got.get("lock", [])
    if not isinstance(lock, list) or not all(isinstance(p, str) for p in lock):
        rd.fail("lock", f"must be a list of joint-name patterns, got {lock!r}")
    try:
        robot = load_robot(robot_ref, lock=lock)
    except ArmrlError as exc:
        rd.fail("robot", str(exc))
    n = robot.nv

    name = rd.string("name", got.get("name", Path(source).stem))
    duration = rd.number("duration", got["duration"], positive=True)
    seed = rd.integer("seed", got.get("seed", 0), low=0, high=2**32 - 1)
    mode = rd.choice("mode", got.get("mode", "default"), MODES)

    simulation = _simulation(rd, got.get("simulation", {}))
    initial = _initial(rd, got.get("initial", {}), robot)
    reference = _reference(rd, got["reference"], robot)
    disturbance = _disturbance(rd, got.get("disturbance", {"kind": "none"}), robot)
    uncertainty = _uncertainty(rd, got.get("uncertainty", {}), robot)
    auto = {  # what gains = "auto" designs from: the controller's model, not the plant
        "model": _scaled(robot, uncertainty),
        "disturbance": disturbance,
        "period": 1.0 / simulation.controller_rate,
        "horizon": duration,
        "start_range": _start_range(initial),
    }
    controller = _controller(rd, got["controller"], robot, reference, auto)
    Q, R, exact = _cost(rd, got["cost"], robot, controller, reference)  # noqa: N806
    learning = _learning(rd, got["learning"], robot, reference)
    if learning.exact_weights is None and exact is not None and learning.basis == "inertia":
        learning = dataclasses.replace(learning, exact_weights=exact)
    probe = _probe(rd, got.get("probe", {}))
    faults = _faults(rd, got.get("faults", {}))
    expect = _expect(rd, got.get("expect", {}), n)
    return Scenario(
        name=name,
        source=source,
        robot=robot_ref,
        lock=tuple(lock),
        duration=duration,
        seed=seed,
        mode=mode,
        simulation=simulation,
        initial=initial,
        reference=reference,
        disturbance=disturbance,
        Q=Q,
        R=R,
        controller=controller,
        learning=learning,
        probe=probe,
        uncertainty=uncertainty,
        n=n,
        faults=faults,
        expect=expect,
    )


def _cost(rd: _Reader, value, robot: Robot, controller: ControllerSpec, reference):
    """``(Q, R, exact weights or None)``: ``Q`` as given, or built from ``P`` (ground truth)."""
    n = robot.nv
    cost = rd.table("cost", value)
    if ("R" in cost) == ("R_bandwidth" in cost):
        rd.fail("cost.R", "give exactly one of R and R_bandwidth")
    m = _joint_inertia(robot, reference)
    if "R" in cost:
        R = rd.spd("cost.R", cost.pop("R"), n)  # noqa: N806
    else:  # R = diag(1 / (ω m_j)): u* = -R⁻¹ s then acts at ω [rad/s] on every joint
        omega = rd.number("cost.R_bandwidth", cost.pop("R_bandwidth"), positive=True)
        R = np.diag(1.0 / (omega * m))  # noqa: N806
    if "P_per_inertia" in cost:
        if "P" in cost:
            rd.fail("cost.P", "give P or P_per_inertia, not both")
        p = rd.number("cost.P_per_inertia", cost.pop("P_per_inertia"), positive=True)
        cost["P"] = p * np.diag(m)
    if "Q" in cost and "P" in cost:
        rd.fail("cost", "give Q, or P (for the cost whose optimal value is known), not both")
    if "P" in cost:
        P = rd.spd("cost.P", cost.pop("P"), n)  # noqa: N806
        rd.leftovers("cost", cost, {"P", "P_per_inertia", "R", "R_bandwidth"})
        from armrl.ground_truth import exact_cost

        try:
            exact = exact_cost(robot, P, controller.lambda1, R)
        except ArmrlError as exc:
            rd.fail("cost.P", str(exc).removeprefix("exact_cost: "))
        return exact.Q, R, exact.weights
    if "Q" not in cost:
        rd.fail("cost.Q", "is required (or P, for the cost whose optimal value is known)")
    Q = rd.spd("cost.Q", cost.pop("Q"), 2 * n)  # noqa: N806
    rd.leftovers("cost", cost, {"Q", "R", "R_bandwidth", "P", "P_per_inertia"})
    return Q, R, None


def _pop_all(rd: _Reader, section: str, value, spec: dict) -> dict:
    """Read the keys of a table with ``spec = {key: reader(key_path, value)}``; reject others."""
    table = rd.table(section, value)
    out = {}
    for key, read in spec.items():
        if key in table:
            out[key] = read(f"{section}.{key}", table.pop(key))
    rd.leftovers(section, table, spec)
    return out


def _simulation(rd: _Reader, value) -> SimulationSpec:
    got = _pop_all(
        rd,
        "simulation",
        value,
        {
            "dt": lambda k, v: rd.number(k, v, positive=True),
            "controller_rate": lambda k, v: rd.number(k, v, positive=True),
            "integrator": lambda k, v: rd.choice(k, v, ("rk4", "euler")),
            "log_rate": lambda k, v: rd.number(k, v, positive=True),
            "max_speed": lambda k, v: rd.number(k, v, positive=True),
        },
    )
    spec = SimulationSpec(**got)
    steps = 1.0 / (spec.controller_rate * spec.dt)
    if abs(steps - round(steps)) > 1e-9 * steps or round(steps) < 1:
        rd.fail(
            "simulation.controller_rate",
            f"its period 1/{spec.controller_rate:g} s must be a whole multiple of "
            f"dt = {spec.dt:g} s",
        )
    per_log = spec.controller_rate / spec.log_rate
    if abs(per_log - round(per_log)) > 1e-9 * per_log or round(per_log) < 1:
        rd.fail(
            "simulation.log_rate",
            f"must divide controller_rate = {spec.controller_rate:g} Hz, got {spec.log_rate:g} Hz",
        )
    return spec


def _random_or_vector(rd: _Reader, n: int):
    def read(key, value):
        if isinstance(value, str) and value == "random":
            return None
        return rd.vector(key, value, n)

    return read


def _initial(rd: _Reader, value, robot: Robot) -> InitialSpec:
    n = robot.nv
    table = rd.table("initial", value)
    if "q_range_fraction" in table:  # of each joint's range: (low (n,), high (n,))
        if "q_range" in table:
            rd.fail("initial.q_range_fraction", "give q_range_fraction or q_range, not both")
        f0, f1 = rd.interval("initial.q_range_fraction", table.pop("q_range_fraction"))
        if f0 < 0 or f1 > 1:
            rd.fail("initial.q_range_fraction", f"must lie in [0, 1], got {[f0, f1]}")
        lo, hi = joint_ranges(robot)
        table["q_range"] = (lo + f0 * (hi - lo), lo + f1 * (hi - lo))
    if isinstance(table.get("q"), str) and table["q"] == "reference":
        table.pop("q")
        if "dq" in table:
            rd.fail("initial.dq", 'is set by q = "reference"; remove it')
        return InitialSpec(on_reference=True, **_pop_all(rd, "initial", table, {}))
    value = table
    got = _pop_all(
        rd,
        "initial",
        value,
        {
            "q": _random_or_vector(rd, n),
            "dq": _random_or_vector(rd, n),
            "q_range": lambda k, v: v if isinstance(v, tuple) else rd.interval(k, v),
            "dq_range": rd.interval,
        },
    )
    return InitialSpec(**got)


def _reference(rd: _Reader, value, robot: Robot) -> ReferenceSpec:
    n = robot.nv
    table = rd.table("reference", value)
    fractions = {}
    for key in ("amplitude_fraction", "offset_fraction"):
        if key in table:
            frac = rd.vector(f"reference.{key}", table.pop(key), n, nonnegative=True)
            if np.any(frac > 1):
                rd.fail(f"reference.{key}", f"must be in [0, 1], got {frac.tolist()}")
            plain = key.removesuffix("_fraction")
            if plain in table:
                rd.fail(f"reference.{key}", f"give {key} or {plain}, not both")
            fractions[plain] = frac
    if fractions:  # fractions of each joint's range
        lo, hi = joint_ranges(robot)
        if "amplitude" in fractions:
            table["amplitude"] = 0.5 * fractions["amplitude"] * (hi - lo)
        if "offset" in fractions:
            table["offset"] = lo + fractions["offset"] * (hi - lo)
    blend = rd.number("reference.blend", table.pop("blend", 0.0), nonnegative=True)
    kind = rd.choice(
        "reference.kind", table.pop("kind", "sinusoid"), ("sinusoid", "step", "custom")
    )
    vec = lambda k, v: rd.vector(k, v, n)  # noqa: E731
    if kind == "sinusoid":
        got = _pop_all(
            rd,
            "reference",
            table,
            {
                "amplitude": vec,
                "frequency": vec,
                "phase": vec,
                "offset": vec,
            },
        )
        if "amplitude" not in got or "frequency" not in got:
            rd.fail("reference", "a sinusoid needs amplitude and frequency")
        got.setdefault("phase", np.zeros(n))
        got.setdefault("offset", np.zeros(n))
    elif kind == "step":
        got = _pop_all(rd, "reference", table, {"value": vec})
        if "value" not in got:
            rd.fail("reference.value", "is required for a step")
    else:
        got = _pop_all(
            rd,
            "reference",
            table,
            {
                "trajectory": _callable(rd),
                "exosystem": _callable(rd),
            },
        )
        if "trajectory" not in got:
            rd.fail("reference.trajectory", "is required for a custom reference")
    return ReferenceSpec(kind=kind, blend=blend, **got)


def _callable(rd: _Reader):
    def read(key, value):
        if not callable(value):
            rd.fail(key, f"must be a callable, got {type(value).__name__}")
        return value

    return read


def _effort_fractions(rd: _Reader, section: str, table: dict, keys, robot: Robot) -> None:
    """Replace ``KEY_effort_fraction`` by ``KEY = fraction × effort`` per joint, in place.

    Where a joint states no effort limit, the fraction is of its largest gravity torque
    (:meth:`armrl.robot.Robot.effort_scale`).
    """
    for key in keys:
        name = f"{key}_effort_fraction"
        if name in table:
            if key in table:
                rd.fail(f"{section}.{name}", f"give {name} or {key}, not both")
            frac = rd.vector(f"{section}.{name}", table.pop(name), robot.nv)
            table[key] = frac * robot.effort_scale()


def _disturbance(rd: _Reader, value, robot: Robot, where: str = "disturbance") -> DisturbanceSpec:
    n = robot.nv
    table = rd.table(where, value)
    kind = rd.choice(
        f"{where}.kind",
        table.pop("kind", "none"),
        ("none", "sinusoid", "random", "custom", "sum"),
    )
    vec = lambda k, v: rd.vector(k, v, n)  # noqa: E731
    if kind == "sinusoid":
        _effort_fractions(rd, where, table, ("amplitude", "offset"), robot)
        got = _pop_all(
            rd,
            where,
            table,
            {
                "amplitude": vec,
                "frequency": vec,
                "phase": vec,
                "offset": vec,
            },
        )
        if "amplitude" not in got:
            rd.fail(f"{where}.amplitude", "is required for a sinusoid")
        got.setdefault("frequency", np.ones(n))
        got.setdefault("phase", np.zeros(n))
        got.setdefault("offset", np.zeros(n))
    elif kind == "random":
        _effort_fractions(rd, where, table, ("low", "high"), robot)
        got = _pop_all(
            rd,
            where,
            table,
            {
                "low": vec,
                "high": vec,
                "hold": lambda k, v: rd.number(k, v, positive=True),
            },
        )
        for key in ("low", "high", "hold"):
            if key not in got:
                rd.fail(f"{where}.{key}", "is required for a random disturbance")
        if np.any(got["low"] > got["high"]):
            rd.fail(f"{where}.low", f"must not exceed high; got {got['low'].tolist()}")
    elif kind == "custom":
        got = _pop_all(rd, where, table, {"function": _callable(rd)})
        if "function" not in got:
            rd.fail(f"{where}.function", "is required for a custom disturbance")
    elif kind == "sum":
        parts = table.pop("parts", None)
        if not isinstance(parts, list) or not parts:
            rd.fail(f"{where}.parts", "a sum needs a list of disturbance tables ([[...parts]])")
        got = {
            "parts": tuple(
                _disturbance(rd, part, robot, f"{where}.parts[{k}]") for k, part in enumerate(parts)
            )
        }
        rd.leftovers(where, table, ("kind", "parts"))
    else:
        got = _pop_all(rd, where, table, {})
    return DisturbanceSpec(kind=kind, **got)


def _controller(
    rd: _Reader, value, robot: Robot, reference: ReferenceSpec, auto: dict
) -> ControllerSpec:
    """The ``[controller]`` table; ``auto`` has what ``gains = "auto"`` designs from."""
    n = robot.nv
    pos = lambda k, v: rd.vector(k, v, n, positive=True)  # noqa: E731
    got = _pop_all(
        rd,
        "controller",
        value,
        {
            "gains": lambda k, v: rd.choice(k, v, ("auto",)),
            "gain_margin": lambda k, v: rd.number(k, v, low=1.0),
            "model_error": lambda k, v: rd.number(k, v, nonnegative=True),
            "lambda1_max": lambda k, v: rd.number(k, v, positive=True),
            "gain_schedule": rd.boolean,
            "feedforward": lambda k, v: rd.choice(k, v, ("none", "model")),
            "lambda1": lambda k, v: rd.spd(k, v, n),
            "lambda2": pos,
            "ks": pos,
            "gamma1": pos,
            "rise_bandwidth": lambda k, v: rd.number(k, v, positive=True),
            "gamma1_per_inertia": lambda k, v: rd.number(k, v, positive=True),
            "zeta1": lambda k, v: rd.number(k, v, nonnegative=True),
            "zeta2": lambda k, v: rd.number(k, v, nonnegative=True),
            "anti_windup": rd.boolean,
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
        m = _joint_inertia(robot, reference)
        if "rise_bandwidth" in got:  # (Ks + I)_j = bandwidth · m_j
            got["ks"] = got.pop("rise_bandwidth") * m - 1.0
        if "gamma1_per_inertia" in got:
            got["gamma1"] = got.pop("gamma1_per_inertia") * m
    for key in ("lambda1", "lambda2"):
        if key not in got:
            rd.fail(f"controller.{key}", "is required")
    return ControllerSpec(**got)


GAIN_KEYS = ("lambda1", "lambda2", "ks", "gamma1", "rise_bandwidth", "gamma1_per_inertia")
_DESIGN_ARGS = {"gain_margin": "margin", "gain_schedule": "schedule"}


def _design(rd: _Reader, robot: Robot, reference: ReferenceSpec, auto: dict, got, options):
    """Gains from :func:`armrl.gains.design_gains` for the controller's model of ``robot``."""
    from armrl.build import make_disturbance, make_reference
    from armrl.gains import design_gains

    n = robot.nv
    disturbance = make_disturbance(auto["disturbance"], n, auto["horizon"], 0)
    z1, z2 = disturbance.joint_bounds() if hasattr(disturbance, "joint_bounds") else (None, None)
    if "zeta1" in got:
        z1 = np.full(n, got["zeta1"])
    if "zeta2" in got:
        z2 = np.full(n, got["zeta2"])
    if z1 is None or z2 is None:
        rd.fail("controller.gains", "needs zeta1 and zeta2 for a custom disturbance: state them")
    nominal = dataclasses.replace(reference, blend=0.0)
    try:
        design = design_gains(
            auto["model"],
            auto["period"],
            make_reference(nominal),
            zeta1=z1,
            zeta2=z2,
            rates=disturbance.joint_rate_bounds()
            if hasattr(disturbance, "joint_rate_bounds") and "zeta2" not in got
            else None,
            feedforward=got.get("feedforward", "none"),
            horizon=auto["horizon"],
            lambda1=got.get("lambda1"),
            start_range=auto["start_range"],
            **{_DESIGN_ARGS.get(k, k): v for k, v in options.items()},
        )
    except ArmrlError as exc:
        rd.fail("controller.gains", str(exc).removeprefix('gains = "auto": '))
    return {
        "lambda1": design.lambda1,
        "lambda2": design.lambda2,
        "ks": design.ks,
        "gamma1": design.gamma1,
        "design": design,
    }


def _joint_inertia(robot: Robot, reference: ReferenceSpec) -> np.ndarray:
    """``1 / (M⁻¹)_jj`` at the reference's centre, ``(n,)``: the inertia each joint moves alone."""
    if reference.kind == "sinusoid":
        q = reference.offset
    elif reference.kind == "step":
        q = reference.value
    else:
        q = np.asarray(reference.trajectory(0.0)[0], float)
    return 1.0 / np.diag(robot.mass_matrix_inverse(q))


def _learning(rd: _Reader, value, robot: Robot, reference) -> LearningSpec:
    n = robot.nv
    table = rd.table("learning", value)
    basis = table.pop("basis", "inertia")
    if isinstance(basis, str):
        basis = rd.choice("learning.basis", basis, BASES)
        if basis == "paper" and n != 2:
            rd.fail("learning.basis", f"'paper' is the 2-DOF basis (30); this robot has {n} joints")
    else:
        try:
            check_basis(basis)
        except ArmrlError as exc:
            rd.fail("learning.basis", f"must be paper, quadratic, inertia or a basis object: {exc}")
    size = basis_size(basis, robot)
    weights = lambda k, v: rd.vector(k, v, size)  # noqa: E731
    got = _pop_all(
        rd,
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
            "exact_weights": weights,
            "extrapolation_points": lambda k, v: (
                max(30, 4 * size)
                if isinstance(v, str) and v == "auto"
                else rd.integer(k, v, low=0, high=100_000)
            ),
            "extrapolation_batch": lambda k, v: rd.integer(k, v, low=1, high=100_000),
            "extrapolation_range": lambda k, v: tuple(rd.vector(k, v, 2, positive=True).tolist()),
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
        got["warm_start_gain"] = got.pop("warm_start_bandwidth") * _joint_inertia(robot, reference)
    lam0 = float(np.linalg.eigvalsh(got["gamma0"]).min())
    if got["phi1"] >= lam0:
        rd.fail(
            "learning.phi1",
            f"must be below the smallest eigenvalue of gamma0 ({lam0:g}); got {got['phi1']:g}",
        )
    return LearningSpec(basis=basis, **got)


def _faults(rd: _Reader, value) -> FaultSpec:
    nonneg = lambda k, v: rd.number(k, v, nonnegative=True)  # noqa: E731
    got = _pop_all(
        rd,
        "faults",
        value,
        {
            "sensor_noise_q": nonneg,
            "sensor_noise_dq": nonneg,
            "torque_saturation": rd.boolean,
            "payload_mass": nonneg,
            "payload_time": nonneg,
            "actuator_delay_steps": lambda k, v: rd.integer(k, v, low=0, high=1000),
        },
    )
    return FaultSpec(**got)


def _expect(rd: _Reader, value, n: int) -> dict:
    """Bounds on the run's figures: a number, or for a per-joint window one bound per joint."""

    def per_joint(key, v):
        if isinstance(v, list):
            return rd.vector(key, v, n, nonnegative=True).tolist()
        return rd.number(key, v, nonnegative=True)

    spec = {key: (lambda k, v: rd.number(k, v, nonnegative=True)) for key in SCALARS}
    spec.update({key: per_joint for key in WINDOWS})
    spec["status"] = lambda k, v: rd.choice(k, v, ("ok", "diverged"))
    return _pop_all(rd, "expect", value, spec)


def _probe(rd: _Reader, value) -> ProbeSpec:
    got = _pop_all(
        rd,
        "probe",
        value,
        {
            "amplitude": lambda k, v: rd.number(k, v, nonnegative=True),
            "frequencies": lambda k, v: tuple(
                rd.array(k, v, (len(v) if isinstance(v, list) else 1,)).tolist()
            ),
            "until": lambda k, v: rd.number(k, v, nonnegative=True),
        },
    )
    return ProbeSpec(**got)


def _uncertainty(rd: _Reader, value, robot: Robot) -> UncertaintySpec:
    n = robot.nv
    table = rd.table("uncertainty", value)
    _effort_fractions(rd, "uncertainty", table, ("viscous_friction", "coulomb_friction"), robot)
    got = _pop_all(
        rd,
        "uncertainty",
        table,
        {
            "mass_scale": lambda k, v: rd.number(k, v, positive=True),
            "inertia_scale": lambda k, v: rd.number(k, v, positive=True),
            "viscous_friction": lambda k, v: rd.vector(k, v, n, nonnegative=True),
            "coulomb_friction": lambda k, v: rd.vector(k, v, n, nonnegative=True),
        },
    )
    return UncertaintySpec(**got)


def _absolute_robot(data: dict, folder: Path) -> dict:
    robot = data.get("robot")
    if isinstance(robot, str) and ("/" in robot or robot.endswith(".urdf")):
        candidate = Path(robot)
        data["robot"] = str(
            candidate if candidate.is_absolute() else (folder / candidate).resolve()
        )
    return data


def _merge(base: dict, child: dict) -> dict:
    out = dict(base)
    for key, value in child.items():
        out[key] = (
            _merge(out[key], value)
            if isinstance(value, dict) and isinstance(out.get(key), dict)
            else value
        )
    return out


def _extend(data: dict, path: Path, seen: tuple) -> dict:
    """``extends = "other.toml"``: the other file's tables, with this file's keys on top."""
    if "extends" not in data:
        return data
    base_path = data.pop("extends")
    if not isinstance(base_path, str):
        raise ScenarioError(str(path), "extends", f"must be a file name, got {base_path!r}")
    full = (path.parent / base_path).resolve()
    if full in seen:
        raise ScenarioError(str(path), "extends", f"{base_path} extends itself, in a loop")
    try:
        base = tomllib.loads(full.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(str(path), "extends", f"no such scenario file {full}") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(str(path), "extends", f"{full} cannot be read ({exc})") from exc
    base = _absolute_robot(_extend(base, full, (*seen, full)), full.parent)
    return _merge(base, _absolute_robot(data, path.parent))


def load_scenario(path: str | Path, **overrides) -> Scenario:
    """Read and validate a scenario TOML file.

    Args:
        path: the file.
        **overrides: top-level values to replace (``seed``, ``duration``, ``mode``, ``name``,
            and ``robot``: a name or a URDF path, relative to the working folder).

    Raises:
        ScenarioError: missing or malformed file, unknown key, or an invalid value.
    """
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(source, "", "no such scenario file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(source, "", f"cannot be read ({exc})") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "", f"not valid TOML ({exc})") from exc
    data = _extend(data, path, seen=(path.resolve(),))
    robot = overrides.pop("robot", None)
    if robot is not None:
        robot = str(robot)
        looks_like_path = "/" in robot or robot.endswith(".urdf")
        data["robot"] = str(Path(robot).resolve()) if looks_like_path else robot
    scenario = scenario_from_dict(data, source=source, base_dir=path.parent)
    return scenario.with_overrides(**overrides) if overrides else scenario


def scenario_robot(scenario: Scenario) -> Robot:
    """The scenario's robot, with its locked joints locked (the plant's model)."""
    return load_robot(scenario.robot, lock=scenario.lock)


def controller_robot(scenario: Scenario) -> Robot:
    """The controller's model: the scenario's robot with its mass and inertia scales applied."""
    return _scaled(scenario_robot(scenario), scenario.uncertainty)


def _start_range(initial: InitialSpec) -> tuple[np.ndarray, np.ndarray] | None:
    """Where the robot may start, ``(low, high)`` per joint (None: on the reference)."""
    if initial.on_reference:
        return None
    if initial.q is not None:
        return initial.q, initial.q
    return tuple(np.asarray(v, float) for v in initial.q_range)


def _scaled(robot: Robot, u: UncertaintySpec) -> Robot:
    if u.mass_scale == 1.0 and u.inertia_scale == 1.0:
        return robot
    return robot.scaled(u.mass_scale, u.inertia_scale)
