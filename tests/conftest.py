import importlib
import os
import signal
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
PAPER_ARM = ROOT / "robots" / "paper_arm.urdf"
PAPER_ARM_LIMITED = ROOT / "robots" / "paper_arm_limited.urdf"  # with 1000 N m actuators


def learning_only_unconverged(summary) -> bool:
    """Whether a finished run's only reasons for ``degraded`` are its learning's, as in a run
    too short for the weights to converge (no clip, no velocity over its limit, no oscillation)."""
    return summary.success and all(
        reason.startswith("the learning did not converge") for reason in summary.status_reasons
    )


LIFT_ARM = ROOT / "tests" / "robots" / "lift_arm.urdf"  # yaw, a prismatic lift, elbow
G = 9.81  # [m/s²]


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


def paper_dynamics(q, dq):
    """The paper's (28) with rho = (5, 1, 1, 1.2 g, g)."""
    c, s = np.cos(q[1]), np.sin(q[1])
    M = np.array([[5 + 2 * c, 1 + c], [1 + c, 1.0]])
    C = np.array([[-s * dq[1], -s * (dq[0] + dq[1])], [s * dq[0], 0.0]])
    Gv = np.array([1.2 * G * np.cos(q[0]) + G * np.cos(q[0] + q[1]), G * np.cos(q[0] + q[1])])
    return M, C, Gv


@pytest.fixture(scope="session")
def paper_runs():
    """Full 150 s default-mode runs of the paper's cases (seed 2), computed once per session."""
    import armrl

    cache = {}

    def get(case: int):
        if case not in cache:
            scenario = armrl.load_scenario(SCENARIOS / f"paper_case{case}.toml", seed=2)
            cache[case] = armrl.simulate(scenario, progress=False)
        return cache[case]

    return get


def require_docs_extra(module: str):
    """``module`` of the ``[docs]`` extra, imported; skip without it (fail under ``CI=true``)."""
    try:
        return importlib.import_module(module)
    except ImportError:
        if os.environ.get("CI"):
            pytest.fail("the docs extra is not installed: pip install -e '.[docs]'")
        pytest.skip("the docs extra is not installed (pip install -e '.[docs]')")


def run_cli(*args, cwd=None, timeout=300) -> subprocess.CompletedProcess:
    """Run ``armrl ARGS`` as a user would, in a fresh process; capture its output."""
    return subprocess.run(
        [sys.executable, "-m", "armrl.commands.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
    )


def cli_in_process(*args, cwd=None, timeout=300) -> subprocess.CompletedProcess:
    """Run ``armrl ARGS`` in this process (``main(argv)``): what :func:`run_cli` returns, sooner.

    The exit code, stdout and stderr are the command's: argparse's exits (``SystemExit``) give
    theirs, and warnings reach stderr under a fresh interpreter's filters. Output is captured at
    the file descriptors, so what a process the command forks (the figure workers) writes is
    caught too. An exception that ``main`` lets escape (where the command would print a
    traceback) is raised here, failing the test, as is a command still running after
    ``timeout`` [s]. The working folder and the signal handlers are restored afterwards. For the
    many refusals of bad input; ``test_cli.py`` checks the same in a fresh process.
    """
    from armrl.commands.cli import main

    def too_long(*_):
        raise TimeoutError(f"armrl {' '.join(map(str, args))} ran over {timeout} s")

    here = Path.cwd()
    handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGALRM)}
    streams = sys.stdout, sys.stderr
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        for stream in streams:
            stream.flush()
        saved = os.dup(1), os.dup(2)
        os.dup2(out.fileno(), 1)
        os.dup2(err.fileno(), 2)
        sys.stdout, sys.stderr = (open(fd, "w", buffering=1, encoding="utf-8", closefd=False)
                                  for fd in (1, 2))  # fmt: skip
        signal.signal(signal.SIGALRM, too_long)
        signal.alarm(timeout)
        try:
            if cwd is not None:
                os.chdir(cwd)
            with warnings.catch_warnings():
                warnings.resetwarnings()  # Python's own defaults, not pytest's
                for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning):
                    warnings.simplefilter("ignore", category)
                warnings.simplefilter("ignore", ResourceWarning)
                try:
                    code = main([str(a) for a in args])
                except SystemExit as exc:  # as the interpreter turns it into an exit code
                    if exc.code is None or isinstance(exc.code, int):
                        code = exc.code or 0
                    else:
                        print(exc.code, file=sys.stderr)
                        code = 1
        finally:
            signal.alarm(0)
            sys.stdout.flush()
            sys.stderr.flush()
            sys.stdout, sys.stderr = streams
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            os.chdir(here)
            for sig, handler in handlers.items():
                signal.signal(sig, handler)
        out.seek(0)
        err.seek(0)
        stdout, stderr = (f.read().decode("utf-8", errors="replace") for f in (out, err))
    return subprocess.CompletedProcess(["armrl", *map(str, args)], code, stdout, stderr)
