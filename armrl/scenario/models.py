"""The keys of the scenario file's own tables, each declared once (:mod:`armrl.core.schema`).

One :class:`~armrl.core.schema.Section` per table: the top level, ``[simulation]``,
``[initial]``, ``[cost]``, ``[controller]``, ``[learning]``, ``[probe]``, ``[uncertainty]`` and
``[expect]``. ``[sensors]`` and ``[faults]`` are declared beside their specs
(:class:`armrl.plant.sensors.SensorKeys`, :class:`armrl.plant.faults.FaultKeys`); the keys of a
reference, disturbance or basis kind are its ``Params`` (:mod:`armrl.core.kinds`), and the keys a
kind-bearing table shares whatever its kind are
:class:`~armrl.control.reference.ReferenceShared`,
:class:`~armrl.plant.disturbance.DisturbanceShared` and :class:`BasisShared`.

The readers (:mod:`armrl.scenario.sections`, :mod:`armrl.scenario.control`) parse a table with
:func:`~armrl.core.schema.parse` and then resolve its values against the robot.
"""

from typing import Any, ClassVar, Literal

from pydantic import create_model

from armrl.control.gains import GainOptions
from armrl.control.reference_check import ACTIONS
from armrl.core.schema import Interval, Matrix, PerJoint, Section, key, number, per_joint, whole
from armrl.plant.engines import ENGINES
from armrl.plant.faults import FaultKeys
from armrl.plant.sensors import SensorKeys
from armrl.results.tracking import LATE_START, SCALARS, WINDOWS

#: The learning laws a scenario names (``mode``).
MODES = ("default", "paper")
#: How the extrapolation states' ``s`` is spread over the joints (``[learning]``).
BALANCES = ("inertia", "none")
#: The largest entry of a stated gain (``lambda1``, ``lambda2`` [1/s], ``ks``, ``gamma1`` [N m]).
GAIN_CAP = 1e6
#: The gains a scenario states by hand (``gains = "auto"`` designs them instead).
HAND_GAINS = ("lambda2", "ks", "gamma1", "rise_bandwidth", "gamma1_per_inertia")
#: The options of the gain design, only with ``gains = "auto"``.
DESIGN_KEYS = ("gain_margin", "model_error", "lambda1_max", "gain_schedule")


def _designed(name: str):
    """The default of a design option: :class:`~armrl.control.gains.GainOptions`' own."""
    return GainOptions.__dataclass_fields__[name].default


Limit = Literal[ACTIONS]  # type: ignore[valid-type]
Gain = per_joint(gt=0, le=GAIN_CAP)


class TopLevel(Section):
    """The file's own keys; the tables are its sections (each with a model of its own).

    The file's own keys; the tables below are its sections. `m_j = 1/(M⁻¹)_jj` at the
    reference's centre, used by the per-inertia keys, is the inertia joint `j` moves on its own.
    A scalar fills a vector, a vector fills a diagonal matrix. A file may begin with a line
    `#:schema PATH`: the JSON Schema `armrl schema` prints, for an editor's completion.
    """

    name: str | None = key(None, doc="the run's name (default: the file's stem)")
    robot: str = key(
        doc="a URDF, xacro (with `name:=value` arguments) or MJCF path relative "
        "to the file, URDF text, or a name: `paper_arm` or a robot of "
        "example-robot-data"
    )
    lock: list[str] = key(
        [], doc="`fnmatch` patterns of joints to fix (removed with Pinocchio's reduced model)"
    )
    package_dirs: list[str] = key([], doc="folders holding the packages of `package://` files")
    armature: PerJoint | None = key(
        None,
        unit="kg m²",
        doc="rotor inertia per joint, in the plant and the controller's model (none: 0)",
    )
    duration: number(gt=0) = key(unit="s", doc="simulated time, at least one controller period")
    seed: int = key(0, ge=0, le=2**32 - 1, doc="drives every random draw (independent streams)")
    mode: Literal[MODES] = key(
        "default",
        doc='`"paper"`: the on-trajectory laws as published; '
        '`"default"`: with extrapolation, warm start and trust region',
    )
    extends: str | None = key(
        None,
        doc="a base scenario file (relative to this one); what this "
        "file states replaces the base's forms of the same value",
    )
    simulation: dict = key({}, doc="{ref}`time steps and the plant <scenario-simulation>`")
    initial: dict = key({}, doc="{ref}`initial state <scenario-initial>`")
    reference: dict = key(doc="{ref}`the reference <scenario-reference-sinusoid>`")
    disturbance: dict = key({}, doc="{ref}`the disturbance d(t) <scenario-disturbance-none>`")
    cost: dict | None = key(
        None, doc="{ref}`the cost <scenario-cost>` (required with `[learning]`)"
    )
    controller: dict = key(doc="{ref}`gains and the controller's options <scenario-controller>`")
    learning: dict | None = key(
        None,
        doc="{ref}`the basis and the actor–critic "
        "<scenario-learning>`; without it, the scenario is for a "
        "controller of your own that does not learn "
        "(`simulate(scenario, controller=...)`)",
    )
    probe: dict = key({}, doc="{ref}`exploration <scenario-probe>`")
    uncertainty: dict = key(
        {}, doc="{ref}`model error and the plant's friction <scenario-uncertainty>`"
    )
    sensors: dict = key({}, doc="{ref}`encoders, velocity, clock <scenario-sensors>`")
    faults: dict = key({}, doc="{ref}`injected faults <scenario-faults>`")
    expect: dict = key({}, doc="{ref}`bounds the run should hold <scenario-expect>`")


class Simulation(Section):
    """``[simulation]``: time steps and the plant."""

    dt: number(gt=0) = key(0.001, unit="s", doc="plant integration step")
    controller_rate: number(gt=0) = key(
        1000.0, unit="Hz", doc="controller sampling rate; its period a whole multiple of `dt`"
    )
    integrator: Literal["rk4", "euler"] = key(
        "rk4",
        doc="the plant's integrator (a plant with dry friction takes its implicit–explicit step)",
    )
    log_rate: number(gt=0) = key(
        100.0, unit="Hz", doc="rate of the logged series; divides `controller_rate`"
    )
    max_speed: number(gt=0) = key(
        1e3, unit="rad/s", doc="a joint-velocity norm above it counts as divergence"
    )
    engine: Literal[tuple(ENGINES)] = key("pinocchio", doc="the plant's physics engine")
    joint_limits: bool = key(
        False, doc="MuJoCo's plant enforces the URDF's limits (needs `engine = \"mujoco\"`)"
    )
    balance_inertia: bool = key(
        False,
        doc="MuJoCo balances a link whose inertia breaks the triangle inequality (needs MuJoCo)",
    )
    mujoco_friction: Literal["stiff", "default"] = key(
        "stiff",
        doc='`"stiff"`: MuJoCo\'s friction loss as stiff as it allows; `"default"`: '
        "MuJoCo's own settings",
    )


class Initial(Section):
    """``[initial]``: the initial joint state."""

    q: PerJoint | Literal["random", "reference"] = key(
        "random", unit="rad", doc='`"reference"` starts on the reference (then `dq` follows it)'
    )
    dq: PerJoint | Literal["random", "reference"] = key(
        "random", unit="rad/s", doc="initial velocity"
    )
    q_range: Interval = key([-1.0, 1.0], unit="rad", doc="range of a random `q(0)`")
    q_range_fraction: Interval | None = key(
        None,
        excludes=("q_range",),
        doc="`q_range` as fractions of each joint's range, within [0, 1]",
    )
    dq_range: Interval = key([-1.0, 1.0], unit="rad/s", doc="range of a random `q̇(0)`")


class Cost(Section):
    """``[cost]``: ``½(xᵀQx + uᵀRu)``; ``Q`` or the ground truth's ``P``, ``R`` or its bandwidth."""

    one_of: ClassVar[tuple[tuple[str, ...], ...]] = (
        ("Q", "P", "P_per_inertia"),
        ("R", "R_bandwidth"),
    )

    Q: Matrix | None = key(
        None, doc="state weight of `½(xᵀQx + uᵀRu)`, `x = [e, s]`; give `Q`, `P` or `P_per_inertia`"
    )
    P: Matrix | None = key(
        None, doc="the ground-truth cost: `Q` is built so that `V* = eᵀPe + ½ sᵀM(q)s` is optimal"
    )
    P_per_inertia: number(gt=0) | None = key(None, doc="`P = p diag(m_j)`")
    R: Matrix | None = key(None, doc="input weight; give `R` or `R_bandwidth`")
    R_bandwidth: number(gt=0) | None = key(
        None, unit="rad/s", doc="`R = diag(1/(ω m_j))`: `u* = −R⁻¹s` acts at ω on every joint"
    )


_AUTO = 'with `gains = "auto"`: '
_AUTO_ONLY = 'applies to gains = "auto" only'
_DESIGNED = 'is designed by gains = "auto"; remove it'


class Controller(Section):
    """``[controller]``: the gains (by hand, or designed) and the controller's options."""

    lambda1: Matrix | None = key(
        None,
        unit="1/s",
        doc="`λ1` of the sliding variable `s = ė + λ1 e`, symmetric positive definite",
    )
    lambda2: Gain | None = key(
        None, unit="1/s", excludes=("gains",), why=_DESIGNED, doc="`Λ2` of RISE"
    )
    ks: Gain | None = key(
        None,
        excludes=("gains",),
        why=_DESIGNED,
        doc="RISE's proportional gain `Ks`; give `ks` or `rise_bandwidth`",
    )
    rise_bandwidth: number(gt=0) | None = key(
        None,
        unit="rad/s",
        excludes=("ks", "gains"),
        why={"gains": _DESIGNED},
        doc="`(Ks + I)_j = ω m_j`",
    )
    gamma1: Gain | None = key(
        None,
        unit="N m",
        excludes=("gains",),
        why=_DESIGNED,
        doc="RISE's sign gain `Γ1`; give `gamma1` or `gamma1_per_inertia`",
    )
    gamma1_per_inertia: number(gt=0) | None = key(
        None, excludes=("gamma1", "gains"), why={"gains": _DESIGNED}, doc="`Γ1_j = g m_j`"
    )
    gains: Literal["auto"] | None = key(
        None, doc="design `λ1`, `λ2`, `Ks`, `Γ1` from the robot (a stated `lambda1` is kept)"
    )
    gain_margin: number(ge=1.0) = key(
        _designed("margin"),
        excludes=HAND_GAINS,
        why=_AUTO_ONLY,
        doc=_AUTO + "the factor below the gain at which the sampled loop stops contracting",
    )
    model_error: number(ge=0) = key(
        _designed("model_error"),
        excludes=HAND_GAINS,
        why=_AUTO_ONLY,
        doc=_AUTO + "the share of the model's torque the model may miss",
    )
    lambda1_max: number(gt=0) = key(
        _designed("lambda1_max"),
        unit="1/s",
        excludes=HAND_GAINS,
        why=_AUTO_ONLY,
        doc=_AUTO + "the largest designed `λ1`",
    )
    gain_schedule: bool = key(
        _designed("schedule"),
        excludes=HAND_GAINS,
        why=_AUTO_ONLY,
        doc=_AUTO + "`Ks + I = c M(q)/T`, scheduled with the configuration",
    )
    zeta1: number(ge=0) | None = key(
        None,
        unit="N m",
        doc="bound on `f + d` for condition (27) and the design (default: from the disturbance)",
    )
    zeta2: number(ge=0) | None = key(
        None, unit="N m/s", doc="bound on its rate (default: from the disturbance)"
    )
    anti_windup: bool = key(
        True, doc="clip at the effort limits and hold RISE's integral on the joints that saturate"
    )
    feedforward: Literal["none", "model", "identify"] = key(
        "none",
        doc='`"model"`: `τ = f̂ + ε̂ − u` with the model at the reference; `"identify"`: '
        "its friction identified online",
    )
    watchdog: bool = key(True, doc="check every step and act (hold, reset, freeze the learning)")
    watchdog_weight_limit: number(gt=0, le=1e150) = key(
        1e8, doc="weight norm beyond which the watchdog resets the learning"
    )
    joint_limits: bool = key(
        True, doc="keep the reference inside the URDF's limits and brake near them"
    )
    joint_limit_margin: number(ge=0, le=0.45) = key(
        0.05, doc="the guard band inside each limit, a fraction of the joint's range"
    )
    velocity_limits: Limit = key(
        "refuse",
        doc=(
            "a reference faster than a joint's velocity limit (the URDF's `<limit velocity>`) "
            'anywhere in the run, its blend from the initial state included: `"refuse"`: stop '
            'before the run, in one line naming the joint, the time and both figures; `"warn"`: '
            "run it, `degraded` with the reason"
        ),
    )
    position_limits: Limit = key(
        "refuse",
        doc=(
            "a reference outside a joint's position limits (the URDF's `lower` and `upper`) "
            "anywhere in the run, its blend from the initial state included, where `joint_limits` "
            'does not hold it inside them: `"refuse"`: stop before the run, in one line naming the '
            'joint, the time and both figures; `"warn"`: run it, `degraded` with the reason'
        ),
    )
    effort_limits: Limit = key(
        "refuse",
        doc=(
            "a reference that needs more torque than a joint's effort limit anywhere in the run "
            "(the controller's model's inverse dynamics along it, its friction and armature "
            'included), its blend from the initial state included: `"refuse"`: stop before the '
            'run, in one line naming the joint, the time and both figures; `"warn"`: run it, '
            "`degraded` with the reason"
        ),
    )


class Learning(Section):
    """``[learning]``: the basis and the actor–critic's options."""

    basis: Any = key(
        "inertia",
        doc="{ref}`the basis ψ <scenario-learning-basis-paper>`: a "
        "kind's name, a table, or in Python a basis object",
    )
    kc: number(gt=0) = key(doc="critic gain of (21)")
    nu: number(gt=0) = key(doc="normalisation `ν` of (21)–(22)")
    ka1: number(ge=0) = key(doc="actor gain of the gradient term of (24)")
    ka2: number(ge=0) = key(doc="actor gain pulling `Ŵa` to `Ŵc`")
    gamma0: Matrix = key(
        doc="`Γ(0)`, the critic's initial gain matrix, symmetric positive "
        "definite, (N, N) for a basis of N terms"
    )
    phi1: number(gt=0) = key(doc="covariance reset threshold on `λmin(Γ)`, below λmin(gamma0)")
    initial_weights: PerJoint | Literal["random"] = key(
        "random", doc="initial critic and actor weights, (N,)"
    )
    initial_weight_range: Interval = key([-1.0, 1.0], doc="range of random initial weights")
    exact_weights: PerJoint | Literal["none"] | None = key(
        None, doc='the known optimal weights (N,), to score the learning; `"none"`: not known'
    )
    extrapolation_points: whole(ge=0, le=100_000) | Literal["auto"] = key(
        30, doc='fixed extrapolation states (default mode); `"auto"`: max(30, 4N), 30 the default'
    )
    extrapolation_batch: int = key(
        30, ge=1, le=100_000, doc="how many of them each step uses, in turn"
    )
    extrapolation_range: per_joint(gt=0) = key(
        [0.5, 1.0],
        unit="rad, rad/s",
        doc="half-widths of the sampled `e` and `s` (of the heaviest joint's `s` where balanced)",
    )
    extrapolation_balance: Literal[BALANCES] = key(
        "inertia",
        doc=(
            '`"inertia"`: a lighter joint\'s `s` is sampled wider, by `sqrt(m_max / m_j)` (`m_j` '
            "the mean `M_jj` over the sampled reference states), to the same kinetic energy as "
            "the heaviest joint's, so that a light wrist's weights show in the Bellman error (the "
            'check states likewise); `"none"`: one half-width for all'
        ),
    )
    extrapolation_weight: number(gt=0) = key(
        1.0, doc="total weight of the extrapolation states against the measured state's"
    )
    warm_start_gain: number(gt=0) = key(
        1.0, unit="N m s/rad", doc="`k0` of the admissible initial policy `u0 = −k0 s`"
    )
    warm_start_bandwidth: number(gt=0) | None = key(
        None, unit="1/s", excludes=("warm_start_gain",), doc="`k0_j = ω0 m_j`"
    )
    check_points: int = key(200, ge=1, le=100_000, doc="states the learned branch is checked at")
    normalize: bool = key(False, doc="run the laws for the basis scaled to unit RMS")
    deploy_tolerance: number(gt=0) | None = key(
        None,
        doc="apply the actor only once the weights solve the HJB to this relative Bellman error",
    )
    projection_margin: number(ge=0) = key(
        0.0, doc="`μ`: project the actor so that `sᵀû ≤ −μ sᵀR⁻¹s`"
    )
    reset_keep: number(ge=0, lt=1) = key(
        0.0, doc="`κ`: a covariance reset sets `Γ⁻¹ ← κΓ⁻¹ + Γ(0)⁻¹` (0: the paper's)"
    )


class Probe(Section):
    """``[probe]``: exploration sinusoids added to the actor's input."""

    amplitude: number(ge=0) = key(0.0, unit="N m", doc="amplitude of each sinusoid added to `û`")
    frequencies: list[number()] | number() = key(
        [], unit="rad/s", doc="the sinusoids' frequencies (phases drawn from the seed)"
    )
    until: number(ge=0) = key(0.0, unit="s", doc="the probe stops here")


_EFFORT = "_effort_fraction"
_FRICTIONS = {
    "viscous_friction": ("N m s/rad", "plant damping the controller does not know, added on top"),
    "coulomb_friction": (
        "N m",
        "plant Coulomb friction the controller does not know, added on top",
    ),
    "unstated_viscous_friction": (
        "N m s/rad",
        "the plant's damping on joints whose URDF states none (none: 0)",
    ),
    "unstated_coulomb_friction": (
        "N m",
        "the plant's Coulomb friction on joints whose URDF states none (none: 0)",
    ),
}


def _friction_keys() -> dict:
    out = {}
    for name, (unit, doc) in _FRICTIONS.items():
        out[name] = (per_joint(ge=0) | None, key(None, unit=unit, doc=doc))
        out[name + _EFFORT] = (
            per_joint(ge=0) | None,
            key(
                None,
                excludes=(name,),
                doc=f"`{name}` as a fraction of each joint's effort limit "
                "(of its largest gravity torque where the URDF states none)",
            ),
        )
    return out


Uncertainty = create_model(
    "Uncertainty",
    __base__=Section,
    __doc__="``[uncertainty]``: how the controller's model and the plant differ.",
    mass_scale=(number(gt=0), key(1.0, doc="factor on the controller's link masses")),
    inertia_scale=(
        number(gt=0),
        key(1.0, doc="factor on the controller's rotational inertias"),
    ),
    **_friction_keys(),
    viscous_friction_scale=(
        number(ge=0),
        key(1.0, doc="factor on the URDF's damping in the plant (0: none)"),
    ),
    coulomb_friction_scale=(
        number(ge=0),
        key(1.0, doc="factor on the URDF's Coulomb friction in the plant (0: none)"),
    ),
    static_friction_ratio=(
        number(ge=1.0),
        key(1.0, doc="static (breakaway) over Coulomb friction"),
    ),
    stribeck_velocity=(
        number(gt=0),
        key(0.01, unit="rad/s", doc="speed over which friction falls from static to Coulomb"),
    ),
)

#: The units and descriptions of the figures ``[expect]`` may bound (their names are the
#: summary's, :mod:`armrl.results.tracking`).
EXPECTED = {
    "settle_time_s": ("s", "settle time at most"),
    "rms_error_rad": ("rad", "RMS error after settling at most"),
    "max_abs_error_rad": ("rad", "max |e| over the run at most"),
    "max_abs_error_after_probe_rad": ("rad", "max |e_j| after the probe, per joint"),
    "max_abs_error_last_half_rad": ("rad", "max |e_j| over the last half, per joint"),
    "max_abs_error_late_rad": ("rad", "max |e_j| over t ≥ `late_start`, per joint"),
}


def _expected(name: str, per: bool) -> tuple:
    unit, doc = EXPECTED.get(name, ("", ""))
    kind = per_joint(ge=0) if per else number(ge=0)
    return (kind | None, key(None, unit=unit, doc=doc))


Expect = create_model(
    "Expect",
    __base__=Section,
    __doc__="``[expect]``: bounds a run should hold; the summary reports each.\n\n"
    "Bounds a run should hold, and how its figures are measured (`settle_band`, `late_start`: "
    "not bounds); the summary reports each bound (`expectations`). A per-joint window takes a "
    "number for every joint or a list with one bound per joint.",
    **{name: _expected(name, False) for name in SCALARS},
    **{name: _expected(name, True) for name in WINDOWS},
    status=(Literal["ok", "degraded", "diverged"] | None, key(None, doc="the run's status")),
    late_start=(
        number(ge=0),
        key(
            LATE_START,
            unit="s",
            doc="where the late window (`max_abs_error_late_rad`, "
            "`task_space.late`) starts; not a bound",
        ),
    ),
    settle_band=(
        per_joint(gt=0) | None,
        key(
            None,
            unit="rad or m",
            doc="each joint's band, in its unit, that `settle_time_s` is "
            "measured against (one number only where every joint is of one kind; default "
            "0.05 rad, 0.01 m for a prismatic joint); not a bound",
        ),
    ),
)

#: The model of each plain section of the file, by its name (the kind-bearing ones,
#: ``reference`` and ``disturbance``, are composed with their kinds).
SECTIONS: dict[str, type[Section]] = {
    "simulation": Simulation,
    "initial": Initial,
    "cost": Cost,
    "controller": Controller,
    "learning": Learning,
    "probe": Probe,
    "uncertainty": Uncertainty,
    "sensors": SensorKeys,
    "faults": FaultKeys,
    "expect": Expect,
}


class BasisShared(Section):
    """The keys of ``[learning.basis]`` (a table) whatever its kind."""

    kind: str = key(
        "inertia",
        doc="the basis kind (a registered kind): a table may name it; "
        "one with `terms` or `monomials` is a polynomial",
    )
