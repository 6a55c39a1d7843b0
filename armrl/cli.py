"""The ``armrl`` command line.

Bad input (a missing or malformed file, an unknown key, an out-of-range value, a wrong flag) gets
one line on standard error naming what is wrong, and exit code 2; nothing is written.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from pathlib import Path

from armrl.errors import ArmrlError

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="armrl", description="Learning-based optimal control of robot arms.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="simulate a scenario and write its results")
    run.add_argument("scenario", help="scenario TOML file")
    run.add_argument("--out", help="output folder (default: runs/<scenario name>)")
    run.add_argument("--seed", type=int, help="seed for every random draw (overrides the file)")
    run.add_argument("--duration", type=float, help="simulated time [s] (overrides the file)")
    run.add_argument(
        "--mode", choices=("paper", "default"), help="learning laws (overrides the file)"
    )
    run.add_argument("--no-figures", action="store_true", help="do not draw the PNG figures")
    return parser


def _stage(out: Path) -> Path:
    """A fresh folder beside ``out`` where results are written before they are moved in."""
    out.parent.mkdir(parents=True, exist_ok=True)
    return Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))


def _publish(stage: Path, out: Path) -> None:
    """Move the staged results into ``out`` (each file replaced atomically)."""
    if not out.exists():
        os.replace(stage, out)
        return
    for path in sorted(stage.rglob("*")):
        if path.is_file():
            target = out / path.relative_to(stage)
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(path, target)
    shutil.rmtree(stage, ignore_errors=True)


def _run(args) -> int:
    from armrl.plots import save_figures
    from armrl.results import save_result
    from armrl.scenario import load_scenario
    from armrl.simulate import simulate

    overrides = {
        k: getattr(args, k) for k in ("seed", "duration", "mode") if getattr(args, k) is not None
    }
    scenario = load_scenario(args.scenario, **overrides)
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    if out.exists() and not out.is_dir():
        raise ArmrlError(f"--out {out}: exists and is not a folder; choose another path")
    result = simulate(scenario)
    stage = _stage(out)
    try:
        save_result(result, stage)
        if not args.no_figures:
            save_figures(result, stage / "figures")
        _publish(stage, out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    s = result.summary
    print(f"{s['scenario']} seed {s['seed']} ({s['mode']} mode): {s['status']}: {s['message']}")
    tr = s["tracking"]
    if s["max_weight_error"] is not None:
        print(f"  max |W - W*| = {s['max_weight_error']:.3g}, branch {s['branch']}")
    if tr["rms_error_rad"] is not None:
        print(
            f"  settle {tr['settle_time_s']:.2f} s, RMS error {tr['rms_error_rad']:.4f} rad "
            f"after settling, cost J = {s['cost']:.4g}"
        )
    print(f"  wall {s['wall_time_s']:.1f} s; results in {out}/")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``armrl`` command; returns the exit code."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            return _run(args)
    except ArmrlError as exc:
        print(f"armrl: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("armrl: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
