"""Benchmarks: the controller's step time (learning included) and the simulation's speed.

``armrl bench`` prints one table and a comparison. Step times are measured on ``controller.step``
alone, fed the states of a closed-loop run; the real-time factor is simulated time over wall time
for a whole ``armrl.simulate`` (plant, controller, logging). The comparison runs
``benchmarks/numpy_baseline.py`` (the paper's Case 1 as a plain NumPy loop) for the same simulated
time as the paper's Case 1, and gives the ratio of their speeds. The scenarios it times are
shipped with armrl (:data:`SCENARIOS`: copies of the source tree's ``scenarios/paper_case1.toml``,
``paper_case1_terms.toml`` and ``ground_truth.toml``), so that it runs from an installed package;
the NumPy loop is in the source tree only.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armrl.control.reference import make_reference
from armrl.scenario import Scenario, load_scenario, scenario_from_dict
from armrl.sim.build import build_controller
from armrl.sim.simulate import simulate

#: The scenarios of the benchmark, shipped with armrl.
SCENARIOS = Path(__file__).resolve().parent / "data"
#: The plain NumPy loop, in a source checkout.
BASELINE = Path(__file__).resolve().parents[2] / "benchmarks" / "numpy_baseline.py"


def case1(engine: str = "pinocchio") -> Scenario:
    """The paper's Case 1, as ``scenarios/paper_case1.toml`` states it."""
    return load_scenario(SCENARIOS / "paper_case1.toml", engine=engine)


@dataclass(frozen=True)
class BenchRow:
    """One benchmark case.

    Attributes:
        label: what was measured.
        robot: robot name.
        dof: number of joints.
        basis_size: ``N``.
        extrapolation_points: fixed states, and how many of them each step uses.
        step_p50_us, step_p99_us: controller step time quantiles [µs].
        realtime_factor: simulated over wall time of a full run (None if not run).
        status: the full run's status.
    """

    label: str
    robot: str
    dof: int
    basis_size: int
    extrapolation_points: str
    step_p50_us: float
    step_p99_us: float
    realtime_factor: float | None
    status: str


def step_times(scenario: Scenario, steps: int = 3000, warmup: int = 300) -> np.ndarray:
    """Wall time of each ``controller.step`` [µs], ``(steps,)``, in a closed loop with the plant.

    The run is :func:`armrl.simulate` of ``warmup + steps`` controller periods (its disturbance
    sized to them); the first ``warmup`` steps are not reported. A run that diverges reports
    the steps it took.
    """
    period = 1.0 / scenario.simulation.controller_rate
    short = scenario.with_overrides(duration=(warmup + steps) * period)
    times = simulate(short, progress=False, time_steps=True).step_time_us
    return times[warmup:] if times.size > warmup else times


def measure(label: str, scenario: Scenario, run_seconds: float, steps: int) -> BenchRow:
    """One row: step times, then a full run of ``run_seconds`` simulated (0: none).

    The real-time factor is that of the loop (plant, controller, logging), without building the
    controller and summarizing the run.
    """
    times = step_times(scenario, steps)
    controller = build_controller(scenario)
    ext = controller.setup.extrapolation_points
    batch = controller.batch_size
    rtf, status = None, "not run"
    if run_seconds > 0:
        short = scenario.with_overrides(duration=run_seconds)
        result = simulate(short, progress=False)
        status = result.summary.status
        rtf = result.summary.duration_s / result.loop_time_s
    return BenchRow(
        label=label,
        robot=Path(scenario.robot).stem,
        dof=scenario.n,
        basis_size=controller.basis.size,
        extrapolation_points=f"{ext} ({batch}/step)" if ext else "0",
        step_p50_us=float(np.percentile(times, 50)),
        step_p99_us=float(np.percentile(times, 99)),
        realtime_factor=rtf,
        status=status,
    )


def baxter(engine: str = "pinocchio") -> Scenario:
    """The ground-truth scenario on Baxter (15 joints, ``N = 177``), gains stated.

    Designed gains are refused on Baxter (its shoulders hold about their effort limit against
    gravity); the step costs the same with stated ones.
    """
    base = load_scenario(SCENARIOS / "ground_truth.toml", engine=engine)
    controller = {"lambda1": 10.0, "lambda2": 10.0, "rise_bandwidth": 20.0,
                  "gamma1_per_inertia": 1.0, "feedforward": "model"}  # fmt: skip
    return scenario_from_dict({**base.table, "robot": "baxter", "controller": controller},
                              base.source)  # fmt: skip


def recorded(scenario: Scenario) -> Scenario:
    """The scenario with its reference sampled at every controller period into an NPZ file.

    The same motion as a ``kind = "file"`` reference (quintic Hermite pieces through the
    samples, read by the compiled spline evaluator): what a recorded motion costs the step
    beside the sinusoid it was sampled from. The file is in a temporary folder.
    """
    reference = make_reference(scenario.reference, blend=False)
    t = np.arange(int(np.ceil(scenario.duration / scenario.period)) + 2) * scenario.period  # [s]
    rows = np.array([reference(float(tk)) for tk in t])  # (T, 3, n)
    path = Path(tempfile.mkdtemp(prefix="armrl-bench-")) / "motion.npz"
    np.savez(path, t=t, q=rows[:, 0], dq=rows[:, 1], ddq=rows[:, 2], centre=reference.centre())
    table = {**scenario.table, "reference": {"kind": "file", "path": str(path)}}
    return scenario_from_dict(table, scenario.source)


def default_cases(engine: str = "pinocchio") -> list[tuple[str, Scenario, bool]]:
    """The cases of ``armrl bench``: ``(label, scenario, with a full run)``.

    The paper arm's Case 1, with its basis by name and written as terms; the ground-truth
    scenario on a 6-, 7- and 15-DOF arm (UR5, Panda, Baxter; Baxter's step only), on the UR5
    and Panda also with the same motion read from a file (:func:`recorded`); the paper arm
    with more and fewer extrapolation states.
    """
    first = case1(engine)
    truth = SCENARIOS / "ground_truth.toml"
    terms = load_scenario(SCENARIOS / "paper_case1_terms.toml", engine=engine)
    cases = [("paper Case 1", first, True), ("paper Case 1, (30) as terms", terms, True)]
    for robot in ("ur5", "panda"):
        sc = load_scenario(truth, robot=robot, engine=engine)
        cases.append((f"ground truth, {robot}", sc, True))
        cases.append((f"ground truth, {robot}, its motion from a file", recorded(sc), True))
    cases.append(("ground truth, baxter", baxter(engine), False))
    for points in (0, 10, 100, 300):  # a variant is its tables changed, then resolved
        learning = {
            **first.table["learning"],
            "extrapolation_points": points,
            "extrapolation_batch": max(points, 1),
        }
        variant = scenario_from_dict({**first.table, "learning": learning}, first.source)
        cases.append((f"paper Case 1, {points} states", variant, True))
    return cases


def run_bench(
    run_seconds: float = 10.0, steps: int = 3000, engine: str = "pinocchio"
) -> list[BenchRow]:
    """Measure every case of :func:`default_cases` (after a warm-up that is not reported)."""
    cases = default_cases(engine)
    step_times(cases[0][1], steps=500)  # first calls: compiled code loaded, caches warm
    return [
        measure(label, sc, run_seconds if full else 0.0, steps if full else min(steps, 1000))
        for label, sc, full in cases
    ]


@dataclass(frozen=True)
class Baseline:
    """The paper's Case 1 in armrl against the plain NumPy loop, same simulated time.

    Attributes:
        seconds: simulated time of each [s].
        armrl_us, numpy_us: wall time per 1 ms step of each [µs] (armrl: the loop of
            :func:`armrl.simulate`, plant and logging included).
        ratio: ``numpy_us / armrl_us``.
    """

    seconds: float
    armrl_us: float
    numpy_us: float

    @property
    def ratio(self) -> float:
        """How many times faster armrl is."""
        return self.numpy_us / self.armrl_us


def baseline(seconds: float = 10.0, engine: str = "pinocchio") -> Baseline | None:
    """Run both for ``seconds`` simulated; None where ``benchmarks/`` is not there (an install)."""
    if not BASELINE.is_file():
        return None
    import importlib.util

    spec = importlib.util.spec_from_file_location("numpy_baseline", BASELINE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    plain = module.run(seconds)
    result = simulate(case1(engine).with_overrides(duration=seconds), progress=False)
    steps = round(result.summary.duration_s / result.summary.controller_period_s)
    return Baseline(
        seconds, result.loop_time_s / steps * 1e6, plain["wall_s"] / plain["steps"] * 1e6
    )


@dataclass(frozen=True)
class Deadline:
    """How close ``controller.step`` comes to its period over a long closed-loop run.

    Attributes:
        label: the case.
        seconds: simulated time [s].
        period_us: the control period [µs].
        steps: steps timed (every step but the first).
        first_ms: the first call [ms] (it loads the compiled step; a driver makes it before
            the loop starts).
        over_half, over_period: shares of the steps longer than 50 % and 100 % of the period.
        p999_us, max_us: the 99.9th percentile and the longest step [µs].
    """

    label: str
    seconds: float
    period_us: float
    steps: int
    first_ms: float
    over_half: float
    over_period: float
    p999_us: float
    max_us: float


def deadline(label: str, scenario: Scenario, seconds: float) -> Deadline:
    """Time every step of a run of ``seconds`` simulated [s] against the scenario's period."""
    result = simulate(scenario.with_overrides(duration=seconds), progress=False, time_steps=True)
    times = result.step_time_us
    period = 1e6 / scenario.simulation.controller_rate  # [µs]
    rest = times[1:] if times.size > 1 else times
    return Deadline(
        label=label,
        seconds=float(result.summary.duration_s),
        period_us=period,
        steps=int(rest.size),
        first_ms=float(times[0]) * 1e-3 if times.size else 0.0,
        over_half=float(np.mean(rest > 0.5 * period)) if rest.size else 0.0,
        over_period=float(np.mean(rest > period)) if rest.size else 0.0,
        p999_us=float(np.percentile(rest, 99.9)) if rest.size else 0.0,
        max_us=float(rest.max()) if rest.size else 0.0,
    )


def format_deadline(d: Deadline) -> str:
    """One line: the step's margin to its deadline."""
    return (
        f"{d.label}, {d.seconds:g} s at {1e6 / d.period_us:g} Hz ({d.steps} steps after the "
        f"first): step p99.9 {d.p999_us:.1f} µs = {100 * d.p999_us / d.period_us:.1f} % of the "
        f"{d.period_us:g} µs period, max {d.max_us:.0f} µs; over 50 % of the period "
        f"{100 * d.over_half:.3f} % of the steps, over 100 % {100 * d.over_period:.3f} %; the "
        f"first call (loading the compiled step) {d.first_ms:.1f} ms"
    )


def format_table(rows: list[BenchRow]) -> str:
    """The rows as a Markdown table."""
    lines = [
        "| case | robot | DOF | N | extrapolation states | step p50 [µs] | step p99 [µs] "
        "| real-time factor | full run |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        rtf = f"{r.realtime_factor:.1f}" if r.realtime_factor is not None else "–"
        lines.append(
            f"| {r.label} | {r.robot} | {r.dof} | {r.basis_size} | {r.extrapolation_points} "
            f"| {r.step_p50_us:.1f} | {r.step_p99_us:.1f} | {rtf} | {r.status} |"
        )
    return "\n".join(lines)


def format_baseline(b: Baseline | None) -> str:
    """One line: armrl against the plain NumPy loop."""
    if b is None:
        return "plain NumPy loop: benchmarks/numpy_baseline.py not found (run from a checkout)"
    return (
        f"paper Case 1, {b.seconds:g} s simulated: armrl {b.armrl_us:.1f} µs per 1 ms step "
        f"({1e3 / b.armrl_us:.0f}x real time), plain NumPy loop {b.numpy_us:.0f} µs "
        f"({1e3 / b.numpy_us:.1f}x): armrl {b.ratio:.1f}x faster"
    )
