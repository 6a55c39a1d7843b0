"""Run a scenario on many arms and seeds and print one Markdown row per arm.

    python scenarios/arms.py scenarios/track.toml [--arms ur5,panda] [--seeds 0:5] [--out DIR]
                             [--engine pinocchio|mujoco]

Each arm is one resumable `armrl sweep` (``DIR/<scenario>/<engine>/<arm>/``); the columns are
the tracking, torque and learning figures of its seeds' ``summary.json`` (worst over the seeds).
A seed whose reference the run would refuse (beyond a joint's position, velocity or effort limit)
is not run, and counted as refused.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import armrl
from armrl.commands.sweep import parse_seeds, sweep
from armrl.core.errors import ArmrlError
from armrl.results.summary import Summary
from armrl.results.tracking import late_start
from armrl.robot.source import example_robot_data_share
from armrl.scenario.files import parse_file
from armrl.sim.simulate import check_reference_at_start

#: The arms the docs' tables cover (docs/concepts/gains.md, docs/concepts/real-loop.md): names,
#: or URDFs under example-robot-data's robots/.
ARMS = {
    "paper_arm": "paper_arm",
    "ur5": "ur5",
    "ur10": "ur10",
    "panda": "panda",
    "ur3": "ur3",
    "kinova": "kinova",
    "so100": "so_arm_description/urdf/so100.urdf",
    "so101": "so_arm_description/urdf/so101.urdf",
    "double_pendulum": "double_pendulum",
    "z1": "z1",
    "xarm7": "xarm7",
    "asr_twodof": "asr_twodof_description/urdf/TwoDofs.urdf",
    "finger_edu": "finger_edu_description/robots/finger_edu.urdf",
}


def robot_of(arm: str) -> str:
    """A robot name, or the URDF path of an arm of :data:`ARMS`."""
    ref = ARMS[arm]
    if not ref.endswith(".urdf"):
        return ref
    return str(example_robot_data_share() / "example-robot-data" / "robots" / ref)


def refused(scenario: str, seeds, overrides: dict) -> list[int]:
    """The seeds whose reference the run refuses (a joint's position, velocity or effort limit)."""
    out = []
    for seed in seeds:
        sc = armrl.load_scenario(scenario, **overrides, seed=seed)
        try:
            check_reference_at_start(sc, armrl.build_controller(sc))
        except ArmrlError:
            out.append(seed)
    return out


def row(arm: str, summaries: list[Summary], refused: int = 0) -> str:
    """The arm's figures, worst over its seeds (``refused``: seeds not run)."""
    n = len(summaries)
    done = sum(s.success for s in summaries)  # ok, or degraded
    degraded = sum(s.status == "degraded" for s in summaries)
    ok = f"{done}/{n + refused}" + (f" ({degraded} degraded)" if degraded else "")
    if refused:
        ok += f" ({refused} refused: reference limits)"
    if not summaries:
        return f"| {arm} | – | {ok} | – | – | – | – | – | – |"
    learned = [s.learning for s in summaries if s.learning is not None]
    stab = sum(lr.branch == "stabilizing" for lr in learned)
    settle = [s.tracking.settle_time_s for s in summaries]
    late = [max(s.tracking.max_abs_error_late_rad or [np.nan]) for s in summaries]
    peak = [max(s.peak_torque_over_effort or [np.nan]) for s in summaries]
    clipped = sum(s.clipped_steps for s in summaries)
    weights = [lr.max_weight_error for lr in learned if lr.max_weight_error is not None]
    settled = "–" if None in settle else f"{max(settle):.2f}"
    weight = f"{np.median(weights):.1e}, {max(weights):.1e}" if weights else "–"
    return (
        f"| {arm} | {len(summaries[0].effort_Nm)} | {ok} | {stab}/{n} | {settled} "
        f"| {max(late):.2e} | {max(peak):.2f} | {clipped} | {weight} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--arms", default=",".join(ARMS), help="comma-separated names of ARMS")
    parser.add_argument("--seeds", default="0:5", help="A:B, seeds A to B-1")
    parser.add_argument("--out", default="runs/arms", help="one sweep folder per arm in it")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--engine", default="pinocchio", help="the plant's: pinocchio, mujoco")
    args = parser.parse_args()
    seeds = parse_seeds(args.seeds)
    out = Path(args.out) / Path(args.scenario).stem / args.engine
    late = late_start(parse_file(args.scenario).get("expect"))  # [s] the late window's start
    print(
        f"| robot | DOF | ok | stabilizing | settled by [s] | max \\|e\\| after {late:g} s [rad] "
        "| peak \\|τ\\| / effort | steps clipped | max weight error: median, max |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for arm in args.arms.split(","):
        folder = out / arm
        overrides = {"robot": robot_of(arm), "engine": args.engine}
        skip = refused(args.scenario, seeds, overrides)
        run = [s for s in seeds if s not in skip]
        if run:
            sweep(args.scenario, run, folder, workers=args.workers, overrides=overrides,
                  progress=False)  # fmt: skip
        summaries = [Summary.load(folder / "seeds" / f"{s}.json") for s in run]
        print(row(arm, summaries, len(skip)), flush=True)


if __name__ == "__main__":
    main()
