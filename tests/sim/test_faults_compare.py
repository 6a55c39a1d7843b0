"""Faults (shipped examples and others like them), baselines, and reproducibility."""

import dataclasses
import hashlib
import json

import numpy as np
import pytest
from conftest import SCENARIOS, run_cli

import armrl
from armrl.commands.compare import CONTROLLERS, compare, make_controller, run_controller
from armrl.control.reference import make_reference
from armrl.plant.faults import FaultSpec
from armrl.results.summary import Summary
from armrl.sim.build import scenario_reference

FAULTS = sorted((SCENARIOS / "faults").glob("*.toml"))


@pytest.mark.parametrize("path", FAULTS, ids=[p.stem for p in FAULTS])
def test_shipped_fault_scenarios_hold_what_their_files_state(path):
    scenario = armrl.load_scenario(path)
    assert scenario.expect, f"{path.name} states no bounds"
    s = armrl.simulate(scenario, progress=False).summary.to_dict()
    assert s["status"] == scenario.expect.get("status", "ok"), s["message"]
    assert s["expectations"]["holds"], s["expectations"]


def test_every_kind_of_fault_is_shipped():
    names = {p.stem for p in FAULTS}
    assert {
        "sensor_noise",
        "torque_saturation",
        "payload",
        "model_error",
        "actuator_delay",
        "encoder_velocity",
        "clock_jitter",
        "nan_measurement",
        "corrupted_weight",
    } <= names


@pytest.mark.parametrize(
    "faults",
    [
        FaultSpec(sensor_noise_q=0.002, sensor_noise_dq=0.02),
        FaultSpec(actuator_delay_steps=2),
        FaultSpec(payload_mass=0.5, payload_time=5.0, payload_link="link2"),  # at joint 2
        FaultSpec(
            sensor_noise_q=0.0005,
            actuator_delay_steps=1,
            payload_mass=0.3,
            payload_time=8.0,
            payload_link="link2",
        ),
    ],
    ids=["more noise", "two-sample delay", "lighter payload sooner", "combined"],
)
def test_faults_not_shipped_behave_the_same(faults):
    base = armrl.load_scenario(SCENARIOS / "faults" / "sensor_noise.toml", seed=7, duration=15.0)
    # the shipped file's [expect] is for its 30 s; these runs are held to the bounds below
    unbound = dataclasses.replace(base, faults=faults, expect={})
    s = armrl.simulate(unbound, progress=False).summary.to_dict()
    assert s["status"] == "ok", s["message"]
    assert s["tracking"]["settle_time_s"] is not None and s["tracking"]["settle_time_s"] < 10.0
    assert max(s["tracking"]["max_abs_error_late_rad"]) <= 0.045  # the shipped files' worst bound


def test_saturation_without_anti_windup_is_reported_as_it_goes():
    sc = armrl.load_scenario(SCENARIOS / "faults" / "torque_saturation.toml", duration=8.0)
    plain = dataclasses.replace(
        sc, controller=dataclasses.replace(sc.controller, anti_windup=False)
    )
    s = armrl.simulate(plain, progress=False).summary.to_dict()
    assert s["faults"]["saturation_time_s"] > 0
    assert s["expectations"]["holds"] is False  # RISE's integral winds up: a finding, kept visible


def test_compare_has_all_four_controllers_with_their_cost():
    scenario = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=4.0)
    rows = [run.row for run in compare(scenario)]
    assert [r["controller"] for r in rows] == list(CONTROLLERS)
    # in 4 s the learning has not reached W*: the two learning controllers are degraded for it
    statuses = [r["status"] for r in rows]
    assert statuses == ["degraded", "degraded", "ok", "ok"], statuses
    for r in rows:
        assert r["cost_u_eff"] > 0 and max(r["peak_torque_Nm"]) > 0
        assert min(r["max_abs_error_last_half_rad"]) > 0


def test_compare_cli_writes_json_and_figure(tmp_path):
    out = tmp_path / "cmp"
    proc = run_cli("compare", SCENARIOS / "paper_case1.toml", "--out", out, "--duration", "2")
    assert proc.returncode == 0, proc.stderr
    rows = json.loads((out / "compare.json").read_text())
    assert {r["controller"] for r in rows} == set(CONTROLLERS)
    assert all(
        {"cost_u_eff", "rms_error_rad", "max_abs_error_last_half_rad", "peak_torque_Nm", "status"}
        <= r.keys()
        for r in rows
    )
    assert (out / "compare_errors.png").stat().st_size > 10_000


def _wide(tmp_path):
    """track.toml with a reference over each joint's whole range: held inside the limits."""
    path = tmp_path / "wide.toml"
    path.write_text(f'extends = "{SCENARIOS / "track.toml"}"\nduration = 5.0\n'
                    "[reference]\namplitude_fraction = 1.0\nfrequency = 0.5\n"
                    '[controller]\nvelocity_limits = "warn"\n')  # fmt: skip
    return path


def test_the_four_controllers_follow_the_reference_the_scenario_gives(tmp_path):
    scenario = armrl.load_scenario(_wide(tmp_path))
    times = np.linspace(0.0, scenario.duration, 501)  # [s]
    followed = scenario_reference(scenario)
    expected = np.array([followed(t)[0] for t in times])  # (T, n) [rad]
    unheld = make_reference(scenario.reference)
    assert np.abs(np.array([unheld(t)[0] for t in times]) - expected).max() > 0.5  # [rad]
    for kind in CONTROLLERS:
        reference = make_controller(scenario, kind).reference
        got = np.array([reference(t)[0] for t in times])
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12, err_msg=kind)


def test_compare_writes_each_controller_s_run_as_a_run_folder(tmp_path):
    out = tmp_path / "cmp"
    proc = run_cli("compare", _wide(tmp_path), "--out", out)
    assert proc.returncode == 0, proc.stderr
    rows = {r["controller"]: r for r in json.loads((out / "compare.json").read_text())}
    logged = {}
    for kind in CONTROLLERS:
        summary = Summary.load(out / kind / "summary.json")
        assert summary.status == rows[kind]["status"] and summary.cost_u_eff is not None
        assert summary.cost_u_eff == pytest.approx(rows[kind]["cost_u_eff"], rel=1e-12)
        task = summary.task_space  # the frame's error in mm, as the summary has it
        assert rows[kind]["frame"] == task.frame
        assert rows[kind]["max_position_error_last_half_mm"] == task.last_half.max_position_error_mm
        with np.load(out / kind / "result.npz") as data:
            logged[kind] = data["q_ref"]  # (T, n) [rad]: what the run was scored against
            assert data["t"].size == logged[kind].shape[0] > 400
    for kind in CONTROLLERS:
        np.testing.assert_allclose(logged[kind], logged["adp_rise"], rtol=0, atol=1e-9,
                                   err_msg=kind)  # fmt: skip
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [*CONTROLLERS, "compare.json", "compare_errors.png"]
    )
    assert not list(tmp_path.glob(".cmp.*"))  # no staging folder left behind


def test_same_scenario_and_seed_give_identical_result_files(tmp_path):
    digests = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        proc = run_cli(
            "run",
            SCENARIOS / "paper_case2.toml",
            "--out",
            out,
            "--duration",
            "2",
            "--seed",
            "3",
            "--no-figures",
            "--no-html",
        )
        assert proc.returncode == 0, proc.stderr
        digests.append(hashlib.sha256((out / "result.npz").read_bytes()).hexdigest())
        summary = json.loads((out / "summary.json").read_text())
        assert {"armrl", "pinocchio", "numpy"} <= summary["versions"].keys()
        assert len(summary["scenario_hash"]) == 64
    assert digests[0] == digests[1]


def test_compare_applies_the_scenario_s_faults_to_every_controller():
    scenario = armrl.load_scenario(SCENARIOS / "faults" / "torque_saturation.toml", duration=1.0)
    limit = 1000.0  # [N m], the paper arm's URDF effort
    rows = [run.row for run in compare(scenario)]
    for r in rows:
        assert r["faults"]["torque_saturation"] is True, r["controller"]
        assert max(r["peak_torque_Nm"]) <= limit + 1e-9, r["controller"]
    # without the fault the same start asks for more than the limit
    free = dataclasses.replace(scenario, faults=FaultSpec())
    assert max(run_controller(free, "pd").row["peak_torque_Nm"]) > limit


def test_the_two_costs_have_two_names():
    scenario = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=0.5)
    row = run_controller(scenario, "adp_rise").row
    summary = armrl.simulate(scenario, progress=False).summary.to_dict()
    assert "cost" not in row and "cost" not in summary
    assert row["cost_u_eff"] > 0 and summary["cost_u"] > 0 and summary["cost_u_eff"] is None
    assert row["cost_u_eff"] != summary["cost_u"]


def test_on_track_the_paper_s_controller_tracks_best_of_the_four():
    """The compare figures' targets on one arm (the docs' results have every arm)."""
    scenario = armrl.load_scenario(SCENARIOS / "track.toml", robot="ur5")
    rows = {run.row["controller"]: run.row for run in compare(scenario)}
    late = {kind: max(r["max_abs_error_last_half_rad"]) for kind, r in rows.items()}
    assert min(late, key=late.get) == "adp_rise", late
    costs = {kind: r["cost_u_eff"] for kind, r in rows.items()}
    assert min(costs, key=costs.get) == "adp_rise", costs
