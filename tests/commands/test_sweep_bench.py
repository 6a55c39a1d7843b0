"""Monte Carlo sweeps (local pool and Dask), their resumption, and the benchmark table."""

import csv
import json
import os
import shutil
import subprocess
import sys
import time
import tomllib

import pytest
from conftest import PAPER_ARM_LIMITED, ROOT, SCENARIOS, run_cli

from armrl.commands.bench import SCENARIOS as BENCH_SCENARIOS
from armrl.commands.bench import deadline, format_deadline, format_table, measure
from armrl.commands.sweep import sweep
from armrl.scenario import load_scenario
from armrl.sim.summarize import scenario_hash

CASE1 = SCENARIOS / "paper_case1.toml"


_cli = run_cli


def test_sweep_of_6_seeds_with_2_workers_then_resumed(tmp_path):
    out = tmp_path / "sweep"
    first = _cli("sweep", CASE1, "--seeds", "0:6", "--workers", 2, "--out", out, "--duration", 3)
    assert first.returncode == 0, first.stderr
    rows = list(csv.DictReader((out / "sweep.csv").open()))
    assert [int(r["seed"]) for r in rows] == list(range(6))
    assert all(r["status"] in ("ok", "degraded") for r in rows)  # degraded: unconverged in 3 s
    summary = json.loads((out / "sweep_summary.json").read_text())
    assert summary["seeds_done"] == 6 and summary["quantiles"]["max_weight_error"]["max"] > 0
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "seeds").iterdir()}
    start = time.perf_counter()
    again = _cli("sweep", CASE1, "--seeds", "0:6", "--workers", 2, "--out", out, "--duration", 3)
    assert again.returncode == 0 and time.perf_counter() - start < 5.0
    assert stamps == {p.name: p.stat().st_mtime_ns for p in (out / "seeds").iterdir()}


def test_interrupted_sweep_runs_only_the_missing_seeds(tmp_path):
    out = tmp_path / "sweep"
    sweep(CASE1, range(0, 3), out, workers=1, overrides={"duration": 0.5}, progress=False)
    (out / "seeds" / "1.json").unlink()  # as if interrupted before seed 1 finished
    kept = (out / "seeds" / "0.json").stat().st_mtime_ns
    summary = sweep(CASE1, range(0, 4), out, workers=1, overrides={"duration": 0.5}, progress=False)
    assert summary["seeds_done"] == 4 and (out / "seeds" / "1.json").exists()
    assert (out / "seeds" / "0.json").stat().st_mtime_ns == kept


def test_sweep_on_a_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        summary = sweep(
            CASE1,
            range(0, 2),
            tmp_path / "d",
            scheduler=cluster.scheduler_address,
            overrides={"duration": 0.5},
            progress=False,
        )
    assert summary["seeds_done"] == 2 and summary["diverged"] == 0


@pytest.mark.parametrize("seeds", ["5", "3:1", "a:b", "-1:4"])
def test_bad_seed_ranges(tmp_path, seeds):
    proc = _cli("sweep", CASE1, "--seeds", seeds, "--out", tmp_path / "s")
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "--seeds" in proc.stderr and not (tmp_path / "s").exists()


def test_bench_row_and_table():
    row = measure("case 1", load_scenario(CASE1), run_seconds=0.5, steps=200)
    assert row.dof == 2 and row.basis_size == 8 and row.step_p50_us > 0
    assert row.step_p99_us >= row.step_p50_us and row.realtime_factor > 0
    table = format_table([row])
    assert "| case 1 | paper_arm | 2 | 8 | 30 (30/step) |" in table


def test_the_deadline_margin_counts_every_step_but_the_first():
    d = deadline("case 1", load_scenario(CASE1), seconds=0.3)
    assert d.steps == 299 and d.period_us == 1000.0 and d.first_ms > 0
    assert 0.0 <= d.over_period <= d.over_half <= 1.0
    assert 0 < d.p999_us <= d.max_us
    assert (d.over_period > 0) == (d.max_us > 1000.0)
    line = format_deadline(d)
    assert "case 1, 0.3 s at 1000 Hz (299 steps after the first): step p99.9" in line


def test_sweep_refuses_to_resume_with_another_scenario(tmp_path):
    out = tmp_path / "sweep"
    first = _cli("sweep", CASE1, "--seeds", "0:2", "--workers", 1, "--out", out, "--duration", 0.3)
    assert first.returncode == 0, first.stderr
    table = (out / "sweep.csv").read_text()
    for change in (["--duration", 0.4], ["--duration", 0.3, "--mode", "paper"],
                   ["--duration", 0.3, "--robot", SCENARIOS.parent / "robots" / "paper_arm.urdf",
                    "--seeds", "0:3"]):  # fmt: skip
        args = ["sweep", CASE1, "--seeds", "0:2", "--workers", 1, "--out", out, *change]
        proc = _cli(*args)
        if "--robot" in change:  # the same URDF by path: the same experiment, resumed
            assert proc.returncode == 0, proc.stderr
            continue
        assert proc.returncode == 2, proc.stdout
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and "another scenario" in lines[0] and "--out" in lines[0]
        assert (out / "sweep.csv").read_text() == table


def test_sweep_over_diverging_seeds_completes_and_counts_them(tmp_path):
    # the paper's laws diverge on these seeds; with 1000 N m actuators the watchdog sees the actor
    # ask for more than they give and freezes the learning: degraded
    arm = f'robot = "{PAPER_ARM_LIMITED}"\n'
    bare = tmp_path / "bare.toml"
    bare.write_text(f'extends = "{CASE1}"\n{arm}[controller]\nwatchdog = false\n')
    guarded = tmp_path / "guarded.toml"
    guarded.write_text(f'extends = "{CASE1}"\n{arm}')
    for scenario, counts in [(bare, (0, 0, 2)), (guarded, (0, 2, 0))]:
        out = tmp_path / scenario.stem
        proc = _cli(
            "sweep", scenario, "--seeds", "3:5", "--workers", 1, "--out", out, "--mode", "paper",
            "--duration", 1,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        summary = json.loads((out / "sweep_summary.json").read_text())
        assert summary["seeds_done"] == 2
        assert (summary["ok"], summary["degraded"], summary["diverged"]) == counts
        assert f"{counts[1]} degraded, {counts[2]} diverged" in proc.stdout


def test_bench_sizes_the_disturbance_to_what_it_runs(monkeypatch):
    from armrl.plant.disturbance import DISTURBANCES, RandomDisturbance

    sizes = []

    class Recording(RandomDisturbance):
        def __init__(self, low, high, hold, duration, seed):
            sizes.append(duration)
            super().__init__(low, high, hold, duration, seed)

    monkeypatch.setitem(DISTURBANCES._classes, "random", Recording)
    row = measure("case 2", load_scenario(SCENARIOS / "paper_case2.toml"), 0.0, steps=100)
    assert row.step_p50_us > 0
    assert sizes and max(sizes) <= 1.0  # [s]: 400 controller periods of 1 ms, not 1e9 s


def _installed(site):
    """armrl as a wheel installs it into ``site``: its modules and the declared package data."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = config["tool"]["setuptools"]["package-data"]["armrl"]
    package = ROOT / "armrl"
    data = [path for pattern in patterns for path in package.glob(pattern)]
    for path in [*package.rglob("*.py"), *data]:
        target = site / "armrl" / path.relative_to(package)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, target)
    return site


def test_bench_runs_from_an_installed_package_in_any_folder(tmp_path):
    site, elsewhere = _installed(tmp_path / "site"), tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(site)}  # before the editable install of the checkout

    def python(*args):
        return subprocess.run([sys.executable, *args], cwd=elsewhere, env=env, text=True,
                              capture_output=True, timeout=600)  # fmt: skip

    where = python("-c", "import armrl; print(armrl.__file__)")
    assert where.stdout.strip() == str(site / "armrl" / "__init__.py"), where
    proc = python("-m", "armrl.commands.cli", "bench", "--steps", "1", "--run-seconds", "0",
                  "--deadline-seconds", "0.01")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "| paper Case 1 | paper_arm | 2 | 8 | 30 (30/step) |" in proc.stdout
    assert "| ground truth, panda | panda | 7 | 56 |" in proc.stdout
    assert "paper Case 1, 0.01 s at 1000 Hz" in proc.stdout
    assert "numpy_baseline.py not found" in proc.stdout  # the plain loop is the checkout's


@pytest.mark.parametrize("name", ["paper_case1", "paper_case1_terms", "ground_truth"])
def test_the_bench_s_scenarios_are_the_source_tree_s(name):
    shipped = load_scenario(BENCH_SCENARIOS / f"{name}.toml")
    assert scenario_hash(shipped) == scenario_hash(load_scenario(SCENARIOS / f"{name}.toml"))
