"""Benchmarks: the controller's step time (learning included) and the simulation's speed.

``armrl bench`` prints one table. Step times are measured on ``controller.step`` alone, fed the
states of a closed-loop run; the real-time factor is simulated time over wall time for a whole
``armrl.simulate`` (plant, controller, logging).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armrl.build import build_controller
from armrl.scenario import Scenario, load_scenario, scenario_from_dict
from armrl.simulate import simulate

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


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
    """One row: step times, then a full run of ``run_seconds`` simulated (0: none)."""
    times = step_times(scenario, steps)
    controller = build_controller(scenario)
    ext = controller.setup.extrapolation_points
    batch = controller.batch_size
    rtf, status = None, "not run"
    if run_seconds > 0:
        short = scenario.with_overrides(duration=run_seconds)
        result = simulate(short, progress=False)
        status = result.summary.status
        rtf = result.summary.duration_s / result.summary.wall_time_s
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


def default_cases(engine: str = "pinocchio") -> list[tuple[str, Scenario]]:
    """The cases of ``armrl bench``.

    The paper arm's Case 1, with its basis by name and written as terms; the ground-truth
    scenario on a 6- and a 7-DOF arm (UR5, Panda); the
    paper arm with more and fewer extrapolation states.
    """
    case1 = load_scenario(SCENARIOS / "paper_case1.toml", engine=engine)
    truth = SCENARIOS / "ground_truth.toml"
    terms = load_scenario(SCENARIOS / "paper_case1_terms.toml", engine=engine)
    cases = [("paper Case 1", case1), ("paper Case 1, (30) as terms", terms)]
    for robot in ("ur5", "panda"):
        cases.append((f"ground truth, {robot}", load_scenario(truth, robot=robot, engine=engine)))
    for points in (0, 10, 100, 300):  # a variant is its tables changed, then resolved
        learning = {
            **case1.table["learning"],
            "extrapolation_points": points,
            "extrapolation_batch": max(points, 1),
        }
        variant = scenario_from_dict({**case1.table, "learning": learning}, case1.source)
        cases.append((f"paper Case 1, {points} states", variant))
    return cases


def run_bench(
    run_seconds: float = 10.0, steps: int = 3000, engine: str = "pinocchio"
) -> list[BenchRow]:
    """Measure every case of :func:`default_cases` (after a warm-up that is not reported)."""
    cases = default_cases(engine)
    step_times(cases[0][1], steps=500)  # first calls: compiled code loaded, caches warm
    return [measure(label, sc, run_seconds, steps) for label, sc in cases]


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
