"""The command line: a short run end to end, and bad input answered in one line with exit 2."""

import json

import numpy as np
import pytest
from conftest import SCENARIOS, run_cli

SUMMARY_KEYS = {
    "scenario",
    "seed",
    "mode",
    "duration_s",
    "dt_s",
    "status",
    "message",
    "critic_weights",
    "actor_weights",
    "exact_weights",
    "max_weight_error",
    "branch",
    "tracking",
    "cost_u",
    "cost_u_eff",
    "peak_torque_Nm",
    "wall_time_s",
    "rise_gain_condition",
}
TRACKING_KEYS = {
    "settle_time_s",
    "rms_error_rad",
    "max_abs_error_rad",
    "max_abs_error_after_probe_rad",
    "max_abs_error_last_half_rad",
    "max_abs_error_late_rad",
}
NPZ_KEYS = {
    "t",
    "q",
    "dq",
    "q_ref",
    "e",
    "s",
    "tau",
    "u",
    "eps_hat",
    "f_plus_d",
    "Wc",
    "Wa",
    "gamma_eig",
}


armrl = run_cli


def test_run_writes_summary_arrays_and_figures(tmp_path):
    out = tmp_path / "case1"
    proc = armrl("run", SCENARIOS / "paper_case1.toml", "--out", out, "--duration", 3, "--seed", 5)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= summary.keys() and TRACKING_KEYS <= summary["tracking"].keys()
    assert (summary["seed"], summary["mode"], summary["duration_s"]) == (5, "default", 3.0)
    # 3 s is enough for the default mode's extrapolation to reach the stabilizing branch, not
    # W* itself: the run is degraded for that alone
    assert summary["branch"] == "stabilizing", summary["message"]
    assert summary["status"] == "degraded" and len(summary["status_reasons"]) == 1
    assert summary["status_reasons"][0].startswith("the learning did not converge: max |W - W*|")
    assert len(summary["tracking"]["max_abs_error_last_half_rad"]) == 2
    cond = summary["rise_gain_condition"]
    assert cond["holds"] is False and cond["zeta1"] == 50.0 and cond["zeta2"] == 50.0
    with np.load(out / "result.npz", allow_pickle=False) as data:
        assert NPZ_KEYS <= set(data.files)
        T = data["t"].size
        assert T == 300 and data["q"].shape == (T, 2) and data["Wc"].shape == (T, 8)
    for name in ("tracking", "rise_estimate", "critic_weights", "actor_weights"):
        assert (out / "figures" / f"{name}.png").stat().st_size > 10_000
    assert "(default mode): degraded: " in proc.stdout
    assert "\n  degraded: the learning did not converge" in proc.stdout


def test_paper_mode_says_what_it_reached(tmp_path):
    proc = armrl(
        "run",
        SCENARIOS / "paper_case1.toml",
        "--out",
        tmp_path / "p",
        "--duration",
        1,
        "--mode",
        "paper",
        "--no-figures",
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert summary["mode"] == "paper" and summary["initial_weights"]["adjustment"] is None
    assert summary["extrapolation_points"] == 0
    assert summary["initial_weights"]["critic_start"] == summary["initial_weights"]["critic_drawn"]
    assert summary["message"]


BASE = (
    (SCENARIOS / "paper_case1.toml")
    .read_text()
    .replace('"../robots/paper_arm.urdf"', '"paper_arm"')
)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["run", "{dir}/missing.toml"], "no such scenario file"),
        (["run", "{bad}"], "learning.kc: must be > 0"),
        (["run", "{good}", "--duration", "-3"], "duration: must be > 0"),
        (["run", "{good}", "--seed", "-1"], "seed: must be >= 0"),
        (["run", "{good}", "--mode", "fast"], "invalid choice"),
        (["run", "{good}", "--seed", "x"], "invalid int value"),
        (["run", "{badurdf}"], "not well-formed XML"),
        (["run", "{nourdf}"], "no such URDF file"),
        (["run"], "required: scenario"),
        (["fly"], "invalid choice"),
    ],
)
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, args, needle):
    good = tmp_path / "good.toml"
    good.write_text(BASE)
    bad = tmp_path / "bad.toml"
    bad.write_text(BASE.replace("kc = 800.0", "kc = -1.0"))
    (tmp_path / "arm.urdf").write_text("<robot name='a'><link name='l'>")
    badurdf = tmp_path / "badurdf.toml"
    badurdf.write_text(BASE.replace('"paper_arm"', '"arm.urdf"'))
    nourdf = tmp_path / "nourdf.toml"
    nourdf.write_text(BASE.replace('"paper_arm"', '"gone.urdf"'))
    out = tmp_path / "out"
    args = [
        a.format(dir=tmp_path, good=good, bad=bad, badurdf=badurdf, nourdf=nourdf) for a in args
    ]
    proc = armrl(*args, "--out", out) if args[0] == "run" and len(args) > 1 else armrl(*args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()
    assert not list(tmp_path.glob(".out.partial-*"))
