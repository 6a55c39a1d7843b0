"""Monte Carlo: one simulation per seed, in parallel, resumable.

Each finished seed's summary is written at once to ``DIR/seeds/<seed>.json`` (atomically), so an
interrupted sweep loses nothing and a second call runs only the seeds still missing. A seed's file
is reused only when its ``scenario_hash`` is that of the scenario asked for now (same file
contents, overrides, robot and seed); otherwise the sweep is refused before anything runs. The table
``DIR/sweep.csv`` and ``DIR/sweep_summary.json`` are rewritten from all the seeds' files at the end.
Seeds run in a local process pool, or on a Dask distributed cluster when a scheduler address is
given. The scenario is read and resolved here, on the client; each worker gets its tables
(``extends`` merged, overrides applied) with the robot as its text (a xacro compiled, an MJCF's
``<include>`` files inlined), so a worker needs none of the client's files and runs from any
folder. A sweep plays nothing back, so
no mesh is sent. A worker's refusal comes back as a :class:`WorkerError` naming the worker
(exit 2), any other failure of it as a :class:`armrl.core.errors.WorkerFailure` (exit 1).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
import socket
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from armrl.core.errors import ArmrlError, WorkerFailure
from armrl.results.summary import Summary
from armrl.results.tracking import late_start, worst
from armrl.results.writing import atomic_write, json_bytes
from armrl.sim.sizes import check_memory
from armrl.sim.summarize import package_dirs, scenario_hash

COLUMNS = (
    "seed",
    "status",
    "branch",
    "max_weight_error",
    "settle_time_s",
    "rms_error_rad",
    "max_abs_error_after_probe_rad",
    "max_abs_error_last_half_rad",
    "max_abs_error_late_rad",
    "cost_u",
    "wall_time_s",
)


def parse_seeds(text: str) -> range:
    """``"A:B"`` → seeds ``A`` to ``B - 1``."""
    try:
        lo, hi = (int(part) for part in text.split(":"))
    except ValueError:
        raise ArmrlError(f"--seeds {text}: expected A:B with whole numbers, e.g. 0:100") from None
    if not 0 <= lo < hi <= 2**32:
        raise ArmrlError(f"--seeds {text}: need 0 <= A < B <= 2^32")
    return range(lo, hi)


class WorkerError(ArmrlError):
    """A seed a worker refused: its message names the worker, the seed and the reason."""


def worker_table(scenario) -> dict:
    """What a worker needs of a resolved scenario: its tables, the robot as text.

    The client's paths go: ``robot`` becomes the robot's text (a URDF, a xacro's compiled URDF,
    an MJCF with its includes inlined: :attr:`armrl.robot.source.RobotSource.text`),
    ``package_dirs`` is dropped (a sweep loads no mesh).
    """
    table = {k: v for k, v in scenario.table.items() if k != "package_dirs"}
    table["robot"] = scenario.model.source.text
    return table


def _where() -> str:
    """This worker, for a message: its Dask address where it is one, host, process, folder."""
    name = f"{socket.gethostname()} pid {os.getpid()} in {os.getcwd()}"
    try:
        from dask.distributed import get_worker

        return f"{get_worker().address} ({name})"
    except (ImportError, ValueError):
        return name


def run_seed(table: dict, source: str, seed: int) -> Summary:
    """Simulate one seed of a scenario's :func:`worker_table`; return its summary (in a worker).

    Raises:
        WorkerError: the worker refused the scenario or the run (its memory, its engines).
        WorkerFailure: any other exception of the worker, with its message.
    """
    from armrl.scenario import scenario_from_dict
    from armrl.sim.simulate import simulate

    try:
        scenario = scenario_from_dict({**table, "seed": seed}, source)
        return simulate(scenario, progress=False).summary
    except ArmrlError as exc:
        raise WorkerError(f"worker {_where()}, seed {seed}: {exc}") from None
    except Exception as exc:  # the worker's own failure, named as the worker's
        raise WorkerFailure(
            f"worker {_where()}, seed {seed}: {type(exc).__name__}: {exc}"
        ) from None


def _row(summary: Summary) -> dict:
    """One seed's row; per-joint figures by their worst joint."""
    flat = summary.to_dict()
    row = {key: flat.get(key) for key in COLUMNS}
    tracking = flat["tracking"]
    row.update({key: worst(tracking[key]) for key in COLUMNS if key in tracking})
    return row


def _quantiles(values) -> dict | None:
    v = np.array([x for x in values if x is not None], float)
    if v.size == 0:
        return None
    qs = np.quantile(v, [0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0])
    return dict(
        zip(("min", "p5", "p25", "median", "p75", "p95", "max"), map(float, qs), strict=True)
    )


def summarize_sweep(rows: list[dict], requested: int) -> dict:
    """Success rate and quantiles of the figures over seeds.

    A seed succeeds when its run finished (``ok``, or ``degraded``: the watchdog acted) on the
    stabilizing branch.
    """
    done = ("ok", "degraded")
    good = [r for r in rows if r["status"] in done and r["branch"] == "stabilizing"]
    return {
        "seeds_requested": requested,
        "seeds_done": len(rows),
        "ok": sum(r["status"] == "ok" for r in rows),
        "degraded": sum(r["status"] == "degraded" for r in rows),
        "diverged": sum(r["status"] == "diverged" for r in rows),
        "stabilizing": sum(r["branch"] == "stabilizing" for r in rows),
        "success_rate": len(good) / len(rows) if rows else None,
        "failed_seeds": [r["seed"] for r in rows if r not in good],
        "quantiles": {key: _quantiles(r[key] for r in rows) for key in COLUMNS[3:]},
    }


def _pending(scenario, seeds: range, folder: Path) -> list[int]:
    """Seeds without a file; refuse where a file holds a run of another scenario."""
    todo = []
    for seed in seeds:
        path = folder / f"{seed}.json"
        if not path.exists():
            todo.append(seed)
            continue
        try:
            stored = json.loads(path.read_text()).get("scenario_hash")
        except (OSError, ValueError, AttributeError):
            stored = None
        if stored != scenario_hash(scenario.with_overrides(seed=seed)):
            raise ArmrlError(
                f"{path}: seed {seed} was run with another scenario (its file, --duration, "
                f"--mode or --robot differ); give a new --out, or delete {folder.parent} to "
                "start afresh"
            )
    return todo


def _save_seed(folder: Path, summary: Summary) -> None:
    text = json_bytes(summary.to_dict(), indent=1)
    atomic_write(folder / f"{summary.seed}.json", lambda fh: fh.write(text))


def sweep(
    path: str | Path,
    seeds: range,
    out: Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    overrides: dict | None = None,
    progress: bool | None = None,
) -> dict:
    """Run every seed not already done, then write ``sweep.csv`` and ``sweep_summary.json``.

    Returns:
        The contents of ``sweep_summary.json``.
    """
    from armrl.scenario import load_scenario

    overrides = overrides or {}
    scenario = load_scenario(path, **overrides)  # bad input fails here, before any file is written
    folder = out / "seeds"
    todo = _pending(scenario, seeds, folder) if folder.is_dir() else list(seeds)
    if not scheduler:  # a cluster's workers check their own memory
        check_memory(scenario, runs=min(workers, len(todo)) or 1)
    show = progress if progress is not None else sys.stderr.isatty()
    bar = None
    if show and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(seeds), initial=len(seeds) - len(todo), unit="seed", leave=False)
    if todo:
        job = (worker_table(scenario), str(path))

        def save(summary: Summary) -> None:  # the seed's file names the robot as the client does
            folder.mkdir(parents=True, exist_ok=True)  # once a seed is done: none, nothing written
            robot = {"robot": scenario.robot, "package_dirs": package_dirs(scenario)}
            _save_seed(folder, dataclasses.replace(summary, **robot))
            if bar is not None:
                bar.update(1)

        if scheduler:
            _run_dask(job, todo, scheduler, save)
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = [pool.submit(run_seed, *job, s) for s in todo]
                for future in as_completed(futures):
                    save(future.result())
    if bar is not None:
        bar.close()
    rows = [_row(Summary.load(folder / f"{s}.json")) for s in seeds]
    # [s] late_start_s: the window of max_abs_error_late_rad
    about = {"scenario": str(path), "overrides": overrides,
             "late_start_s": late_start(scenario.expect)}  # fmt: skip
    return _write_tables(out, rows, len(seeds), about)


def _write_tables(out: Path, rows: list[dict], requested: int, about: dict) -> dict:
    """Write ``sweep.csv`` and ``sweep_summary.json`` (and ``about``) from the seeds' rows."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write(out / "sweep.csv", lambda fh: fh.write(buffer.getvalue().encode()))
    summary = {**summarize_sweep(rows, requested), **about}
    text = json_bytes(summary)
    atomic_write(out / "sweep_summary.json", lambda fh: fh.write(text))
    return summary


def _run_dask(job, todo, scheduler, save) -> None:
    try:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed
    except ImportError:
        raise ArmrlError("--scheduler needs Dask: pip install 'dask[distributed]'") from None
    try:
        client = Client(scheduler, timeout="10s")
    except OSError as exc:
        raise ArmrlError(f"--scheduler {scheduler}: cannot connect ({exc})") from exc
    with client:
        [table] = client.scatter([job[0]], broadcast=True)  # sent once, not once per seed
        futures = [client.submit(run_seed, table, job[1], s, pure=False) for s in todo]
        for future in dask_completed(futures):
            save(future.result())
