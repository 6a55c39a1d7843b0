"""Run the paper's three cases over several seeds, in both modes, and print a Markdown table.

    python scenarios/paper_cases.py --seeds 0:5 [--mode default|paper|both] [--out DIR]
                                    [--engine pinocchio|mujoco]

Each (case, mode) is one resumable `armrl sweep` (``DIR/case<k>_<mode>/``) of 150 s runs (or
--duration); the columns are fields of the seeds' ``summary.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from armrl.commands.sweep import parse_seeds, sweep
from armrl.results.summary import Summary

HERE = Path(__file__).parent


def row(case: int, summary: Summary) -> dict:
    """The table's figures of one seed."""
    tr, learned = summary.tracking, summary.learning
    return {
        "case": case,
        "seed": summary.seed,
        "mode": summary.mode,
        "status": summary.status,
        "branch": learned.branch if learned else None,
        "max_weight_error": learned.max_weight_error if learned else None,
        "settle_time_s": tr.settle_time_s,
        "rms_error_rad": tr.rms_error_rad,
        "max_abs_error_late_rad": tr.max_abs_error_late_rad,
        "late_start_s": tr.late_start_s,
        "max_abs_error_after_probe_rad": tr.max_abs_error_after_probe_rad,
        "duration_s": summary.duration_s,
        "wall_time_s": summary.wall_time_s,
        "message": summary.message,
    }


def _fmt(value, spec):
    if isinstance(value, list):  # per joint
        return " / ".join(format(v, spec) for v in value)
    return "–" if value is None else format(value, spec)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0:3", help="A:B, seeds A to B-1")
    parser.add_argument("--mode", default="both", choices=("default", "paper", "both"))
    parser.add_argument("--cases", default="1,2,3")
    parser.add_argument("--duration", type=float, default=None, help="[s]; default: the file's")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="runs/paper_cases", help="one sweep folder per case")
    parser.add_argument("--json", help="also write the rows to this file")
    parser.add_argument(
        "--engine", default="pinocchio", help="the plant's physics engine: pinocchio, mujoco"
    )
    args = parser.parse_args()
    seeds = parse_seeds(args.seeds)
    modes = ("default", "paper") if args.mode == "both" else (args.mode,)
    rows = []
    for mode in modes:
        for case in (int(c) for c in args.cases.split(",")):
            overrides = {"mode": mode, "engine": args.engine}
            if args.duration:
                overrides["duration"] = args.duration
            folder = Path(args.out) / args.engine / f"case{case}_{mode}"
            sweep(HERE / f"paper_case{case}.toml", seeds, folder, workers=args.workers,
                  overrides=overrides, progress=False)  # fmt: skip
            rows += [row(case, Summary.load(folder / "seeds" / f"{s}.json")) for s in seeds]
    late = ", ".join(sorted({f"{r['late_start_s']:g}" for r in rows}))  # [s] the window's start
    print(
        "| case | mode | seed | status | branch | max weight error | settle [s] "
        f"| max e after {late} s, per joint [rad] | RMS e [rad] "
        "| max e after probe, per joint [rad] | wall [s] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['case']} | {r['mode']} | {r['seed']} | {r['status']} | {r['branch']} "
            f"| {_fmt(r['max_weight_error'], '.1e')} | {_fmt(r['settle_time_s'], '.2f')} "
            f"| {_fmt(r['max_abs_error_late_rad'], '.4f')} "
            f"| {_fmt(r['rms_error_rad'], '.4f')} "
            f"| {_fmt(r['max_abs_error_after_probe_rad'], '.4f')} | {r['wall_time_s']:.1f} |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
