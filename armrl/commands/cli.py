"""The ``armrl`` command line.

Bad input (a missing or malformed file, an unknown key, an out-of-range value, a wrong flag) gets
one line on standard error naming what is wrong, and exit code 2; nothing is written.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading
from pathlib import Path

from armrl.core.errors import ArmrlError, WorkerFailure
from armrl.plant.engines import ENGINES
from armrl.results.run_folder import check_out, write_folder
from armrl.robot.model import load_robot
from armrl.scenario import scenario_robot

EXIT_BAD_INPUT = 2
ENGINE_NAMES = tuple(ENGINES)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


class _Versions(argparse.Action):
    """``--version``: armrl's version and those of the libraries that decide its numbers."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        from armrl.results.printout import version_text

        print(version_text())
        parser.exit(0)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="armrl", description="Learning-based optimal control of robot arms.")
    parser.add_argument(
        "--version", action=_Versions, help="print the versions of armrl and its libraries"
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="simulate a scenario and write its results")
    run.add_argument("scenario", help="scenario TOML file")
    run.add_argument("--out", help="output folder (default: runs/<scenario name>)")
    run.add_argument("--seed", type=int, help="seed for every random draw (overrides the file)")
    run.add_argument("--duration", type=float, help="simulated time [s] (overrides the file)")
    run.add_argument(
        "--mode", choices=("paper", "default"), help="learning laws (overrides the file)"
    )
    run.add_argument("--robot", help="robot name or URDF path (overrides the file)")
    run.add_argument("--engine", choices=ENGINE_NAMES, help="the plant's physics engine")
    run.add_argument("--no-figures", action="store_true", help="do not draw the PNG figures")
    run.add_argument("--no-html", action="store_true", help="do not write playback.html")
    run.add_argument(
        "--live", action="store_true", help="stream the run to a live Meshcat viewer (127.0.0.1)"
    )
    cmp = sub.add_parser(
        "compare", help="the paper's controller against three baselines",
        description="Run adp_rise, rise_only, pd and computed_torque on one scenario, all "
        "following its reference; write DIR/compare.json, DIR/compare_errors.png and each "
        "controller's summary.json and result.npz in DIR/<controller>/.",
    )  # fmt: skip
    cmp.add_argument("scenario", help="scenario TOML file")
    cmp.add_argument("--out", required=True, metavar="DIR", help="output folder")
    cmp.add_argument("--seed", type=int, help="seed (overrides the file)")
    cmp.add_argument("--duration", type=float, help="simulated time [s] (overrides the file)")
    cmp.add_argument("--robot", help="robot name or URDF path (overrides the file)")
    cmp.add_argument("--engine", choices=ENGINE_NAMES, help="the plant's physics engine")
    sw = sub.add_parser("sweep", help="one run per seed, in parallel; resumable")
    sw.add_argument("scenario", help="scenario TOML file")
    sw.add_argument("--seeds", required=True, help="A:B, seeds A to B-1")
    sw.add_argument("--out", required=True, help="output folder")
    sw.add_argument("--workers", type=int, default=2, help="local worker processes")
    sw.add_argument("--scheduler", help="Dask scheduler address (tcp://host:port)")
    sw.add_argument("--duration", type=float, help="simulated time [s] (overrides the file)")
    sw.add_argument("--mode", choices=("paper", "default"), help="learning laws")
    sw.add_argument("--robot", help="robot name or URDF path (overrides the file)")
    sw.add_argument("--engine", choices=ENGINE_NAMES, help="the plant's physics engine")
    bench = sub.add_parser("bench", help="time the controller step and the simulation")
    bench.add_argument("--steps", type=int, default=3000, help="controller steps timed per case")
    bench.add_argument(
        "--engine", choices=ENGINE_NAMES, default="pinocchio", help="the plant's physics engine"
    )
    bench.add_argument(
        "--run-seconds", type=float, default=10.0, help="simulated time of each full run [s]"
    )
    bench.add_argument(
        "--deadline-seconds", type=float, default=150.0,
        help="simulated time of the paper's Case 1 whose every step is timed (0: none) [s]",
    )  # fmt: skip
    _add_play_and_schema(sub)
    return parser


def _add_play_and_schema(sub) -> None:
    play = sub.add_parser("play", help="replay a saved run in a live Meshcat viewer")
    play.add_argument("run_dir", help="a folder written by `armrl run`")
    play.add_argument("--speed", type=float, default=1.0, help="playback speed (1 = real time)")
    play.add_argument("--loop", action="store_true", help="repeat until interrupted")
    sub.add_parser(
        "schema", help="print the JSON Schema of a scenario file (for editors)",
        description="Print the JSON Schema of a scenario file. Save it and begin a scenario "
        "with a line `#:schema PATH`: an editor with TOML support (taplo, Even Better TOML) "
        "then completes and checks its keys.",
    )  # fmt: skip


def friction_line(s) -> str:
    """The identified Coulomb friction per joint beside the plant's, on one line."""
    found = s.friction_identified
    true = found.get("plant_coulomb_Nm") or [None] * len(found["coulomb_Nm"])
    parts = [
        f"{c:.3g}" + (f" ({t:.3g})" if t is not None else "")
        for c, t in zip(found["coulomb_Nm"], true, strict=True)
    ]
    return f"  identified Coulomb friction [N m] (the plant's): {', '.join(parts)}"


def _run(args) -> int:
    from armrl.scenario import load_scenario
    from armrl.sim.simulate import simulate

    overrides = {
        k: getattr(args, k)
        for k in ("seed", "duration", "mode", "robot", "engine")
        if getattr(args, k) is not None
    }
    scenario = load_scenario(args.scenario, **overrides)
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    check_out(out)
    notes = []
    with contextlib.ExitStack() as stack:
        workers = None
        if not (args.no_figures and args.no_html):  # they load while the run simulates
            from armrl.commands.figure_workers import FigureWorkers

            workers = stack.enter_context(FigureWorkers())
        live = None
        if args.live:
            from armrl.viz.live import LiveViewer

            live = stack.enter_context(contextlib.closing(LiveViewer(scenario_robot(scenario))))
            print(f"live viewer: {live.url}", flush=True)
        result = simulate(scenario, on_sample=live.show if live else None)

        def fill(folder: Path) -> None:
            from armrl.sim.run_files import write_run_files

            if not args.no_html:
                robot = scenario_robot(scenario)
                workers.playback(robot, result, scenario.name, folder / "playback.html")
            if not args.no_figures:
                workers.figures(result, folder / "figures")
            write_run_files(scenario, result, folder)  # re-running its scenario reproduces it
            if workers is not None:
                notes.append(workers.wait())

        write_folder(out, fill)
    note = next((n for n in notes if n), None)
    from armrl.results.printout import run_lines

    for line in run_lines(result.summary):
        print(line)
    if result.summary.friction_identified is not None:
        print(friction_line(result.summary))
    print(f"  wall {result.summary.wall_time_s:.1f} s; results in {out}/")
    if note:
        print(note)
    return 0


def _compare(args) -> int:
    import matplotlib.pyplot as plt

    from armrl.commands.compare import compare, error_figure, table
    from armrl.results.writing import json_bytes
    from armrl.scenario import load_scenario

    overrides = {
        k: getattr(args, k)
        for k in ("seed", "duration", "robot", "engine")
        if getattr(args, k) is not None
    }
    scenario = load_scenario(args.scenario, **overrides)
    out = Path(args.out)
    check_out(out)
    rows = []

    def fill(folder: Path) -> None:  # each run written as it finishes, the folder put in place
        runs = compare(scenario, out=folder)
        rows.extend(run.row for run in runs)
        (folder / "compare.json").write_bytes(json_bytes(rows))
        fig = error_figure(runs, scenario.name)
        fig.savefig(folder / "compare_errors.png", dpi=110)
        plt.close(fig)

    write_folder(out, fill)
    print(table(rows))
    print(f"  {out}/compare.json, {out}/compare_errors.png; each controller's run in "
          f"{out}/<controller>/ (summary.json, result.npz)")  # fmt: skip
    return 0


def _sweep(args) -> int:
    from armrl.commands.sweep import parse_seeds, sweep

    seeds = parse_seeds(args.seeds)
    if args.workers < 1:
        raise ArmrlError(f"--workers: must be >= 1, got {args.workers}")
    overrides = {
        k: getattr(args, k)
        for k in ("duration", "mode", "robot", "engine")
        if getattr(args, k) is not None
    }
    out = Path(args.out)
    check_out(out)
    s = sweep(
        args.scenario,
        seeds,
        out,
        workers=args.workers,
        scheduler=args.scheduler,
        overrides=overrides,
    )
    q = s["quantiles"]["max_weight_error"]
    print(
        f"{s['seeds_done']} seeds: {s['ok']} ok, {s['degraded']} degraded, "
        f"{s['diverged']} diverged, "
        f"{s['stabilizing']} stabilizing "
        f"(success rate {s['success_rate']:.0%})"
    )
    if q:
        print(
            f"  max weight error: median {q['median']:.3g}, p95 {q['p95']:.3g}, max {q['max']:.3g}"
        )
    print(f"  {out}/sweep.csv, {out}/sweep_summary.json")
    return 0


def _bench(args) -> int:
    from armrl.commands import bench

    if args.steps < 1 or args.run_seconds < 0 or args.deadline_seconds < 0:
        raise ArmrlError("--steps must be >= 1, --run-seconds and --deadline-seconds >= 0")
    print(bench.format_table(bench.run_bench(args.run_seconds, args.steps, args.engine)))
    print()
    print(bench.format_baseline(bench.baseline(max(args.run_seconds, 1.0), args.engine)))
    if args.deadline_seconds > 0:
        case1 = bench.case1(args.engine)
        print(bench.format_deadline(bench.deadline("paper Case 1", case1, args.deadline_seconds)))
    return 0


def _play(args) -> int:
    import numpy as np

    from armrl.results.summary import Summary
    from armrl.viz.live import LiveViewer

    folder = Path(args.run_dir)
    try:
        summary = Summary.load(folder / "summary.json")
        with np.load(folder / "result.npz", allow_pickle=False) as data:
            t, q, q_ref = data["t"], data["q"], data["q_ref"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ArmrlError(
            f"{folder}: not a run folder of `armrl run` (summary.json and result.npz): {exc}"
        ) from exc
    if not args.speed > 0:
        raise ArmrlError(f"--speed: must be > 0, got {args.speed:g}")
    robot = load_robot(
        summary.robot, lock=summary.lock or [], package_dirs=summary.package_dirs or []
    )
    viewer = LiveViewer(robot)
    length = (float(t[-1] - t[0]) if t.size else 0.0) / args.speed  # [s] of wall time
    until = "until Ctrl-C" if args.loop else f"once, {length:.1f} s; --loop repeats it"
    print(f"live viewer: {viewer.url} (plays the run {until})", flush=True)
    try:
        while True:
            viewer.replay(t, q, q_ref, speed=args.speed)
            if not args.loop:
                break
    finally:
        viewer.close()
    return 0


def _schema(args) -> int:
    from armrl.commands.schema import schema_text

    sys.stdout.write(schema_text())
    return 0


def _terminated(signum, frame):
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``armrl`` command; returns the exit code."""
    args = _parser().parse_args(argv)
    if threading.current_thread() is threading.main_thread():  # cleanup runs as on an exit
        signal.signal(signal.SIGTERM, _terminated)
    commands = {"run": _run, "play": _play, "bench": _bench, "sweep": _sweep,
                "compare": _compare, "schema": _schema}  # fmt: skip
    try:
        return commands[args.command](args)
    except ArmrlError as exc:
        print(f"armrl: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except WorkerFailure as exc:
        print(f"armrl: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("armrl: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
