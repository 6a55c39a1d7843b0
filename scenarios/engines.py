"""Run a scenario on each arm with both engines and print how far apart the trajectories are.

    python scenarios/engines.py [--scenario scenarios/track.toml] [--arms ur5,panda]
                                [--seconds 30] [--seed 0]

One Markdown row per arm: whether its URDF (or the scenario) gives the joints friction, the
largest |q_mujoco - q_pinocchio| over the run [rad], and each engine's max |e| over the late
window (``[expect] late_start``, 5 s by default; worst joint) [rad].
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from arms import ARMS, robot_of

import armrl
from armrl.results.tracking import late_start
from armrl.scenario.files import parse_file

TRACK = Path(__file__).parent / "track.toml"


def row(scenario: Path, arm: str, seconds: float, seed: int) -> str:
    """One arm's row."""
    table = parse_file(scenario, {"robot": robot_of(arm), "duration": seconds, "seed": seed})
    runs = []
    for engine in ("pinocchio", "mujoco"):
        simulation = {**table.get("simulation", {}), "engine": engine}
        sc = armrl.scenario_from_dict({**table, "simulation": simulation})
        runs.append(armrl.simulate(sc, progress=False))
    urdf = sc.model.damping.any() or sc.model.friction_coulomb.any()
    extra = any(
        f is not None and np.any(f)
        for f in (sc.uncertainty.viscous_friction, sc.uncertainty.coulomb_friction)
    )
    friction = " and ".join(w for w, on in (("URDF", urdf), ("scenario", extra)) if on) or "none"
    apart = np.abs(runs[0].q - runs[1].q).max()
    late = [max(r.summary.tracking.max_abs_error_late_rad or [np.nan]) for r in runs]
    return f"| {arm} | {friction} | {apart:.1e} | {late[0]:.2e} | {late[1]:.2e} |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=TRACK)
    parser.add_argument("--arms", default=",".join(ARMS), help="comma-separated names of ARMS")
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    late = f"after {late_start(parse_file(args.scenario).get('expect')):g} s"
    print(
        "| robot | friction | max \\|q_mujoco − q_pinocchio\\| [rad] "
        f"| max \\|e\\| {late}, Pinocchio [rad] | max \\|e\\| {late}, MuJoCo [rad] |"
    )
    print("|---|---|---|---|---|")
    for arm in args.arms.split(","):
        print(row(args.scenario, arm, args.seconds, args.seed), flush=True)


if __name__ == "__main__":
    main()
