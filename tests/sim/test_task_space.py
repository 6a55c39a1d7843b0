"""Results in task space: a frame's error in mm and deg, on the printout, a figure, the playback."""

import base64
import dataclasses
import json
import re

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from conftest import PAPER_ARM, ROOT, SCENARIOS, run_cli
from scipy.spatial.transform import Rotation

import armrl
from armrl.results.printout import run_lines, task_space_line
from armrl.results.summary import Summary, TaskSpace, TaskWindow
from armrl.results.task_space import orientation_error_deg, task_space
from armrl.sim import task_space as sim_task_space
from armrl.viz.playback import resample

CASE1 = SCENARIOS / "paper_case1.toml"
DURATION = 1.5  # [s]


@pytest.fixture(scope="module")
def link2_run(tmp_path_factory):
    """``armrl run`` of the paper's Case 1 judged at ``link2`` (not its tool frame), 1.5 s."""
    folder = tmp_path_factory.mktemp("task_space")
    scenario = folder / "link2.toml"
    scenario.write_text(f'extends = "{CASE1}"\n[reference]\nframe = "link2"\n')
    out = folder / "out"
    proc = run_cli("run", scenario, "--out", out, "--duration", DURATION)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    with np.load(out / "result.npz", allow_pickle=False) as data:
        arrays = {key: data[key] for key in data.files}
    return out, proc.stdout, summary, arrays


def _poses(q: np.ndarray, frame: str) -> tuple[np.ndarray, list[np.ndarray]]:
    """The frame's positions (T, 3) [m] and rotations along q, by Pinocchio on the URDF itself."""
    model = pin.buildModelFromUrdf(str(PAPER_ARM))
    data, fid = model.createData(), model.getFrameId(frame)
    p, rot = [], []
    for qk in q:
        pin.framesForwardKinematics(model, data, qk)
        p.append(data.oMf[fid].translation.copy())
        rot.append(data.oMf[fid].rotation.copy())
    return np.array(p), rot


def test_the_summary_is_the_forward_kinematics_of_result_npz(link2_run):
    _, _, summary, arrays = link2_run
    ts = summary["task_space"]
    assert ts["frame"] == "link2" and ts["reference_residual"] is None
    assert ts["late"] is None and ts["after_probe"] is None  # a 1.5 s run has neither
    p, rot = _poses(arrays["q"], "link2")
    p_ref, rot_ref = _poses(arrays["q_ref"], "link2")
    distance = 1e3 * np.linalg.norm(p - p_ref, axis=1)  # [mm]
    pairs = zip(rot_ref, rot, strict=True)
    angle = np.degrees([np.linalg.norm(pin.log3(a.T @ b)) for a, b in pairs])  # R_refᵀ R
    late = arrays["t"] >= 0.5 * DURATION
    window = ts["last_half"]
    assert window["start_s"] == 0.5 * DURATION
    assert distance[late].max() > 1.0  # the run tracks badly this early: a figure to get right
    assert abs(window["max_position_error_mm"] - distance[late].max()) < 1e-9
    assert abs(window["rms_position_error_mm"] - np.sqrt(np.mean(distance[late] ** 2))) < 1e-9
    assert abs(window["max_orientation_error_deg"] - angle[late].max()) < 1e-9
    assert abs(window["rms_orientation_error_deg"] - np.sqrt(np.mean(angle[late] ** 2))) < 1e-9
    assert abs(ts["max_position_error_mm"] - distance.max()) < 1e-9
    assert abs(ts["max_orientation_error_deg"] - angle.max()) < 1e-9
    assert np.abs(arrays["frame_pos"] - p).max() < 1e-12  # the paths are in result.npz
    assert np.abs(arrays["frame_pos_ref"] - p_ref).max() < 1e-12


def test_the_printout_says_the_frames_error_on_one_line(link2_run):
    _, stdout, summary, _ = link2_run
    w = summary["task_space"]["last_half"]
    line = (
        f"  link2: max {w['max_position_error_mm']:.3g} mm, rms {w['rms_position_error_mm']:.3g} "
        f"mm, max {w['max_orientation_error_deg']:.3g} deg over the last half"
    )
    assert line in stdout.splitlines()


def test_the_figure_is_written(link2_run):
    out = link2_run[0]
    assert (out / "figures" / "task_space.png").stat().st_size > 10_000


def _lines(html: str) -> dict[str, np.ndarray]:
    """The Meshcat lines of a playback page by path: their points (P, 3) [m]."""
    blobs = json.loads(re.search(r"var armrlCommands = (\[.*?\]);", html).group(1))
    lines = {}
    for blob in blobs:
        command = umsgpack.unpackb(base64.b64decode(blob))
        if command["type"] == "set_object" and command["object"]["object"]["type"] == "Line":
            points = command["object"]["geometries"][0]["data"]["attributes"]["position"]
            lines[command["path"]] = np.frombuffer(points["array"].data, np.float32).reshape(-1, 3)
    return lines


def test_the_playback_draws_both_paths_of_the_chosen_frame(link2_run):
    out, _, _, arrays = link2_run
    lines = _lines((out / "playback.html").read_text())
    assert set(lines) == {"/meshcat/path", "/meshcat/reference_path"}
    frames = resample(arrays["t"], arrays["q"], arrays["q_ref"])
    for path, q in (("/meshcat/path", frames.q), ("/meshcat/reference_path", frames.q_ref)):
        expected = _poses(q, "link2")[0]
        assert lines[path].shape == expected.shape
        assert np.abs(lines[path] - expected).max() < 1e-6  # float32 in the page
    assert np.abs(lines["/meshcat/path"] - lines["/meshcat/reference_path"]).max() > 1e-3


def test_no_error_is_zero_and_a_known_error_is_measured_exactly():
    t = np.linspace(0.0, 10.0, 11)
    rot = Rotation.random(t.size, random_state=3).as_matrix()
    p = np.random.default_rng(3).normal(size=(t.size, 3))
    same = task_space("tool0", t, (p, rot), (p.copy(), rot.copy()), 10.0, None)
    for window in (same.last_half, same.late):
        assert dataclasses.astuple(window)[1:] == (0.0, 0.0, 0.0, 0.0)
    assert same.max_position_error_mm == same.max_orientation_error_deg == 0.0
    turn = Rotation.from_rotvec(np.radians(2.0) * np.array([2.0, -1.0, 2.0]) / 3.0).as_matrix()
    off = task_space("tool0", t, (p + [3e-4, 4e-4, 0.0], rot @ turn), (p, rot), 10.0, 2.0)
    assert off.after_probe.start_s == 2.0 and off.late.start_s == 5.0
    assert off.last_half.start_s == 5.0
    for window in (off.after_probe, off.last_half, off.late):
        assert window.max_position_error_mm == pytest.approx(0.5, abs=1e-12)
        assert window.rms_position_error_mm == pytest.approx(0.5, abs=1e-12)
        assert window.max_orientation_error_deg == pytest.approx(2.0, abs=1e-12)


def test_the_orientation_error_is_the_norm_of_log3():
    a = Rotation.random(200, random_state=1).as_matrix()
    b = Rotation.random(200, random_state=2).as_matrix()
    small = a @ Rotation.from_rotvec(1e-7 * np.ones((200, 3))).as_matrix()
    for ref, rot in ((a, b), (a, small)):
        pairs = zip(ref, rot, strict=True)
        log3 = np.degrees([np.linalg.norm(pin.log3(r.T @ m)) for r, m in pairs])
        # within 10° of a half turn log3's arccos loses digits (1e-9 deg; the error's atan2 not)
        away = log3 < 170.0
        assert away.sum() > 150
        assert np.abs(orientation_error_deg(rot, ref) - log3)[away].max() < 1e-9


def test_the_tool_frame_by_default_and_the_references_ik_residual_copied(monkeypatch):
    scenario = armrl.load_scenario(CASE1, duration=0.3)
    assert sim_task_space.task_frame(scenario) == scenario.model.tool_frame == "tool"
    residual = {"position_mm": 2.5e-4, "orientation_deg": 1.5e-5}
    real = sim_task_space.make_reference

    class WithResidual:  # a reference stating its own IK residual, as a Cartesian path does
        def __init__(self, spec, blend):
            self.ik_residual = residual
            self.nominal = real(spec, blend=blend)

    monkeypatch.setattr(sim_task_space, "make_reference", WithResidual)
    summary = armrl.simulate(scenario, progress=False).summary
    ts = summary.task_space
    assert ts.frame == "tool" and ts.reference_residual == residual
    assert Summary.from_dict(json.loads(summary.to_json())).task_space == ts
    late = TaskWindow(5.0, 0.0123, 0.00412, 0.00107, 0.0005)
    summary = dataclasses.replace(summary, task_space=dataclasses.replace(ts, late=late))
    line = (
        "  tool: max 0.0123 mm, rms 0.00412 mm, max 0.00107 deg after 5 s; the reference's IK "
        "residual 0.00025 mm, 1.5e-05 deg"
    )
    assert task_space_line(summary) == line and line in run_lines(summary)


class Damper:  # a controller of no reference of its own: scored against the scenario's
    def step(self, t, q, dq):
        return -20.0 * dq


def _custom(table: dict) -> dict:
    centre = np.array([0.5, 1.0])  # [rad]

    def trajectory(t):
        return centre + 0.1 * np.sin(t), 0.1 * np.cos(t) * np.ones(2), -0.1 * np.sin(t) * np.ones(2)

    return {**table, "reference": {"kind": "custom", "trajectory": trajectory,
                                   "exosystem": lambda q, dq: -(q - centre)}}  # fmt: skip


@pytest.mark.parametrize("kind", ["step", "custom"])
def test_every_kind_of_reference_is_judged_in_task_space(kind):
    scenario = armrl.load_scenario(SCENARIOS / "paper_case3.toml", duration=0.5)  # a step
    if kind == "custom":
        scenario = armrl.scenario_from_dict(_custom(scenario.table))
    assert scenario.reference.kind == kind
    result = armrl.simulate(scenario, controller=Damper(), progress=False)
    ts = result.summary.task_space
    distance = 1e3 * np.linalg.norm(result.frame_pos - result.frame_pos_ref, axis=1)  # [mm]
    assert ts.frame == "tool" and distance.max() > 10.0  # a damper does not track
    assert ts.max_position_error_mm == distance.max()
    assert ts.last_half.max_position_error_mm == distance[result.t >= 0.25].max()


def test_the_docs_describe_every_task_space_key():
    page = (ROOT / "docs" / "reference" / "summary.md").read_text(encoding="utf-8")
    bullet = page[page.index("- `task_space` —") : page.index("- `status` —")]
    described = set(re.findall(r"`([^`]+)`", bullet))
    fields = {f.name for cls in (TaskSpace, TaskWindow) for f in dataclasses.fields(cls)}
    assert fields <= described, fields - described
