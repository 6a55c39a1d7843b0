import contextlib
import io
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
PAPER_ARM = ROOT / "robots" / "paper_arm.urdf"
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


def run_cli(*args, cwd=None, timeout=300) -> subprocess.CompletedProcess:
    """Run ``armrl ARGS`` as a user would, in a fresh process; capture its output."""
    return subprocess.run(
        [sys.executable, "-m", "armrl.commands.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
    )


def cli_in_process(*args, cwd=None) -> subprocess.CompletedProcess:
    """Run ``armrl ARGS`` in this process (``main(argv)``): what :func:`run_cli` returns, sooner.

    The exit code, stdout and stderr are the command's: argparse's exits (``SystemExit``) give
    theirs, and warnings reach stderr under a fresh interpreter's filters. An exception that
    ``main`` lets escape (where the command would print a traceback) is raised here, failing the
    test. The working folder and the SIGTERM handler ``main`` installs are restored afterwards.
    For the many refusals of bad input; ``test_cli.py`` checks the same in a fresh process.
    """
    from armrl.commands.cli import main

    out, err = io.StringIO(), io.StringIO()
    here, handler = Path.cwd(), signal.getsignal(signal.SIGTERM)
    try:
        if cwd is not None:
            os.chdir(cwd)
        with (
            contextlib.redirect_stdout(out),
            contextlib.redirect_stderr(err),
            warnings.catch_warnings(),
        ):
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
        os.chdir(here)
        signal.signal(signal.SIGTERM, handler)
    return subprocess.CompletedProcess(
        ["armrl", *map(str, args)], code, out.getvalue(), err.getvalue()
    )
