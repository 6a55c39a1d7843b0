"""Run the paper's three cases over several seeds, in both modes, and print a Markdown table.

    python scenarios/paper_cases.py --seeds 0:5 [--mode default|paper|both] [--workers 2]

Each row is one run of 150 s (or --duration); the columns are summary.json fields.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import armrl

HERE = Path(__file__).parent


def one(job: tuple[int, int, str, float | None]) -> dict:
    case, seed, mode, duration = job
    overrides = {"seed": seed, "mode": mode}
    if duration:
        overrides["duration"] = duration
    scenario = armrl.load_scenario(HERE / f"paper_case{case}.toml", **overrides)
    s = armrl.simulate(scenario, progress=False).summary
    tr = s["tracking"]
    return {
        "case": case,
        "seed": seed,
        "mode": mode,
        "status": s["status"],
        "branch": s["branch"],
        "max_weight_error": s["max_weight_error"],
        "settle_time_s": tr["settle_time_s"],
        "rms_error_rad": tr["rms_error_rad"],
        "max_abs_error_after_5s_rad": tr["max_abs_error_after_5s_rad"],
        "max_abs_error_after_probe_rad": tr["max_abs_error_after_probe_rad"],
        "duration_s": s["duration_s"],
        "wall_time_s": s["wall_time_s"],
        "message": s["message"],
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
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args()
    lo, hi = (int(x) for x in args.seeds.split(":"))
    modes = ("default", "paper") if args.mode == "both" else (args.mode,)
    cases = [int(c) for c in args.cases.split(",")]
    jobs = [(c, s, m, args.duration) for m in modes for c in cases for s in range(lo, hi)]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(one, jobs))
    print(
        "| case | mode | seed | status | branch | max weight error | settle [s] "
        "| max e after 5 s, per joint [rad] | RMS e [rad] | max e after probe, per joint [rad] "
        "| wall [s] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['case']} | {r['mode']} | {r['seed']} | {r['status']} | {r['branch']} "
            f"| {_fmt(r['max_weight_error'], '.1e')} | {_fmt(r['settle_time_s'], '.2f')} "
            f"| {_fmt(r['max_abs_error_after_5s_rad'], '.4f')} "
            f"| {_fmt(r['rms_error_rad'], '.4f')} "
            f"| {_fmt(r['max_abs_error_after_probe_rad'], '.4f')} | {r['wall_time_s']:.1f} |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
