"""A sweep on a Dask cluster whose worker runs in another folder than the client."""

import contextlib
import json
import pickle
import socket
import subprocess
import sys
import time

import pytest
from conftest import ROOT, SCENARIOS, run_cli

from armrl.commands.sweep import WorkerError, run_seed, worker_table
from armrl.scenario import load_scenario

pytest.importorskip("distributed")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@contextlib.contextmanager
def _cluster(folder):
    """A scheduler and one worker, local processes on 127.0.0.1 started in ``folder``."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m"]
    common = {"cwd": folder, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = subprocess.Popen(
        [*dask, "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port),
         "--no-dashboard"], **common,
    )  # fmt: skip
    worker = None
    try:
        worker = subprocess.Popen(
            [*dask, "distributed.cli.dask_worker", address, "--host", "127.0.0.1",
             "--nworkers", "1", "--nthreads", "1", "--no-dashboard"], **common,
        )  # fmt: skip
        from distributed import Client

        deadline = time.monotonic() + 60
        with Client(address, timeout="30s") as client:
            while not client.scheduler_info()["workers"]:
                assert time.monotonic() < deadline, "the worker did not join"
                time.sleep(0.2)
        yield address
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                proc.terminate()
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()


def test_sweep_with_a_relative_path_on_a_worker_in_another_folder(tmp_path):
    elsewhere = tmp_path / "worker"
    elsewhere.mkdir()
    out = tmp_path / "sweep"
    with _cluster(elsewhere) as address:
        proc = run_cli(
            "sweep", "scenarios/paper_case1.toml", "--seeds", "0:2", "--scheduler", address,
            "--out", out, "--duration", "0.3", cwd=ROOT,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        summary = json.loads((out / "sweep_summary.json").read_text())
        # 0.3 s: finished, the learning not converged so soon (degraded for it)
        assert summary["seeds_done"] == 2 and summary["diverged"] == 0, summary
        seed = json.loads((out / "seeds" / "1.json").read_text())
        assert seed["robot"].endswith("robots/paper_arm.urdf"), seed["robot"]  # not its text
    # the local pool reuses the seeds the cluster ran (same scenario, same hash)
    again = run_cli(
        "sweep", "scenarios/paper_case1.toml", "--seeds", "0:2", "--out", out,
        "--duration", "0.3", cwd=ROOT,
    )  # fmt: skip
    assert again.returncode == 0, again.stderr


def test_a_workers_refusal_names_the_worker_and_crosses_processes():
    table = worker_table(load_scenario(SCENARIOS / "paper_case1.toml", duration=0.3))
    table = {**table, "learning": {**table["learning"], "kc": -1.0}}
    with pytest.raises(WorkerError) as info:
        run_seed(table, "scenarios/paper_case1.toml", 3)
    message = str(info.value)
    assert message.startswith("worker ") and "seed 3" in message and "learning.kc" in message
    assert str(pickle.loads(pickle.dumps(info.value))) == message


def test_any_failure_of_a_worker_is_named_as_the_workers(monkeypatch):
    import importlib

    from armrl.core.errors import WorkerFailure

    def broken(*args, **kwargs):
        raise RuntimeError("the worker's own failure")

    monkeypatch.setattr(importlib.import_module("armrl.sim.simulate"), "simulate", broken)
    table = worker_table(load_scenario(SCENARIOS / "paper_case1.toml", duration=0.3))
    with pytest.raises(WorkerFailure, match=r"^worker .*, seed 3: RuntimeError: the worker's own"):
        run_seed(table, "scenarios/paper_case1.toml", 3)
